"""The tiers over other engines: the scan tiers, and the mesh tiers.

The scan tiers' oracle is the polygon tiers themselves: the scan entry gives the same floats
as the engine with its grid, so a flight on either is the same flight, bit for bit. The
mesh tiers' oracle of each test is the same satellite on the polygon engine (the polygon tiers,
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
from seff_gym.engine.geometry import Satellite
from seff_gym.envs import SeffVectorEnv
from seff_gym.envs.attitude import flight_kernel, kernel
from seff_gym.envs.attitude.config import EnvConfig
from seff_gym.envs.attitude.model import Model
from seff_gym.envs.attitude.tiers import MESH_FLIGHT, MESH_IDEAL, SCAN_FLIGHT, SCAN_IDEAL


@pytest.fixture(scope="module")
def dish():
    """The gallery's 12U with a parabolic dish (deep self-shadowing) on each engine."""
    pytest.importorskip("trimesh")
    from seff_gym.gallery import gallery_satellite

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


# --------------------------------------------------------------------------- scan tiers
def _many_plates(n=40, seed=0):
    """A satellite of ``n`` square plates (more regions than ``GRID_MIN_REGIONS``)."""
    rng = np.random.default_rng(seed)
    sq = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float) * 0.05
    plates = [
        sq @ np.linalg.qr(rng.normal(size=(3, 3)))[0] + rng.normal(size=3) * 0.2 for _ in range(n)
    ]
    return Satellite.from_polygons(plates, np.diag([0.04, 0.05, 0.06]))


def test_the_model_picks_the_scan_tier_for_a_satellite_that_never_takes_the_grid():
    assert Model(EnvConfig()).kernels is SCAN_IDEAL  # the paper's CubeSat: 7 regions at most
    assert Model(EnvConfig(flight={})).kernels is SCAN_FLIGHT
    many = _many_plates()
    assert Model(EnvConfig(satellite=many)).kernels is kernel.IDEAL
    assert Model(EnvConfig(satellite=many, flight={})).kernels is flight_kernel.FLIGHT
    for tier in (SCAN_IDEAL, SCAN_FLIGHT):  # a tier pickles by its name
        assert pickle.loads(pickle.dumps(tier)) is tier
    assert SCAN_FLIGHT.step_rows_parallel.targetoptions["parallel"]


@pytest.mark.parametrize(
    ("env_id", "grid_tier"),
    [
        ("seff_gym/SeffTracking-v0", kernel.IDEAL),
        ("seff_gym/SeffSunTrackingFlight-v0", flight_kernel.FLIGHT),
    ],
)
def test_the_scan_tier_flies_the_polygon_tiers_flight_bit_for_bit(env_id, grid_tier):
    """The same episode on the scan tier (the id's own) and, swapped in, on the polygon
    tier with the grid-capable engine: every observation, reward and info value equal."""
    flights, names = [], []
    for tier in (None, grid_tier):
        env = gym.make(env_id)
        if tier is not None:
            env.unwrapped.model.kernels = tier
        obs, info = env.reset(seed=5)
        trace = [(obs, 0.0, info)]
        for a in np.random.default_rng(5).uniform(-1.2, 1.2, (80, 3)):
            obs, reward, term, trunc, info = env.step(a)
            trace.append((obs, reward, info))
            if term or trunc:
                break
        flights.append(trace)
        names.append(env.unwrapped.model.kernels.name)
    assert names == [f"{grid_tier.name}-scan", grid_tier.name]
    assert len(flights[0]) == len(flights[1]) > 40
    for (o0, r0, i0), (o1, r1, i1) in zip(*flights, strict=True):
        np.testing.assert_array_equal(o0, o1)
        assert r0 == r1
        assert i0.keys() == i1.keys()
        for key in i0:
            np.testing.assert_array_equal(i0[key], i1[key], err_msg=key)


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
