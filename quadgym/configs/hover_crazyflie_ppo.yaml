# PPO hover on the Crazyflie 2.x preset (configs/vehicle/crazyflie2.yaml: 100 Hz control, 5
# physics substeps) with rotor commands and the sim-to-real randomization Learning to Fly in
# Seconds (Eschmann et al. 2023) trained with: motor time constant and gain, one control step
# of random actuation delay, and the recent rotor commands in the observation.
# benchmarks/bench_train_crazyflie.py measures the wall time to >= 95 % success with a median
# final error <= 2 cm over seeds 0-4. Sections as in hover_ppo.yaml. The PPO values and the
# integral's radius are the best of the two rounds of configs/sweeps/crazyflie_fast.yaml (40
# and 30 trials, seed 0). Rollouts come from a second process while the previous one trains
# (train.async_collection): over seeds 0-4 all five reach the target in 18.5-26.7 s, median
# 22.2 s, where the reference workload prints 0.91-0.97 s (the 18 s target is not met;
# collected in process, 30.9-34.4 s, median 32.7 s), and the values before the search
# reached it on 2 of 5 within 75 s (docs/results.md).
env:
  task: hover
  vehicle: crazyflie2
  action_mode: rotor
  # 1 physics substep of 10 ms instead of the preset's 5 (the firmware's 500 Hz rate loop,
  # which rotor commands do not use): 1 s of flight under the config's randomization ends
  # within 0.1 mm of 32 substeps (tests/test_vehicles.py), and the env steps 5x faster. At
  # 75 s (seeds 0-4, before the error integral) 82-100 % / 2.9-7.9 cm, where 5 substeps
  # reached 6-97 % / 4.9-16 cm.
  physics_substeps: 1
  episode_s: 5.0
  # Start spread (uniform per component) kept: as hard as L2F's in another way (L2F,
  # include/learning_to_fly/simulator/parameters/init/default.h: +-0.2 m, up to 90 deg,
  # 1 m/s, 1 rad/s); the farthest start is 0.87 m, which the vehicle flies in < 2 s of the 5 s
  # (500 steps at 100 Hz, L2F's ENVIRONMENT_STEP_LIMIT 500). Success: < 10 cm at 5 s.
  init:
    position_m: 0.5
    attitude_rad: 0.3
    yaw_rad: 0.3
    velocity_m_s: 0.5
    body_rate_rad_s: 0.5
  observation:
    history_steps: 4            # what identifies the motor lag and the delay
    # The integral of the position error, integrated within 0.4 m of the target (the LQI's
    # conditional integration): the +-5 % mass and motor gain leave a steady offset that a
    # memoryless policy cancels only with an error it keeps. With the previous PPO values, at
    # 75 s, seeds 0-4: 96-100 % / 1.7-3.2 cm within 0.2 m, where without it 82-100 % /
    # 2.9-7.9 cm; within 0.5 m 97-99 % / 2.2-3.5 cm, within 0.1 m 1-67 % / 7-26 cm. The
    # search's fastest trials integrate within 0.3 m (round 1) and 0.4 m (round 2).
    error_integral: true
    error_integral_radius_m: 0.4
  # 2 m instead of the task's 5 m: the step reward alive - position * |e| turns negative beyond
  # 2 m, so with 5 m a policy that drifts earns less than one that crashes at once and early
  # PPO learned to crash (seed 0: 0 % / 2.1 m median at 600k steps, 39 % / 12 cm at 1.0M;
  # with 2 m: 11 % / 17 cm at 600k). Out of bounds is a crash (-10). L2F ends at 0.6 m
  # (termination/default.h fast_learning), too close for this 0.87 m start box.
  termination: {max_distance_m: 2.0}
  randomization:
    tau_motor: [0.5, 2.0]       # x the identified time constant
    motor_gain: 0.05
    mass: 0.05
    action_latency_steps: 1     # 0 or 1 control steps (10 ms) of delay
# The search's fastest trials share lr 1e-3 (round 1) to 1.5e-3 (round 2), 512-sample
# minibatches, 2-4 epochs, gamma 0.98 (a 0.5 s horizon at 100 Hz), GAE 0.92-0.95 and ReLU
# (the tanh of the 64-wide layers was ~10 % of a training's time: docs/results.md
# "Training speed").
ppo:
  learning_rate: lin_1.5e-3
  n_steps: 64                   # x 128 envs = 8192 transitions per update
  batch_size: 512               # 16 minibatches per epoch
  n_epochs: 3
  gamma: 0.98
  gae_lambda: 0.93
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [64, 64]
    activation_fn: relu
    # std 0.45 of the +/-1 rotor range, i.e. +/-340 rad/s around the 1516 rad/s hover command
    # (a = +/-1 is 0.25 .. 2.25 x hover thrust per rotor): zero-mean noise of that size flips
    # the Crazyflie within ~0.5 s (mean episode 50 steps at std 0.37, 84 at 0.135, 199
    # without noise), ~4x what it does to the iron drone; still, less noise learned slower:
    # -1.6 11 % / 18 cm at 600k steps, -2.0 and -2.5 0 % / 2 m at 400-600k (with tanh), and
    # the search's fastest trials drew -0.78 .. -0.94.
    log_std_init: -0.8
    optimizer_kwargs: {fused: true}  # torch's fused Adam: the same update, fewer calls
train:
  num_envs: 128
  total_timesteps: 3006464
  seed: 0
  normalize_obs: true
  normalize_reward: true
  eval_freq: 100000
  eval_episodes: 100
  checkpoint_freq: 1000000
  torch_threads: 1
  # the envs step on the second core while PPO updates on the first, each rollout collected
  # by the policy one update behind (quadgym/training/rollouts.py): 1.6x the steps/s
  async_collection: true
  run_root: runs
