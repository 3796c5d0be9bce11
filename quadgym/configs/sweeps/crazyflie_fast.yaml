# The search for the fastest Crazyflie hover (configs/hover_crazyflie_ppo.yaml, the L2F-style
# randomization kept): as hover_fast.yaml (Optuna samples, ASHA stops the trials that lag),
# one trial at a time (one core; the other stays free), with the 100 Hz vehicle's own axes:
# gamma 0.99 is a 1 s horizon there, 0.98 a 0.5 s one; the rotor noise that flips a
# Crazyflie is ~4x smaller than the iron drone's (the config's log_std_init comment); the
# error integral's radius and the command history are the observation's two Crazyflie
# terms. A trial's length is the config's 3.0M steps, so the learning rate decays over the
# packaged config's horizon (a shorter total decays it faster, which learned slower:
# docs/results.md). The objective is the training time to the first evaluation with
# >= 95 % success and a median final error <= 2 cm (time_to_target_s); a trial stops there.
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
  space:
    ppo.learning_rate: {choice: [lin_5.0e-4, lin_7.0e-4, lin_1.0e-3]}
    ppo.n_epochs: {randint: [3, 9]}
    ppo.batch_size: {choice: [512, 1024, 2048]}
    ppo.n_steps: {choice: [32, 64]}
    train.num_envs: {choice: [128, 256]}
    ppo.gamma: {choice: [0.98, 0.99]}
    ppo.gae_lambda: {uniform: [0.92, 0.99]}
    ppo.policy_kwargs.activation_fn: {choice: [tanh, relu]}
    ppo.policy_kwargs.log_std_init: {uniform: [-1.3, -0.8]}
    env.observation.error_integral_radius_m: {choice: [0.2, 0.3]}
    env.observation.history_steps: {choice: [2, 4]}
  # the values before this search first (its 57 s trial): a start that learns
  start_points:
    - ppo.learning_rate: lin_5.0e-4
      ppo.n_epochs: 5
      ppo.batch_size: 1024
      ppo.n_steps: 64
      train.num_envs: 128
      ppo.gamma: 0.99
      ppo.gae_lambda: 0.98
      ppo.policy_kwargs.activation_fn: tanh
      ppo.policy_kwargs.log_std_init: -1.0
      env.observation.error_integral_radius_m: 0.2
      env.observation.history_steps: 4
  metric: time_to_target_s
  num_samples: 40
  algorithm: optuna
  scheduler: {type: asha, grace_period: 400000, reduction_factor: 2}
max_failures: 2
