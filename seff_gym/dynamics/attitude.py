r"""Rigid-body attitude kinematics and dynamics in the paper's conventions.

Conventions (docs/physics.md, section "Conventions"; the paper's Section 2.3):

* A unit quaternion ``q = [eta, eps1, eps2, eps3]`` (scalar first) is the rotation of the
  body frame {b} relative to the inertial frame {i}.
* $R(q) = I + 2\eta S(\epsilon) + 2 S(\epsilon)^2$ maps body vectors to inertial ones, so
  $v^b = R(q)^\top v^i$ (:func:`body_vector`), with $S(a)\,b = a \times b$ (:func:`skew`).
* Kinematics, paper eq. (``eq:quatkin``)/(``eq:Attitude_kin``):
  $\dot q = T(q)\,\omega$ with
  $T(q) = \frac{1}{2}\left[-\epsilon^\top;\ \eta I + S(\epsilon)\right]$ and $\omega$
  the body rate of {b} relative to {i}, expressed in {b}. Equivalently
  $\dot q = \frac{1}{2} q \otimes [0, \omega]$ and $\dot R = R\,S(\omega)$.
* Dynamics, paper eq. (``eq:attitude_dyn_simplest``): $I\dot\omega - S(I\omega)\,\omega = \tau$,
  i.e. $\dot\omega = I^{-1}\left((I\omega) \times \omega + \tau\right)$ (no disturbance torques).

Quaternion products are Hamilton products, scalar first, consistent with ``R(q)``:
``R(q) v = vec(q (x) [0, v] (x) q*)``.

All kernels that an environment step may call are compiled with
``numba.njit(cache=True, fastmath=False)`` and take/return ``float64`` NumPy arrays;
they do not validate their inputs. They avoid ``@``/``np.dot`` because numba lowers those
to BLAS through SciPy, which is not a dependency. Use :func:`normalize_quaternion` (plain Python) to
validate user-supplied quaternions.

Euler angles (for the paper's Figure 2) use the *extrinsic* x-then-y-then-z convention:
the body is first rotated by ``phi`` about the inertial x axis, then by ``theta`` about the
inertial y axis, then by ``psi`` about the inertial z axis, so
``R = Rz(psi) Ry(theta) Rx(phi)`` (:func:`quat_from_euler_zyx`).
"""

from __future__ import annotations

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "skew",
    "rotation_matrix",
    "kinematics_matrix",
    "attitude_derivative",
    "quaternion_rate",
    "body_rate_derivative",
    "rk4_hold",
    "rotate_to_body",
    "rk4_step",
    "rk4_step_batch",
    "rk4_propagate",
    "quat_multiply",
    "quat_conjugate",
    "quat_from_axis_angle",
    "quat_rotate",
    "quat_from_euler_zyx",
    "body_vector",
    "rotational_energy",
    "angular_momentum_inertial",
    "normalize_quaternion",
    "direction_from_euler_yz",
    "euler_yz_from_direction",
]

_JIT = {"cache": True, "fastmath": False}


@nb.njit(**_JIT)
def _matvec(a: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
    """``a @ x`` for a 3x3 matrix without BLAS (numba's ``@`` needs SciPy)."""
    out = np.empty(3)
    for i in range(3):
        out[i] = a[i, 0] * x[0] + a[i, 1] * x[1] + a[i, 2] * x[2]
    return out


@nb.njit(**_JIT)
def skew(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """Skew-symmetric cross-product matrix ``S(a)`` with ``S(a) b = a x b``.

    Parameters
    ----------
    a : ndarray, shape (3,)
        Vector.

    Returns
    -------
    ndarray, shape (3, 3)
        ``[[0, -a3, a2], [a3, 0, -a1], [-a2, a1, 0]]``.
    """
    s = np.zeros((3, 3))
    s[0, 1] = -a[2]
    s[0, 2] = a[1]
    s[1, 0] = a[2]
    s[1, 2] = -a[0]
    s[2, 0] = -a[1]
    s[2, 1] = a[0]
    return s


@nb.njit(**_JIT)
def rotation_matrix(q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation matrix ``R(q) = I + 2 eta S(eps) + 2 S(eps)^2`` (body to inertial).

    Parameters
    ----------
    q : ndarray, shape (4,)
        Unit quaternion ``[eta, eps1, eps2, eps3]``.

    Returns
    -------
    ndarray, shape (3, 3)
        ``R`` with ``v^i = R v^b``.
    """
    e, x, y, z = q[0], q[1], q[2], q[3]
    r = np.empty((3, 3))
    r[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    r[0, 1] = 2.0 * (x * y - e * z)
    r[0, 2] = 2.0 * (x * z + e * y)
    r[1, 0] = 2.0 * (x * y + e * z)
    r[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    r[1, 2] = 2.0 * (y * z - e * x)
    r[2, 0] = 2.0 * (x * z - e * y)
    r[2, 1] = 2.0 * (y * z + e * x)
    r[2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return r


@nb.njit(**_JIT)
def kinematics_matrix(q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Quaternion kinematics matrix ``T(q) = 1/2 [-eps^T ; eta I + S(eps)]``.

    Parameters
    ----------
    q : ndarray, shape (4,)
        Unit quaternion.

    Returns
    -------
    ndarray, shape (4, 3)
        ``T`` with ``q' = T(q) w`` (paper eq. ``eq:Attitude_kin``).
    """
    e, x, y, z = q[0], q[1], q[2], q[3]
    t = np.empty((4, 3))
    t[0, 0] = -0.5 * x
    t[0, 1] = -0.5 * y
    t[0, 2] = -0.5 * z
    t[1, 0] = 0.5 * e
    t[1, 1] = -0.5 * z
    t[1, 2] = 0.5 * y
    t[2, 0] = 0.5 * z
    t[2, 1] = 0.5 * e
    t[2, 2] = -0.5 * x
    t[3, 0] = -0.5 * y
    t[3, 1] = 0.5 * x
    t[3, 2] = 0.5 * e
    return t


@nb.njit(inline="always", **_JIT)
def quaternion_rate(q0, q1, q2, q3, w0, w1, w2):
    """``q' = T(q) w`` on scalars (paper eq. of the kinematics), without forming ``T``."""
    return (
        -0.5 * (q1 * w0 + q2 * w1 + q3 * w2),
        0.5 * (q0 * w0 - q3 * w1 + q2 * w2),
        0.5 * (q3 * w0 + q0 * w1 - q1 * w2),
        0.5 * (-q2 * w0 + q1 * w1 + q0 * w2),
    )


@nb.njit(inline="always", **_JIT)
def body_rate_derivative(inertia, inertia_inv, w0, w1, w2, tau0, tau1, tau2):
    """``w' = I^-1 ((I w) x w + tau)`` on scalars; ``inertia``, ``inertia_inv`` flat (9,).

    From ``I w' - S(I w) w = tau`` with ``S(a) b = a x b``: ``S(I w) w = (I w) x w``.
    """
    h0 = inertia[0] * w0 + inertia[1] * w1 + inertia[2] * w2
    h1 = inertia[3] * w0 + inertia[4] * w1 + inertia[5] * w2
    h2 = inertia[6] * w0 + inertia[7] * w1 + inertia[8] * w2
    r0 = h1 * w2 - h2 * w1 + tau0
    r1 = h2 * w0 - h0 * w2 + tau1
    r2 = h0 * w1 - h1 * w0 + tau2
    return (
        inertia_inv[0] * r0 + inertia_inv[1] * r1 + inertia_inv[2] * r2,
        inertia_inv[3] * r0 + inertia_inv[4] * r1 + inertia_inv[5] * r2,
        inertia_inv[6] * r0 + inertia_inv[7] * r1 + inertia_inv[8] * r2,
    )


@nb.njit(inline="always", **_JIT)
def _rates(inertia, inertia_inv, q0, q1, q2, q3, w0, w1, w2, tau0, tau1, tau2):
    dq0, dq1, dq2, dq3 = quaternion_rate(q0, q1, q2, q3, w0, w1, w2)
    dw0, dw1, dw2 = body_rate_derivative(inertia, inertia_inv, w0, w1, w2, tau0, tau1, tau2)
    return dq0, dq1, dq2, dq3, dw0, dw1, dw2


@nb.njit(inline="always", **_JIT)
def rk4_hold(inertia, inertia_inv, q0, q1, q2, q3, w0, w1, w2, tau0, tau1, tau2, h, n_steps):
    """``n_steps`` classic RK4 steps of length ``h`` under a held torque, on scalars.

    The integrator of ``[q, w]``: :func:`rk4_step` (and through it the closed-loop
    simulator and the formation's inner loop) and the ideal tier's compiled step call it
    (the flight tier integrates ``[q, w, h]`` with its own RK4 of the same stages,
    :func:`seff_gym.dynamics.flight.flight_rk4`). The quaternion is renormalised after
    every step. ``inertia`` and ``inertia_inv`` are flat row-major (9,) arrays.
    """
    hh = 0.5 * h
    h6 = h / 6.0
    for _ in range(n_steps):
        a0, a1, a2, a3, b0, b1, b2 = _rates(
            inertia, inertia_inv, q0, q1, q2, q3, w0, w1, w2, tau0, tau1, tau2
        )
        c0, c1, c2, c3, d0, d1, d2 = _rates(
            inertia,
            inertia_inv,
            q0 + hh * a0,
            q1 + hh * a1,
            q2 + hh * a2,
            q3 + hh * a3,
            w0 + hh * b0,
            w1 + hh * b1,
            w2 + hh * b2,
            tau0,
            tau1,
            tau2,
        )
        e0, e1, e2, e3, f0, f1, f2 = _rates(
            inertia,
            inertia_inv,
            q0 + hh * c0,
            q1 + hh * c1,
            q2 + hh * c2,
            q3 + hh * c3,
            w0 + hh * d0,
            w1 + hh * d1,
            w2 + hh * d2,
            tau0,
            tau1,
            tau2,
        )
        g0, g1, g2, g3, k0, k1, k2 = _rates(
            inertia,
            inertia_inv,
            q0 + h * e0,
            q1 + h * e1,
            q2 + h * e2,
            q3 + h * e3,
            w0 + h * f0,
            w1 + h * f1,
            w2 + h * f2,
            tau0,
            tau1,
            tau2,
        )
        q0 = q0 + h6 * (a0 + 2.0 * c0 + 2.0 * e0 + g0)
        q1 = q1 + h6 * (a1 + 2.0 * c1 + 2.0 * e1 + g1)
        q2 = q2 + h6 * (a2 + 2.0 * c2 + 2.0 * e2 + g2)
        q3 = q3 + h6 * (a3 + 2.0 * c3 + 2.0 * e3 + g3)
        w0 = w0 + h6 * (b0 + 2.0 * d0 + 2.0 * f0 + k0)
        w1 = w1 + h6 * (b1 + 2.0 * d1 + 2.0 * f1 + k1)
        w2 = w2 + h6 * (b2 + 2.0 * d2 + 2.0 * f2 + k2)
        n = np.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
        q0, q1, q2, q3 = q0 / n, q1 / n, q2 / n, q3 / n
    return q0, q1, q2, q3, w0, w1, w2


@nb.njit(inline="always", **_JIT)
def rotate_to_body(q0, q1, q2, q3, x0, x1, x2):
    """``R(q)^T x`` on scalars (inertial to body)."""
    r00 = 1.0 - 2.0 * (q2 * q2 + q3 * q3)
    r01 = 2.0 * (q1 * q2 - q0 * q3)
    r02 = 2.0 * (q1 * q3 + q0 * q2)
    r10 = 2.0 * (q1 * q2 + q0 * q3)
    r11 = 1.0 - 2.0 * (q1 * q1 + q3 * q3)
    r12 = 2.0 * (q2 * q3 - q0 * q1)
    r20 = 2.0 * (q1 * q3 - q0 * q2)
    r21 = 2.0 * (q2 * q3 + q0 * q1)
    r22 = 1.0 - 2.0 * (q1 * q1 + q2 * q2)
    return (
        r00 * x0 + r10 * x1 + r20 * x2,
        r01 * x0 + r11 * x1 + r21 * x2,
        r02 * x0 + r12 * x1 + r22 * x2,
    )


@nb.njit(**_JIT)
def attitude_derivative(
    q: NDArray[np.float64],
    w: NDArray[np.float64],
    tau: NDArray[np.float64],
    inertia: NDArray[np.float64],
    inertia_inv: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Right-hand side of the attitude equations (array form of :func:`quaternion_rate`
    and :func:`body_rate_derivative`).

    Parameters
    ----------
    q : ndarray, shape (4,)
        Quaternion (body relative to inertial, scalar first).
    w : ndarray, shape (3,)
        Body rate in {b} [rad/s].
    tau : ndarray, shape (3,)
        Control torque in {b} [N m].
    inertia, inertia_inv : ndarray, shape (3, 3)
        Inertia matrix [kg m^2] and its inverse.

    Returns
    -------
    dq : ndarray, shape (4,)
        ``T(q) w``.
    dw : ndarray, shape (3,)
        ``I^-1 (S(I w) w + tau)`` [rad/s^2].
    """
    i9 = np.ascontiguousarray(inertia).reshape(9)
    v9 = np.ascontiguousarray(inertia_inv).reshape(9)
    r = _rates(i9, v9, q[0], q[1], q[2], q[3], w[0], w[1], w[2], tau[0], tau[1], tau[2])
    return np.array([r[0], r[1], r[2], r[3]]), np.array([r[4], r[5], r[6]])


@nb.njit(**_JIT)
def rk4_step(
    q: NDArray[np.float64],
    w: NDArray[np.float64],
    tau: NDArray[np.float64],
    inertia: NDArray[np.float64],
    inertia_inv: NDArray[np.float64],
    h: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """One classic fourth-order Runge-Kutta step with zero-order-hold torque
    (:func:`rk4_hold` with one step).

    The quaternion is renormalised to unit length at the end of the step.

    Parameters
    ----------
    q : ndarray, shape (4,)
        Quaternion at the start of the step.
    w : ndarray, shape (3,)
        Body rate at the start of the step [rad/s].
    tau : ndarray, shape (3,)
        Torque held constant over the step [N m].
    inertia, inertia_inv : ndarray, shape (3, 3)
        Inertia matrix and its inverse.
    h : float
        Step length [s].

    Returns
    -------
    q_new : ndarray, shape (4,)
        Unit quaternion after the step.
    w_new : ndarray, shape (3,)
        Body rate after the step.
    """
    i9 = np.ascontiguousarray(inertia).reshape(9)
    v9 = np.ascontiguousarray(inertia_inv).reshape(9)
    r = rk4_hold(i9, v9, q[0], q[1], q[2], q[3], w[0], w[1], w[2], tau[0], tau[1], tau[2], h, 1)
    return np.array([r[0], r[1], r[2], r[3]]), np.array([r[4], r[5], r[6]])


@nb.njit(cache=True, fastmath=False, parallel=True)
def rk4_step_batch(
    q: NDArray[np.float64],
    w: NDArray[np.float64],
    tau: NDArray[np.float64],
    inertia: NDArray[np.float64],
    inertia_inv: NDArray[np.float64],
    h: float,
    q_out: NDArray[np.float64],
    w_out: NDArray[np.float64],
) -> None:
    """:func:`rk4_step` for ``N`` satellites in parallel (``numba.prange``).

    Parameters
    ----------
    q : ndarray, shape (N, 4)
        Quaternions.
    w : ndarray, shape (N, 3)
        Body rates [rad/s].
    tau : ndarray, shape (N, 3)
        Torques held over the step [N m].
    inertia, inertia_inv : ndarray, shape (3, 3)
        Common inertia matrix and its inverse.
    h : float
        Step length [s].
    q_out : ndarray, shape (N, 4)
        Output quaternions (written in place; may alias ``q``).
    w_out : ndarray, shape (N, 3)
        Output rates (written in place; may alias ``w``).
    """
    for i in nb.prange(q.shape[0]):
        qn, wn = rk4_step(q[i], w[i], tau[i], inertia, inertia_inv, h)
        q_out[i, :] = qn
        w_out[i, :] = wn


@nb.njit(**_JIT)
def rk4_propagate(
    q0: NDArray[np.float64],
    w0: NDArray[np.float64],
    tau: NDArray[np.float64],
    inertia: NDArray[np.float64],
    inertia_inv: NDArray[np.float64],
    h: float,
    n_steps: int,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Propagate ``n_steps`` RK4 steps under a constant torque and record the states.

    Parameters
    ----------
    q0 : ndarray, shape (4,)
        Initial unit quaternion.
    w0 : ndarray, shape (3,)
        Initial body rate [rad/s].
    tau : ndarray, shape (3,)
        Constant body torque [N m].
    inertia, inertia_inv : ndarray, shape (3, 3)
        Inertia matrix and its inverse.
    h : float
        Step length [s].
    n_steps : int
        Number of steps.

    Returns
    -------
    qs : ndarray, shape (n_steps + 1, 4)
        Quaternions at ``t = 0, h, ..., n_steps h``.
    ws : ndarray, shape (n_steps + 1, 3)
        Body rates at the same instants.
    """
    qs = np.empty((n_steps + 1, 4))
    ws = np.empty((n_steps + 1, 3))
    qs[0] = q0
    ws[0] = w0
    q = q0.copy()
    w = w0.copy()
    for k in range(n_steps):
        q, w = rk4_step(q, w, tau, inertia, inertia_inv, h)
        qs[k + 1] = q
        ws[k + 1] = w
    return qs, ws


@nb.njit(**_JIT)
def quat_multiply(p: NDArray[np.float64], q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Hamilton product ``p (x) q`` of scalar-first quaternions.

    Parameters
    ----------
    p, q : ndarray, shape (4,)
        Quaternions.

    Returns
    -------
    ndarray, shape (4,)
        ``[p0 q0 - pv.qv, p0 qv + q0 pv + pv x qv]``; ``R(p (x) q) = R(p) R(q)``.
    """
    r = np.empty(4)
    r[0] = p[0] * q[0] - p[1] * q[1] - p[2] * q[2] - p[3] * q[3]
    r[1] = p[0] * q[1] + p[1] * q[0] + p[2] * q[3] - p[3] * q[2]
    r[2] = p[0] * q[2] - p[1] * q[3] + p[2] * q[0] + p[3] * q[1]
    r[3] = p[0] * q[3] + p[1] * q[2] - p[2] * q[1] + p[3] * q[0]
    return r


@nb.njit(**_JIT)
def quat_conjugate(q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Conjugate ``[eta, -eps]`` (the inverse of a unit quaternion).

    Parameters
    ----------
    q : ndarray, shape (4,)
        Quaternion.

    Returns
    -------
    ndarray, shape (4,)
        Conjugate quaternion.
    """
    r = np.empty(4)
    r[0] = q[0]
    r[1] = -q[1]
    r[2] = -q[2]
    r[3] = -q[3]
    return r


@nb.njit(**_JIT)
def quat_from_axis_angle(axis: NDArray[np.float64], angle: float) -> NDArray[np.float64]:
    """Unit quaternion of a rotation by ``angle`` about ``axis``.

    Parameters
    ----------
    axis : ndarray, shape (3,)
        Rotation axis (need not be unit; must be nonzero).
    angle : float
        Rotation angle [rad], right-handed.

    Returns
    -------
    ndarray, shape (4,)
        ``[cos(angle/2), sin(angle/2) axis/|axis|]``.
    """
    n = np.sqrt(axis[0] ** 2 + axis[1] ** 2 + axis[2] ** 2)
    s = np.sin(0.5 * angle) / n
    r = np.empty(4)
    r[0] = np.cos(0.5 * angle)
    r[1] = s * axis[0]
    r[2] = s * axis[1]
    r[3] = s * axis[2]
    return r


@nb.njit(**_JIT)
def quat_rotate(q: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotate ``v`` by ``q``: ``vec(q (x) [0, v] (x) q*) = R(q) v``.

    Parameters
    ----------
    q : ndarray, shape (4,)
        Unit quaternion.
    v : ndarray, shape (3,)
        Vector (body components).

    Returns
    -------
    ndarray, shape (3,)
        Inertial components ``R(q) v``.
    """
    p = np.empty(4)
    p[0] = 0.0
    p[1:] = v
    r = quat_multiply(quat_multiply(q, p), quat_conjugate(q))
    return r[1:].copy()


@nb.njit(**_JIT)
def quat_from_euler_zyx(phi: float, theta: float, psi: float) -> NDArray[np.float64]:
    """Quaternion from extrinsic x-then-y-then-z Euler angles.

    The body is rotated by ``phi`` about the inertial x axis, then by ``theta`` about the
    inertial y axis, then by ``psi`` about the inertial z axis:
    ``R = Rz(psi) Ry(theta) Rx(phi)`` and ``q = qz (x) qy (x) qx``. (This is the same matrix
    as the intrinsic z-y'-x'' yaw-pitch-roll sequence.) The paper's Figure 2 uses
    ``phi = 0`` with ``theta`` about y and ``psi`` about z.

    Parameters
    ----------
    phi, theta, psi : float
        Angles about x, y and z [rad].

    Returns
    -------
    ndarray, shape (4,)
        Unit quaternion, scalar first.
    """
    cx, sx = np.cos(0.5 * phi), np.sin(0.5 * phi)
    cy, sy = np.cos(0.5 * theta), np.sin(0.5 * theta)
    cz, sz = np.cos(0.5 * psi), np.sin(0.5 * psi)
    r = np.empty(4)
    r[0] = cz * cy * cx + sz * sy * sx
    r[1] = cz * cy * sx - sz * sy * cx
    r[2] = cz * sy * cx + sz * cy * sx
    r[3] = sz * cy * cx - cz * sy * sx
    return r


@nb.njit(**_JIT)
def body_vector(q: NDArray[np.float64], v_inertial: NDArray[np.float64]) -> NDArray[np.float64]:
    """Body components of an inertial vector: ``v^b = R(q)^T v^i``.

    Parameters
    ----------
    q : ndarray, shape (4,)
        Unit quaternion.
    v_inertial : ndarray, shape (3,)
        Inertial components.

    Returns
    -------
    ndarray, shape (3,)
        Body components.
    """
    x = rotate_to_body(q[0], q[1], q[2], q[3], v_inertial[0], v_inertial[1], v_inertial[2])
    return np.array([x[0], x[1], x[2]])


@nb.njit(**_JIT)
def rotational_energy(w: NDArray[np.float64], inertia: NDArray[np.float64]) -> float:
    """Rotational kinetic energy ``1/2 w^T I w`` [J].

    Parameters
    ----------
    w : ndarray, shape (3,)
        Body rate [rad/s].
    inertia : ndarray, shape (3, 3)
        Inertia matrix [kg m^2].

    Returns
    -------
    float
        Kinetic energy.
    """
    e = 0.0
    for i in range(3):
        for j in range(3):
            e += w[i] * inertia[i, j] * w[j]
    return 0.5 * e


@nb.njit(**_JIT)
def angular_momentum_inertial(
    q: NDArray[np.float64], w: NDArray[np.float64], inertia: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Angular momentum in inertial components ``R(q) I w`` [kg m^2/s].

    Constant under zero torque.

    Parameters
    ----------
    q : ndarray, shape (4,)
        Unit quaternion.
    w : ndarray, shape (3,)
        Body rate [rad/s].
    inertia : ndarray, shape (3, 3)
        Inertia matrix.

    Returns
    -------
    ndarray, shape (3,)
        Inertial angular momentum.
    """
    h = _matvec(inertia, w)
    return _matvec(rotation_matrix(q), h)


def normalize_quaternion(q: ArrayLike, name: str = "q") -> NDArray[np.float64]:
    """Validate and normalise a quaternion (plain Python, for user input).

    Parameters
    ----------
    q : array_like, shape (4,)
        Quaternion ``[eta, eps1, eps2, eps3]``.
    name : str, optional
        Field name used in error messages.

    Returns
    -------
    ndarray, shape (4,)
        ``q / |q|`` as a new ``float64`` array.

    Raises
    ------
    ValueError
        If ``q`` does not have 4 components, contains NaN/inf, or has zero norm.
    """
    arr = np.asarray(q, dtype=np.float64)
    if arr.shape != (4,):
        raise ValueError(f"{name} must have shape (4,), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    n = float(np.linalg.norm(arr))
    if n < 1e-12:
        raise ValueError(f"{name} must have nonzero norm, got {arr.tolist()}")
    return arr / n


def direction_from_euler_yz(theta: ArrayLike, psi: ArrayLike) -> NDArray[np.float64]:
    """Body components of the flow direction ``v^i = e_x`` for Figure-2 angles.

    With ``q = quat_from_euler_zyx(0, theta, psi)`` and ``v^i = [1, 0, 0]``,
    ``v^b = R(q)^T v^i = [cos(theta) cos(psi), -sin(psi), sin(theta) cos(psi)]``.

    Parameters
    ----------
    theta, psi : array_like
        Extrinsic rotation angles about y and z [rad] (broadcast together).

    Returns
    -------
    ndarray, shape (..., 3)
        Unit vectors ``v^b``.
    """
    th = np.asarray(theta, dtype=np.float64)
    ps = np.asarray(psi, dtype=np.float64)
    th, ps = np.broadcast_arrays(th, ps)
    return np.stack([np.cos(th) * np.cos(ps), -np.sin(ps), np.sin(th) * np.cos(ps)], axis=-1)


def euler_yz_from_direction(v_b: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Figure-2 angles ``(theta, psi)`` whose attitude sees the flow along ``v_b``.

    Inverse of :func:`direction_from_euler_yz`: ``psi = asin(-v_y)`` in ``[-pi/2, pi/2]`` and
    ``theta = atan2(v_z, v_x)`` in ``(-pi, pi]``. Because ``S_eff`` depends only on ``v^b``,
    this places any trajectory ``v^b(t)`` on the ``S_eff(theta, psi)`` map.

    Parameters
    ----------
    v_b : array_like, shape (..., 3)
        Flow direction in body components (need not be unit, must be nonzero).

    Returns
    -------
    theta, psi : ndarray, shape (...)
        Angles about y and z [rad].
    """
    v = np.asarray(v_b, dtype=np.float64)
    v = v / np.linalg.norm(v, axis=-1, keepdims=True)
    psi = np.arcsin(np.clip(-v[..., 1], -1.0, 1.0))
    theta = np.arctan2(v[..., 2], v[..., 0])
    return theta, psi
