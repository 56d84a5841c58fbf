"""The paper's finite-difference route to G and G' (Section 3.1-3.2).

The paper cannot differentiate S_eff analytically, so it takes the gradient and the
Hessian of S_eff(q) = S_eff(R(q)^T v^i) in the quaternion by finite differences and
maps them with the kinematics matrix T(q) (paper eq. for G and its rate):

    G  = dS/dq T(q)
    G' = (d2S/dq2 T(q) w)^T T(q) + dS/dq T(q')        (T is linear in q, q' = T(q) w)

Scheme: second-order central differences with step ``h`` in each quaternion component
(gradient: 2 evaluations per component; Hessian: the 3-point rule on the diagonal and
the 4-point rule off it), 33 evaluations of S_eff in all, done in one batched call of
the exact engine.  S_eff(q) is extended off the unit sphere by normalising q, which
does not change G or G' (both are derivatives along T(q) w, tangent to the sphere).

Truncation error is O(h^2) in smooth regions; rounding error is O(eps S / h) in G and
O(eps S / h^2) in G'.  Across a kink of S_eff (a face going edge-on, collinear edges)
within distance ~h the Hessian is O(1/h) garbage (docs/physics.md "S_eff and its derivatives");
:mod:`seff_gym.engine.area` gives the exact values and ``tests/dynamics/test_finite_difference.py``
measures the difference.
"""

from __future__ import annotations

import numpy as np

from seff_gym.dynamics.attitude import kinematics_matrix, rotation_matrix
from seff_gym.engine.geometry import Satellite

__all__ = ["DEFAULT_STEP", "fd_area_derivatives", "fd_gradient_hessian"]

#: Default quaternion step of the central differences.
DEFAULT_STEP = 1e-4


def _stencil(h: float) -> np.ndarray:
    """(33, 4) quaternion offsets: 0, +-h e_i, and +-h e_i +-h e_j for i < j."""
    eye = np.eye(4) * h
    rows = [np.zeros(4)]
    for i in range(4):
        rows += [eye[i], -eye[i]]
    for i in range(4):
        for j in range(i + 1, 4):
            for si in (1.0, -1.0):
                for sj in (1.0, -1.0):
                    rows.append(si * eye[i] + sj * eye[j])
    return np.array(rows)


def fd_gradient_hessian(
    sat: Satellite, q, v_inertial, h: float = DEFAULT_STEP
) -> tuple[float, np.ndarray, np.ndarray]:
    """S_eff, dS/dq (4,) and d2S/dq2 (4, 4) by central differences of step ``h``."""
    if not (np.isfinite(h) and h > 0):
        raise ValueError(f"h must be a positive finite step, got {h!r}")
    q = np.asarray(q, dtype=float)
    v_i = np.asarray(v_inertial, dtype=float)
    qs = q + _stencil(h)
    qs /= np.linalg.norm(qs, axis=1, keepdims=True)
    v_b = np.array([rotation_matrix(qk).T @ v_i for qk in qs])
    s = sat.effective_area(v_b)
    s0 = s[0]
    grad = (s[1:9:2] - s[2:9:2]) / (2 * h)
    hess = np.empty((4, 4))
    hess[np.arange(4), np.arange(4)] = (s[1:9:2] - 2 * s0 + s[2:9:2]) / h**2
    k = 9
    for i in range(4):
        for j in range(i + 1, 4):
            pp, pm, mp, mm = s[k : k + 4]
            hess[i, j] = hess[j, i] = (pp - pm - mp + mm) / (4 * h**2)
            k += 4
    return float(s0), grad, hess


def fd_area_derivatives(
    sat: Satellite, q, w, v_inertial, h: float = DEFAULT_STEP
) -> tuple[float, np.ndarray, np.ndarray]:
    """(S, G, G') by the paper's route: finite-difference gradient and Hessian in q.

    Same return convention as :func:`seff_gym.engine.area.area_derivatives` for
    v^b = R(q)^T v^i.
    """
    q = np.asarray(q, dtype=float)
    w = np.asarray(w, dtype=float)
    s, grad, hess = fd_gradient_hessian(sat, q, v_inertial, h)
    t = kinematics_matrix(q)
    q_dot = t @ w
    g = grad @ t
    g_dot = (hess @ q_dot) @ t + grad @ kinematics_matrix(q_dot)
    return s, g, g_dot
