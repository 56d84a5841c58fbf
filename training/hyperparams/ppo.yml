# PPO hyperparameters for seff-gym, RL Baselines3 Zoo format: top-level keys are env ids.
# Used by `seff-gym train --algo ppo` and equally by
#   rl_zoo3 train --algo ppo --env seff_gym/SeffTracking-v0 --gym-packages seff_gym \
#     --conf-file training/hyperparams/ppo.yml
# Training episodes draw random references (the paper's sinusoid with some probability,
# band-limited random references and smoothed steps: reference='mixed') and random initial
# attitudes, so that the agent generalises beyond the paper's single case; the
# evaluation (`seff-gym evaluate`) uses other, fixed seeds. The env's control period is
# 0.1 s (400 actions per 40 s episode); gamma = 0.99 is a 10 s (100-step) horizon.
# Rewards lie in [-0.01, 1] per step; VecNormalize normalises the observations only
# (the reward is already well scaled), and its statistics ship with the model.

seff_gym/SeffTracking-v0: &ppo_defaults
  n_timesteps: !!float 1.5e6
  policy: 'MlpPolicy'
  n_envs: 8
  normalize: "dict(norm_obs=True, norm_reward=False)"
  env_kwargs:
    reference: mixed
    initial_state: random
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-0.5)"

seff_gym/SeffSunTracking-v0:
  <<: *ppo_defaults

# The flight tier: the same settings (its observation appends the eclipse flag and the
# wheel momenta; VecNormalize scales them).
seff_gym/SeffTrackingFlight-v0:
  <<: *ppo_defaults

seff_gym/SeffSunTrackingFlight-v0:
  <<: *ppo_defaults

# The formation env. An episode is 2 days; manoeuvres take about a day. Training acts
# every 600 s (288 decisions per episode; gamma = 0.99 is a 100-decision, 17 h horizon),
# on the 'mixed' task (0-2 km target, 0-8 km start error, density uncertainty: both
# evaluated tasks are inside it), with a 1 km reward width (the default 100 m gives almost
# no gradient kilometres away). `seff-gym evaluate` scores the agent on the default 60 s
# env, on the baselines' episodes, holding each command for 10 steps. Chosen from four
# 0.4-1 M-step trials (60 s / 300 s / 600 s periods, rendezvous-only or mixed task; see
# docs/formation.md); not tuned further.
seff_gym/DragFormation-v0:
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  n_envs: 16
  normalize: "dict(norm_obs=True, norm_reward=False)"
  env_kwargs:
    control_period: 600.0
    position_scale: 1000.0
    task: mixed
  n_steps: 288
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.98
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-0.5)"
