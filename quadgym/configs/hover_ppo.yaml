# PPO on quadgym/Hover-v0 (the quadgym-train default): >= 95 % success with a median final
# error <= 2 cm after 330k-520k steps (seeds 0-4), ~1 cm soon after; benchmarks/
# bench_train_hover.py --seeds 0 1 2 3 4 measures it (docs/results.md "Training speed").
# Sections: env (TaskConfig fields merged onto configs/task/<env.task>.yaml, the reward lives
# there), ppo (SB3 PPO keyword arguments), train (quadgym.training.TrainSettings).
env:
  task: hover
  action_mode: rotor          # wrench learns as fast; rotor needs no inverse mixer
  # 2 m, not the task's 5 m: the step reward alive - 0.5 |e| - ... is < 0 beyond 2 m, so with
  # 5 m a drone drifting away earned less than one crashing at once, and PPO spent its first
  # ~550k steps crashing (seed 0: 100 % success at 721k steps with 5 m, at 393k with 2 m).
  termination: {max_distance_m: 2.0}
ppo:
  learning_rate: lin_5.0e-4   # linear decay to 0 at total_timesteps: the hover point settles
  n_steps: 64                 # x 128 envs = 8192 transitions per update
  batch_size: 1024            # 8 updates per rollout: 2x the gradient steps of 2048 for 1.4x
                              # the update cost; 0.53x the steps to target over seeds 0-4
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
    optimizer_kwargs: {fused: true}  # torch's fused Adam: the same update, 1.24x steps/s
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
