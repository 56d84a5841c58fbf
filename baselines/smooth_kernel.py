"""The compiled anti-chattering law: the one implementation of ``backstepping-smooth``.

:mod:`baselines.smooth_backstepping` derives the law (the governor, the mollified and
hysteretic gradient, the bounded virtual rate, the Lyapunov argument); this module is
that law as numba kernels, so that one decision is one compiled call rather than a few
hundred numpy operations on 3-vectors (about 0.5 ms in Python against tens of
microseconds here; ``seff-gym bench --only distilled``). :class:`~baselines.
smooth_backstepping.BacksteppingSmooth` packs its gains and model once (:data:`LAW`) and
calls :func:`smooth_terms` for every term of the law or :func:`smooth_actions` for a
batch of observations.

The kernels are written against the polygon engine's
:func:`~seff_gym.engine.area.eval_one`; :func:`kernels_for` compiles the same code
against the entry of another engine (:data:`seff_gym.engine.geometry.ENTRY_KINDS`, with
:func:`seff_gym.envs.attitude.kernel.retarget`, as the environments' tiers do), so the
law runs on the satellite's own engine.

Layouts: :data:`LAW` (the packed gains and model), :data:`TERMS` (one evaluation's
output, the fields of :class:`~baselines.smooth_backstepping.SmoothTerms` in order).
A kernel returns a status (:data:`OK`, :data:`BAD_STATE`, :data:`BAD_DIRECTION`,
:data:`EMPTY_BAND`) that the Python side turns into the ``ValueError``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from baselines.basins import cell_index
from baselines.laws import damped_pinv_kernel, torque_kernel
from seff_gym.dynamics.attitude import body_vector
from seff_gym.engine.area import (
    NEED_GDOT,
    RESULT_G,
    RESULT_GDOT,
    RESULT_SEFF,
    eval_one,
    eval_one_scan,
)
from seff_gym.engine.geometry import ENTRY_KINDS
from seff_gym.engine.mesh_area import mesh_eval_one
from seff_gym.engine.sun import (
    sun_error_and_jacobian,
    sun_error_full_jacobian,
    sun_jacobian_rate,
)
from seff_gym.envs.attitude.config import OBS_SCALES
from seff_gym.envs.attitude.kernel import retarget
from seff_gym.envs.attitude.layout import OBSERVATION, make_layout

__all__ = [
    "BAD_DIRECTION",
    "BAD_STATE",
    "EMPTY_BAND",
    "LAW",
    "OK",
    "TERMS",
    "crease_rotation_kernel",
    "governed_reference_kernel",
    "kernels_for",
]

LAW = make_layout(
    "SmoothLaw",
    (
        ("k_e", 1),  # area-error gain [1/s]
        ("k_s", 1),  # Sun-error gain [1/s] (0: no Sun term)
        ("margin_low", 1),  # governor margins [m^2]
        ("margin_high", 1),
        ("blend", 1),  # width b of the governor's clamps [m^2]
        ("layer", 1),  # boundary-layer half-width delta [rad]
        ("hysteresis", 1),  # pull h towards a crease [rad]
        ("pinv_eps", 1),  # damping of G_delta^+ [m^2/rad]
        ("w_max", 1),  # bound of |xi| [rad/s]
        ("torque_limit", 1),  # torque of a full action [N m]
        ("inertia", 9),  # I, row-major [kg m^2]
        ("k_z", 9),  # K_z, row-major [N m s]
        ("velocity", 3),  # v^i (unit)
        ("sun", 3),  # k^i (unit)
        ("panel_normal", 3),  # n^b (unit)
        ("basin_cells", 1),  # cube-map cells per face edge of the governor's table
    ),
)
"""The packed gains and model of one :class:`~baselines.smooth_backstepping.BacksteppingSmooth`."""

TERMS = make_layout(
    "SmoothTermsLayout",
    (
        ("tau", 3),
        ("xi", 3),
        ("xi_dot", 3),
        ("z1", 3),
        ("s_eff", 1),
        ("e_e", 1),  # e_r = S_r - S_eff
        ("e_e_dot", 1),
        ("g", 3),
        ("g_dot", 3),
        ("e_s", 1),
        ("e_s_dot", 1),
        ("sun_jac", 3),
        ("v1", 1),
        ("v2", 1),
        ("s_r", 1),
        ("s_r_dot", 1),
        ("s_r_ddot", 1),
        ("g_smooth", 3),
        ("c", 1),
        ("rho", 1),
    ),
)
"""One evaluation of the law: the fields of :class:`~baselines.smooth_backstepping.SmoothTerms`."""

OK, BAD_STATE, BAD_DIRECTION, EMPTY_BAND = 0, 1, 2, 3
"""Kernel statuses: done; ``q`` or ``w`` not finite or ``q`` zero; the engine refused a
direction; the governor's band is empty."""

_W_SCALE = OBS_SCALES["w"]
_S_D_SCALE = OBS_SCALES["S_d"]
_S_D_DOT_SCALE = OBS_SCALES["S_d_dot"]
_S_D_DDOT_SCALE = OBS_SCALES["S_d_ddot"]
_JIT = {"cache": True, "error_model": "numpy"}


# ------------------------------------------------------------------ small helpers
@njit(inline="always", **_JIT)
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(inline="always", **_JIT)
def _cross(a, b):
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


@njit(inline="always", **_JIT)
def _matvec(m, x):
    """``m @ x`` for (3, 3) ``m``."""
    out = np.empty(3)
    for i in range(3):
        out[i] = m[i, 0] * x[0] + m[i, 1] * x[1] + m[i, 2] * x[2]
    return out


@njit(inline="always", **_JIT)
def _tmatvec(m, x):
    """``m.T @ x`` for (3, 3) ``m``."""
    out = np.empty(3)
    for i in range(3):
        out[i] = m[0, i] * x[0] + m[1, i] * x[1] + m[2, i] * x[2]
    return out


@njit(inline="always", **_JIT)
def _rotate(axis, angle, x):
    """``R_axis(angle) x``: the rotation by ``angle`` about body axis ``axis``."""
    c, s = math.cos(angle), math.sin(angle)
    i, j = (axis + 1) % 3, (axis + 2) % 3
    out = x.copy()
    out[i] = c * x[i] - s * x[j]
    out[j] = s * x[i] + c * x[j]
    return out


@njit(inline="always", **_JIT)
def _softplus(y):
    return max(y, 0.0) + math.log1p(math.exp(-abs(y)))


@njit(inline="always", **_JIT)
def _sigmoid(y):
    if y >= 0:
        return 1.0 / (1.0 + math.exp(-y))
    e = math.exp(y)
    return e / (1.0 + e)


# ------------------------------------------------------------------ the law's parts
@njit(**_JIT)
def governed_reference_kernel(s_d, s_d_dot, s_d_ddot, low, high, blend):
    """``(S_r, S_r', S_r'')`` of the smooth clamp of ``S_d`` into ``(low, high)``
    (:func:`baselines.smooth_backstepping.governed_reference`; ``high > low``)."""
    y_u = (high - s_d) / blend
    u = high - blend * _softplus(y_u)
    du = _sigmoid(y_u)
    ddu = -du * (1.0 - du) / blend
    y_l = (u - low) / blend
    s_r = low + blend * _softplus(y_l)
    dl = _sigmoid(y_l)
    ddl = dl * (1.0 - dl) / blend
    u_dot = du * s_d_dot
    u_ddot = ddu * s_d_dot * s_d_dot + du * s_d_ddot
    return s_r, dl * u_dot, ddl * u_dot * u_dot + dl * u_ddot


@njit(**_JIT)
def crease_rotation_kernel(v_b, normals, pull, band):
    """Rotation ``R`` (3, 3) taking ``v_b`` to the hysteresis stencil centre ``v_c``
    (:func:`baselines.smooth_backstepping.crease_rotation`)."""
    eye = np.eye(3)
    if pull == 0.0:
        return eye
    d = np.zeros(3)
    for m in range(normals.shape[0]):
        n = normals[m]
        x = _dot(v_b, n)
        ax = abs(x)
        if ax >= 2.0 * band:
            continue
        phi = 1.0 if ax <= band else 0.5 * (1.0 + math.cos(math.pi * (ax - band) / band))
        sgn = 1.0 if x >= 0.0 else -1.0
        for c in range(3):
            d[c] -= pull * phi * sgn * n[c]
    if d[0] == 0.0 and d[1] == 0.0 and d[2] == 0.0:
        return eye
    v_c = v_b + d
    v_c = v_c / math.sqrt(_dot(v_c, v_c))
    axis = _cross(v_b, v_c)
    s = math.sqrt(_dot(axis, axis))
    c = _dot(v_b, v_c)
    if s < 1e-15:
        return eye
    k = axis / s
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return eye + s * kx + (1.0 - c) * (kx @ kx)


@njit(**_JIT)
def mollified_gradient_kernel(v_b, w, delta, fgeo, igeo, tol, fwork, iwork, out):
    """``G_delta`` into ``out[0:3]`` and its exact rate ``G_delta'`` into ``out[3:6]`` at
    flow direction ``v_b`` (:func:`baselines.smooth_backstepping.mollified_gradient`);
    False if the engine refused a direction. The engine is asked for ``G'`` too (which
    is not used), as at the stencil's centre: numba compiles the engine once per value of
    ``need``, so one value keeps the law to one compiled copy of the engine."""
    end = fwork.shape[0]
    for j in range(3):
        s_minus, s_plus, r_minus, r_plus = 0.0, 0.0, 0.0, 0.0
        for side in range(2):
            angle = -delta if side == 0 else delta
            u = _rotate(j, angle, v_b)
            ru = _rotate(j, angle, w)
            if not eval_one(u, ru, NEED_GDOT, fgeo, igeo, tol, fwork, iwork):
                return False
            g = fwork[end - RESULT_G : end - RESULT_G + 3]
            if side == 0:
                s_minus, r_minus = fwork[end - RESULT_SEFF], _dot(g, ru)
            else:
                s_plus, r_plus = fwork[end - RESULT_SEFF], _dot(g, ru)
        out[j] = (s_minus - s_plus) / (2.0 * delta)
        out[3 + j] = (r_minus - r_plus) / (2.0 * delta)
    return True


@njit(inline="always", **_JIT)
def _put(out, at, x):
    for c in range(3):
        out[at + c] = x[c]


@njit(**_JIT)
def smooth_terms(q_raw, w, s_d, s_d_dot, s_d_ddot, law, normals, floor, ceiling, fgeo, igeo,
                 tol, fwork, iwork, out):  # fmt: skip
    """Every term of the smooth law at state ``(q, w)`` and reference ``S_d, S_d',
    S_d''`` (SI) into ``out`` (:data:`TERMS`); a status (:data:`OK`, ...).

    ``law`` is packed as :data:`LAW`, ``normals`` (m, 3) are the face normals of the
    hysteresis, ``floor`` and ``ceiling`` the governor's basin table (one value per cube-map
    cell), the rest the engine entry's arguments. The order of the computation is the
    derivation's (:mod:`baselines.smooth_backstepping`, sections 1-3 and the torque).
    """
    n = math.sqrt(_dot4(q_raw))
    if not (np.all(np.isfinite(q_raw)) and np.all(np.isfinite(w)) and n > 0):
        return BAD_STATE
    q = q_raw / n
    v_b = body_vector(q, law[LAW.velocity : LAW.velocity + 3])
    # 1. the reference governor
    cell = cell_index(v_b[0], v_b[1], v_b[2], int(law[LAW.basin_cells]))
    low = floor[cell] + law[LAW.margin_low]
    high = ceiling[cell] - law[LAW.margin_high]
    if not high > low:
        return EMPTY_BAND
    s_r, s_r_dot, s_r_ddot = governed_reference_kernel(
        s_d, s_d_dot, s_d_ddot, low, high, law[LAW.blend]
    )
    # the true S_eff, G, G'
    if not eval_one(v_b, w, NEED_GDOT, fgeo, igeo, tol, fwork, iwork):
        return BAD_DIRECTION
    end = fwork.shape[0]
    s = fwork[end - RESULT_SEFF]
    g = fwork[end - RESULT_G : end - RESULT_G + 3].copy()
    g_dot = fwork[end - RESULT_GDOT : end - RESULT_GDOT + 3].copy()
    # 2. the mollified gradient at the hysteresis stencil's centre, rotated back
    h, layer = law[LAW.hysteresis], law[LAW.layer]
    rot = crease_rotation_kernel(v_b, normals, h, h + layer)
    mg = np.empty(6)
    if not mollified_gradient_kernel(
        _matvec(rot, v_b), _matvec(rot, w), layer, fgeo, igeo, tol, fwork, iwork, mg
    ):
        return BAD_DIRECTION
    gs = _tmatvec(rot, mg[0:3])
    gs_dot = _tmatvec(rot, mg[3:6])
    # 3. the bounded virtual rate
    k_e = law[LAW.k_e]
    e_r = s_r - s
    e_r_dot = s_r_dot - _dot(g, w)
    a = s_r_dot + k_e * e_r
    a_dot = s_r_ddot + k_e * e_r_dot
    gp, gp_dot, rho = damped_pinv_kernel(gs, gs_dot, law[LAW.pinv_eps])  # G_delta^+, rate
    xi0 = gp * a
    xi0_dot = gp * a_dot + gp_dot * a
    e_s, e_s_dot, sj = 0.0, 0.0, np.zeros(3)
    feedback = g * e_r
    v1 = 0.5 * e_r * e_r
    k_s = law[LAW.k_s]
    if k_s > 0.0:  # the paper's Sun term (Theorem)
        k_b = body_vector(q, law[LAW.sun : LAW.sun + 3])
        n_b = law[LAW.panel_normal : LAW.panel_normal + 3]
        e_s, sj = sun_error_and_jacobian(v_b, k_b, n_b)
        sj_dot = sun_jacobian_rate(v_b, k_b, n_b, w)
        e_s_dot = _dot(sun_error_full_jacobian(v_b, k_b, n_b)[1], w)
        xi0 = xi0 - k_s * e_s * sj
        xi0_dot = xi0_dot - k_s * (e_s_dot * sj + e_s * sj_dot)
        feedback = feedback - (k_s * e_s) * sj
        v1 += 0.5 * k_s * e_s * e_s
    wm4 = law[LAW.w_max] ** 4
    r2 = _dot(xi0, xi0)
    base = 1.0 + r2 * r2 / wm4
    c = base**-0.25
    c_dot = -(base**-1.25) * r2 * _dot(xi0, xi0_dot) / wm4
    xi = c * xi0
    xi_dot = c * xi0_dot + c_dot * xi0
    # the torque: tau = I xi' - S(I w) w - K_z z1 + feedback
    inertia = law[LAW.inertia : LAW.inertia + 9].reshape(3, 3)
    k_z = law[LAW.k_z : LAW.k_z + 9].reshape(3, 3)
    tau, z1, kinetic = torque_kernel(inertia, w, xi, xi_dot, k_z, feedback)
    _put(out, TERMS.tau, tau)
    _put(out, TERMS.xi, xi)
    _put(out, TERMS.xi_dot, xi_dot)
    _put(out, TERMS.z1, z1)
    out[TERMS.s_eff] = s
    out[TERMS.e_e] = e_r
    out[TERMS.e_e_dot] = e_r_dot
    _put(out, TERMS.g, g)
    _put(out, TERMS.g_dot, g_dot)
    out[TERMS.e_s] = e_s
    out[TERMS.e_s_dot] = e_s_dot
    _put(out, TERMS.sun_jac, sj)
    out[TERMS.v1] = v1
    out[TERMS.v2] = v1 + kinetic
    out[TERMS.s_r] = s_r
    out[TERMS.s_r_dot] = s_r_dot
    out[TERMS.s_r_ddot] = s_r_ddot
    _put(out, TERMS.g_smooth, gs)
    out[TERMS.c] = c
    out[TERMS.rho] = rho
    return OK


@njit(inline="always", **_JIT)
def _dot4(q):
    return q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]


@njit(**_JIT)
def smooth_actions(obs, law, normals, floor, ceiling, fgeo, igeo, tol, fwork, iwork, actions):
    """The normalised actions ``clip(tau / torque_limit, -1, 1)`` (a non-finite torque
    component commands 0) of the observations ``obs`` (n, obs_dim), decoded as
    :meth:`baselines.backstepping.BacksteppingTracking.decode` does, into ``actions`` (n, 3,
    float32: rounded once, from the float64 action);
    the first row's status that is not :data:`OK`, else :data:`OK`."""
    terms = np.empty(TERMS.size)
    limit = law[LAW.torque_limit]
    for r in range(obs.shape[0]):
        o = obs[r]
        status = smooth_terms(
            o[OBSERVATION.q : OBSERVATION.q + 4].copy(),
            o[OBSERVATION.w : OBSERVATION.w + 3] * _W_SCALE,
            o[OBSERVATION.S_d] * _S_D_SCALE,
            o[OBSERVATION.S_d_dot] * _S_D_DOT_SCALE,
            o[OBSERVATION.S_d_ddot] * _S_D_DDOT_SCALE,
            law, normals, floor, ceiling, fgeo, igeo, tol, fwork, iwork, terms,
        )  # fmt: skip
        if status != OK:
            return status
        for c in range(3):
            tau = terms[TERMS.tau + c]
            x = tau / limit if np.isfinite(tau) else 0.0
            actions[r, c] = min(max(x, -1.0), 1.0)
    return OK


_DRIVERS = (mollified_gradient_kernel, smooth_terms, smooth_actions)
_ENTRIES = {"scan": eval_one_scan, "mesh": mesh_eval_one}
_COMPILED: dict[str, dict[str, Any]] = {
    "grid": {d.py_func.__name__: d for d in _DRIVERS},
}


def kernels_for(entry_kind: str) -> dict[str, Any]:
    """``{"mollified_gradient_kernel", "smooth_terms", "smooth_actions"}`` compiled
    against the engine entry ``entry_kind`` (:data:`seff_gym.engine.geometry.ENTRY_KINDS`;
    each compiles at its first call)."""
    if entry_kind not in _COMPILED:
        if entry_kind not in _ENTRIES:
            raise ValueError(f"entry_kind must be one of {ENTRY_KINDS}, got {entry_kind!r}")
        _COMPILED[entry_kind] = retarget(
            f"smooth-{entry_kind}", _DRIVERS, {"eval_one": _ENTRIES[entry_kind]}
        )
    return _COMPILED[entry_kind]
