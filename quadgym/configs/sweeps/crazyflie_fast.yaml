# The search for the fastest Crazyflie hover (configs/hover_crazyflie_ppo.yaml, the L2F-style
# randomization kept): as hover_fast.yaml (Optuna samples, ASHA stops the trials that lag,
# one trial at a time), with the 100 Hz vehicle's own axes: gamma 0.99 is a 1 s horizon
# there, 0.995 a 2 s one, and the rotor noise that flips a Crazyflie is ~4x smaller than the
# iron drone's (the config's log_std_init comment). The objective is the wall time to the first
# evaluation with >= 95 % success and a median final error <= 2 cm (time_to_target_s).
#   quadgym-sweep crazyflie_fast
name: crazyflie_fast
base: hover_crazyflie_ppo
set:
  train.total_timesteps: 1507328   # the cap of a trial: a whole number of every rollout size
  train.eval_freq: 100000
  train.eval_episodes: 100
  train.checkpoint_freq: 0
  train.tensorboard: false
seeds: [0]
target: {success_rate: 0.95, final_error_median_m: 0.02}
resources: {cpus_per_trial: 1, max_concurrent_trials: 1}
search:
  space:
    ppo.learning_rate: {choice: [lin_5.0e-4, lin_1.0e-3, lin_2.0e-3]}
    ppo.n_epochs: {randint: [3, 11]}
    ppo.batch_size: {choice: [1024, 2048, 4096]}
    ppo.n_steps: {choice: [32, 64]}
    train.num_envs: {choice: [128, 256]}
    ppo.gamma: {choice: [0.99, 0.995]}
    ppo.gae_lambda: {uniform: [0.95, 0.99]}
    ppo.policy_kwargs.activation_fn: {choice: [tanh, relu]}
    ppo.policy_kwargs.log_std_init: {uniform: [-2.0, -0.8]}
  # the packaged values first, so the search starts from a trial that learns
  start_points:
    - ppo.learning_rate: lin_5.0e-4
      ppo.n_epochs: 5
      ppo.batch_size: 2048
      ppo.n_steps: 64
      train.num_envs: 128
      ppo.gamma: 0.99
      ppo.gae_lambda: 0.98
      ppo.policy_kwargs.activation_fn: tanh
      ppo.policy_kwargs.log_std_init: -1.0
  metric: time_to_target_s
  num_samples: 20
  algorithm: optuna
  scheduler: {type: asha, grace_period: 400000, reduction_factor: 2}
max_failures: 2
