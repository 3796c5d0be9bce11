# rl-zoo3 hyperparameters for quadgym (the same PPO as configs/hover_ppo.yaml):
#   python -m rl_zoo3.train --algo ppo --env quadgym/Hover-v0 --gym-packages quadgym \
#       --conf-file configs/rlzoo/ppo.yml
# rl-zoo3 steps single envs in a DummyVecEnv, so 16 envs x 512 steps give the 8192 transitions
# per update of hover_ppo.yaml (128 native envs x 64 steps); the rest is copied from there.
# The env's own settings (reward, start box, 50 Hz, rotor actions) come from configs/task/;
# hover_ppo.yaml's 2 m distance bound is rl-zoo3's
#   --env-kwargs "termination:{'max_distance_m': 2.0}"
quadgym/Hover-v0:
  normalize: "{'norm_obs': True, 'norm_reward': True, 'clip_obs': 10.0, 'clip_reward': 10.0, 'gamma': 0.99}"
  n_envs: 16
  n_timesteps: !!float 2e6
  policy: 'MlpPolicy'
  n_steps: 512
  batch_size: 1024
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.98        # the key setting of hover_ppo.yaml (precise hover point)
  learning_rate: lin_5e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-1.0, optimizer_kwargs=dict(eps=1e-5, fused=True))"

