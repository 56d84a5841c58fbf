"""Tests of the differential-drag formation environment (DragFormation-v0), ideal inner loop."""

from __future__ import annotations

import math

import gymnasium as gym
import numba as nb
import numpy as np
import pytest

import seff_gym  # noqa: F401  (registers the ids)
from seff_gym.dynamics.relative_orbit import circular_speed, hcw_along_track_response, hcw_stm
from seff_gym.envs.formation import kernel as K
from seff_gym.envs.formation.config import TASKS, FormationConfig, FormationTask
from seff_gym.envs.formation.env import FormationEnv
from seff_gym.envs.formation.vector import FormationVectorEnv

ENV_ID = "seff_gym/DragFormation-v0"
SHORT = {"episode_seconds": 6 * 3600.0}  # 360 steps


def test_checkers_pass():
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(ENV_ID, **SHORT)
    check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(gym.make(ENV_ID, **SHORT))
    assert env.observation_space.shape == (9,) and env.action_space.shape == (1,)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"leader_mass": -3.0}, "leader_mass"),
        ({"follower_mass": -1.0}, "follower_mass"),
        ({"altitude_m": 90e3}, "altitude_m"),
        ({"inner_loop": "perfect"}, "inner_loop"),
        ({"inner_loop": "attitude"}, "inner_controller"),
        ({"dynamics": "kepler"}, "dynamics"),
        ({"task": "docking"}, "task"),
        ({"command_weight": 1.0}, "command_weight"),
        ({"atmosphere": {"model": "jacchia"}}, "model"),
    ],
)
def test_bad_config_names_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        FormationEnv(**kwargs)


def test_unknown_kwarg_and_bad_actions():
    with pytest.raises(
        TypeError, match="FormationEnv got an unexpected keyword argument 'altitude'"
    ):
        FormationEnv(altitude=400e3)
    env = FormationEnv(**SHORT)
    ref = FormationEnv(**SHORT)
    env.reset(seed=0)
    ref.reset(seed=0)
    for big, clipped in ((1.5, 1.0), (-1.01, -1.0)):  # clipped and counted
        o, r, _, _, info = env.step(np.array([big], np.float32))
        o_ref, r_ref, _, _, info_ref = ref.step(np.array([clipped], np.float32))
        np.testing.assert_array_equal(o, o_ref)
        assert r == r_ref and info["saturated"] == 1 and info_ref["saturated"] == 0
        assert info["S_cmd"] == info_ref["S_cmd"]
    for bad in (np.array([np.nan]), np.array([-np.inf]), "left"):
        with pytest.raises(ValueError, match="action"):
            env.step(bad)
    with pytest.raises(ValueError, match="action"):
        env.step(np.zeros(2))
    with pytest.raises(ValueError, match="reset option"):
        env.reset(options={"speed": 1})
    with pytest.raises(ValueError, match="initial_state"):
        env.reset(options={"initial_state": [0, 1, 2]})
    with pytest.raises(ValueError, match="target"):
        env.reset(options={"target": "far"})
    with pytest.raises(ValueError, match="task"):
        env.reset(options={"task": "docking"})


def _rollout(env, seed, steps=200):
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = [obs]
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, 1).astype(np.float32))
        out.append(np.append(obs, r))
        if term or trunc:
            break
    return np.concatenate(out)


def test_seeded_determinism():
    for task in TASKS:
        a = _rollout(FormationEnv(task=task, **SHORT), 7)
        b = _rollout(FormationEnv(task=task, **SHORT), 7)
        c = _rollout(FormationEnv(task=task, **SHORT), 8)
        np.testing.assert_array_equal(a, b)
        assert not np.array_equal(a[:9], c[:9])


def test_constant_area_matches_closed_form_hcw():
    """Area held at its initial value: the state is Phi(t) x0 + the constant-drag response."""
    env = FormationEnv(**SHORT)
    x0 = np.array([30.0, -3000.0, 0.0, 0.01, -0.05, 0.0])
    obs, info = env.reset(seed=0, options={"initial_state": x0})
    cmd = np.array([obs[6]], np.float32)  # command = current area: nothing moves
    s_f = info["S_eff"]
    cfg = env.config
    rho = cfg.nominal_density
    a = (
        -0.5
        * rho
        * circular_speed(cfg.altitude_m) ** 2
        * cfg.drag_coefficient
        * (s_f / cfg.follower_mass_kg - cfg.leader_area_m2 / cfg.leader_mass)
    )
    for _ in range(300):
        obs, _, _, _, info = env.step(cmd)
    t = 300 * cfg.control_period
    n = cfg.mean_motion
    want = hcw_stm(n, t) @ x0 + hcw_along_track_response(n, a, t)
    np.testing.assert_allclose(env.state, want, rtol=1e-6, atol=1e-3)
    assert info["acceleration"] == pytest.approx(a, rel=1e-5)  # float32 command rounding
    assert info["t"] == pytest.approx(t)


@nb.njit
def _lag(s0, c, tau, rate, period):
    return K.lag_slew_response(s0, c, tau, rate, period)


def _integrate(s0, c, tau, rate, period, h=1e-4):
    s, integral = s0, 0.0
    for _ in range(round(period / h)):
        ds = min(max((c - s) / tau, -rate), rate)
        integral += h * (s + 0.5 * h * ds)
        s += h * ds
    return s, integral / period


@pytest.mark.parametrize("s0", [0.0, 0.01, 0.0349, 0.06, 0.075])
@pytest.mark.parametrize("period", [0.5, 3.0, 60.0])
def test_lag_slew_response_against_integration(s0, period):
    # knee rate * tau = 0.0315 m^2: s0 = 0 and 0.075 start in the slew phase
    c, tau, rate = 0.035, 5.0, 6.3e-3
    end, mean = _lag(s0, c, tau, rate, period)
    want_end, want_mean = _integrate(s0, c, tau, rate, period)
    assert end == pytest.approx(want_end, abs=1e-7)  # Euler, h = 1e-4 s: ~2e-8 m^2
    assert mean == pytest.approx(want_mean, abs=1e-7)


def test_vector_env_matches_single_envs():
    n = 3
    venv = FormationVectorEnv(n, task="station_keeping", episode_seconds=3600.0)  # 60 steps
    envs = [FormationEnv(task="station_keeping", episode_seconds=3600.0) for _ in range(n)]
    obs, _ = venv.reset(seed=11)
    singles = [e.reset(seed=11 + i)[0] for i, e in enumerate(envs)]
    np.testing.assert_array_equal(obs, np.array(singles))
    rng = np.random.default_rng(0)
    for _ in range(60):
        acts = rng.uniform(-1, 1, (n, 1)).astype(np.float32)
        obs, rew, term, trunc, info = venv.step(acts)
        for i, e in enumerate(envs):
            o, r, te, tr, inf = e.step(acts[i])
            np.testing.assert_array_equal(obs[i], o)
            assert rew[i] == r and term[i] == te and trunc[i] == tr
            for key, value in inf.items():
                assert info[key][i] == value, key
    assert trunc.all()
    obs, rew, term, trunc, _ = venv.step(np.zeros((n, 1), np.float32))  # autoreset step
    assert np.all(rew == 0) and not term.any() and not trunc.any()
    with pytest.raises(ValueError, match="actions"):
        venv.step(np.full((n, 1), np.nan, np.float32))
    make_vec = gym.make_vec(ENV_ID, 2, vectorization_mode="vector_entry_point", **SHORT)
    assert make_vec.reset(seed=0)[0].shape == (2, 9)


def test_station_keeping_density_uncertainty():
    env = FormationEnv(task="station_keeping", **SHORT)
    factors = []
    for seed in range(5):
        _, info = env.reset(seed=seed)
        assert 0.7 <= info["density_factor"] <= 1.4
        assert 500.0 <= abs(env.target) <= 2000.0
        assert info["position_error"] <= 100.0
        for _ in range(100):
            _, r, _, _, info = env.step(np.zeros(1, np.float32))
            factors.append(info["density_factor"])
            assert 0.0 <= r <= 1.0
    assert np.std(np.log(factors)) > 0.05  # the OU factor moves
    env = FormationEnv(**SHORT)  # rendezvous: nominal density
    _, info = env.reset(seed=0)
    env.step(np.zeros(1, np.float32))
    assert env.step(np.zeros(1, np.float32))[4]["density_factor"] == 1.0
    task = FormationTask("custom", (100.0, 100.0), (50.0, 50.0), radial_std=0.0, drift_std=0.0)
    env.reset(seed=0, options={"task": task})
    assert abs(env.target) == 100.0 and abs(env.state[1] - env.target) == pytest.approx(50.0)


def test_nonfinite_state_ends_the_episode():
    env = FormationEnv(**SHORT)
    env.reset(seed=0, options={"initial_state": [1e308, 1e308, 0, 1e308, 1e308, 0]})
    obs, r, term, trunc, info = env.step(np.zeros(1, np.float32))
    assert term and info["nonfinite"] and r == 0.0
    assert np.all(np.isfinite(obs))


def test_lost_and_render():
    env = FormationEnv(render_mode="rgb_array", lost_distance=2100.0, **SHORT)
    env.reset(seed=0, options={"initial_state": [0, 2000.0, 0, 0, 0, 0]})
    term = False
    for _ in range(200):
        _, _, term, _, info = env.step(np.array([1.0], np.float32))  # most drag: y grows
        if term:
            break
    assert term and info["lost"] and not info["nonfinite"]
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.std() > 0


def test_drag_authority_and_time_scales():
    cfg = FormationConfig()
    lo, hi = cfg.drag_authority()
    assert lo > 0 > hi and 1e-6 < -hi < 5e-6  # a few 1e-6 m/s^2 at 400 km
    assert cfg.max_episode_steps == 2880
    ts = cfg.time_scales()
    assert ts["authority"] == pytest.approx(-hi)
    # bang-bang on ybar'' = -3u: accelerate half the way, brake the other half
    u3 = 3.0 * ts["authority"]
    assert 0.5 * u3 * (ts["min_time_8km_h"] * 1800.0) ** 2 == pytest.approx(4000.0)
    assert 300.0 < ts["decay_leader_m_per_day"] < 600.0
    assert 2 * math.pi / cfg.mean_motion / 60 == pytest.approx(92.6, abs=0.1)


def test_schweighart_sedwick_option():
    x0 = [20.0, 1500.0, 0.0, 0.0, -0.04, 0.0]
    states = {}
    for dyn in ("hcw", "ss"):
        env = FormationEnv(dynamics=dyn, **SHORT)
        env.reset(seed=0, options={"initial_state": x0})
        for _ in range(100):
            env.step(np.zeros(1, np.float32))
        states[dyn] = env.state
    assert FormationConfig(dynamics="ss").ss_c > 1.0
    diff = np.abs(states["ss"] - states["hcw"])
    assert 0 < diff[1] < 0.01 * abs(states["hcw"][1])  # a J2 correction, not a new model
