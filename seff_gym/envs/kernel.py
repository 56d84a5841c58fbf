"""Compiled physics of one environment step (numba), shared by the single and vector envs.

One call of :func:`step_kernel` does the whole step of SPEC.md's model: ``n`` RK4 steps of
``I w' - S(I w) w = tau``, ``q' = T(q) w`` with the torque held (zero-order hold) and the
quaternion renormalised after every step, then the body directions
``v^b = R(q)^T v^i``, ``k^b = R(q)^T k^i``, the exact ``S_eff`` and face-visibility mode
(:func:`seff_gym.area._eval_one`), the Sun error ``e_s = 1 - k_perp . n_perp``
(:mod:`seff_gym.sun`), the reference ``S_d, S_d', S_d''`` (:mod:`seff_gym.references`
kernels), the reward, the tumble and time-limit flags and the scaled observation.
:func:`step_batch` does the same for ``N`` environments in parallel (``numba.prange``),
resetting the ones flagged for autoreset.

The kernels take flat ``float64`` arrays to keep numba's dispatch cheap; the ``P_*``,
``S_*`` and ``O_*`` constants index them. :func:`pack_parameters` builds the parameter
vector from an :class:`~seff_gym.envs.config.EnvConfig` and :func:`pack_reference` a
reference. The RK4 here works on scalars (no temporary arrays) and is checked against
:func:`seff_gym.attitude.rk4_step` in the tests.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from numpy.typing import NDArray

from ..area import _eval_one
from ..references import SmoothStepReference, SumOfSinusoidsReference, eval_sinusoids
from ..references import eval_smooth_steps as _eval_steps
from .config import (
    AREA_ACC_SCALE,
    AREA_RATE_SCALE,
    AREA_SCALE,
    REFERENCE_DERIVATIVE_BOUND,
    W_SCALE,
    EnvConfig,
)

__all__ = [
    "STATE_SIZE",
    "OUT_SIZE",
    "pack_parameters",
    "pack_reference",
    "observation_bounds",
    "step_kernel",
    "observe_kernel",
    "step_batch",
    "step_batch_serial",
]

# parameter vector
P_DT, P_NSUB, P_TLIM = 0, 1, 2
P_I, P_IINV = 3, 12  # 3x3 row-major each
P_V, P_K, P_N = 21, 24, 27  # v^i, k^i, n^b (unit)
P_MAXRATE, P_SIGMA, P_WT, P_WS, P_WE = 30, 31, 32, 33, 34
P_MAXSTEPS, P_NOBS = 35, 36
P_LOW, P_HIGH = 37, 49  # 12 each
P_TOL = 61
P_SIZE = 62

# state vector: q (4), w (3), t, step count
S_Q, S_W, S_T, S_K = 0, 4, 7, 8
STATE_SIZE = 9

# outputs
O_REWARD, O_SEFF, O_SD, O_EE, O_ES, O_SUNPROJ = 0, 1, 2, 3, 4, 5
O_TAU = 6  # 3
O_MODE, O_SAT, O_TUMBLED, O_TRUNC, O_T, O_SDD, O_SDDD = 9, 10, 11, 12, 13, 14, 15
OUT_SIZE = 16

# reference kinds
R_SINUSOIDS, R_STEPS = 0.0, 1.0

_JIT = {"cache": True, "fastmath": False, "error_model": "numpy"}


# --------------------------------------------------------------------------- packing
def observation_bounds(
    config: EnvConfig, s_min: float, s_max: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Finite (low, high) of the observation Box (float64; cast to float32 for the Box).

    q: [0, 1] x [-1, 1]^3; w / W_SCALE: +-max_rate / W_SCALE; e_e: +-1.05 (S_max - S_min);
    e_s: [0, 2]; S_d: [0.95 S_min, 1.05 S_max]; S_d', S_d'': +-REFERENCE_DERIVATIVE_BOUND.
    The kernel clips every feature into these bounds.
    """
    wb = config.max_rate / W_SCALE
    eb = 1.05 * (s_max - s_min) / AREA_SCALE
    r = REFERENCE_DERIVATIVE_BOUND
    low = [0.0, -1.0, -1.0, -1.0, -wb, -wb, -wb, -eb, 0.0]
    high = [1.0, 1.0, 1.0, 1.0, wb, wb, wb, eb, 2.0]
    if config.include_reference:
        low += [0.95 * s_min / AREA_SCALE, -r, -r]
        high += [1.05 * s_max / AREA_SCALE, r, r]
    return np.array(low), np.array(high)


def pack_parameters(
    config: EnvConfig, inertia: NDArray[np.float64], tol: float, s_min: float, s_max: float
) -> NDArray[np.float64]:
    """The kernel's parameter vector for ``config`` (see the ``P_*`` indices)."""
    par = np.zeros(P_SIZE)
    rew = config.reward_config
    par[P_DT] = config.dt
    par[P_NSUB] = config.control_substeps
    par[P_TLIM] = config.torque_limit
    par[P_I : P_I + 9] = np.asarray(inertia, dtype=np.float64).reshape(9)
    par[P_IINV : P_IINV + 9] = np.linalg.inv(inertia).reshape(9)
    par[P_V : P_V + 3] = config.velocity_inertial
    par[P_K : P_K + 3] = config.sun_inertial
    par[P_N : P_N + 3] = config.panel_normal_body()
    par[P_MAXRATE] = config.max_rate
    par[P_SIGMA] = rew.sigma_e
    par[P_WT] = rew.track_weight
    par[P_WS] = rew.sun_weight
    par[P_WE] = rew.effort_weight
    par[P_MAXSTEPS] = config.max_episode_steps
    par[P_NOBS] = config.obs_dim
    low, high = observation_bounds(config, s_min, s_max)
    par[P_LOW : P_LOW + low.size] = low
    par[P_HIGH : P_HIGH + high.size] = high
    par[P_TOL] = tol
    return par


def pack_reference(ref: SumOfSinusoidsReference | SmoothStepReference) -> NDArray[np.float64]:
    """Flat array the kernels evaluate: ``[0, K, offset, a(K), omega(K), phi(K)]`` for
    sinusoid-based references, ``[1, M, rise, levels(M+1), times(M)]`` for smoothed steps."""
    if isinstance(ref, SumOfSinusoidsReference):
        off, amp, om, ph = ref.coefficients()
        return np.concatenate([[R_SINUSOIDS, amp.size, off], amp, om, ph]).astype(np.float64)
    if isinstance(ref, SmoothStepReference):
        lv, tm = np.asarray(ref.levels, float), np.asarray(ref.times, float)
        return np.concatenate([[R_STEPS, tm.size, ref.rise_time], lv, tm]).astype(np.float64)
    raise ValueError(f"reference of type {type(ref).__name__} cannot be compiled")


# --------------------------------------------------------------------------- kernels
@nb.njit(inline="always", **_JIT)
def _deriv(par, q0, q1, q2, q3, w0, w1, w2, t0, t1, t2):
    """(q', w') = (T(q) w, I^-1 ((I w) x w + tau)) on scalars."""
    dq0 = -0.5 * (q1 * w0 + q2 * w1 + q3 * w2)
    dq1 = 0.5 * (q0 * w0 - q3 * w1 + q2 * w2)
    dq2 = 0.5 * (q3 * w0 + q0 * w1 - q1 * w2)
    dq3 = 0.5 * (-q2 * w0 + q1 * w1 + q0 * w2)
    h0 = par[P_I + 0] * w0 + par[P_I + 1] * w1 + par[P_I + 2] * w2
    h1 = par[P_I + 3] * w0 + par[P_I + 4] * w1 + par[P_I + 5] * w2
    h2 = par[P_I + 6] * w0 + par[P_I + 7] * w1 + par[P_I + 8] * w2
    r0 = h1 * w2 - h2 * w1 + t0
    r1 = h2 * w0 - h0 * w2 + t1
    r2 = h0 * w1 - h1 * w0 + t2
    dw0 = par[P_IINV + 0] * r0 + par[P_IINV + 1] * r1 + par[P_IINV + 2] * r2
    dw1 = par[P_IINV + 3] * r0 + par[P_IINV + 4] * r1 + par[P_IINV + 5] * r2
    dw2 = par[P_IINV + 6] * r0 + par[P_IINV + 7] * r1 + par[P_IINV + 8] * r2
    return dq0, dq1, dq2, dq3, dw0, dw1, dw2


@nb.njit(**_JIT)
def _integrate(state, par, t0, t1, t2, n_sub, h):
    """``n_sub`` RK4 steps of length ``h`` under constant torque; renormalise q each step."""
    q0, q1, q2, q3 = state[0], state[1], state[2], state[3]
    w0, w1, w2 = state[4], state[5], state[6]
    hh = 0.5 * h
    h6 = h / 6.0
    for _ in range(n_sub):
        a0, a1, a2, a3, b0, b1, b2 = _deriv(par, q0, q1, q2, q3, w0, w1, w2, t0, t1, t2)
        c0, c1, c2, c3, d0, d1, d2 = _deriv(
            par, q0 + hh * a0, q1 + hh * a1, q2 + hh * a2, q3 + hh * a3,
            w0 + hh * b0, w1 + hh * b1, w2 + hh * b2, t0, t1, t2,
        )  # fmt: skip
        e0, e1, e2, e3, f0, f1, f2 = _deriv(
            par, q0 + hh * c0, q1 + hh * c1, q2 + hh * c2, q3 + hh * c3,
            w0 + hh * d0, w1 + hh * d1, w2 + hh * d2, t0, t1, t2,
        )  # fmt: skip
        g0, g1, g2, g3, k0, k1, k2 = _deriv(
            par, q0 + h * e0, q1 + h * e1, q2 + h * e2, q3 + h * e3,
            w0 + h * f0, w1 + h * f1, w2 + h * f2, t0, t1, t2,
        )  # fmt: skip
        q0 = q0 + h6 * (a0 + 2.0 * c0 + 2.0 * e0 + g0)
        q1 = q1 + h6 * (a1 + 2.0 * c1 + 2.0 * e1 + g1)
        q2 = q2 + h6 * (a2 + 2.0 * c2 + 2.0 * e2 + g2)
        q3 = q3 + h6 * (a3 + 2.0 * c3 + 2.0 * e3 + g3)
        w0 = w0 + h6 * (b0 + 2.0 * d0 + 2.0 * f0 + k0)
        w1 = w1 + h6 * (b1 + 2.0 * d1 + 2.0 * f1 + k1)
        w2 = w2 + h6 * (b2 + 2.0 * d2 + 2.0 * f2 + k2)
        n = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
        q0, q1, q2, q3 = q0 / n, q1 / n, q2 / n, q3 / n
    state[0], state[1], state[2], state[3] = q0, q1, q2, q3
    state[4], state[5], state[6] = w0, w1, w2


@nb.njit(inline="always", **_JIT)
def _body(q0, q1, q2, q3, x0, x1, x2):
    """``R(q)^T x`` (inertial to body)."""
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


@nb.njit(inline="always", **_JIT)
def _sun_error(v0, v1, v2, k0, k1, k2, n0, n1, n2):
    """``e_s = 1 - k_perp . n_perp`` (1 when undefined), as :func:`seff_gym.sun.sun_error`."""
    vn = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    v0, v1, v2 = v0 / vn, v1 / vn, v2 / vn
    kn = math.sqrt(k0 * k0 + k1 * k1 + k2 * k2)
    k0, k1, k2 = k0 / kn, k1 / kn, k2 / kn
    nn = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    n0, n1, n2 = n0 / nn, n1 / nn, n2 / nn
    kv = k0 * v0 + k1 * v1 + k2 * v2
    a0, a1, a2 = k0 - kv * v0, k1 - kv * v1, k2 - kv * v2
    nv = n0 * v0 + n1 * v1 + n2 * v2
    b0, b1, b2 = n0 - nv * v0, n1 - nv * v1, n2 - nv * v2
    na = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
    nb_ = math.sqrt(b0 * b0 + b1 * b1 + b2 * b2)
    if na < 1e-9 or nb_ < 1e-9:  # seff_gym.sun.DEGENERATE_TOL
        return 1.0
    return 1.0 - (a0 * b0 + a1 * b1 + a2 * b2) / (na * nb_)


@nb.njit(**_JIT)
def _reference(ref, t):
    """``(S_d, S_d', S_d'')`` of a packed reference at time ``t``."""
    n = int(ref[1])
    if ref[0] == R_SINUSOIDS:
        return eval_sinusoids(t, ref[2], ref[3 : 3 + n], ref[3 + n : 3 + 2 * n],
                              ref[3 + 2 * n : 3 + 3 * n])  # fmt: skip
    return _eval_steps(t, ref[3 : 4 + n], ref[4 + n : 4 + 2 * n], ref[2])


@nb.njit(**_JIT)
def observe_kernel(state, par, ref, fgeo, igeo, fwork, iwork, buf, obs, out):
    """Fill ``obs`` and ``out`` (all but reward/torque/saturation) for the current state."""
    q0, q1, q2, q3 = state[0], state[1], state[2], state[3]
    t = state[S_T]
    v0, v1, v2 = _body(q0, q1, q2, q3, par[P_V], par[P_V + 1], par[P_V + 2])
    k0, k1, k2 = _body(q0, q1, q2, q3, par[P_K], par[P_K + 1], par[P_K + 2])
    n0, n1, n2 = par[P_N], par[P_N + 1], par[P_N + 2]
    buf[0], buf[1], buf[2] = v0, v1, v2
    buf[3], buf[4], buf[5] = 0.0, 0.0, 0.0
    _eval_one(buf[0:3], buf[3:6], 0, fgeo, igeo, par[P_TOL], fwork, iwork)
    m = fwork.shape[0] - 8
    s_eff = fwork[m]
    mode = fwork[m + 7]
    e_s = _sun_error(v0, v1, v2, k0, k1, k2, n0, n1, n2)
    s_d, s_dd, s_ddd = _reference(ref, t)
    e_e = s_d - s_eff
    w0, w1, w2 = state[4], state[5], state[6]
    out[O_SEFF] = s_eff
    out[O_SD] = s_d
    out[O_SDD] = s_dd
    out[O_SDDD] = s_ddd
    out[O_EE] = e_e
    out[O_ES] = e_s
    out[O_SUNPROJ] = n0 * k0 + n1 * k1 + n2 * k2
    out[O_MODE] = mode
    out[O_T] = t
    out[O_TUMBLED] = 1.0 if math.sqrt(w0 * w0 + w1 * w1 + w2 * w2) > par[P_MAXRATE] else 0.0
    out[O_TRUNC] = 1.0 if state[S_K] >= par[P_MAXSTEPS] else 0.0
    sg = 1.0 if q0 >= 0.0 else -1.0  # canonical sign: eta >= 0
    feats = buf[6:18]
    feats[0], feats[1], feats[2], feats[3] = sg * q0, sg * q1, sg * q2, sg * q3
    feats[4], feats[5], feats[6] = w0 / W_SCALE, w1 / W_SCALE, w2 / W_SCALE
    feats[7] = e_e / AREA_SCALE
    feats[8] = e_s
    feats[9] = s_d / AREA_SCALE
    feats[10] = s_dd / AREA_RATE_SCALE
    feats[11] = s_ddd / AREA_ACC_SCALE
    for i in range(int(par[P_NOBS])):
        x = min(max(feats[i], par[P_LOW + i]), par[P_HIGH + i])
        obs[i] = x


@nb.njit(**_JIT)
def _step_one(state, action, par, ref, fgeo, igeo, fwork, iwork, buf, obs, out):
    """Advance one control period with ``action`` (assumed finite) and observe."""
    n_sat = 0
    eff = 0.0
    tl = par[P_TLIM]
    for i in range(3):
        a = action[i]
        if a > 1.0:
            a = 1.0
            n_sat += 1
        elif a < -1.0:
            a = -1.0
            n_sat += 1
        out[O_TAU + i] = a * tl
        eff += a * a
    n_sub = int(par[P_NSUB])
    dt = par[P_DT]
    _integrate(state, par, out[O_TAU], out[O_TAU + 1], out[O_TAU + 2], n_sub, dt)
    state[S_K] += 1.0
    state[S_T] = state[S_K] * n_sub * dt
    observe_kernel(state, par, ref, fgeo, igeo, fwork, iwork, buf, obs, out)
    x = out[O_EE] / par[P_SIGMA]
    task = par[P_WT] / (1.0 + x * x) + par[P_WS] * (1.0 - 0.5 * out[O_ES])
    out[O_REWARD] = (1.0 - par[P_WE]) * task + par[P_WE] * (1.0 - eff / 3.0)
    out[O_SAT] = n_sat


@nb.njit(**_JIT)
def step_kernel(state, action, par, ref, fgeo, igeo, fwork, iwork, buf, obs, out, hist):
    """One step of the single environment; False (nothing changed) for a non-finite action.

    ``hist`` (3, K) receives ``[t, S_eff, S_d]`` at column ``step`` while it fits.
    """
    for i in range(3):
        if not math.isfinite(action[i]):
            return False
    _step_one(state, action, par, ref, fgeo, igeo, fwork, iwork, buf, obs, out)
    k = int(state[S_K])
    if k < hist.shape[1]:
        hist[0, k] = out[O_T]
        hist[1, k] = out[O_SEFF]
        hist[2, k] = out[O_SD]
    return True


@nb.njit(**_JIT)
def _batch_rows(
    lo, hi, states, actions, reset_mask, step_others, par, refs, fgeo, igeo, n_fwork, n_iwork,
    obs, out,
):  # fmt: skip
    """Rows ``lo:hi`` of :func:`step_batch`, with their own S_eff scratch arrays."""
    fwork = np.zeros(n_fwork)
    iwork = np.zeros(n_iwork, np.int64)
    buf = np.zeros(18)
    for i in range(lo, hi):
        if reset_mask[i]:
            observe_kernel(states[i], par, refs[i], fgeo, igeo, fwork, iwork, buf, obs[i],
                           out[i])  # fmt: skip
            out[i, O_REWARD] = 0.0
            out[i, O_TAU] = 0.0
            out[i, O_TAU + 1] = 0.0
            out[i, O_TAU + 2] = 0.0
            out[i, O_SAT] = 0.0
            out[i, O_TUMBLED] = 0.0
            out[i, O_TRUNC] = 0.0
        elif step_others:
            _step_one(states[i], actions[i], par, refs[i], fgeo, igeo, fwork, iwork, buf,
                      obs[i], out[i])  # fmt: skip


@nb.njit(cache=True, fastmath=False, error_model="numpy", parallel=True)
def step_batch(
    states, actions, reset_mask, step_others, par, refs, fgeo, igeo, n_fwork, n_iwork, obs, out,
    n_chunks,
):  # fmt: skip
    """Step ``N`` environments in parallel (``numba.prange`` over ``n_chunks`` chunks).

    Rows with ``reset_mask`` are only observed: they get reward 0, zero torque, no
    saturation and cleared flags (the caller has already set their state to the new
    episode's start). With ``step_others`` False the other rows are left untouched (a
    partial reset). Actions must be finite.
    """
    n = states.shape[0]
    for ch in nb.prange(n_chunks):
        _batch_rows((ch * n) // n_chunks, ((ch + 1) * n) // n_chunks, states, actions,
                    reset_mask, step_others, par, refs, fgeo, igeo, n_fwork, n_iwork, obs,
                    out)  # fmt: skip


@nb.njit(cache=True, fastmath=False, error_model="numpy")
def step_batch_serial(
    states, actions, reset_mask, step_others, par, refs, fgeo, igeo, n_fwork, n_iwork, obs, out,
    n_chunks,
):  # fmt: skip
    """:func:`step_batch` on the calling thread (cheaper for a few environments)."""
    _batch_rows(0, states.shape[0], states, actions, reset_mask, step_others, par, refs, fgeo,
                igeo, n_fwork, n_iwork, obs, out)  # fmt: skip
