# PPO hover on the Crazyflie 2.x preset (configs/vehicle/crazyflie2.yaml: 100 Hz control, 5
# physics substeps) with rotor commands and the sim-to-real randomization Learning to Fly in
# Seconds (Eschmann et al. 2023) trained with: motor time constant and gain, one control step
# of random actuation delay, and the recent rotor commands in the observation.
# benchmarks/bench_train_crazyflie.py measures the wall time to >= 95 % success with a median
# final error <= 2 cm over seeds 0-4. Sections as in hover_ppo.yaml.
env:
  task: hover
  vehicle: crazyflie2
  action_mode: rotor
  episode_s: 5.0
  init:
    position_m: 0.5
    attitude_rad: 0.3
    yaw_rad: 0.3
    velocity_m_s: 0.5
    body_rate_rad_s: 0.5
  observation:
    history_steps: 4            # what identifies the motor lag and the delay
  randomization:
    tau_motor: [0.5, 2.0]       # x the identified time constant
    motor_gain: 0.05
    mass: 0.05
    action_latency_steps: 1     # 0 or 1 control steps (10 ms) of delay
ppo:
  learning_rate: lin_5.0e-4
  n_steps: 64                   # x 128 envs = 8192 transitions per update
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
  total_timesteps: 3006464
  seed: 0
  normalize_obs: true
  normalize_reward: true
  eval_freq: 100000
  eval_episodes: 100
  checkpoint_freq: 1000000
  torch_threads: 1
  run_root: runs
