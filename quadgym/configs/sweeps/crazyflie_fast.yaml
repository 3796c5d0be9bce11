# The search for the fastest Crazyflie hover (configs/hover_crazyflie_ppo.yaml, the L2F-style
# randomization kept): as hover_fast.yaml (Optuna samples, ASHA stops the trials that lag),
# one trial at a time (it takes both cores: the config collects its rollouts in a second
# process), with the 100 Hz vehicle's own axes:
# gamma 0.98 is a 0.5 s horizon there; the rotor noise that flips a Crazyflie is ~4x smaller
# than the iron drone's (the config's log_std_init comment); the error integral's radius is
# the observation's Crazyflie term. A trial's length is the config's 3.0M steps, so the
# learning rate decays over the packaged config's horizon (a shorter total decays it faster,
# which learned slower: docs/results.md). The objective is the training time to the first
# evaluation with >= 95 % success and a median final error <= 2 cm (time_to_target_s); a
# trial stops there.
#   quadgym-sweep crazyflie_fast
name: crazyflie_fast
base: hover_crazyflie_ppo
set:
  train.eval_freq: 100000
  train.eval_episodes: 100
  train.checkpoint_freq: 0
  train.tensorboard: false
seeds: [0]
target: {success_rate: 0.95, final_error_median_m: 0.02}
resources: {cpus_per_trial: 1, max_concurrent_trials: 1}
search:
  # Round 2, around round 1's fastest trials (round 1: lr lin 5e-4 / 7e-4 / 1e-3, epochs 3-8,
  # batch 512-2048, n_steps 32/64 x 128/256 envs, gamma 0.98/0.99, GAE 0.92-0.99, tanh/relu,
  # log std -1.3 .. -0.8, radius 0.2/0.3, history 2/4, 40 samples; docs/results.md).
  space:
    ppo.learning_rate: {choice: [lin_1.0e-3, lin_1.5e-3, lin_2.0e-3]}
    ppo.n_epochs: {randint: [2, 6]}
    ppo.batch_size: {choice: [256, 512, 1024]}
    ppo.n_steps: {choice: [32, 64]}
    train.num_envs: {choice: [128, 256]}
    ppo.gamma: {choice: [0.97, 0.98]}
    ppo.gae_lambda: {uniform: [0.9, 0.96]}
    ppo.policy_kwargs.log_std_init: {uniform: [-1.0, -0.7]}
    env.observation.error_integral_radius_m: {choice: [0.3, 0.4]}
  # round 1's middle first (the packaged values when round 2 ran): a start that learns
  start_points:
    - ppo.learning_rate: lin_1.0e-3
      ppo.n_epochs: 4
      ppo.batch_size: 512
      ppo.n_steps: 64
      train.num_envs: 128
      ppo.gamma: 0.98
      ppo.gae_lambda: 0.94
      ppo.policy_kwargs.log_std_init: -0.85
      env.observation.error_integral_radius_m: 0.3
  metric: time_to_target_s
  num_samples: 30
  algorithm: optuna
  scheduler: {type: asha, grace_period: 400000, reduction_factor: 2}
max_failures: 2
