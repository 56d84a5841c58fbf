# PPO for seff_gym/DragFormation-v0 (RL Baselines3 Zoo format), a starting point only:
#   seff-gym train --algo ppo --env seff_gym/DragFormation-v0 \
#     --conf-file training/hyperparams/formation_ppo.yml
# An episode is 2 days of 60 s steps (2,880 actions); manoeuvres take hours, so the
# horizon must be long: gamma = 0.999 is about 1,000 steps (17 h). Rewards lie in [0, 1].
# Not tuned: no trained agent ships with this file (see docs/formation.md).

seff_gym/DragFormation-v0:
  n_timesteps: !!float 2e6
  policy: 'MlpPolicy'
  n_envs: 8
  normalize: "dict(norm_obs=True, norm_reward=False)"
  n_steps: 1024
  batch_size: 256
  n_epochs: 10
  gamma: 0.999
  gae_lambda: 0.98
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-0.5)"
