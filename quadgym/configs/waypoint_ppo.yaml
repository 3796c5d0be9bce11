# PPO on quadgym/Waypoint-v0. Sections: env (TaskConfig fields merged onto
# configs/task/<env.task>.yaml), ppo (SB3 PPO kwargs), train (quadgym.training.TrainSettings).
env:
  task: waypoint
ppo:
  learning_rate: 3.0e-4
  n_steps: 64
  batch_size: 1024
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -0.5}
train:
  num_envs: 64
  total_timesteps: 5000000
  seed: 0
  normalize_obs: true
  normalize_reward: true
  eval_freq: 250000
  eval_episodes: 100
  checkpoint_freq: 1000000
  torch_threads: 1
  run_root: runs
