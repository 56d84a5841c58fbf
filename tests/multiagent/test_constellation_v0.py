"""The PettingZoo view of ``DragConstellation-v0``: PettingZoo's own API and seed tests,
and the same trajectory as the Gymnasium id."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

import gymnasium as gym  # noqa: E402
from pettingzoo.test import parallel_api_test, parallel_seed_test  # noqa: E402

import seff_gym  # noqa: E402, F401
from seff_gym.multiagent.constellation_v0 import parallel_env  # noqa: E402


def test_pettingzoos_parallel_api_and_seed_tests() -> None:
    parallel_api_test(parallel_env(n=5), num_cycles=100)
    parallel_seed_test(lambda: parallel_env(n=5), num_cycles=50)


def test_the_agents_see_the_gymnasium_ids_fleet() -> None:
    pz = parallel_env(n=5)
    env = gym.make("seff_gym/DragConstellation-v0", n_satellites=5)
    obs_pz, _ = pz.reset(seed=3)
    obs_gym, _ = env.reset(seed=3)
    rng = np.random.default_rng(1)
    for _ in range(20):
        np.testing.assert_array_equal(np.concatenate([obs_pz[a] for a in pz.agents]), obs_gym)
        np.testing.assert_array_equal(pz.state(), obs_gym)
        act = rng.uniform(-1, 1, 5).astype(np.float32)
        obs_pz, rew, term, trunc, infos = pz.step(
            {a: act[k : k + 1] for k, a in enumerate(pz.agents)}
        )
        obs_gym, r, te, tr, info = env.step(act)
        assert all(v == r for v in rew.values()) and all(v == te for v in term.values())
    assert infos["sat_2"]["charge"] == info["charge"][2]


def test_bad_actions_are_named() -> None:
    pz = parallel_env(n=3)
    pz.reset(seed=0)
    with pytest.raises(ValueError, match="actions missing"):
        pz.step({"sat_0": [0.0]})
    with pytest.raises(ValueError, match="one number"):
        pz.step({a: [0.0, 1.0] for a in pz.agents})
    with pytest.raises(ValueError, match="finite"):
        pz.step({a: [np.nan] for a in pz.agents})


def test_shared_parameter_ppo_trains_through_supersuit() -> None:
    """The SB3 route: SuperSuit turns the agents into one vector env (one row per
    satellite) for a single shared policy. SuperSuit's ConcatVecEnv has no ``seed``, so
    SB3 is built with ``seed=None`` and torch is seeded directly."""
    ss = pytest.importorskip("supersuit")
    pytest.importorskip("stable_baselines3")
    import torch
    from stable_baselines3 import PPO

    torch.manual_seed(0)
    venv = ss.pettingzoo_env_to_vec_env_v1(parallel_env(n=4, episode_seconds=48 * 3600.0))
    venv = ss.concat_vec_envs_v1(venv, 2, num_cpus=0, base_class="stable_baselines3")
    assert venv.num_envs == 8 and venv.observation_space.shape == (8,)
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=64, n_epochs=1, device="cpu")
    model.learn(256)
    actions, _ = model.predict(venv.reset(), deterministic=True)
    assert model.num_timesteps == 256 and actions.shape == (8, 1)
    assert np.all(np.abs(actions) <= 1.0)


def test_discrete_commands_pass_pettingzoos_api_test() -> None:
    env = parallel_env(n=4, action_levels=2)
    assert env.action_space("sat_0") == gym.spaces.Discrete(2)
    parallel_api_test(env, num_cycles=50)
    # level 1 is high drag: the continuous view's +1
    cont = parallel_env(n=4)
    env.reset(seed=3)
    cont.reset(seed=3)
    obs_d, *_ = env.step({a: 1 for a in env.agents})
    obs_c, *_ = cont.step({a: np.ones(1, np.float32) for a in cont.agents})
    for a in obs_d:
        np.testing.assert_array_equal(obs_d[a], obs_c[a])
