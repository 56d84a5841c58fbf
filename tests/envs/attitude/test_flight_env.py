"""The flight tier through the environments: checkers, conservation, eclipse, sensors,
randomisation, delay, vector env, and the ideal tier untouched."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import seff_gym  # noqa: F401  (registers the ids)
from seff_gym.dynamics.attitude import rotation_matrix
from seff_gym.dynamics.flight import FlightConfig
from seff_gym.dynamics.orbit import OrbitConfig
from seff_gym.dynamics.sensors import ARCSEC, SensorConfig
from seff_gym.dynamics.wheels import ReactionWheelConfig
from seff_gym.envs import SUN_TRACKING_FLIGHT_ID, TRACKING_FLIGHT_ID, SeffEnv, SeffVectorEnv
from seff_gym.envs.attitude.config import EnvConfig

FLIGHT_IDS = (TRACKING_FLIGHT_ID, SUN_TRACKING_FLIGHT_ID)
RANDOM = {"reference": "random", "initial_state": "random"}
#: wheels only: no orbit, no disturbance, perfect sensors, nominal plant
WHEELS_ONLY = FlightConfig(
    orbit=None,
    aerodynamics=None,
    gravity_gradient=False,
    eclipse=False,
    sensors=None,
    randomization=None,
)


@pytest.mark.parametrize("env_id", FLIGHT_IDS)
def test_checkers(env_id):
    env = gym.make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=True)
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_checker.check_env(gym.make(env_id, **RANDOM).unwrapped, warn=True)


def test_flight_observation_info_and_plant():
    env = gym.make(SUN_TRACKING_FLIGHT_ID)
    obs, info = env.reset(seed=3)
    assert obs.shape == (16,) == env.observation_space.shape  # 12 + eclipse + 3 wheels
    assert "plant" not in info  # an attribute: step infos have no such key (Minari)
    plant = env.unwrapped.plant
    ranges = env.unwrapped.config.flight.randomization.ranges()
    for name, (lo, hi) in ranges.items():
        assert np.all((lo <= plant["randomization"][name]) & (plant["randomization"][name] <= hi))
    for _ in range(20):
        obs, _, _, _, info = env.step(np.array([1.0, -1.0, 0.5], np.float32))
    h = info["wheel_momentum"]
    np.testing.assert_allclose(obs[13:16], h / plant["wheel_max_momentum"], rtol=1e-6)
    assert info["density"] == pytest.approx(plant["density"])
    # drag F = -1/2 rho C_D S_eff V^2 v^b, with v^b from the true attitude and the orbit
    orbit = env.unwrapped.config.flight.orbit
    v_b = rotation_matrix(info["q_true"]).T @ orbit.directions(info["t"])[1]
    f = -0.5 * plant["density"] * plant["drag_coefficient"] * info["S_eff"] * orbit.speed**2
    np.testing.assert_allclose(info["drag_force"], f * v_b, rtol=1e-9)
    # gravity gradient 3 n^2 r x I r at the observed state
    r_b = rotation_matrix(info["q_true"]).T @ orbit.directions(info["t"])[0]
    gg = 3 * orbit.mean_motion**2 * np.cross(r_b, plant["inertia"] @ r_b)
    np.testing.assert_allclose(info["gravity_torque"], gg, rtol=1e-9, atol=1e-20)
    assert np.isscalar(info["density"]) and isinstance(info["eclipse"], np.bool_)


def test_wheels_conserve_total_momentum_through_the_env():
    env = SeffEnv(EnvConfig(flight=WHEELS_ONLY, torque_limit=1e-3, **RANDOM))
    env.reset(seed=1)
    a = np.ascontiguousarray(ReactionWheelConfig().axis_matrix)
    inertia = env.satellite.inertia

    def momentum(info):
        return rotation_matrix(info["q_true"]) @ (
            inertia @ info["w_true"] + a @ info["wheel_momentum"]
        )

    rng = np.random.default_rng(0)
    _, _, _, _, info = env.step(np.zeros(3))
    m0 = momentum(info)
    for _ in range(300):
        _, _, term, trunc, info = env.step(rng.uniform(-1, 1, 3))
        assert not term
    assert np.abs(info["wheel_momentum"]).max() > 1e-3  # momentum really moved
    np.testing.assert_allclose(momentum(info), m0, atol=1e-10 * np.linalg.norm(m0) + 1e-14)


def test_saturation_is_counted_and_holds():
    env = SeffEnv(EnvConfig(flight=WHEELS_ONLY, torque_limit=1e-3, max_rate=10.0))
    env.reset(seed=0)
    cap = ReactionWheelConfig().max_momentum
    saturated = 0
    for _ in range(150):  # 1 mN m for 15 s: 15 mN m s > capacity
        _, _, _, _, info = env.step(np.array([1.0, 1.0, -1.0]))
        assert np.all(np.abs(info["wheel_momentum"]) <= cap * (1 + 1e-12))
        saturated = max(saturated, int(info["wheel_saturated"]))
    assert saturated == 3
    np.testing.assert_allclose(np.abs(info["wheel_momentum"]), cap, rtol=1e-2)


def _eclipse_config(**kw):
    """An orbit that starts at the anti-Sun point (beta = -6.6 deg)."""
    sun = np.array([0.0, 1.0, 1.0]) / math.sqrt(2.0)
    o = OrbitConfig(raan=0.0)
    p, q = o.plane_basis()
    u_anti = math.atan2(-sun @ q, -sun @ p)
    orbit = OrbitConfig(raan=0.0, initial_argument_of_latitude=u_anti)
    flight = FlightConfig(orbit=orbit, randomization=None, sensors=None, **kw)
    v0 = orbit.directions(0.0)[1]
    return EnvConfig(
        sun_pointing=True, flight=flight, velocity_inertial=tuple(v0), torque_limit=1e-3
    )


def test_eclipse_masks_the_sun_term():
    cfg = _eclipse_config()
    env = SeffEnv(cfg)
    obs, info = env.reset(seed=0)
    assert info["eclipse"] and obs[12] == 1.0
    _, r, _, _, info = env.step(np.zeros(3))
    assert info["eclipse"] and info["e_s"] == 1.0
    w = cfg.reward_config
    assert info["reward_sun"] == pytest.approx((1 - w.effort_weight) * w.sun_weight * 0.5)
    # the same orbit without the eclipse model sees the Sun
    lit = SeffEnv(_eclipse_config(eclipse=False))
    _, info = lit.reset(seed=0)
    assert not info["eclipse"] and info["e_s"] != 1.0


def test_sensors_measure_around_the_truth_and_are_seeded():
    flight = FlightConfig(randomization=None, sensors=SensorConfig(star_tracker_sigma=20 * ARCSEC))
    env = SeffEnv(EnvConfig(flight=flight, torque_limit=1e-3))
    runs = []
    for seed in (5, 5, 6):
        obs, info = env.reset(seed=seed)
        seq = [obs]
        for _ in range(30):
            obs, _, _, _, info = env.step(np.array([0.3, -0.2, 0.1]))
            seq.append(obs)
        runs.append(np.array(seq))
        q_true = info["q_true"] * np.sign(info["q_true"][0])
        err = np.linalg.norm(obs[:4] - q_true)
        assert 0 < err < 1e-3  # arcsecond-level noise (and float32 rounding)
        assert 0 < np.abs(obs[4:7] * 0.1 - info["w_true"]).max() < 1e-3
    np.testing.assert_array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])


def test_actuation_delay_applies_the_previous_command():
    def first_rates(delay):
        sensors = SensorConfig(
            star_tracker_sigma=0.0,
            gyro_arw=0.0,
            gyro_rrw=0.0,
            gyro_initial_bias=0.0,
            actuation_delay=delay,
        )
        flight = FlightConfig(
            orbit=None,
            aerodynamics=None,
            gravity_gradient=False,
            eclipse=False,
            sensors=sensors,
            randomization=None,
        )
        env = SeffEnv(EnvConfig(flight=flight, torque_limit=1e-3))
        env.reset(seed=0)
        a = np.array([1.0, 0.0, 0.0])
        return [env.step(a)[4]["w_true"].copy() for _ in range(2)]

    now, late = first_rates(False), first_rates(True)
    np.testing.assert_array_equal(late[0], 0.0)  # nothing applied in the first period
    np.testing.assert_allclose(late[1], now[0], rtol=1e-9, atol=1e-15)


def test_vector_env_rows_equal_single_envs():
    n = 3
    venv = SeffVectorEnv(n, config=EnvConfig(flight=FlightConfig(), torque_limit=1e-3, **RANDOM))
    obs_v, _ = venv.reset(seed=10)
    singles = [
        SeffEnv(EnvConfig(flight=FlightConfig(), torque_limit=1e-3, **RANDOM)) for _ in range(n)
    ]
    obs_s = [e.reset(seed=10 + i)[0] for i, e in enumerate(singles)]
    np.testing.assert_array_equal(obs_v, np.array(obs_s))
    rng = np.random.default_rng(0)
    for _ in range(5):
        a = rng.uniform(-1, 1, (n, 3))
        obs_v, r_v, _, _, info_v = venv.step(a)
        for i, e in enumerate(singles):
            o, r, _, _, info = e.step(a[i])
            np.testing.assert_array_equal(obs_v[i], o)
            assert r_v[i] == r
            np.testing.assert_array_equal(info_v["wheel_momentum"][i], info["wheel_momentum"])


def test_ideal_ids_have_no_flight_keys():
    env = gym.make("seff_gym/SeffSunTracking-v0")
    obs, info = env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(3, np.float32))
    assert obs.shape == (12,) and "wheel_momentum" not in info and "plant" not in info


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"flight": {"wheels": {"max_momentum": -1.0}}}, "max_momentum"),
        ({"flight": {"bogus": 1}}, "flight"),
        ({"flight": FlightConfig(), "velocity_inertial": (0.0, 1.0, 0.0)}, "velocity_inertial"),
        ({"flight": {"wheels": {"axes": np.ones((3, 5)) + np.eye(3, 5)}}}, "wheels"),
        ({"flight": {"orbit": {"altitude": 50e3}}}, "altitude"),
        ({"flight": {"atmosphere": {"model": "jacchia"}}}, "model"),
        ({"flight": {"atmosphere": None}}, "atmosphere"),
    ],
)
def test_bad_flight_configs_name_the_field(kwargs, match):
    with pytest.raises(ValueError, match=match):
        EnvConfig(**kwargs)


def test_render_shows_wheel_momentum_and_eclipse():
    env = SeffEnv(_eclipse_config(), render_mode="rgb_array")
    env.reset(seed=0)
    env.step(np.array([1.0, 0.0, 0.0]))
    assert "ECLIPSE" in env._title() and "mN m s" in env._title()
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3
    env.close()


def test_rollout_matches_the_flight_env_and_initial_states_carry_the_plant():
    from seff_gym.envs.attitude.layout import STATE
    from seff_gym.envs.attitude.rollout import rollout

    env = SeffEnv(EnvConfig(flight=FlightConfig(), torque_limit=1e-3, **RANDOM))
    env.reset(seed=4)
    actions = np.random.default_rng(1).uniform(-1, 1, (1, 10, 3))
    r = rollout(env.model, env._state[None].copy(), env._ref[None].copy(), actions)
    for k in range(10):
        obs = env.step(actions[0, k])[0]
        np.testing.assert_array_equal(r.obs[0, k], obs)
    s = env.model.initial_states(np.array([[1.0, 0, 0, 0]]), np.zeros((1, 3)))
    np.testing.assert_allclose(
        s[0, STATE.inertia : STATE.inertia + 9], env.satellite.inertia.reshape(9)
    )


def test_flight_tier_without_wheels_keeps_the_torque_box():
    env = SeffEnv(EnvConfig(flight=FlightConfig(wheels=None, randomization=None)))
    obs, _ = env.reset(seed=0)
    assert obs.shape == (13,)  # 12 + eclipse, no wheel momenta
    _, _, _, _, info = env.step(np.array([2.0, -0.5, 0.25]))
    np.testing.assert_allclose(info["torque"], np.array([1.0, -0.5, 0.25]) * 5e-3)
    assert info["saturated"] == 1 and info["wheel_momentum"].shape == (0,)


def test_drag_torque_through_the_silhouette_centroid():
    """tau = (c - r_cm) x F with the engine's centroid; skipped until the engine has it."""
    from seff_gym.engine.geometry import Satellite

    if not hasattr(Satellite, "silhouette_centroid"):
        pytest.skip("pending Satellite.silhouette_centroid (the area engine)")
    env = gym.make(SUN_TRACKING_FLIGHT_ID)
    _, info = env.reset(seed=2)
    plant = env.unwrapped.plant
    for _ in range(5):
        _, _, _, _, info = env.step(np.array([0.5, -0.3, 0.8], np.float32))
    orbit = env.unwrapped.config.flight.orbit
    v_b = rotation_matrix(info["q_true"]).T @ orbit.directions(info["t"])[1]
    c = np.asarray(env.unwrapped.satellite.silhouette_centroid(v_b))
    expected = np.cross(c - plant["center_of_mass"], info["drag_force"])
    np.testing.assert_allclose(info["aero_torque"], expected, rtol=1e-9, atol=1e-20)
    assert np.linalg.norm(expected) > 0


_STEP_THE_FLIGHT_TIER = """
import numpy as np, gymnasium as gym
import seff_gym
from seff_gym.envs import SeffVectorEnv
from seff_gym.envs.attitude import rollout

e = gym.make("seff_gym/SeffTrackingFlight-v0"); e.reset(seed=0); e.step(e.action_space.sample())
v = SeffVectorEnv(40, e.unwrapped.config)
v.reset(seed=0); v.step(np.zeros((40, 3), np.float32))
v = SeffVectorEnv(2, e.unwrapped.config)  # below PARALLEL_MIN_ROWS: the serial driver
v.reset(seed=0); v.step(np.zeros((2, 3), np.float32))
m = e.unwrapped.model
for n in (1, 40):
    q = np.tile([1.0, 0, 0, 0], (n, 1))
    rollout.rollout(m, m.initial_states(q, np.zeros((n, 3))), e.unwrapped._ref, np.zeros((2, 3)))
t = m.kernels
drivers = [t.observe_reset, t.step_single, t.step_rows, t.step_rows_parallel]
drivers += list(rollout._drivers(t).values())
for d in drivers:
    print(d.py_func.__qualname__, sum(d.stats.cache_hits.values()),
          sum(d.stats.cache_misses.values()))
"""


def test_the_flight_tiers_own_entry_points_load_from_the_cache():
    """The flight tier's copies of the drivers are cached like any kernel: a second fresh
    process loads every one it steps through (no compile)."""
    import subprocess
    import sys

    for _ in range(2):  # the first may compile (a cold cache), the second must load
        done = subprocess.run(
            [sys.executable, "-c", _STEP_THE_FLIGHT_TIER],
            capture_output=True,
            text=True,
            timeout=900,
        )
        assert done.returncode == 0, done.stderr[-3000:]
    rows = [line.split() for line in done.stdout.splitlines()]
    # the paper's CubeSat steps with the flight tier on the scan engine (no region grid)
    assert len(rows) == 6 and {r[0].split(".")[0] for r in rows} == {"flight-scan"}
    for name, hits, misses in rows:
        assert int(hits) >= 1 and int(misses) == 0, (name, hits, misses)


def _srp_config(**kw):
    """The eclipse orbit's plant with solar pressure as its only disturbance besides the
    command (no wheels, drag, gravity gradient, noise or randomisation)."""
    cfg = _eclipse_config(
        solar_pressure={"reflectivity": 0.4},
        wheels=None,
        aerodynamics=None,
        gravity_gradient=False,
        **kw,
    )
    return cfg


def test_solar_pressure_is_the_lit_silhouette_and_zero_in_the_shadow():
    from seff_gym.dynamics.disturbances import solar_pressure_wrench

    for eclipse in (True, False):
        cfg = _srp_config(eclipse=eclipse)
        env = SeffEnv(cfg)
        _, info = env.reset(seed=0)
        sat = env.satellite
        seen = set()
        for _ in range(20):
            _, _, _, _, info = env.step(np.zeros(3))
            seen.add(bool(info["eclipse"]))
            if info["eclipse"]:
                assert not np.any(info["srp_torque"]) and not np.any(info["srp_force"])
                continue
            k = rotation_matrix(info["q_true"]).T @ np.asarray(cfg.sun_inertial)
            f, tau = solar_pressure_wrench(
                cfg.flight.solar_pressure,
                sat.effective_area(k),
                k,
                sat.silhouette_centroid(k),
                sat.center_of_mass,
            )
            np.testing.assert_allclose(info["srp_force"], f, rtol=1e-12)
            np.testing.assert_allclose(info["srp_torque"], tau, rtol=1e-9, atol=1e-22)
            assert np.linalg.norm(f) > 0
        assert seen == {eclipse}  # the orbit starts in the shadow: the model decides


def test_solar_pressure_torque_turns_the_satellite():
    """From rest with a zero command, the only torque is the solar pressure's: after one
    period w = I^-1 tau T to first order (the rate stays tiny)."""
    cfg = _srp_config(eclipse=False)
    env = SeffEnv(cfg, initial_state=((1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0)))
    _, info = env.reset(seed=0)
    tau = info["srp_torque"]
    assert np.linalg.norm(tau) > 0
    _, _, _, _, info = env.step(np.zeros(3))
    want = np.linalg.solve(env.satellite.inertia, tau) * cfg.control_period
    np.testing.assert_allclose(info["w_true"], want, rtol=1e-3, atol=1e-6 * np.abs(want).max())
    # without it the satellite stays at rest
    off = SeffEnv(_eclipse_config(wheels=None, aerodynamics=None, gravity_gradient=False,
                                  eclipse=False),
                  initial_state=((1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0)))  # fmt: skip
    off.reset(seed=0)
    _, _, _, _, info_off = off.step(np.zeros(3))
    assert not np.any(info_off["w_true"]) and "srp_torque" not in info_off
