"""Tests for :mod:`seff_gym.dynamics.attitude` (docs/physics.md "Conventions", paper eqs.
quatkin/dyn)."""

from __future__ import annotations

import numpy as np
import pytest

from seff_gym.dynamics.attitude import (
    angular_momentum_inertial,
    attitude_derivative,
    body_vector,
    direction_from_euler_yz,
    euler_yz_from_direction,
    kinematics_matrix,
    normalize_quaternion,
    quat_conjugate,
    quat_from_axis_angle,
    quat_from_euler_zyx,
    quat_multiply,
    quat_rotate,
    rk4_propagate,
    rk4_step,
    rk4_step_batch,
    rotation_matrix,
    rotational_energy,
    skew,
)

INERTIA = np.diag([2.479e-2, 0.896e-2, 2.250e-2])
INERTIA_INV = np.linalg.inv(INERTIA)


def _random_quats(rng: np.random.Generator, n: int) -> np.ndarray:
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def _rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def test_skew_is_cross_product() -> None:
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=3), rng.normal(size=3)
    np.testing.assert_allclose(skew(a) @ b, np.cross(a, b), atol=1e-15)
    np.testing.assert_allclose(skew(a), -skew(a).T)


def test_rotation_matrix_orthonormal_and_paper_formula() -> None:
    rng = np.random.default_rng(1)
    for q in _random_quats(rng, 50):
        r = rotation_matrix(q)
        np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-14)
        assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-13)
        s = skew(q[1:])
        np.testing.assert_allclose(r, np.eye(3) + 2 * q[0] * s + 2 * s @ s, atol=1e-14)


def test_rotation_matrix_matches_quaternion_rotation() -> None:
    rng = np.random.default_rng(2)
    for q in _random_quats(rng, 20):
        v = rng.normal(size=3)
        np.testing.assert_allclose(rotation_matrix(q) @ v, quat_rotate(q, v), atol=1e-14)
        np.testing.assert_allclose(body_vector(q, rotation_matrix(q) @ v), v, atol=1e-14)


def test_quat_multiply_composes_rotations_and_conjugate_inverts() -> None:
    rng = np.random.default_rng(3)
    p, q = _random_quats(rng, 2)
    np.testing.assert_allclose(
        rotation_matrix(quat_multiply(p, q)), rotation_matrix(p) @ rotation_matrix(q), atol=1e-14
    )
    np.testing.assert_allclose(quat_multiply(q, quat_conjugate(q)), [1, 0, 0, 0], atol=1e-15)


def test_axis_angle_rotates_right_handed() -> None:
    q = quat_from_axis_angle(np.array([0.0, 0.0, 2.0]), np.pi / 2)
    np.testing.assert_allclose(rotation_matrix(q) @ [1.0, 0, 0], [0, 1.0, 0], atol=1e-15)
    np.testing.assert_allclose(rotation_matrix(q), _rot_z(np.pi / 2), atol=1e-15)


def test_kinematics_matrix_matches_rotation_matrix_rate() -> None:
    """q' = T(q) w must give R' = R S(w) (body-rate kinematics)."""
    rng = np.random.default_rng(4)
    d = 1e-6
    for q in _random_quats(rng, 10):
        w = rng.normal(size=3)
        dq = kinematics_matrix(q) @ w
        np.testing.assert_allclose(
            dq, attitude_derivative(q, w, np.zeros(3), INERTIA, INERTIA_INV)[0], atol=1e-15
        )
        r_dot = (rotation_matrix(q + d * dq) - rotation_matrix(q - d * dq)) / (2 * d)
        np.testing.assert_allclose(r_dot, rotation_matrix(q) @ skew(w), atol=1e-8)
        # T(q) w equals 1/2 q (x) [0, w]
        np.testing.assert_allclose(dq, 0.5 * quat_multiply(q, np.r_[0.0, w]), atol=1e-15)
        assert q @ dq == pytest.approx(0.0, abs=1e-15)


def test_euler_dynamics_rhs() -> None:
    rng = np.random.default_rng(5)
    w, tau = rng.normal(size=3), rng.normal(size=3) * 1e-3
    _, dw = attitude_derivative(np.array([1.0, 0, 0, 0]), w, tau, INERTIA, INERTIA_INV)
    # I w' + w x (I w) = tau
    np.testing.assert_allclose(INERTIA @ dw + np.cross(w, INERTIA @ w), tau, atol=1e-15)


def _torque_free_errors(h: float) -> tuple[float, float]:
    q0 = normalize_quaternion([0.96, 0.14, 0.20, 0.14])
    w0 = np.array([0.8, -1.2, 0.5])  # tumble near the unstable intermediate axis mix
    n = round(40.0 / h)
    qs, ws = rk4_propagate(q0, w0, np.zeros(3), INERTIA, INERTIA_INV, h, n)
    e0 = rotational_energy(w0, INERTIA)
    l0 = angular_momentum_inertial(q0, w0, INERTIA)
    de = max(abs(rotational_energy(w, INERTIA) - e0) for w in ws) / e0
    dl = max(
        np.linalg.norm(angular_momentum_inertial(q, w, INERTIA) - l0)
        for q, w in zip(qs, ws, strict=True)
    ) / np.linalg.norm(l0)
    np.testing.assert_allclose(np.linalg.norm(qs, axis=1), 1.0, atol=1e-14)
    return de, dl


def test_torque_free_conservation_fourth_order() -> None:
    de1, dl1 = _torque_free_errors(0.02)
    de2, dl2 = _torque_free_errors(0.01)
    assert de1 < 1e-6 and dl1 < 1e-6
    # RK4 is fourth order: halving h shrinks the momentum (state) error ~2^4 = 16 times;
    # the energy error of this tumble shrinks slightly faster (observed order ~4.9).
    assert 3.7 < np.log2(dl1 / dl2) < 4.3
    assert 3.7 < np.log2(de1 / de2) < 5.3


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_constant_torque_spin_up_from_rest(axis: int) -> None:
    tau = np.zeros(3)
    tau[axis] = 2e-4
    q0 = np.array([1.0, 0.0, 0.0, 0.0])
    h, n = 0.01, 1000
    qs, ws = rk4_propagate(q0, np.zeros(3), tau, INERTIA, INERTIA_INV, h, n)
    t = h * n
    ik = INERTIA[axis, axis]
    expected_w = np.zeros(3)
    expected_w[axis] = tau[axis] / ik * t
    np.testing.assert_allclose(ws[-1], expected_w, atol=1e-12)
    angle = tau[axis] * t**2 / (2 * ik)
    e = np.zeros(3)
    e[axis] = 1.0
    q_expected = quat_from_axis_angle(e, angle)
    np.testing.assert_allclose(qs[-1], q_expected, atol=1e-9)


def test_batch_step_equals_single_step() -> None:
    rng = np.random.default_rng(6)
    n = 17
    q = _random_quats(rng, n)
    w = rng.normal(size=(n, 3))
    tau = rng.normal(size=(n, 3)) * 1e-3
    q_out, w_out = np.empty_like(q), np.empty_like(w)
    rk4_step_batch(q, w, tau, INERTIA, INERTIA_INV, 0.01, q_out, w_out)
    for i in range(n):
        qi, wi = rk4_step(q[i], w[i], tau[i], INERTIA, INERTIA_INV, 0.01)
        np.testing.assert_array_equal(q_out[i], qi)
        np.testing.assert_array_equal(w_out[i], wi)


def test_euler_extrinsic_xyz_convention() -> None:
    phi, theta, psi = 0.3, -0.7, 1.1
    q = quat_from_euler_zyx(phi, theta, psi)
    assert np.linalg.norm(q) == pytest.approx(1.0)
    np.testing.assert_allclose(
        rotation_matrix(q), _rot_z(psi) @ _rot_y(theta) @ _rot_x(phi), atol=1e-14
    )


def test_figure2_direction_round_trip() -> None:
    rng = np.random.default_rng(7)
    theta = rng.uniform(-np.pi, np.pi, 30)
    psi = rng.uniform(-np.pi / 2 + 1e-3, np.pi / 2 - 1e-3, 30)
    v = direction_from_euler_yz(theta, psi)
    for th, ps, vb in zip(theta, psi, v, strict=True):
        q = quat_from_euler_zyx(0.0, th, ps)
        np.testing.assert_allclose(body_vector(q, np.array([1.0, 0, 0])), vb, atol=1e-14)
    th2, ps2 = euler_yz_from_direction(v)
    np.testing.assert_allclose(th2, theta, atol=1e-12)
    np.testing.assert_allclose(ps2, psi, atol=1e-12)


def test_normalize_quaternion_validation() -> None:
    np.testing.assert_allclose(normalize_quaternion([2.0, 0, 0, 0]), [1, 0, 0, 0])
    for bad in ([0.0, 0, 0, 0], [np.nan, 0, 0, 1], [np.inf, 0, 0, 0]):
        with pytest.raises(ValueError, match="q0"):
            normalize_quaternion(bad, name="q0")
    with pytest.raises(ValueError, match="shape"):
        normalize_quaternion([1.0, 0, 0])
