# PPO on quadgym/Race-v0 (configs/task/race.yaml: loop4 by default, --set env.race.track=NAME
# for another track; docs/racing.md) in the ctbr action mode (collective thrust + body rates,
# what the published racing policies command: Kaufmann et al. 2023, Song et al. 2023).
# benchmarks/bench_train_race.py measures completion on unseen seeds over wall time.
# Sections as in hover_ppo.yaml.
env:
  task: race
  action_mode: ctbr           # a0 -> thrust m g (1 + a0); a1..3 -> body rates * max_rate_rad_s
  physics_substeps: 2         # the rate loop and the gate/contact checks at 100 Hz
  race:
    # No world-frame term (race.observation_frame, docs/racing.md "Race-v0"): height, body
    # velocity and gravity in the body frame, beside the body-frame gates. loop4, seed 0,
    # 20 unseen starts: 100 % completion from 4M steps (398 s at reference 2.1 s) where the
    # world frame never completed (0 % after 18M steps: lap 2 hit the first gate's frame)
    observation_frame: body
    random_start: 0.5         # half the training episodes start on a leg (evaluation: none)
    # Leg starts on the curve into each gate along its normal, not the straight line between
    # gate centres: loop4, seed 0, 100 % from 3M steps (266 s at reference 2.1 s) against 4M
    # (386 s). figure8 and technical also need --set env.race.reward.beyond=2.0 (docs/racing.md
    # "PPO": >= 95 % at 13M / 11M steps, ~10 / ~9 nominal minutes, where with straight-line
    # starts figure8 (beyond 0) and technical (beyond 0 and 2) stayed at 0 % after 16-17M)
    random_start_path: curve
    reward: {body_rate: 0.0, collision: 5.0}   # docs/racing.md "PPO": what was measured
ppo:
  learning_rate: lin_5.0e-4
  n_steps: 64                 # x 128 envs = 8192 transitions per update
  batch_size: 1024            # hover's lesson: 8 minibatches per epoch (docs/racing.md "PPO")
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  # figure8 (levels 0 and 2) and technical at level 2 learn with --set ppo.ent_coef=0.003;
  # loop4's lap is 1.8x slower with it (8.30 against 4.50 s; docs/racing.md "PPO")
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [128, 128]
    activation_fn: tanh
    log_std_init: -1.0
    optimizer_kwargs: {fused: true}  # torch's fused Adam: the same update, fewer calls
train:
  num_envs: 128
  total_timesteps: 19988480     # 2440 rollouts of 8192
  seed: 0
  normalize_obs: true
  normalize_reward: true
  eval_freq: 500000
  eval_episodes: 100
  checkpoint_freq: 0
  torch_threads: 1
  run_root: runs
