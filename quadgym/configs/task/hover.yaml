# quadgym/Hover-v0: hold target_position_m (NED, m; z = -2 is 2 m above the ground at z = 0).
# Keys are the fields of quadgym.tasks.config.TaskConfig.
task: hover
vehicle: iron_drone
integrator: rk4
episode_s: 10.0
target_position_m: [0.0, 0.0, -2.0]
action_mode: rotor
init: {position_m: 1.0, attitude_rad: 0.3, yaw_rad: 0.3, velocity_m_s: 0.5, body_rate_rad_s: 0.5}
reward:
  # Positive while flying (alive > position * |e| inside the 1.73 m start box), so crashing never
  # pays; the old alive 1.0 / position 1.0 made every step at |e| >= 1 m negative and PPO learned
  # to crash within 0.3 s (0 % success). precision: 2.0 * exp(-|e| / 10 cm) is a strong pull over
  # the last 30 cm (a 10 cm offset loses 1.3 of ~3 per step), which keeps the learned hover point
  # from drifting off the target (benchmarks/bench_train_hover.py).
  alive: 1.0
  position: 0.5
  precision: 2.0
  precision_scale_m: 0.1
  velocity: 0.1
  attitude: 0.1
  yaw: 0.1
  body_rate: 0.05
  action: 0.01
  action_rate: 0.05
  crash: 10.0
  waypoint: 0.0
  progress: 0.0             # per metre closed on the target in a step (the swap task uses it)
termination: {max_tilt_rad: 1.2, max_distance_m: 5.0, ground_z_m: 0.0, success_radius_m: 0.1}
observation: {attitude: rotation_matrix, previous_action: true, next_target: false, imu: false}
wind: {enabled: false, mean_speed_m_s: 3.0, gust_std_m_s: 1.0, gust_tau_s: 1.0, force_per_speed_N_s_m: 0.3}
randomization: {mass: 0.0, inertia: 0.0, k_f: 0.0, k_m: 0.0, tau_motor: 0.0}
