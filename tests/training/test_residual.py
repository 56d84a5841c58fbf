"""Residual learning's action wrapper (training.residual): at a zero correction the
wrapped env flies the law exactly; corrections are bounded and reported in info."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import seff_gym  # noqa: F401  (registers the ids)

ENV = "seff_gym/SeffTracking-v0"


@pytest.mark.parametrize("env_id", [ENV, "seff_gym/SeffSunTrackingFlight-v0"])
def test_a_zero_correction_flies_the_law(env_id):
    from baselines import POLICY_REGISTRY
    from training.residual import make_residual_env

    wrapped = make_residual_env(env_id, episode_seconds=3.0)
    plain = gym.make(env_id, episode_seconds=3.0)
    law = POLICY_REGISTRY["backstepping-smooth"](plain)
    obs_w, info_w = wrapped.reset(seed=4)
    obs_p, _ = plain.reset(seed=4)
    done = False
    while not done:
        np.testing.assert_array_equal(obs_w, obs_p)
        action, _ = law.predict(obs_p, deterministic=True)
        obs_w, r_w, term, trunc, info_w = wrapped.step(np.zeros(3, np.float32))
        obs_p, r_p, _, _, _ = plain.step(action)
        assert r_w == r_p
        np.testing.assert_array_equal(info_w["residual"], 0.0)
        done = term or trunc


def test_corrections_are_bounded_and_infos_keep_their_keys():
    from training.residual import ResidualAction

    env = ResidualAction(gym.make(ENV, episode_seconds=2.0), scale=0.25)
    _, info0 = env.reset(seed=0)
    _, _, _, _, info1 = env.step(np.full(3, 5.0, np.float32))  # clipped to 1, then scaled
    assert set(info0) == set(info1)
    assert np.all(info1["residual"] <= 0.25 + 1e-7)
    applied = info1["base_action"] + info1["residual"]
    np.testing.assert_allclose(applied, np.clip(info1["base_action"] + 0.25, -1, 1), atol=1e-6)
    with pytest.raises(ValueError, match="scale"):
        ResidualAction(gym.make(ENV), scale=0.0)
    with pytest.raises(ValueError, match="law"):
        ResidualAction(gym.make(ENV), law="ppo")
