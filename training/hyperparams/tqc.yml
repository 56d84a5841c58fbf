# TQC hyperparameters for seff-gym, RL Baselines3 Zoo format: top-level keys are env ids.
# Used by `seff-gym train --algo tqc` (sb3-contrib's TQC, in the [train] extra) and equally by
#   rl_zoo3 train --algo tqc --env seff_gym/SeffTrackingFlight-v0 --gym-packages seff_gym \
#     --conf-file training/hyperparams/tqc.yml
# SAC's settings (sac.yml: one environment, one gradient step per env step, a [64, 64] net,
# 150 k steps) with TQC's distributional critic at sb3-contrib's defaults: 2 critics of 25
# quantiles each, the top 2 quantiles of each dropped from the target (the TQC paper used 5
# critics on MuJoCo). So a TQC run differs from a SAC run only in its critic. On a 2-core
# machine a run costs about 2.5 times a SAC run (45-50 against 110-120 env-steps/s on one
# core).

seff_gym/SeffTracking-v0: &tqc_defaults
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
  top_quantiles_to_drop_per_net: 2
  policy_kwargs: "dict(net_arch=[64, 64], n_critics=2, n_quantiles=25)"

seff_gym/SeffSunTracking-v0:
  <<: *tqc_defaults

seff_gym/SeffTrackingFlight-v0:
  <<: *tqc_defaults

seff_gym/SeffSunTrackingFlight-v0:
  <<: *tqc_defaults
