# PPO on quadgym/Waypoint-v0: the hover_ppo settings (see there for why) on the waypoint task;
# benchmarks/bench_train_waypoint.py measures it. Sections: env (TaskConfig fields merged onto
# configs/task/<env.task>.yaml, the reward lives there), ppo (SB3 PPO keyword arguments),
# train (quadgym.training.TrainSettings).
env:
  task: waypoint
ppo:
  learning_rate: lin_5.0e-4   # linear decay to 0 at total_timesteps
  n_steps: 64                 # x 128 envs = 8192 transitions per update
  batch_size: 1024            # as hover_ppo.yaml: seed 0 at 100 % at 800k steps (2048: 84 % at 1.6M)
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
    optimizer_kwargs: {fused: true}  # torch's fused Adam: the same update, fewer calls
train:
  num_envs: 128
  total_timesteps: 4005888
  seed: 0
  normalize_obs: true
  normalize_reward: true
  eval_freq: 400000
  eval_episodes: 100
  checkpoint_freq: 1000000
  torch_threads: 1
  run_root: runs
