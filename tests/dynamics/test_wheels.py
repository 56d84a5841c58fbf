"""Reaction wheels against conservation laws and their own limits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seff_gym.dynamics.attitude import kinematics_matrix, rotation_matrix
from seff_gym.dynamics.wheels import (
    ISOTROPIC_PYRAMID_ELEVATION,
    ReactionWheelConfig,
    wheel_command,
    wheel_energy,
    wheel_momentum_body,
    wheel_momentum_rates,
)

INERTIA = np.diag([2.479e-2, 0.896e-2, 2.250e-2])  # the paper's CubeSat [kg m^2]


class Plant:
    """Body + wheels, integrated by an RK4 written here (an oracle independent of the env).

    State ``x = [q (4), w (3), h (N), W]`` with ``W`` the accumulated wheel work
    ``sum (u_i + f_i) Omega_i``.
    """

    def __init__(self, cfg: ReactionWheelConfig, inertia=INERTIA):
        self.cfg = cfg
        self.a = np.ascontiguousarray(cfg.axis_matrix)
        self.i = inertia
        self.i_inv = np.linalg.inv(inertia)
        self.n = cfg.n_wheels
        self.h_dot = np.zeros(self.n)

    def rhs(self, x, u):
        q, w, h = x[:4], x[4:7], x[7 : 7 + self.n]
        c = self.cfg
        tau = np.array(
            wheel_momentum_rates(
                u,
                h,
                w[0],
                w[1],
                w[2],
                self.a,
                c.wheel_inertia,
                c.viscous_friction,
                c.coulomb_friction,
                self.h_dot,
            )
        )
        hb = np.array(wheel_momentum_body(h, self.a))
        dw = self.i_inv @ (np.cross(self.i @ w + hb, w) + tau)
        dq = kinematics_matrix(q) @ w
        omega = h / c.wheel_inertia - self.a.T @ w
        power = float(self.h_dot @ omega)
        return np.concatenate([dq, dw, self.h_dot.copy(), [power]])

    def step(self, x, u, dt):
        k1 = self.rhs(x, u)
        k2 = self.rhs(x + 0.5 * dt * k1, u)
        k3 = self.rhs(x + 0.5 * dt * k2, u)
        k4 = self.rhs(x + dt * k3, u)
        x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        x[:4] /= np.linalg.norm(x[:4])
        return x

    def momentum(self, x):
        hb = np.array(wheel_momentum_body(x[7 : 7 + self.n], self.a))
        return rotation_matrix(x[:4]) @ (self.i @ x[4:7] + hb)

    def energy(self, x):
        w, h = x[4:7], x[7 : 7 + self.n]
        return 0.5 * w @ self.i @ w + wheel_energy(h, self.cfg.wheel_inertia)


def _run(cfg, n_steps, dt, seed=0):
    """Tumble with wheels commanded by a random torque held per step; return plant, x0, x."""
    rng = np.random.default_rng(seed)
    plant = Plant(cfg)
    q0 = rng.normal(size=4)
    h0 = 0.3 * cfg.max_momentum * np.sign(rng.normal(size=cfg.n_wheels))
    x = np.concatenate([q0 / np.linalg.norm(q0), [0.3, -0.2, 0.4], h0, [0.0]])
    x0 = x.copy()
    u = np.zeros(cfg.n_wheels)
    cmd = rng.uniform(-0.5, 0.5, size=(n_steps, 3)) * cfg.max_torque
    for k in range(n_steps):
        wheel_command(
            cmd[k, 0],
            cmd[k, 1],
            cmd[k, 2],
            cfg.command_matrix,
            x[7:-1],
            cfg.max_torque,
            cfg.max_momentum,
            dt,
            u,
        )
        x = plant.step(x, u, dt)
    return plant, x0, x


@pytest.mark.parametrize("cfg", [ReactionWheelConfig(), ReactionWheelConfig.pyramid()])
def test_total_momentum_conserved_and_energy_changes_by_wheel_work(cfg):
    dt, n = 0.01, 10_000
    plant, x0, x = _run(cfg, n, dt)
    h0, h1 = plant.momentum(x0), plant.momentum(x)
    # internal torques only: R(q)(I w + A h) is constant up to RK4's truncation error
    assert np.linalg.norm(h1 - h0) < 1e-10 * np.linalg.norm(h0)
    # kinetic energy changes only by the work the wheel torques (motor + friction) do
    d_energy = plant.energy(x) - plant.energy(x0)
    assert abs(d_energy - x[-1]) < 1e-9 * abs(x[-1])
    assert abs(x[-1]) > 1e-4  # the wheels did real work: the check is not vacuous


def test_momentum_error_is_fourth_order():
    cfg = ReactionWheelConfig(viscous_friction=0.0, coulomb_friction=0.0)
    errs = []
    for dt in (0.1, 0.05):
        plant = Plant(cfg)
        x = np.concatenate([[1.0, 0, 0, 0], [0.6, -0.4, 0.8], [2e-3, -3e-3, 1e-3], [0.0]])
        m0 = plant.momentum(x)
        u = np.array([2e-4, -1e-4, 3e-4])
        for _ in range(int(round(40.0 / dt))):
            x = plant.step(x, u, dt)
        errs.append(np.linalg.norm(plant.momentum(x) - m0))
    assert 12.0 < errs[0] / errs[1] < 22.0  # 2^4 = 16 for a fourth-order method


def test_saturation_holds_and_is_counted():
    cfg = ReactionWheelConfig(viscous_friction=0.0, coulomb_friction=0.0)
    plant = Plant(cfg)
    dt = 0.1
    x = np.concatenate([[1.0, 0, 0, 0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0]])
    u = np.zeros(3)
    sat_counts = []
    for _ in range(200):  # 1 mN m for 20 s would store 20 mN m s: twice the capacity
        _, n_sat = wheel_command(
            -1.0, 1.0, -1.0, cfg.command_matrix, x[7:10], cfg.max_torque, cfg.max_momentum, dt, u
        )
        sat_counts.append(n_sat)
        x = plant.step(x, u, dt)
        assert np.all(np.abs(x[7:10]) <= cfg.max_momentum * (1 + 1e-12))
    np.testing.assert_allclose(x[7:10], [1, -1, 1] * np.array(cfg.max_momentum), rtol=1e-12)
    assert sat_counts[0] == 0 and sat_counts[-1] == 3
    # a wheel at capacity may still decelerate
    n_clip, n_sat = wheel_command(
        1e-4, 0, 0, cfg.command_matrix, x[7:10], cfg.max_torque, cfg.max_momentum, dt, u
    )
    assert (n_clip, n_sat) == (0, 0) and u[0] == pytest.approx(-1e-4)


def test_command_mapping_and_clipping():
    u = np.zeros(4)
    cfg = ReactionWheelConfig.pyramid()
    a = cfg.axis_matrix
    np.testing.assert_allclose(a @ a.T, 4.0 / 3.0 * np.eye(3), atol=1e-12)
    tau = np.array([1e-4, -2e-4, 3e-4])
    n = wheel_command(
        *tau, cfg.command_matrix, np.zeros(4), cfg.max_torque, cfg.max_momentum, 0.1, u
    )
    assert n == (0, 0)
    np.testing.assert_allclose(-a @ u, tau, atol=1e-18)  # the body feels the command
    u3 = np.zeros(3)
    n = wheel_command(
        5e-3, -2e-3, 0.5e-3, ReactionWheelConfig().command_matrix, np.zeros(3), 1e-3, 1e-2, 0.1, u3
    )
    assert n == (2, 0)
    np.testing.assert_allclose(u3, [-1e-3, 1e-3, -0.5e-3])


def test_friction_opposes_relative_speed():
    cfg = ReactionWheelConfig()
    h = np.array([5e-3, -5e-3, 0.0])
    hd = np.zeros(3)
    tau = wheel_momentum_rates(
        np.zeros(3),
        h,
        0.0,
        0.0,
        0.0,
        cfg.axis_matrix,
        cfg.wheel_inertia,
        cfg.viscous_friction,
        cfg.coulomb_friction,
        hd,
    )
    om = h / cfg.wheel_inertia
    expected = -cfg.viscous_friction * om - cfg.coulomb_friction * np.sign(om)
    np.testing.assert_allclose(hd, expected, rtol=1e-14)
    np.testing.assert_allclose(tau, -expected, rtol=1e-14)


def test_defaults_and_pyramid_geometry():
    cfg = ReactionWheelConfig()
    assert cfg.n_wheels == 3 and cfg.top_speed == pytest.approx(10e-3 / 1.5e-5)
    p = ReactionWheelConfig.pyramid()
    assert p.n_wheels == 4
    np.testing.assert_allclose(np.linalg.norm(p.axis_matrix, axis=0), 1.0)
    assert math.degrees(ISOTROPIC_PYRAMID_ELEVATION) == pytest.approx(35.264, abs=1e-3)
    s = cfg.scaled(0.5, 2.0)
    assert s.max_torque == pytest.approx(0.5e-3) and s.max_momentum == pytest.approx(20e-3)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"max_momentum": -1e-3}, "max_momentum"),
        ({"max_torque": 0.0}, "max_torque"),
        ({"wheel_inertia": float("nan")}, "wheel_inertia"),
        ({"viscous_friction": -1.0}, "viscous_friction"),
        ({"coulomb_friction": float("inf")}, "coulomb_friction"),
        ({"axes": np.zeros((3, 0))}, "axes"),
        ({"axes": [[1, 0, 1], [0, 1, 1], [0, 0, 0]]}, "axes"),  # rank 2
        ({"axes": np.eye(2)}, "axes"),
        ({"axes": [[1, 0, float("nan")], [0, 1, 0], [0, 0, 1]]}, "axes"),
        ({"axes": [[1, 0, 0], [0, 1, 0], [0, 0, 0]]}, "axes"),  # a zero axis
    ],
)
def test_bad_input_names_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        ReactionWheelConfig(**kwargs)


def test_unknown_keyword_is_a_type_error():
    with pytest.raises(TypeError):
        ReactionWheelConfig(capacity=1.0)
