# PPO on quadgym/Hover-v0 (the quadgym-train default): >= 95 % success with a median final
# error <= 2 cm after ~1M steps, ~0.5 cm at the end of the 4M steps; the hover_fast search's
# best single-seed trial (configs/sweeps/hover_fast.yaml) did not hold over seeds 0-4, so
# these values stay (docs/results.md "Training speed"); benchmarks/bench_train_hover.py
# --seeds measures them. Sections: env (TaskConfig fields merged onto
# configs/task/<env.task>.yaml, the reward lives there), ppo (SB3 PPO keyword arguments),
# train (quadgym.training.TrainSettings).
env:
  task: hover
  action_mode: rotor          # wrench learns as fast; rotor needs no inverse mixer
ppo:
  learning_rate: lin_5.0e-4   # linear decay to 0 at total_timesteps: the hover point settles
  n_steps: 64                 # x 128 envs = 8192 transitions per update
  batch_size: 2048
  n_epochs: 5
  gamma: 0.99
  # The key setting: with 0.95 the learned hover point drifted 5-28 cm off target after first
  # reaching < 2 cm (white per-step noise barely moves a lagged 50 Hz vehicle, so precise
  # position credit needs the longer GAE horizon); 0.98 keeps it < 2 cm on every seed tried.
  gae_lambda: 0.98
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [64, 64]
    activation_fn: tanh
    log_std_init: -1.0        # std 0.37 of the +/-1 rotor command range at the start
train:
  num_envs: 128               # policy calls batch 128 envs: ~45k steps/s on one core
  total_timesteps: 4005888     # 489 whole rollouts of n_steps x num_envs = 8192 steps
  seed: 0
  normalize_obs: true
  normalize_reward: true
  eval_freq: 250000
  eval_episodes: 100
  checkpoint_freq: 1000000
  torch_threads: 1            # 2: only ~5% faster on an idle 2-core machine, slower when busy
  run_root: runs
