# quadgym/Race-v0 (quadgym/tasks/race.py, docs/racing.md): through the gates of a track in
# order, among obstacles. Keys not given here take the TaskConfig / RaceConfig defaults.
task: race
vehicle: iron_drone
control_hz: 50.0
# 1 substep (the hover env's physics): the rotor action mode needs no rate loop between
# control steps, the gate and contact checks sweep each substep's chord exactly (within
# a h^2 / 8 = 1.5 mm of the flown arc at 3 g), and the min-snap + LQR laps of all three
# tracks equal those at 2 substeps to 1e-11 (docs/racing.md "Throughput"). race_ppo.yaml's
# ctbr mode sets 2 for its rate loop.
physics_substeps: 1
integrator: rk4
episode_s: 30.0
target_position_m: [0.0, 0.0, -2.0]   # the init spread is drawn around it, then moved to the start
action_mode: rotor
init: {position_m: 0.1, attitude_rad: 0.05, yaw_rad: 0.05, velocity_m_s: 0.1, body_rate_rad_s: 0.1}
termination: {max_tilt_rad: 1.5, max_distance_m: 30.0, ground_z_m: 0.0}
observation: {attitude: rotation_matrix, previous_action: true}
race:
  track: loop4               # a packaged name (configs/track/) or a path to a track file
  laps: 0                    # 0: the track file's laps
  level: 0                   # 0 nominal, 1 + randomization section, 2 + gate/obstacle perturbation, 3 random tracks
  vehicle_radius_m: 0.4      # the sphere of the gate and contact checks (0.31 m arm + props)
  next_gates: 2
  obstacles: 2
  obstacle_range_m: 10.0
  range_rays: 0              # K > 0: the "rays" observation term (K body-frame ranges)
  range_max_m: 5.0
  exact_clearance: false     # contacts exact either way; true: the clearance metric exact too
  max_clearance_m: 1.0
  perturbation: {gate_position_m: [0.15, 0.15, 0.0], gate_yaw_rad: 0.1, obstacle_position_m: [0.15, 0.15]}
  random_pool: 64
  random_seed: 0
  reward:                    # Song et al. 2023: progress to the next gate centre per step
    progress: 1.0
    gate: 5.0
    collision: 10.0
    body_rate: 0.01
    beyond: 0.0              # + this x the distance past the next gate's plane (exit side)
