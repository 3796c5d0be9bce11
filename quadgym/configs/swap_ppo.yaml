# PPO with one policy shared by every drone of quadgym/Swap-v0 (K = 4 on a 4 m circle; docs/fleets.md).
# Each drone is one row of the batch (its own observation: its state, its goal error and its 3
# nearest neighbours), so SB3 trains the shared policy on all rows unchanged. train.num_envs
# counts rows (drones): 256 = 64 env groups of 4; train.eval_episodes counts groups.
# Sections as in hover_ppo.yaml: env (TaskConfig fields merged onto configs/task/swap.yaml),
# ppo (SB3 PPO keyword arguments), train (quadgym.training.TrainSettings).
env:
  task: swap
  # proximity 4 from 2 m (the task's 1 from 1.5 m): every failure left at 1 was a collision; on
  # 200 unseen swaps 25 episodes collided at 1, 8 at 2, 3 at 4 and none at 4 from 2 m (100 %
  # success); at 8 the drones stop ~0.6 m short (docs/fleets.md "Figures")
  fleet: {num_drones: 4, proximity_penalty: 4.0, safety_distance_m: 2.0}
ppo:
  learning_rate: lin_5.0e-4
  n_steps: 64                 # x 256 rows = 16384 transitions per update
  batch_size: 1024            # 16 minibatches per epoch, hover's lesson (4096: 0 % after 15M)
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.98
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [128, 128]
    activation_fn: tanh
    log_std_init: -1.0
    optimizer_kwargs: {fused: true}  # torch's fused Adam: the same update, fewer calls
train:
  num_envs: 256
  total_timesteps: 18006016  # 1099 rollouts: 1305-1522 s here at reference 2.0-2.4 s (~9.5-10 min nominal)
  seed: 0
  normalize_obs: true
  normalize_reward: true
  eval_freq: 500000
  eval_episodes: 50
  checkpoint_freq: 1000000
  torch_threads: 1
  run_root: runs
