# SAC hyperparameters for seff-gym, RL Baselines3 Zoo format: top-level keys are env ids.
# Used by `seff-gym train --algo sac` and equally by
#   rl_zoo3 train --algo sac --env seff_gym/SeffTracking-v0 --gym-packages seff_gym \
#     --conf-file training/hyperparams/sac.yml
# Random references (reference='mixed') and random initial attitudes for training, as for
# PPO. One environment, one gradient step per env step (zoo defaults for continuous
# control); a [256, 256] net is the zoo's usual choice, [64, 64] keeps SAC affordable on
# a 2-core machine. gamma = 0.99 at the 0.1 s control period is a 10 s horizon.
# 150 k steps is the shipped agents' budget (17-22 min per run on one core); the learning
# curves still rise there, so a larger machine should try more.

seff_gym/SeffTracking-v0: &sac_defaults
  n_timesteps: !!float 1.5e5
  policy: 'MlpPolicy'
  n_envs: 1
  normalize: "dict(norm_obs=True, norm_reward=False)"
  env_kwargs:
    reference: mixed
    initial_state: random
  learning_rate: !!float 3e-4
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  train_freq: 1
  gradient_steps: 1
  tau: 0.01
  gamma: 0.99
  ent_coef: 'auto'
  policy_kwargs: "dict(net_arch=[64, 64])"

seff_gym/SeffSunTracking-v0:
  <<: *sac_defaults

seff_gym/SeffTrackingFlight-v0:
  <<: *sac_defaults

seff_gym/SeffSunTrackingFlight-v0:
  <<: *sac_defaults

# The formation env, with PPO's env settings (600 s decisions, 'mixed' task, 1 km reward
# width; see ppo.yml): 100 k steps are about 350 two-day episodes.
seff_gym/DragFormation-v0:
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  n_envs: 1
  normalize: "dict(norm_obs=True, norm_reward=False)"
  env_kwargs:
    control_period: 600.0
    position_scale: 1000.0
    task: mixed
  learning_rate: !!float 3e-4
  buffer_size: 100000
  batch_size: 256
  learning_starts: 2000
  train_freq: 1
  gradient_steps: 1
  tau: 0.01
  gamma: 0.99
  ent_coef: 'auto'
  policy_kwargs: "dict(net_arch=[64, 64])"
