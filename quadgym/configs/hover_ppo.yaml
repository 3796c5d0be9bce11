# PPO on quadgym/Hover-v0 (the quadgym-train default). The PPO values are the best trial of
# the hover_fast search (configs/sweeps/hover_fast.yaml: Optuna + ASHA, objective the time to
# >= 95 % success with a median final error <= 2 cm); benchmarks/bench_train_hover.py --seeds
# measures it over seeds 0-4 (docs/results.md). Sections: env (TaskConfig fields merged onto
# configs/task/<env.task>.yaml, the reward lives there), ppo (SB3 PPO keyword arguments),
# train (quadgym.training.TrainSettings).
env:
  task: hover
  action_mode: rotor          # wrench learns as fast; rotor needs no inverse mixer
ppo:
  learning_rate: lin_1.0e-3   # linear decay to 0 at total_timesteps: the hover point settles
  n_steps: 64                 # x 256 envs = 16384 transitions per update
  batch_size: 2048
  n_epochs: 7
  gamma: 0.99
  # With 0.95 the learned hover point drifted 5-28 cm off target after first reaching < 2 cm
  # (white per-step noise barely moves a lagged 50 Hz vehicle, so precise position credit
  # needs the longer GAE horizon); the search kept it in 0.97-0.99 and chose 0.983.
  gae_lambda: 0.983
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [64, 64]
    activation_fn: tanh
    log_std_init: -1.2        # std 0.30 of the +/-1 rotor command range at the start
train:
  num_envs: 256               # a policy call batches 256 envs
  total_timesteps: 1507328    # 92 rollouts of 16384 (the search's budget and lr horizon)
  seed: 0
  normalize_obs: true
  normalize_reward: true
  eval_freq: 250000
  eval_episodes: 100
  checkpoint_freq: 1000000
  torch_threads: 1            # the rollout's policy calls: too small to share out
  update_threads: 2           # the gradient updates use the second core (bench_train_threads.py)
  run_root: runs
