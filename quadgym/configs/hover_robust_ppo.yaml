# Robust PPO on quadgym/Hover-v0: trained under domain randomization, actuation latency and
# gusty wind so that one policy holds hover over the robustness grids (docs/robustness.md).
# The PPO settings of hover_ppo.yaml except three (ppo / train below: an entropy bonus, 256
# envs x 32 steps, 30M steps); what else differs is the training distribution, the observation
# (error integral, rotor/action history, accelerometer) and a body-rate penalty.
# benchmarks/bench_train_robust.py measures time-to-target (seeds 0-2: README "Robustness");
# every choice below was measured against the one before it (50 starts per cell; "mass x
# wind" / "tau x latency" = the worst cell of each target grid).
env:
  task: hover
  action_mode: rotor
  observation:
    # The integral of the position error (m s, clipped to +-2, zeroed at reset), appended after
    # the Hover-v0 terms: a memoryless policy can only cancel a steady force (a heavier vehicle,
    # a weak rotor, a steady wind) with an error it keeps; the integral lets it learn what LQI
    # and PID do. Not measured against a run without it (stopped at 1M steps for CPU time,
    # both at 0 % then); the argument is the LQR/LQI mass x1.3 result (0.8-1.9 m vs < 1 cm).
    error_integral: true
    # Integrated only within 0.5 m of the target (the LQI's conditional integration): from a
    # start up to 1.7 m away the integral no longer winds up on the way in. Measured (seed 1,
    # 50 starts per cell, the learning rate decaying over 12M steps): nominal 0.5-0.7 cm from
    # 7M steps and every cell >= 98 %, where integrating everywhere left 2.4-3.5 cm and
    # 92-96 % cells; within 0.2 m: 0.2-0.5 cm but mass x0.7 in wind 92-94 % and flying only
    # from 8M. With it seeds 0-2 meet every target from 6M steps (docs/robustness.md).
    error_integral_radius_m: 0.5
    # The rotor term and action of the 3 steps before the current ones: a memoryless policy
    # cannot tell a slow motor or a delayed command from a fast one; with this history it can.
    # Measured, 50 starts, tau_m x2 at latency 0 / 1 / 2 steps: 84 / 60 / 4 % with it against
    # 66 / 18 / 0 % without; tau_m x1 at 2 steps: 98 % against 89 %. (Wider randomization
    # instead - mass 0.4, tau_m 0.95, asymmetry 0.1 - was worse: 34 / 0 / 0 %; a smoother
    # reward, action_rate 0.2, body_rate 0.1, the same: 46 / 4 / 0 %.)
    history_steps: 3
    # The accelerometer (minus the non-gravitational force per mass, body frame): it feels a
    # gust's force and the thrust per mass before the position moves. Measured (with the
    # tau_m / latency ranges below): mass x wind 58 -> 98-100 %, nominal 2.8 -> 1.5-1.7 cm.
    accelerometer: true
  reward:
    # A stronger body-rate penalty (0.05 in hover.yaml): without it the policy turns
    # aggressive late in training and flips the slow-motor, delayed vehicle in the first 1-3 s
    # (tau x latency 94 % at 7M, 68 % at 14M); with it the tau_m x2 / 2-step cell stays at
    # 98 % at 14-20M. Slower start (0 % at 4M). (Tried and worse: attitude 0.5
    # never learned; action_rate 0.2 + body_rate 0.1 cost gust rejection, mass x wind 58-68 %;
    # crash 100 learns faster but the corner decays to 48 %; with body_rate 0.2 it diverged;
    # a curriculum, 0.05 until 6M steps then 0.2: the corner decayed to 24-68 % by 24M; 0.3
    # (no entropy bonus): nominal 3 cm.)
    body_rate: 0.2
  wind:
    enabled: true
    model: ou                 # OU gusts, std 1 m/s, 1 s (the grid's "gusty wind")
    mean_speed_m_s: 2.0
    gust_std_m_s: 1.0
    gust_tau_s: 1.0
  randomization:
    # Per episode, per env. Wider than the evaluation grids where the grid's edge would
    # otherwise be the edge of the training distribution.
    mass: 0.35                # x0.65 .. x1.35 (grid 0.7 .. 1.3)
    inertia: 0.2
    # One-sided: x0.4 .. x3 (grid 0.5 .. 2). With x0.1 .. x1.9 the tau_m x2 / 2-step cell was
    # 0 %; x0.4 .. x2.6 with up to 3 steps of delay: 40 %; x0.4 .. x3: 68-94 %; x0.4 .. x3.5
    # with the entropy bonus 0.005 (seed 1): 64-78 %, worse than x3.
    tau_motor: [0.4, 3.0]
    motor_gain: 0.05
    drag: 0.3
    motor_asymmetry: 0.03     # each rotor's k_f x(1 +/- 0.03)
    com_offset_m: 0.005
    action_latency_steps: 3   # 0 .. 3 control steps of actuation delay (grid 0 .. 2)
    wind_speed_m_s: 2.5       # mean wind 2 +/- 2.5 m/s, clipped at 0 (grid 0, 2, 4)
ppo:
  learning_rate: lin_5.0e-4
  n_steps: 32                 # x 256 envs = 8192 transitions per update, as in hover_ppo.yaml
  batch_size: 2048
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.98
  clip_range: 0.2
  # The entropy bonus is what made seeds 1 and 2 meet the targets: with 0.0 the action std fell
  # from 0.37 to 0.025 by 28M steps and the slow-motor, delayed corner decayed late in training
  # (seed 1, tau x latency 98 % at 12M -> 64 % at 28M); with 0.005 it held at 92-94 %; with
  # 0.01 at 94-100 % from 12M on, mass x wind 100 % and nominal 1.1-1.6 cm from 14M (seed 1).
  ent_coef: 0.01
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [64, 64]
    activation_fn: tanh
    log_std_init: -1.0
    optimizer_kwargs: {fused: true}  # torch's fused Adam: the same update, fewer calls
train:
  # 256 envs x 32 steps instead of 128 x 64: 1.25x the steps per second (half the policy and
  # env calls per step) and, seeds 1 and 2, flying at 8M steps instead of 12M.
  num_envs: 256
  total_timesteps: 30007296   # ~16 min on one core; the targets are met from 6M (bench)
  seed: 0
  normalize_obs: true
  normalize_reward: true
  eval_freq: 2000000
  eval_episodes: 100
  checkpoint_freq: 2000000
  torch_threads: 1
  run_root: runs
