"""The mesh tiers: the environments' compiled step on the mesh engine.

The oracle of each test is the same satellite on the polygon engine (the polygon tiers,
verified on their own): the two engines agree to rounding on every direction, so in the
ideal tier, where S_eff does not act on the dynamics, the two flights are the same flight,
and in the flight tier, where drag acts through S_eff and the centroid, they stay within
rounding's growth over a short episode.
"""

from __future__ import annotations

import pickle
from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest

import seff_gym  # noqa: F401  (registers the ids)
from seff_gym.envs import SeffVectorEnv
from seff_gym.envs.attitude.config import EnvConfig
from seff_gym.envs.attitude.mesh_kernel import MESH_FLIGHT, MESH_IDEAL
from seff_gym.envs.attitude.model import Model

pytest.importorskip("trimesh")
from seff_gym.gallery import gallery_satellite  # noqa: E402


@pytest.fixture(scope="module")
def dish():
    """The gallery's 12U with a parabolic dish (deep self-shadowing) on each engine."""
    sat = gallery_satellite("12u-dish")
    assert sat.engine == "mesh"  # 288 faces: "auto" takes the mesh engine
    return {"mesh": sat, "polygon": replace(sat, engine="polygon")}


def _fly(env_id, sat, n_steps, seed=3, **kwargs):
    env = gym.make(env_id, satellite=sat, **kwargs)
    obs, info = env.reset(seed=seed)
    actions = np.random.default_rng(seed).uniform(-1.2, 1.2, (n_steps, 3))
    trace, infos = [obs], [info]
    for a in actions:
        obs, _, term, trunc, info = env.step(a)
        trace.append(obs)
        infos.append(info)
        if term or trunc:
            break
    return env, np.array(trace), infos


def test_the_model_picks_the_mesh_tier_for_a_mesh_engine_satellite(dish):
    assert Model(EnvConfig(satellite=dish["mesh"])).kernels is MESH_IDEAL
    flight = EnvConfig(satellite=dish["mesh"], flight={})
    assert Model(flight).kernels is MESH_FLIGHT
    assert Model(EnvConfig(satellite=dish["polygon"])).kernels.name == "ideal"
    # a tier pickles by its name (an environment does, with its model)
    assert pickle.loads(pickle.dumps(MESH_FLIGHT)) is MESH_FLIGHT


def test_ideal_tier_flies_the_same_flight_on_either_engine(dish):
    runs = {k: _fly("seff_gym/SeffSunTracking-v0", s, 40) for k, s in dish.items()}
    (env_p, obs_p, info_p), (env_m, obs_m, info_m) = runs["polygon"], runs["mesh"]
    assert env_m.unwrapped.model.kernels is MESH_IDEAL
    np.testing.assert_allclose(env_m.unwrapped.area_range, env_p.unwrapped.area_range, rtol=1e-12)
    np.testing.assert_allclose(obs_m, obs_p, rtol=0, atol=1e-6)
    s_p = np.array([i["S_eff"] for i in info_p])
    s_m = np.array([i["S_eff"] for i in info_m])
    np.testing.assert_allclose(s_m, s_p, rtol=1e-12)
    for info in info_m:
        assert info["S_eff"].dtype == np.float64 and info["mode"].dtype == np.int64
    # the ideal tier's attitude does not depend on S_eff: the same states bit for bit
    np.testing.assert_array_equal(
        [i["t"] for i in info_m], [i["t"] for i in info_p]
    )  # fmt: skip


def test_flight_tier_stays_with_the_polygon_flight(dish):
    kwargs = {"max_episode_steps": 25}
    runs = {k: _fly("seff_gym/SeffTrackingFlight-v0", s, 25, **kwargs) for k, s in dish.items()}
    (_, obs_p, info_p), (env_m, obs_m, info_m) = runs["polygon"], runs["mesh"]
    assert env_m.unwrapped.model.kernels is MESH_FLIGHT
    np.testing.assert_allclose(obs_m, obs_p, rtol=0, atol=1e-5)
    for key in ("S_eff", "aero_torque", "drag_force", "q_true", "w_true"):
        got = np.array([i[key] for i in info_m[1:]])
        want = np.array([i[key] for i in info_p[1:]])
        scale = np.max(np.abs(want))
        assert scale > 0, key
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * scale, err_msg=key)


def test_the_mesh_tier_vector_env_matches_its_single_envs(dish):
    config = EnvConfig(
        satellite=dish["mesh"], reference="random", initial_state="random", episode_seconds=1.0
    )
    n, n_steps = 3, 30
    actions = np.random.default_rng(1).uniform(-1.0, 1.0, (n_steps, n, 3))
    venv = SeffVectorEnv(n, config)
    obs, _ = venv.reset(seed=20)
    envs = [gym.make("seff_gym/SeffTracking-v0", config=config).unwrapped for _ in range(n)]
    singles = [env.reset(seed=20 + i)[0] for i, env in enumerate(envs)]
    np.testing.assert_array_equal(obs, np.stack(singles))
    done = [False] * n
    for a in actions:
        obs, rew, term, trunc, info = venv.step(a)
        for i, env in enumerate(envs):
            if done[i]:
                o, done[i] = env.reset()[0], False
                np.testing.assert_array_equal(obs[i], o)
                continue
            o, r, te, tr, inf = env.step(a[i])
            np.testing.assert_array_equal(obs[i], o)
            assert rew[i] == r and info["S_eff"][i] == inf["S_eff"]
            done[i] = te or tr
    assert venv.unwrapped.model.kernels is MESH_IDEAL


def test_rollouts_and_mppi_run_on_the_mesh_tier(dish):
    from baselines.mppi import MPPI

    actions = {}
    for engine, sat in dish.items():
        config = EnvConfig(satellite=sat)
        obs, _ = gym.make("seff_gym/SeffTracking-v0", config=config).reset(seed=5)
        actions[engine] = MPPI(config).predict(obs)[0]
    np.testing.assert_allclose(actions["mesh"], actions["polygon"], rtol=0, atol=1e-9)
