# PPO with one policy shared by every drone of quadgym/Swap-v0 (K = 4 on a 4 m circle; docs/fleets.md).
# Each drone is one row of the batch (its own observation: its state, its goal error and its 3
# nearest neighbours), so SB3 trains the shared policy on all rows unchanged. train.num_envs
# counts rows (drones): 256 = 64 env groups of 4; train.eval_episodes counts groups.
# Sections as in hover_ppo.yaml: env (TaskConfig fields merged onto configs/task/swap.yaml),
# ppo (SB3 PPO keyword arguments), train (quadgym.training.TrainSettings).
env:
  task: swap
  fleet: {num_drones: 4}
ppo:
  learning_rate: lin_5.0e-4
  n_steps: 64                 # x 256 rows = 16384 transitions per update
  batch_size: 4096
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.98
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [128, 128]
    activation_fn: tanh
    log_std_init: -1.0
train:
  num_envs: 256
  total_timesteps: 5013504   # ~40 min measured under load here (benchmarks/bench_fleet.py)
  seed: 0
  normalize_obs: true
  normalize_reward: true
  eval_freq: 500000
  eval_episodes: 50
  checkpoint_freq: 1000000
  torch_threads: 1
  run_root: runs
