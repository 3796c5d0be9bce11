# PPO on quadgym/Track-v0 (configs/task/track.yaml: a 2 m x 1 m figure-eight, 10 s period,
# random start phase, 15 s episodes): the hover_ppo settings (see there for why) on the
# tracking task; benchmarks/bench_train_track.py measures RMS tracking error vs wall time
# (target: <= 10 cm within 5 min on a 2-core CPU). Sections: env (TaskConfig fields merged onto
# configs/task/<env.task>.yaml, the reward lives there), ppo (SB3 PPO keyword arguments),
# train (quadgym.training.TrainSettings).
env:
  task: track
  action_mode: rotor
ppo:
  learning_rate: lin_5.0e-4   # linear decay to 0 at total_timesteps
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
  total_timesteps: 4005888     # 8M: 0.3 cm but 6 % flips at the start (lr decays too slowly)
  seed: 0
  normalize_obs: true
  normalize_reward: true
  eval_freq: 500000
  eval_episodes: 100
  checkpoint_freq: 1000000
  torch_threads: 1
  run_root: runs
