"""Tests of seff_gym.dynamics.relative_orbit against closed-form HCW solutions."""

from __future__ import annotations

import math

import numba as nb
import numpy as np
import pytest

from seff_gym.dynamics.earth import MU_EARTH, R_EARTH
from seff_gym.dynamics.relative_orbit import (
    circular_speed,
    continuous_matrices,
    decay_rate,
    differential_drag_acceleration,
    discretize,
    hcw_along_track_response,
    hcw_stm,
    mean_motion,
    ou_step,
    ss_c,
    zoh_step,
)

N400 = mean_motion(400e3)


def rk4_linear(a, b, x0, u, h, n_steps):
    """The oracle: classic RK4 of ``X' = A X + B u`` with ``u`` held, ``n_steps`` of ``h``
    (plain numpy, independent of the exact discretisation under test)."""
    x = np.array(x0, dtype=np.float64)
    bu = b @ u
    for _ in range(n_steps):
        k1 = a @ x + bu
        k2 = a @ (x + 0.5 * h * k1) + bu
        k3 = a @ (x + 0.5 * h * k2) + bu
        k4 = a @ (x + h * k3) + bu
        x = x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return x


@nb.njit
def _propagate(ad, bd, x0, u, steps):
    x = x0.copy()
    y = np.zeros(6)
    for _ in range(steps):
        zoh_step(ad, bd, x, u, y)
        x[:] = y
    return x


def test_orbit_constants():
    assert 2 * math.pi / N400 / 60 == pytest.approx(92.56, abs=0.05)  # ISS-like period
    assert circular_speed(400e3) == pytest.approx(7668.6, abs=0.5)


def test_zero_drag_matches_hcw_closed_form():
    rng = np.random.default_rng(3)
    x0 = np.concatenate([rng.normal(0, 500, 3), rng.normal(0, 0.5, 3)])
    ad, bd = discretize(N400, 60.0)
    for steps in (1, 37, 1440):  # up to one day
        got = _propagate(ad, bd, x0, np.zeros(3), steps)
        want = hcw_stm(N400, 60.0 * steps) @ x0
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * np.abs(x0).max() * steps)
    # independent integrator (RK4) over one orbit
    a, b = continuous_matrices(N400)
    t_orbit = 2 * math.pi / N400
    got = rk4_linear(a, b, x0, np.zeros(3), t_orbit / 2000, 2000)
    np.testing.assert_allclose(got, hcw_stm(N400, t_orbit) @ x0, rtol=1e-8, atol=1e-7)


def test_stm_is_a_flow():
    phi = hcw_stm(N400, 1000.0) @ hcw_stm(N400, 700.0)
    np.testing.assert_allclose(phi, hcw_stm(N400, 1700.0), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(hcw_stm(N400, 0.0), np.eye(6), atol=0)


def test_constant_differential_drag_drift_and_radial_offset():
    a = -2e-6  # follower decelerated relative to the leader [m/s^2]
    ad, bd = discretize(N400, 60.0)
    u = np.array([0.0, a, 0.0])
    for steps in (10, 360, 1440):
        t = 60.0 * steps
        got = _propagate(ad, bd, np.zeros(6), u, steps)
        want = hcw_along_track_response(N400, a, t)
        np.testing.assert_allclose(got, want, rtol=1e-8, atol=1e-9)
    # the secular terms: mean radial offset 2 a t / n (it sinks), along-track -3/2 a t^2 (ahead)
    t = 86400.0
    got = _propagate(ad, bd, np.zeros(6), u, 1440)
    assert got[0] < 0 and got[1] > 0
    assert got[1] == pytest.approx(-1.5 * a * t**2, rel=2e-3)
    # the closed form itself satisfies the ODE (finite differences of the closed form)
    ts = np.linspace(100.0, 5000.0, 50)
    h = 1e-2
    xp, x0, xm = (hcw_along_track_response(N400, a, ts + d) for d in (h, 0.0, -h))
    acc = (xp - 2 * x0 + xm) / h**2
    np.testing.assert_allclose(
        acc[:, 0] - 2 * N400 * x0[:, 4] - 3 * N400**2 * x0[:, 0], 0, atol=1e-9
    )
    np.testing.assert_allclose(acc[:, 1] + 2 * N400 * x0[:, 3], a, atol=1e-9)


def test_schweighart_sedwick_reduces_to_hcw():
    assert ss_c(400e3, 0.9, j2=0.0) == 1.0
    c = ss_c(400e3, math.radians(51.6))
    assert 1.0 < c < 1.001  # J2 correction of order 1e-3 at 400 km
    ad_hcw, bd_hcw = discretize(N400, 60.0)
    errs = []
    for j2 in (1e-3, 1e-5, 1e-7):
        ad, bd = discretize(N400, 60.0, ss_c(400e3, 0.3, j2))
        errs.append(np.abs(ad - ad_hcw).max())
    assert errs[0] > 0 and errs[1] < errs[0] * 2e-2 and errs[2] < errs[1] * 2e-2
    ad, bd = discretize(N400, 60.0, ss_c(400e3, 0.3, 0.0))
    np.testing.assert_array_equal(ad, ad_hcw)
    # SS keeps the RK4 oracle too (non-trivial c)
    a, b = continuous_matrices(N400, c)
    x0 = np.array([100.0, -2000.0, 30.0, 0.01, 0.2, -0.01])
    ad, bd = discretize(N400, 600.0, c)
    u = np.array([1e-7, -3e-6, 0.0])
    np.testing.assert_allclose(
        ad @ x0 + bd @ u, rk4_linear(a, b, x0, u, 1.0, 600), rtol=1e-9, atol=1e-8
    )


@nb.njit
def _dd(rho, v, cd, sf, mf, sl, ml):
    return differential_drag_acceleration(rho, v, cd, sf, mf, sl, ml)


def test_differential_drag_sign_and_size():
    v = circular_speed(400e3)
    rho = 3.725e-12
    # more follower area: follower decelerates relative to the leader
    assert _dd(rho, v, 2.2, 0.06, 3.0, 0.035, 3.0) < 0
    assert _dd(rho, v, 2.2, 0.01, 3.0, 0.035, 3.0) > 0
    assert _dd(rho, v, 2.2, 0.035, 3.0, 0.035, 3.0) == 0
    full = _dd(rho, v, 2.2, 0.060833, 3.0, 0.01, 3.0)
    assert full == pytest.approx(-0.5 * rho * v * v * 2.2 * 0.050833 / 3.0, rel=1e-14)
    assert 5e-7 < -full < 5e-6  # a few 1e-6 m/s^2: the control authority at 400 km


def test_decay_rate_against_energy():
    rho, cd, s, m = 3.725e-12, 2.2, 0.035, 3.0
    a = R_EARTH + 400e3
    v = math.sqrt(MU_EARTH / a)
    de_dt = -0.5 * rho * cd * s * v**3  # drag power F . v [W] on mass m
    want = 2 * a * a / (MU_EARTH * m) * de_dt
    assert decay_rate(rho, 400e3, cd, s, m) == pytest.approx(want, rel=1e-12)


@nb.njit
def _ou_path(noise, dt, tau, sigma):
    xs = np.empty(noise.shape[0])
    x = 0.0
    for i in range(noise.shape[0]):
        x = ou_step(x, dt, tau, sigma, noise[i])
        xs[i] = x
    return xs


def test_ou_statistics():
    xs = _ou_path(np.random.default_rng(1).normal(size=200_000), 60.0, 3600.0, 0.3)
    assert np.std(xs) == pytest.approx(0.3, rel=0.08)
    lag = 60  # one correlation time
    rho = np.corrcoef(xs[:-lag], xs[lag:])[0, 1]
    assert rho == pytest.approx(math.exp(-1.0), abs=0.05)
