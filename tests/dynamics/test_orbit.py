"""Circular orbit, Earth shadow and gravity gradient against closed-form results."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seff_gym.dynamics.attitude import (
    body_vector,
    kinematics_matrix,
    quat_multiply,
    rotation_matrix,
)
from seff_gym.dynamics.earth import R_EARTH
from seff_gym.dynamics.orbit import (
    OrbitConfig,
    gravity_gradient_torque,
    in_shadow,
    orbit_directions,
)

PAPER_SUN = np.array([0.0, 1.0, 1.0]) / math.sqrt(2.0)


def test_default_orbit_starts_on_the_ideal_flow_direction_and_turns_at_n():
    orb = OrbitConfig()
    r0, v0 = orb.directions(0.0)
    np.testing.assert_allclose(v0, [1.0, 0.0, 0.0], atol=1e-15)
    t = np.linspace(0.0, 0.45 * orb.period, 50)
    r, v = orb.directions(t)
    np.testing.assert_allclose(np.linalg.norm(v, axis=1), 1.0, rtol=1e-14)
    np.testing.assert_allclose(np.einsum("ij,ij->i", r, v), 0.0, atol=1e-15)
    np.testing.assert_allclose(np.cross(r, v), np.broadcast_to(orb.normal, r.shape), atol=1e-14)
    np.testing.assert_allclose(np.arccos(np.clip(v @ v0, -1, 1)), orb.mean_motion * t, atol=1e-7)
    # v' = -n r: the flow direction turns about the orbit normal at the orbital rate
    dt = 1e-3
    dv = (orb.directions(t + dt)[1] - orb.directions(t - dt)[1]) / (2 * dt)
    np.testing.assert_allclose(dv, -orb.mean_motion * r, atol=1e-9)
    # the compiled primitive agrees with the plain one
    p, q = orb.plane_basis()
    k = orbit_directions(t[7], orb.initial_argument_of_latitude, orb.mean_motion, *p, *q)
    np.testing.assert_allclose(k, np.concatenate([r[7], v[7]]), atol=1e-15)
    # Kepler's third law written independently: T^2 = 4 pi^2 r^3 / mu
    assert orb.period == pytest.approx(2 * math.pi * orb.radius / orb.speed, rel=1e-12)


def _shadowed(orb, k, t):
    r = orb.directions(t)[0]
    return bool(in_shadow(r[0], r[1], r[2], k[0], k[1], k[2], R_EARTH / orb.radius))


def _crossing(orb, k, a, b):
    """Bisect the shadow boundary between times a (state sa) and b."""
    sa = _shadowed(orb, k, a)
    for _ in range(60):
        m = 0.5 * (a + b)
        if _shadowed(orb, k, m) == sa:
            a = m
        else:
            b = m
    return 0.5 * (a + b)


@pytest.mark.parametrize(
    ("inc_deg", "raan_deg", "sun"),
    [
        (51.6, 180.0, [1.0, 0.3, -0.2]),
        (97.4, 30.0, [0.2, -1.0, 0.4]),
        (0.0, -90.0, [0.0, 1.0, 1.0]),  # equatorial: beta = 45 deg
        (51.6, 0.0, [0.0, 1.0, 1.0]),
    ],
)
def test_eclipse_entry_and_exit_match_the_geometry(inc_deg, raan_deg, sun):
    orb = OrbitConfig(inclination=math.radians(inc_deg), raan=math.radians(raan_deg))
    k = np.asarray(sun) / np.linalg.norm(sun)
    beta = orb.beta_angle(k)
    assert abs(beta) < math.asin(R_EARTH / orb.radius)  # these orbits see a shadow
    n, u0 = orb.mean_motion, orb.initial_argument_of_latitude
    p, q = orb.plane_basis()
    u_anti = math.atan2(-k @ q, -k @ p)  # the anti-Sun direction's angle in the plane
    u_s = orb.shadow_half_angle(k)
    # closed form: shadowed for |u - u_anti| < u_s, cos u_s = sqrt(1 - (R/r)^2) / cos beta
    assert math.cos(u_s) == pytest.approx(
        math.sqrt(1 - (R_EARTH / orb.radius) ** 2) / math.cos(beta), rel=1e-12
    )
    t_mid = ((u_anti - u0) % (2 * math.pi)) / n
    assert _shadowed(orb, k, t_mid)
    entry = _crossing(orb, k, t_mid - 0.5 * orb.period, t_mid)
    exit_ = _crossing(orb, k, t_mid, t_mid + 0.5 * orb.period)
    assert entry == pytest.approx(t_mid - u_s / n, abs=1e-6)
    assert exit_ == pytest.approx(t_mid + u_s / n, abs=1e-6)


def test_no_eclipse_beyond_the_critical_beta_angle():
    orb = OrbitConfig()
    beta = orb.beta_angle(PAPER_SUN)
    assert abs(beta) > math.asin(R_EARTH / orb.radius)  # the default never sees shadow
    assert orb.shadow_half_angle(PAPER_SUN) == 0.0
    t = np.linspace(0.0, orb.period, 2000)
    assert not any(_shadowed(orb, PAPER_SUN, ti) for ti in t)
    # and in an orbit that does see shadow, the scanned fraction matches u_s / pi
    orb2 = OrbitConfig(raan=0.0)
    frac = np.mean([_shadowed(orb2, PAPER_SUN, ti) for ti in t])
    assert frac == pytest.approx(orb2.shadow_half_angle(PAPER_SUN) / math.pi, abs=2e-3)


def test_gravity_gradient_formula():
    inertia = np.array([[3.0, 0.1, -0.2], [0.1, 2.0, 0.05], [-0.2, 0.05, 1.5]]) * 1e-2
    n = OrbitConfig().mean_motion
    rng = np.random.default_rng(3)
    for _ in range(5):
        r = rng.normal(size=3)
        r /= np.linalg.norm(r)
        tau = gravity_gradient_torque(*r, inertia.reshape(9), n)
        np.testing.assert_allclose(tau, 3 * n**2 * np.cross(r, inertia @ r), rtol=1e-13)
    # no torque along a principal axis
    _, vecs = np.linalg.eigh(inertia)
    assert np.linalg.norm(gravity_gradient_torque(*vecs[:, 0], inertia.reshape(9), n)) < 1e-22


@pytest.mark.parametrize("inertia", [(0.030, 0.035, 0.010), (0.020, 0.026, 0.012)])
def test_pitch_libration_period(inertia):
    """Small pitch oscillation of a nadir-pointed body in the LVLH frame.

    LVLH: x along track (v_hat), z to nadir (-r_hat), y = z x x = -h_hat. The frame turns
    at -n about y. Pitching the body by a small theta about y gives r_hat^b =
    [sin theta, 0, -cos theta], so tau_y = -3 n^2 (Ix - Iz) sin theta cos theta and
    Iy theta'' = -3 n^2 (Ix - Iz) theta for small theta: period
    2 pi / (n sqrt(3 (Ix - Iz) / Iy)).
    The inertias satisfy Iy > Ix > Iz (Lagrange region: roll and yaw stay put too).
    """
    orb = OrbitConfig()
    n = orb.mean_motion
    ix, iy, iz = inertia
    inertia_m = np.diag(inertia)
    i9 = inertia_m.reshape(9)
    i_inv = np.linalg.inv(inertia_m)
    r0, v0 = orb.directions(0.0)
    lvlh = np.column_stack([v0, -np.cross(r0, v0), -r0])  # body->inertial when aligned
    q_lvlh = _quat_from_matrix(lvlh)
    theta0 = 0.01
    q = quat_multiply(q_lvlh, np.array([math.cos(theta0 / 2), 0.0, math.sin(theta0 / 2), 0.0]))
    w = np.array([0.0, -n, 0.0])  # co-rotating with LVLH, theta' = 0

    def rhs(t, q, w):
        r_i = orb.directions(t)[0]
        tau = np.array(gravity_gradient_torque(*body_vector(q, r_i), i9, n))
        dw = i_inv @ (np.cross(inertia_m @ w, w) + tau)
        return kinematics_matrix(q) @ w, dw

    expected = 2 * math.pi / (n * math.sqrt(3 * (ix - iz) / iy))
    h = 4.0
    t, pitch, times = 0.0, [], []
    for _ in range(int(3.2 * expected / h)):
        r_b = body_vector(q, orb.directions(t)[0])
        pitch.append(math.atan2(r_b[0], -r_b[2]))
        times.append(t)
        a = rhs(t, q, w)
        b = rhs(t + h / 2, q + h / 2 * a[0], w + h / 2 * a[1])
        c = rhs(t + h / 2, q + h / 2 * b[0], w + h / 2 * b[1])
        d = rhs(t + h, q + h * c[0], w + h * c[1])
        q = q + h / 6 * (a[0] + 2 * b[0] + 2 * c[0] + d[0])
        w = w + h / 6 * (a[1] + 2 * b[1] + 2 * c[1] + d[1])
        q /= np.linalg.norm(q)
        t += h
    pitch, times = np.array(pitch), np.array(times)
    assert pitch[0] == pytest.approx(theta0, rel=1e-9)
    assert np.max(np.abs(pitch)) < 1.01 * theta0  # a libration, not a tumble
    # downward zero crossings, linearly interpolated
    idx = np.flatnonzero((pitch[:-1] > 0) & (pitch[1:] <= 0))
    tz = times[idx] + h * pitch[idx] / (pitch[idx] - pitch[idx + 1])
    assert len(tz) >= 3
    period = np.mean(np.diff(tz))
    assert period == pytest.approx(expected, rel=1e-4)
    # tau_y ~ sin(2 theta): a pendulum in 2 theta, whose period grows by (2 theta0)^2 / 16
    assert period == pytest.approx(expected * (1 + theta0**2 / 4), rel=2e-6)


def _quat_from_matrix(r):
    """Scalar-first quaternion with rotation_matrix(q) = r (for a proper rotation r)."""
    eta = 0.5 * math.sqrt(max(1.0 + np.trace(r), 0.0))
    if eta > 1e-6:
        eps = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / (4 * eta)
        q = np.concatenate([[eta], eps])
    else:  # not needed by these tests' frames
        raise AssertionError("rotation by pi")
    np.testing.assert_allclose(rotation_matrix(q), r, atol=1e-12)
    return q


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"altitude": 99e3}, "altitude"),
        ({"altitude": float("nan")}, "altitude"),
        ({"inclination": 4.0}, "inclination"),
        ({"raan": float("inf")}, "raan"),
        ({"initial_argument_of_latitude": "x"}, "initial_argument_of_latitude"),
    ],
)
def test_bad_input_names_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        OrbitConfig(**kwargs)
