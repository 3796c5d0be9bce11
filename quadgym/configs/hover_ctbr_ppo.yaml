# PPO on quadgym/Hover-v0 in the ctbr action mode (collective thrust + body rates, docs/ctbr.md):
# the hover_ppo.yaml settings with the vehicle's body-rate loop between policy and rotors.
# benchmarks/bench_train_ctbr.py measures it (same targets as hover: >= 95 % success with a
# median final error <= 2 cm). Sections as in hover_ppo.yaml.
env:
  task: hover
  action_mode: ctbr           # a0 -> thrust m g (1 + a0); a1..3 -> body rates * max_rate_rad_s
  physics_substeps: 4         # the rate loop runs per substep: 200 Hz under the 50 Hz policy
ppo:
  learning_rate: lin_5.0e-4
  n_steps: 64                 # x 128 envs = 8192 transitions per update
  batch_size: 2048
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.98            # as hover: the longer GAE horizon keeps the hover point precise
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [64, 64]
    activation_fn: tanh
    log_std_init: -1.0        # std 0.37: +/-37 % of m g thrust, +/-1.1 rad/s roll/pitch rate
train:
  num_envs: 128
  total_timesteps: 4005888
  seed: 0
  normalize_obs: true
  normalize_reward: true
  eval_freq: 250000
  eval_episodes: 100
  checkpoint_freq: 1000000
  torch_threads: 1
  run_root: runs
