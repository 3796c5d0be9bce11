# PPO on quadgym/Land-v0: touch down within 0.1 m of the pad at <= 0.25 m/s from 1-3 m
# (quadgym/tasks/land.py); benchmarks/bench_train_land.py measures the time to >= 95 % soft
# landings on unseen seeds. Sections as in hover_ppo.yaml; the task's reward lives in
# configs/task/land.yaml.
env:
  task: land
  action_mode: rotor
ppo:
  learning_rate: lin_5.0e-4
  n_steps: 64                 # x 128 envs = 8192 transitions per update
  batch_size: 2048
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.98
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [64, 64]
    activation_fn: tanh
    log_std_init: -1.0
train:
  num_envs: 128
  total_timesteps: 6004736
  seed: 0
  normalize_obs: true
  normalize_reward: true
  eval_freq: 250000
  eval_episodes: 100
  checkpoint_freq: 1000000
  torch_threads: 1
  run_root: runs
