"""The batched rollout equals stepping the environment, bit for bit."""

import numpy as np
import pytest

from seff_gym.envs import SeffEnv, SeffVectorEnv
from seff_gym.envs.attitude.layout import STATE
from seff_gym.envs.attitude.model import PARALLEL_MIN_ROWS, Model
from seff_gym.envs.attitude.rollout import rollout


def _env_run(env, actions):
    obs, rew, e_e, tau = [], [], [], []
    for a in actions:
        o, r, term, trunc, info = env.step(a)
        obs.append(o)
        rew.append(r)
        e_e.append(info["e_e"])
        tau.append(info["torque"])
        assert not term
    return np.array(obs), np.array(rew), np.array(e_e), np.array(tau)


@pytest.mark.parametrize("sun", [False, True])
def test_single_row_equals_env_steps(sun):
    env = SeffEnv(sun_pointing=sun, initial_state="random", reference="random")
    env.reset(seed=3)
    start = env._state.copy()
    ref = env._ref.copy()
    actions = np.random.default_rng(0).uniform(-1.2, 1.2, size=(25, 3))
    obs, rew, e_e, tau = _env_run(env, actions)
    r = rollout(env.model, start, ref, actions)
    np.testing.assert_array_equal(r.obs[0], obs)
    np.testing.assert_array_equal(r.reward[0], rew)
    np.testing.assert_array_equal(r.e_e[0], e_e)
    np.testing.assert_array_equal(r.torque[0], tau)
    np.testing.assert_array_equal(r.states[0, -1], env._state)
    assert r.torque_change[0, 0] == np.abs(tau[0]).sum()


@pytest.mark.parametrize("n", [3, PARALLEL_MIN_ROWS + 5])
def test_batched_rows_equal_vector_env_steps_after_resets(n):
    """Rows start from the vector env's states right after (partial) resets."""
    venv = SeffVectorEnv(n, reference="random", initial_state="random")
    venv.reset(seed=11)
    mask = np.zeros(n, bool)
    mask[::2] = True
    venv.reset(seed=[100 + i for i in range(n)], options={"reset_mask": mask})
    start, refs = venv.rows.states.copy(), venv.rows.refs.copy()
    actions = np.random.default_rng(1).uniform(-1, 1, size=(n, 12, 3))
    steps = [venv.step(actions[:, k])[0] for k in range(12)]
    r = rollout(venv.model, start, refs, actions)
    np.testing.assert_array_equal(r.obs, np.stack(steps, axis=1))
    np.testing.assert_array_equal(r.states[:, -1], venv.rows.states)


def test_terminated_rows_freeze_and_flag():
    model = Model.from_config()
    states = model.initial_states(np.array([[1.0, 0, 0, 0]]), np.array([[1.9, 0.0, 0.0]]))
    from seff_gym.envs.attitude.episode import draw_reference

    ref, _ = draw_reference(None, model.config, model.area_range, "paper")
    r = rollout(model, states, ref, np.ones((1, 30, 3)))
    k = int(np.argmax(r.done[0]))
    assert r.done[0, k] and r.tumbled[0, k] and r.done[0, k:].all()
    assert (r.reward[0, k + 1 :] == 0).all()
    np.testing.assert_array_equal(r.states[0, k + 1], r.states[0, -1])
    assert r.states.shape == (1, 31, STATE.size)


def test_bad_inputs_raise():
    model = Model.from_config()
    s = model.initial_states(np.array([[1.0, 0, 0, 0]]), np.zeros((1, 3)))
    ref = np.zeros(6)
    with pytest.raises(ValueError, match="actions"):
        rollout(model, s, ref, np.zeros((2, 5, 3)))
    with pytest.raises(ValueError, match="finite"):
        rollout(model, s, ref, np.full((1, 5, 3), np.nan))
    with pytest.raises(ValueError, match="columns"):
        rollout(model, np.zeros((1, 4)), ref, np.zeros((1, 5, 3)))
