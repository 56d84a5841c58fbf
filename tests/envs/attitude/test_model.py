"""The compiled model: one construction, shared by the single env, the vector env and
the rollout."""

import numpy as np
import pytest

from seff_gym.envs import EnvConfig, SeffEnv, SeffVectorEnv
from seff_gym.envs.attitude.layout import OUTPUTS, STATE
from seff_gym.envs.attitude.model import Model
from seff_gym.paper import PAPER_Q0


def test_both_envs_are_shells_over_the_same_model():
    cfg = EnvConfig(sun_pointing=True)
    env, venv = SeffEnv(cfg), SeffVectorEnv(2, cfg)
    m = Model.from_config(cfg)
    for shell in (env, venv):
        np.testing.assert_array_equal(shell.model.params, m.params)
        assert shell.model.area_range == m.area_range
        np.testing.assert_array_equal(shell.model.obs_low, m.obs_low)


def test_initial_states_normalise_and_zero_the_clock():
    m = Model.from_config()
    s = m.initial_states(np.array([[2.0, 0, 0, 0]]), np.array([[0.1, 0.2, 0.3]]), t=5.0)
    assert s.shape == (1, STATE.size)
    np.testing.assert_array_equal(s[0, STATE.q : STATE.q + 4], [1, 0, 0, 0])
    assert s[0, STATE.t] == 5.0 and s[0, STATE.step] == 0.0


def test_paper_episode_draws_nothing_and_starts_at_q0():
    m = Model.from_config()
    q0, w0, ref, build = m.draw_episode(None, {"initial_state": "paper", "reference": "paper"})
    np.testing.assert_array_equal(q0, PAPER_Q0)
    assert not w0.any() and build().evaluate(0.0)[0] == pytest.approx(600e-4)


def test_info_and_batch_info_decode_the_same_outputs():
    out = np.arange(2 * OUTPUTS.size, dtype=float).reshape(2, OUTPUTS.size)
    batch = Model.batch_info(out)
    for i in range(2):
        single = Model.info(out[i])
        assert set(single) == set(batch)
        for key, value in single.items():
            np.testing.assert_array_equal(value, batch[key][i], err_msg=key)
            assert np.asarray(value).dtype == batch[key].dtype, key


def test_cap_episode_steps_only_shortens():
    m = Model.from_config()
    m.cap_episode_steps(1000)
    assert m.max_episode_steps == 400
    m.cap_episode_steps(10)
    assert m.max_episode_steps == 10
