"""The flight tier's compiled equations of motion against the ideal integrator and
conservation laws."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seff_gym.dynamics.attitude import quat_multiply, rk4_step, rotation_matrix
from seff_gym.dynamics.flight import flight_rk4
from seff_gym.dynamics.orbit import OrbitConfig
from seff_gym.dynamics.wheels import ReactionWheelConfig, wheel_command, wheel_momentum_body

INERTIA = np.diag([2.479e-2, 0.896e-2, 2.250e-2])


def _pack(cfg, orbit=None):
    orb = orbit or OrbitConfig()
    p, q = orb.plane_basis()
    o = np.array([orb.initial_argument_of_latitude, orb.mean_motion, *p, *q])
    wheel = np.array([cfg.wheel_inertia, cfg.viscous_friction, cfg.coulomb_friction])
    return np.ascontiguousarray(cfg.axis_matrix), wheel, o


def test_reduces_to_the_ideal_rigid_body():
    cfg = ReactionWheelConfig(viscous_friction=0.0, coulomb_friction=0.0)
    axes, wheel, orbit = _pack(cfg)
    q = np.array([0.9, 0.1, -0.3, 0.2])
    q /= np.linalg.norm(q)
    w = np.array([0.2, -0.1, 0.3])
    tau = np.array([1e-4, -2e-4, 5e-5])
    x = np.concatenate([q, w, np.zeros(3)])
    work = np.zeros((5, x.size))
    i9, v9 = INERTIA.reshape(9), np.linalg.inv(INERTIA).reshape(9)
    # a held external torque with no wheels acting is the ideal tier's torque
    flight_rk4(x, np.zeros(3), 0.0, 0.01, 1, i9, v9, axes, wheel, tau, orbit, False, work)
    q1, w1 = rk4_step(q, w, tau, INERTIA, np.linalg.inv(INERTIA), 0.01)
    # the same RK4 stages and kinematics (quaternion_rate): equal to the last bit
    np.testing.assert_array_equal(x[:4], q1)
    np.testing.assert_array_equal(x[4:7], w1)
    np.testing.assert_array_equal(x[7:], 0.0)


@pytest.mark.parametrize("cfg", [ReactionWheelConfig(), ReactionWheelConfig.pyramid()])
def test_wheels_conserve_inertial_momentum_over_1e4_steps(cfg):
    axes, wheel, orbit = _pack(cfg)
    rng = np.random.default_rng(0)
    q = rng.normal(size=4)
    x = np.concatenate([q / np.linalg.norm(q), [0.3, -0.2, 0.4], 4e-3 * np.ones(cfg.n_wheels)])
    i9, v9 = INERTIA.reshape(9), np.linalg.inv(INERTIA).reshape(9)

    def momentum(x):
        hb = np.array(wheel_momentum_body(x[7:], axes))
        return rotation_matrix(x[:4]) @ (INERTIA @ x[4:7] + hb)

    m0 = momentum(x)
    work = np.zeros((5, x.size))
    u = np.zeros(cfg.n_wheels)
    zero = np.zeros(3)
    for k in range(1000):  # 1000 control periods of 10 RK4 steps: 10^4 steps
        c = 0.5 * cfg.max_torque * np.array([math.sin(0.01 * k), math.cos(0.03 * k), 0.3])
        wheel_command(*c, cfg.command_matrix, x[7:], cfg.max_torque, cfg.max_momentum, 0.1, u)
        flight_rk4(x, u, 0.1 * k, 0.01, 10, i9, v9, axes, wheel, zero, orbit, False, work)
    # RK4 truncation only (the body spins up to ~1.4 rad/s; order checked in test_wheels)
    assert np.linalg.norm(momentum(x) - m0) < 1e-8 * np.linalg.norm(m0)
    assert np.max(np.abs(x[7:] - 4e-3)) > 1e-3  # the wheels really exchanged momentum


def test_gravity_gradient_pitch_libration():
    """As in test_orbit, through the compiled integrator: period 2 pi / (n sqrt(3 (Ix-Iz)/Iy))."""
    inertia = np.diag([0.030, 0.035, 0.010])
    orb = OrbitConfig()
    cfg = ReactionWheelConfig(viscous_friction=0.0, coulomb_friction=0.0)
    axes, wheel, orbit = _pack(cfg, orb)
    n = orb.mean_motion
    r0, v0 = orb.directions(0.0)
    lvlh = np.column_stack([v0, -np.cross(r0, v0), -r0])
    eta = 0.5 * math.sqrt(1.0 + np.trace(lvlh))
    q_lvlh = np.array(
        [
            eta,
            (lvlh[2, 1] - lvlh[1, 2]) / (4 * eta),
            (lvlh[0, 2] - lvlh[2, 0]) / (4 * eta),
            (lvlh[1, 0] - lvlh[0, 1]) / (4 * eta),
        ]
    )
    np.testing.assert_allclose(rotation_matrix(q_lvlh), lvlh, atol=1e-12)
    theta0 = 0.01
    q = quat_multiply(q_lvlh, np.array([math.cos(theta0 / 2), 0.0, math.sin(theta0 / 2), 0.0]))
    x = np.concatenate([q, [0.0, -n, 0.0], np.zeros(3)])
    work = np.zeros((5, x.size))
    i9, v9 = inertia.reshape(9), np.linalg.inv(inertia).reshape(9)
    zero = np.zeros(3)
    h, t, pitch = 4.0, 0.0, []
    expected = 2 * math.pi / (n * math.sqrt(3 * (0.030 - 0.010) / 0.035))
    while t < 3.2 * expected:
        r_b = rotation_matrix(x[:4]).T @ orb.directions(t)[0]
        pitch.append((t, math.atan2(r_b[0], -r_b[2])))
        flight_rk4(x, np.zeros(3), t, h, 1, i9, v9, axes, wheel, zero, orbit, True, work)
        t += h
    tp = np.array(pitch)
    s = tp[:, 1]
    idx = np.flatnonzero((s[:-1] > 0) & (s[1:] <= 0))
    tz = tp[idx, 0] + h * s[idx] / (s[idx] - s[idx + 1])
    period = np.mean(np.diff(tz))
    assert period == pytest.approx(expected * (1 + theta0**2 / 4), rel=2e-6)


def test_flight_config_components_and_dependencies():
    from seff_gym.dynamics.flight import FlightConfig

    cfg = FlightConfig()
    assert cfg.wheels == ReactionWheelConfig() and cfg.orbit == OrbitConfig()
    d = FlightConfig(wheels={"max_momentum": 5e-3}, sensors=None)
    assert d.wheels.max_momentum == 5e-3 and d.sensors is None
    for kwargs, field in [
        ({"wheels": {"capacity": 1.0}}, "wheels"),
        ({"wheels": {"max_momentum": -1.0}}, "max_momentum"),
        ({"orbit": None}, "orbit"),  # gravity gradient, eclipse and drag need it
        ({"orbit": None, "gravity_gradient": False, "eclipse": False}, "aerodynamics"),
        ({"sensors": 3}, "sensors"),
        ({"eclipse": 1}, "eclipse"),
    ]:
        with pytest.raises(ValueError, match=field):
            FlightConfig(**kwargs)
    off = FlightConfig(orbit=None, aerodynamics=None, gravity_gradient=False, eclipse=False)
    assert off.orbit is None
