"""The RL ecosystem's conventions: autoreset modes, info dtypes, TypeError for unknown
keywords, non-finite states, TorchRL's GymEnv."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import seff_gym  # noqa: F401  (registers the ids)
from seff_gym.envs import ENV_IDS, EnvConfig, SeffEnv, SeffVectorEnv
from seff_gym.envs.attitude.layout import STATE

IDS = tuple(ENV_IDS)
SHORT = {"episode_seconds": 1.5, "initial_state": "random", "reference": "random"}


def _compare_infos(a, b):
    assert set(a) == set(b), set(a) ^ set(b)
    for key in a:
        if key == "final_obs":
            for x, y in zip(a[key], b[key], strict=True):
                assert (x is None and y is None) or np.array_equal(x, y)
        elif key == "final_info":
            _compare_infos(a[key], b[key])
        else:
            np.testing.assert_array_equal(
                np.asarray(a[key], dtype=np.asarray(b[key]).dtype), b[key], err_msg=key
            )


@pytest.mark.parametrize(
    "mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP, AutoresetMode.DISABLED]
)
def test_autoreset_modes_match_sync_vector_env_bit_for_bit(mode):
    n, steps = 3, 40
    native = gym.make_vec(
        IDS[1], num_envs=n, vectorization_mode="vector_entry_point", autoreset_mode=mode, **SHORT
    )
    sync = gym.make_vec(
        IDS[1],
        num_envs=n,
        vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": mode},
        **SHORT,
    )
    assert native.metadata["autoreset_mode"] == mode == native.unwrapped.autoreset_mode
    o1, i1 = native.reset(seed=7)
    o2, i2 = sync.reset(seed=7)
    np.testing.assert_array_equal(o1, o2)
    rng = np.random.default_rng(0)
    ended_any = False
    for _ in range(steps):
        a = rng.uniform(-1, 1, (n, 3)).astype(np.float32)
        r1 = native.step(a)
        r2 = sync.step(a)
        for x, y in zip(r1[:4], r2[:4], strict=True):
            np.testing.assert_array_equal(x, y)
        _compare_infos(r1[4], r2[4])
        ended = r1[2] | r1[3]
        if mode == AutoresetMode.DISABLED and ended.any():
            ended_any = True
            with pytest.raises(ValueError, match="DISABLED"):
                native.step(a)
            o1, _ = native.reset(options={"reset_mask": ended})
            o2, _ = sync.reset(options={"reset_mask": ended})
            np.testing.assert_array_equal(o1, o2)
        ended_any |= bool(ended.any())
    assert ended_any


def test_bad_autoreset_mode_raises():
    with pytest.raises(ValueError, match="autoreset_mode"):
        SeffVectorEnv(2, autoreset_mode="sometimes")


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


def test_unknown_keyword_is_a_type_error_naming_it():
    with pytest.raises(TypeError, match="unexpected keyword argument 'frameskip'"):
        gym.make(IDS[0], frameskip=4)
    with pytest.raises(TypeError, match="frameskip"):
        SeffVectorEnv(2, frameskip=4)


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
    assert np.isfinite(obs).all() and not obs.any()
    venv = SeffVectorEnv(3)
    venv.reset(seed=0)
    venv._states[1, STATE.q] = np.nan
    obs, r, term, trunc, info = venv.step(np.zeros((3, 3), np.float32))
    assert term.tolist() == [False, True, False] and info["non_finite"].tolist()[1]
    assert np.isfinite(obs).all() and np.isfinite(r).all()
    obs, r, term, trunc, info = venv.step(np.zeros((3, 3), np.float32))  # next-step reset
    assert not term.any() and np.isfinite(obs).all() and not info["non_finite"].any()


def test_torchrl_gym_env_builds_and_passes_check_env_specs():
    torchrl_envs = pytest.importorskip("torchrl.envs")
    from torchrl.envs.utils import check_env_specs

    for env_id in IDS:
        env = torchrl_envs.GymEnv(env_id)
        check_env_specs(env)
        td = env.rollout(3)
        assert td["next", "observation"].shape == (3, *gym.make(env_id).observation_space.shape)
