"""The RL ecosystem's conventions of the attitude ids: info dtypes, reward terms, config
bounds, non-finite states, TorchRL's GymEnv (every id). The conventions every id shares
(keyword errors, actions, info keys, seeds, autoreset modes) are in ``test_shell.py``."""

import gymnasium as gym
import numpy as np
import pytest

import seff_gym  # noqa: F401  (registers the ids)
from seff_gym.envs import ENV_IDS, EnvConfig, SeffEnv, SeffVectorEnv
from seff_gym.envs.attitude.layout import STATE
from seff_gym.envs.registration import ALL_IDS

IDS = tuple(ENV_IDS)


def test_info_values_are_numpy_scalars_of_stable_dtypes():
    env = gym.make(IDS[1])
    _, info0 = env.reset(seed=0)
    _, _, _, _, info1 = env.step(np.zeros(3, np.float32))
    for info in (info0, info1):
        for key in (
            "S_eff",
            "S_d",
            "e_e",
            "e_s",
            "sun_projection",
            "t",
            "reward_track",
            "reward_sun",
            "reward_effort",
        ):
            assert type(info[key]) is np.float64, key
        assert type(info["mode"]) is np.int64 and type(info["saturated"]) is np.int64
        assert type(info["tumbled"]) is np.bool_ and type(info["non_finite"]) is np.bool_
        assert info["torque"].dtype == np.float64 and info["torque"].shape == (3,)
    venv = SeffVectorEnv(2)
    _, vinfo = venv.reset(seed=0)
    assert set(info0) == {k for k in vinfo if not k.startswith("_")}


@pytest.mark.parametrize("env_id", IDS)
def test_reward_terms_add_up_to_the_reward(env_id):
    env = gym.make(env_id)
    env.reset(seed=1)
    rng = np.random.default_rng(1)
    for _ in range(20):
        _, r, _, _, info = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
        total = info["reward_track"] + info["reward_sun"] + info["reward_effort"]
        assert total == pytest.approx(r, abs=1e-15)
        if "Sun" not in env_id:
            assert info["reward_sun"] == 0.0


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("torque_limit", 100.0),
        ("dt", 0.0),
        ("dt", 2.0),
        ("episode_seconds", 1e9),
        ("control_substeps", 10**6),
        ("max_rate", 1e4),
    ],
)
def test_config_bounds_name_the_field(field, value):
    with pytest.raises(ValueError, match=field if field != "episode_seconds" else "steps"):
        EnvConfig(**{field: value})


def test_non_finite_state_ends_the_episode_and_is_flagged():
    env = SeffEnv()
    env.reset(seed=0)
    env._state[STATE.w] = np.inf  # what an overflowing plant would produce
    obs, r, term, trunc, info = env.step(np.zeros(3))
    assert term and info["non_finite"] and r == 0.0
    # the terminal observation: zero clipped into the Box, inside the space
    low, high = env.observation_space.low, env.observation_space.high
    assert env.observation_space.contains(obs) and np.array_equal(obs, np.clip(0, low, high))
    venv = SeffVectorEnv(3)
    venv.reset(seed=0)
    venv.rows.states[1, STATE.q] = np.nan
    obs, r, term, trunc, info = venv.step(np.zeros((3, 3), np.float32))
    assert term.tolist() == [False, True, False] and info["non_finite"].tolist()[1]
    assert np.isfinite(obs).all() and np.isfinite(r).all()
    assert all(venv.single_observation_space.contains(o) for o in obs)
    obs, r, term, trunc, info = venv.step(np.zeros((3, 3), np.float32))  # next-step reset
    assert not term.any() and np.isfinite(obs).all() and not info["non_finite"].any()


def test_torchrl_gym_env_builds_and_passes_check_env_specs():
    torchrl_envs = pytest.importorskip("torchrl.envs")
    from torchrl.envs.utils import check_env_specs

    for env_id in ALL_IDS:
        env = torchrl_envs.GymEnv(env_id)
        check_env_specs(env)
        td = env.rollout(3)
        assert td["next", "observation"].shape == (3, *gym.make(env_id).observation_space.shape)
