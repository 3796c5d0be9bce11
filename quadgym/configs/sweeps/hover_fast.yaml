# The search for the fastest PPO hover on a 2-core CPU: Optuna (Ray Tune's OptunaSearch) samples
# the space, the objective is the wall time until the first periodic evaluation with >= 95 %
# success and a median final error <= 2 cm (time_to_target_s; a trial stops there), ASHA stops
# the trials that lag. One trial at a time, so each time is that of a run alone on the machine
# (the other core free, as for quadgym-train). Its results table is in docs/results.md
# ("Training speed"), beside the probes that gave configs/hover_ppo.yaml its values.
#   quadgym-sweep hover_fast
name: hover_fast
base: hover_ppo
set:
  train.total_timesteps: 1507328   # 1.5M: the cap of a trial (and the lr decay horizon)
  train.eval_freq: 65536
  train.eval_episodes: 100
  train.checkpoint_freq: 0
  train.tensorboard: false
seeds: [0]
target: {success_rate: 0.95, final_error_median_m: 0.02}
resources: {cpus_per_trial: 1, max_concurrent_trials: 1}
search:
  space:
    ppo.learning_rate: {choice: [lin_5.0e-4, lin_1.0e-3, lin_2.0e-3]}
    ppo.n_epochs: {randint: [3, 11]}
    ppo.batch_size: {choice: [2048, 4096, 8192]}
    ppo.n_steps: {choice: [32, 64]}
    train.num_envs: {choice: [128, 256]}
    ppo.gae_lambda: {uniform: [0.97, 0.99]}
    ppo.policy_kwargs.activation_fn: {choice: [tanh, relu]}
    ppo.policy_kwargs.log_std_init: {uniform: [-1.5, -0.5]}
    train.update_threads: {choice: [1, 2]}
  # first the PPO values of the previous round (on the base config's 2 m bound): a trial to beat
  start_points:
    - ppo.learning_rate: lin_5.0e-4
      ppo.n_epochs: 5
      ppo.batch_size: 2048
      ppo.n_steps: 64
      train.num_envs: 128
      ppo.gae_lambda: 0.98
      ppo.policy_kwargs.activation_fn: tanh
      ppo.policy_kwargs.log_std_init: -1.0
      train.update_threads: 1
  metric: time_to_target_s
  num_samples: 20
  algorithm: optuna
  scheduler: {type: asha, grace_period: 393216, reduction_factor: 2}
max_failures: 2
