"""Tests for the anti-chattering backstepping law (baselines.smooth_backstepping)."""

from __future__ import annotations

import numpy as np
import pytest

from baselines import BacksteppingTracking
from baselines.basins import basin_map, cell_indices
from baselines.simulate import simulate_closed_loop
from baselines.smooth_backstepping import (
    BacksteppingSmooth,
    SmoothGains,
    governed_reference,
    mollified_gradient,
)
from seff_gym import paper_cubesat
from seff_gym.dynamics.attitude import body_vector, euler_yz_from_direction, quat_from_euler_zyx
from seff_gym.envs.attitude.config import EnvConfig
from seff_gym.envs.attitude.references import SinusoidReference

SAT = paper_cubesat()
VI = np.array([1.0, 0.0, 0.0])


def _q_seeing(u: np.ndarray) -> np.ndarray:
    th, ps = euler_yz_from_direction(u / np.linalg.norm(u))
    return quat_from_euler_zyx(0.0, float(th), float(ps))


def test_governor_band_and_derivatives() -> None:
    lo, hi, b = 0.012, 0.058, 4e-4
    for s in np.linspace(0.0, 0.07, 57):
        r, _, _ = governed_reference(s, 0.0, 0.0, lo, hi, b)
        assert lo < r < hi
        if lo + 10 * b < s < hi - 10 * b:
            assert abs(r - s) < 1e-7
    # S_r', S_r'' by the chain rule = time derivatives along S_d(t) = c + A sin(t)
    c, amp, h = 0.035, 0.026, 1e-5
    for t in np.linspace(0.0, 6.0, 13):
        f = [
            governed_reference(c + amp * np.sin(x), amp * np.cos(x), -amp * np.sin(x), lo, hi, b)
            for x in (t - h, t, t + h)
        ]
        assert f[1][1] == pytest.approx((f[2][0] - f[0][0]) / (2 * h), rel=1e-5, abs=1e-9)
        assert f[1][2] == pytest.approx((f[2][1] - f[0][1]) / (2 * h), rel=1e-4, abs=1e-7)
    with pytest.raises(ValueError):
        governed_reference(0.03, 0.0, 0.0, 0.05, 0.04, b)


def test_mollified_gradient_is_g_in_smooth_region_and_its_rate_exact() -> None:
    v = np.array([0.5, -0.4, 0.6]) / np.linalg.norm([0.5, -0.4, 0.6])
    w = np.array([0.03, -0.02, 0.04])
    _, g, _ = SAT.area_derivatives(v, w)
    gs, gsd = mollified_gradient(SAT, v, w, 1e-3)
    np.testing.assert_allclose(gs, g, rtol=1e-4)
    # the rate is the time derivative along v' = v x w (delta of the law's size)
    h = 1e-5
    gp = mollified_gradient(SAT, v + h * np.cross(v, w), w, 0.15)[0]
    gm = mollified_gradient(SAT, v - h * np.cross(v, w), w, 0.15)[0]
    np.testing.assert_allclose(
        mollified_gradient(SAT, v, w, 0.15)[1], (gp - gm) / (2 * h), rtol=1e-4, atol=1e-9
    )


def test_lyapunov_decreases_outside_its_bound() -> None:
    """V = 1/2 e_r^2 + 1/2 z1^T I z1 decreases along the true closed loop while
    |e_r| > |(1 - gamma) S_r' - Delta xi| / (gamma k_e) (module docstring)."""
    ctl = BacksteppingSmooth(satellite=SAT)
    ref = SinusoidReference(mean=0.03, amplitude=0.0, period=20.0)
    q0 = _q_seeing(np.array([0.5, -0.4, 0.6]))
    tr = simulate_closed_loop(ctl.law, SAT, ref, q0, (0.01, -0.02, 0.0), t_final=0.5, h=1e-3)
    k_e = ctl.gains.k_e
    checked = 0
    for k in range(tr.t.size - 1):
        t = ctl.terms(tr.q[k], tr.w[k], 0.03, 0.0, 0.0)
        gamma = t.c * t.rho
        delta = t.g - t.g_smooth
        bound = abs((1 - gamma) * t.s_r_dot - float(delta @ t.xi)) / (gamma * k_e)
        if abs(t.e_e) > 1.5 * bound:
            checked += 1
            assert tr.v2[k + 1] < tr.v2[k]
    assert checked > 400
    assert tr.v2[-1] < tr.v2[0]


def test_bounded_torque_at_the_maximum() -> None:
    """At the S_eff maximum (G = 0) the smooth law's |xi| stays below w_max and its torque
    is bounded and a fraction of the paper law's (which reaches 0.2 N m here)."""
    u = np.array([0.986, 0.014, 0.166])
    q = _q_seeing(u)
    ctl = BacksteppingSmooth(satellite=SAT)
    paper = BacksteppingTracking(satellite=SAT)
    worst = worst_paper = 0.0
    for s_d, s_dd, s_ddd in [(0.060, -7.8e-3, -2.5e-3), (0.055, 7.8e-3, 2.5e-3), (0.06, 0.0, 0.0)]:
        for w in (np.zeros(3), np.array([0.05, -0.05, 0.02])):
            t = ctl.terms(q, w, s_d, s_dd, s_ddd)
            assert np.linalg.norm(t.xi) < ctl.gains.w_max
            assert np.all(np.isfinite(t.tau))
            worst = max(worst, float(np.max(np.abs(t.tau))))
            worst_paper = max(
                worst_paper, float(np.max(np.abs(paper.terms(q, w, s_d, s_dd, s_ddd).tau)))
            )
    assert np.linalg.norm(SAT.area_derivatives(body_vector(q, VI), np.zeros(3))[1]) < 1e-4
    assert worst_paper > 0.1
    assert worst < 0.2 * worst_paper and worst < 0.03


@pytest.mark.parametrize(
    "u",
    [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 0.6, 0.8], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
    ids=["end face", "side faces edge-on", "panel edge-on", "diagonal", "side face"],
)
def test_finite_output_on_kinks(u) -> None:
    q = _q_seeing(np.asarray(u, float))
    for sun in (False, True):
        ctl = BacksteppingSmooth.from_config(EnvConfig(sun_pointing=sun))
        for w in (np.zeros(3), np.array([0.1, -0.2, 0.05])):
            t = ctl.terms(q, w, 0.02, -7.8e-3, 2e-3)
            for x in (t.tau, t.xi, t.xi_dot, [t.v2, t.s_r]):
                assert np.all(np.isfinite(x))
            assert np.linalg.norm(t.xi) < ctl.gains.w_max


def test_basin_map_of_the_paper_cubesat() -> None:
    bm = basin_map(SAT, 25)
    s_min = float(SAT.effective_area(np.array([0.0, 0.0, 1.0])))
    assert bm.lookup(np.array([0.05, 0.1, 1.0]))[0] == pytest.approx(s_min, abs=1e-9)
    assert bm.lookup(np.array([0.05, 1.0, 0.02]))[0] > s_min + 40e-4  # the side-face basin
    assert np.all(bm.ceiling >= bm.areas) and np.all(bm.floor <= bm.areas)
    n = 25
    assert cell_indices(np.array([0.0, 0.0, -1.0]), n)[0] // (n * n) == 5
    assert cell_indices(np.array([1.0, 0.0, 0.0]), n)[0] == (0 * n + n // 2) * n + n // 2


def test_predict_and_config() -> None:
    ctl = BacksteppingSmooth.from_config(EnvConfig(sun_pointing=True))
    assert ctl.gains.k_s == 0.1
    from seff_gym.envs.attitude.env import SeffEnv

    env = SeffEnv(EnvConfig())
    obs, _ = env.reset(seed=0)
    ctl = BacksteppingSmooth.from_env(env)
    a1, _ = ctl.predict(obs)
    ab, _ = ctl.predict(np.stack([obs, obs]))
    assert a1.shape == (3,) and ab.shape == (2, 3) and np.array_equal(ab[0], a1)
    with pytest.raises(ValueError, match="w_max"):
        SmoothGains(w_max=0.0)
    assert body_vector is not None


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_hysteresis_repels_the_descent_from_a_crease(side: float) -> None:
    """Next to the crease v_x = 0 (x faces edge-on) the plain mollified descent slides onto
    the crease; the hysteresis-pulled one moves away from it, on the side it is on."""
    from baselines.smooth_backstepping import crease_rotation, face_normals

    normals = face_normals(SAT)
    v = np.array([side * 0.005, -0.4, 0.9])
    v /= np.linalg.norm(v)
    for pull, sign in ((0.0, -1.0), (0.015, 1.0)):
        rot = crease_rotation(v, normals, pull, pull + 0.2)
        g = rot.T @ mollified_gradient(SAT, rot @ v, np.zeros(3), 0.2)[0]
        v_dot = np.cross(v, -g)  # steepest descent, w = -G^T
        assert sign * side * v_dot[0] > 0
