# PPO with one policy shared by every drone of quadgym/Swap-v0 (K = 4 on a 4 m circle; docs/fleets.md).
# Each drone is one row of the batch (its own observation: its state, its goal error and its 3
# nearest neighbours), so SB3 trains the shared policy on all rows unchanged. train.num_envs
# counts rows (drones): 256 = 64 env groups of 4; train.eval_episodes counts groups. K = 8:
# --set env.fleet.num_drones=8 --set env.fleet.proximity_penalty=2.0 --set
# env.fleet.safety_distance_m=1.5 --set train.total_timesteps=40009728 (docs/fleets.md).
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
  # An entropy bonus keeps the action noise up until the drones have found their goals: at
  # 0.0 seed 0 never learned (0 % after 18M steps, every drone parked ~0.6 m short of its
  # goal) and seeds 1 and 2 first passed 95 % at 14M and 17M steps; at 0.003 seed 0 passed at
  # 16M, at 0.01 seeds 0-2 at 8-10M, 284-338 s (docs/fleets.md "PPO, swap K = 4").
  ent_coef: 0.01
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [128, 128]
    activation_fn: tanh
    log_std_init: -1.0
    optimizer_kwargs: {fused: true}  # torch's fused Adam: the same update, fewer calls
train:
  num_envs: 256
  total_timesteps: 18006016  # 1099 rollouts: 610-669 s beside another training (reference ~1.4-1.75 s)
  seed: 0
  normalize_obs: true
  normalize_reward: true
  eval_freq: 500000
  eval_episodes: 50
  checkpoint_freq: 1000000
  torch_threads: 1
  run_root: runs
