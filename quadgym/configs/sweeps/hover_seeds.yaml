# The default hover config (configs/hover_ppo.yaml) over 5 seeds: the honest learning result,
# with mean, median, IQM and a 95% bootstrap CI over seeds (quadgym-sweep hover_seeds).
# 1 CPU per trial: on a 2-core machine 2 trials run at once, on a cluster one per CPU.
name: hover_seeds
base: hover_ppo
seeds: 5
target: {success_rate: 0.95, final_error_median_m: 0.02}   # time/steps to target per seed
resources:
  cpus_per_trial: 1
max_failures: 3
