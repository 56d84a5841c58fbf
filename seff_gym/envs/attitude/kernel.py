"""Compiled step of the S_eff environments (numba), shared by every shell over the model.

One control period of the ideal tier (:data:`IDEAL`): ``control_substeps`` RK4 steps of
``I w' - S(I w) w = tau``, ``q' = T(q) w`` with the torque held
(:func:`seff_gym.dynamics.attitude.rk4_hold`), then the body directions ``v^b = R(q)^T v^i``
and ``k^b = R(q)^T k^i`` (:func:`seff_gym.dynamics.attitude.rotate_to_body`), the exact
``S_eff`` and face-visibility mode (:func:`seff_gym.engine.area.eval_one`), the Sun error
``e_s = 1 - k_perp . n_perp`` (:func:`seff_gym.engine.sun.sun_error_scalar`), the reference
``S_d, S_d', S_d''`` (:mod:`seff_gym.envs.attitude.references` kernels), the reward and its
terms, the tumble, time-limit and non-finite flags and the scaled, clipped observation.
Nothing here re-implements physics: it composes the physics modules' inline primitives.

The kernels take flat ``float64`` arrays indexed by the named layouts of
:mod:`seff_gym.envs.attitude.layout` (``PARAMS``, ``STATE``, ``OUTPUTS``, ``OBSERVATION``).
:func:`step_rows` steps a batch of satellites (optionally with ``numba.prange``),
resetting the rows flagged for a new episode. A state that becomes NaN or inf (for example
under an absurd torque), or an observed quantity that does, is never propagated: the row's
observation is the terminal observation (zero clipped into the Box, inside
``observation_space``), ``OUTPUTS.non_finite`` is set and the episode terminates.

**Tiers.** A tier is a pair ``observe``, ``step_one`` and the drivers over it
(:func:`observe_reset`, :func:`step_single`, :func:`step_rows`, :func:`step_rows_parallel`),
written once, here, against the ideal pair (:data:`IDEAL`). :func:`make_tier` compiles
copies of the drivers against another pair (:func:`retarget`; the flight tier's,
:data:`seff_gym.envs.attitude.flight_kernel.FLIGHT`), so each tier has its own compiled
entry points, compiled when a model of that tier first steps:
:class:`~seff_gym.envs.attitude.model.Model` picks the tier, and an ideal-tier model never
compiles (nor loads) a flight kernel. (Passing the tier's step to the drivers as an
argument would also compile each tier on demand, but numba 0.68 cannot cache that
specialisation: the argument's type is tied to one process's dispatcher object, so every
new process misses the cache, compiles the drivers again and appends another entry.)
"""

from __future__ import annotations

import importlib
import math
import types
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numba as nb
import numpy as np
from numpy.typing import NDArray

from seff_gym.dynamics.attitude import rk4_hold, rotate_to_body
from seff_gym.dynamics.earth import R_EARTH
from seff_gym.dynamics.sensors import NOISE_SIZE
from seff_gym.engine.area import NEED_AREA, RESULT_MODE, RESULT_SEFF, eval_one
from seff_gym.engine.sun import sun_error_scalar
from seff_gym.envs.attitude.config import (
    AREA_ACC_SCALE,
    AREA_RATE_SCALE,
    AREA_SCALE,
    REFERENCE_DERIVATIVE_BOUND,
    W_SCALE,
    EnvConfig,
)
from seff_gym.envs.attitude.layout import (
    MAX_WHEELS,
    OBSERVATION,
    OUTPUTS,
    PARAMS,
    STATE,
    make_layout,
)
from seff_gym.envs.attitude.references import (
    SmoothStepReference,
    SumOfSinusoidsReference,
    eval_sinusoids,
)
from seff_gym.envs.attitude.references import eval_smooth_steps as _eval_steps

__all__ = [
    "FEATURE_BUFFER",
    "FLIGHT_SCRATCH",
    "FLIGHT_SCRATCH_START",
    "DRIVERS",
    "IDEAL",
    "R_SINUSOIDS",
    "R_STEPS",
    "Tier",
    "apply_action",
    "make_tier",
    "features_finite",
    "mark_non_finite",
    "observation_bounds",
    "observation_index",
    "observe",
    "observe_reset",
    "pack_parameters",
    "pack_reference",
    "reference_values",
    "retarget",
    "scaled_features",
    "state_is_finite",
    "step_one",
    "step_rows",
    "step_rows_parallel",
    "step_single",
    "write_observation",
    "write_reward",
]

P, S, OUT, F = PARAMS, STATE, OUTPUTS, OBSERVATION

FLIGHT_SCRATCH = make_layout(
    "FlightScratch",
    (
        ("noise", NOISE_SIZE + 1),  # one measurement's standard normals (pairs)
        ("motor", MAX_WHEELS),  # held wheel motor torques [N m]
        ("hold", 3),  # held external body torque [N m]
        ("x", 7 + MAX_WHEELS),  # [q, w, h] being integrated
        ("work", 5 * (7 + MAX_WHEELS)),  # RK4 stages
    ),
)
"""Scratch of the flight tier's step, after the features in the per-thread buffer."""

FLIGHT_SCRATCH_START: int = 6 + OBSERVATION.size

FEATURE_BUFFER: int = FLIGHT_SCRATCH_START + FLIGHT_SCRATCH.size
"""Length of the per-thread scratch vector (3 body directions, the raw features and the
flight tier's scratch)."""

# reference kinds of a packed reference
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
    if config.flight is not None:  # eclipse flag, then h / capacity per wheel
        n = 0 if config.flight.wheels is None else config.flight.wheels.n_wheels
        low += [0.0] + [-1.0] * n
        high += [1.0] + [1.0] * n
    return np.array(low), np.array(high)


def observation_index(config: EnvConfig) -> NDArray[np.float64]:
    """The feature (``OBSERVATION`` offset) of each observation entry, in order."""
    idx = list(range(F.S_d))
    if config.include_reference:
        idx += [F.S_d, F.S_d_dot, F.S_d_ddot]
    if config.flight is not None:
        n = 0 if config.flight.wheels is None else config.flight.wheels.n_wheels
        idx += [F.eclipse] + [F.wheel_momentum + i for i in range(n)]
    return np.array(idx, dtype=np.float64)


def _pack_flight(par: NDArray[np.float64], config: EnvConfig) -> None:
    """The flight tier's parameters (:class:`~seff_gym.dynamics.flight.FlightConfig`)."""
    fl = config.flight
    if fl is None:
        return
    par[P.flight] = 1.0
    if fl.wheels is not None:
        wh = fl.wheels
        n = wh.n_wheels
        axes = np.zeros((3, MAX_WHEELS))
        axes[:, :n] = wh.axis_matrix
        cmd = np.zeros((MAX_WHEELS, 3))
        cmd[:n] = wh.command_matrix
        par[P.n_wheels] = n
        par[P.wheel_axes : P.wheel_axes + 3 * MAX_WHEELS] = axes.reshape(-1)
        par[P.wheel_command : P.wheel_command + 3 * MAX_WHEELS] = cmd.reshape(-1)
        par[P.wheel_friction : P.wheel_friction + 3] = (
            wh.wheel_inertia,
            wh.viscous_friction,
            wh.coulomb_friction,
        )
    if fl.orbit is not None:
        orb = fl.orbit
        p, q = orb.plane_basis()
        par[P.orbit_on] = 1.0
        par[P.orbit : P.orbit + 8] = [orb.initial_argument_of_latitude, orb.mean_motion, *p, *q]
        par[P.shadow_ratio] = R_EARTH / orb.radius
        par[P.orbit_speed] = orb.speed
    par[P.gravity_gradient] = float(fl.gravity_gradient)
    par[P.eclipse] = float(fl.eclipse)
    par[P.aero] = float(fl.aerodynamics is not None)
    par[P.srp] = 0.0 if fl.solar_pressure is None else fl.solar_pressure.coefficient
    if fl.sensors is not None:
        par[P.sensors] = 1.0
        par[P.star_sigma : P.star_sigma + 3] = fl.sensors.star_tracker_sigma
        par[P.gyro_arw] = fl.sensors.gyro_arw
        par[P.gyro_rrw] = fl.sensors.gyro_rrw
        par[P.delay] = float(fl.sensors.actuation_delay)


def pack_parameters(
    config: EnvConfig, inertia: NDArray[np.float64], tol: float, s_min: float, s_max: float
) -> NDArray[np.float64]:
    """The kernel's parameter vector for ``config`` (layout :data:`PARAMS`)."""
    par = np.zeros(P.size)
    rew = config.reward_config
    par[P.dt] = config.dt
    par[P.substeps] = config.control_substeps
    par[P.torque_limit] = config.torque_limit
    par[P.inertia : P.inertia + 9] = np.asarray(inertia, dtype=np.float64).reshape(9)
    par[P.inertia_inv : P.inertia_inv + 9] = np.linalg.inv(inertia).reshape(9)
    par[P.velocity : P.velocity + 3] = config.velocity_inertial
    par[P.sun : P.sun + 3] = config.sun_inertial
    par[P.panel_normal : P.panel_normal + 3] = config.panel_normal_body()
    par[P.max_rate] = config.max_rate
    par[P.sigma_e] = rew.sigma_e
    par[P.track_weight] = rew.track_weight
    par[P.sun_weight] = rew.sun_weight
    par[P.effort_weight] = rew.effort_weight
    par[P.max_steps] = config.max_episode_steps
    par[P.obs_dim] = config.obs_dim
    low, high = observation_bounds(config, s_min, s_max)
    par[P.obs_low : P.obs_low + low.size] = low
    par[P.obs_high : P.obs_high + high.size] = high
    par[P.area_tol] = tol
    index = observation_index(config)
    par[P.obs_index : P.obs_index + index.size] = index
    _pack_flight(par, config)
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


# --------------------------------------------------------------------------- pieces
@nb.njit(**_JIT)
def reference_values(ref, t):
    """``(S_d, S_d', S_d'')`` of a packed reference at time ``t``."""
    n = int(ref[1])
    if ref[0] == R_SINUSOIDS:
        offset = ref[2]
        amplitudes = ref[3 : 3 + n]
        omegas = ref[3 + n : 3 + 2 * n]
        phases = ref[3 + 2 * n : 3 + 3 * n]
        return eval_sinusoids(t, offset, amplitudes, omegas, phases)
    rise = ref[2]
    levels = ref[3 : 4 + n]
    times = ref[4 + n : 4 + 2 * n]
    return _eval_steps(t, levels, times, rise)


@nb.njit(inline="always", **_JIT)
def state_is_finite(state):
    for i in range(S.size):
        if not math.isfinite(state[i]):
            return False
    return True


@nb.njit(inline="always", **_JIT)
def mark_non_finite(par, state, obs, out):
    """A row whose state (or any observed quantity) is not finite: nothing more is
    evaluated on it, its observation is the terminal observation (zero clipped into the
    Box, so it stays inside ``observation_space``), ``non_finite`` and ``tumbled`` (which
    terminates the episode) are set."""
    out[OUT.S_eff] = 0.0
    out[OUT.S_d] = 0.0
    out[OUT.S_d_dot] = 0.0
    out[OUT.S_d_ddot] = 0.0
    out[OUT.e_e] = 0.0
    out[OUT.e_s] = 0.0
    out[OUT.sun_projection] = 0.0
    out[OUT.mode] = 0.0
    out[OUT.t] = state[S.t] if math.isfinite(state[S.t]) else 0.0
    out[OUT.non_finite] = 1.0
    out[OUT.tumbled] = 1.0
    out[OUT.truncated] = 1.0 if state[S.step] >= par[P.max_steps] else 0.0
    for i in range(int(par[P.obs_dim])):
        obs[i] = min(max(0.0, par[P.obs_low + i]), par[P.obs_high + i])


@nb.njit(inline="always", **_JIT)
def features_finite(par, feats):
    """Whether every observed feature is finite (checked before it is clipped into the
    Box, which would hide a NaN or an inf)."""
    for i in range(int(par[P.obs_dim])):
        if not math.isfinite(feats[int(par[P.obs_index + i])]):
            return False
    return True


@nb.njit(inline="always", **_JIT)
def scaled_features(feats, q0, q1, q2, q3, w0, w1, w2, e_e, e_s, s_d, s_d_dot, s_d_ddot):
    """The ideal tier's observation features, scaled (layout ``OBSERVATION``; q with the
    canonical sign eta >= 0). Both tiers call it, with true or measured values."""
    sign = 1.0 if q0 >= 0.0 else -1.0
    feats[F.q], feats[F.q + 1], feats[F.q + 2], feats[F.q + 3] = (
        sign * q0,
        sign * q1,
        sign * q2,
        sign * q3,
    )
    feats[F.w], feats[F.w + 1], feats[F.w + 2] = w0 / W_SCALE, w1 / W_SCALE, w2 / W_SCALE
    feats[F.e_e] = e_e / AREA_SCALE
    feats[F.e_s] = e_s
    feats[F.S_d] = s_d / AREA_SCALE
    feats[F.S_d_dot] = s_d_dot / AREA_RATE_SCALE
    feats[F.S_d_ddot] = s_d_ddot / AREA_ACC_SCALE


@nb.njit(**_JIT)
def observe(state, par, ref, fgeo, igeo, fwork, iwork, buf, obs, out):
    """Fill ``obs`` and the state-dependent ``out`` fields for the current state."""
    if not state_is_finite(state):
        mark_non_finite(par, state, obs, out)
        return
    q0, q1, q2, q3 = state[S.q], state[S.q + 1], state[S.q + 2], state[S.q + 3]
    w0, w1, w2 = state[S.w], state[S.w + 1], state[S.w + 2]
    t = state[S.t]
    v0, v1, v2 = rotate_to_body(
        q0, q1, q2, q3, par[P.velocity], par[P.velocity + 1], par[P.velocity + 2]
    )
    k0, k1, k2 = rotate_to_body(q0, q1, q2, q3, par[P.sun], par[P.sun + 1], par[P.sun + 2])
    n0, n1, n2 = par[P.panel_normal], par[P.panel_normal + 1], par[P.panel_normal + 2]
    buf[0], buf[1], buf[2] = v0, v1, v2
    buf[3], buf[4], buf[5] = 0.0, 0.0, 0.0
    eval_one(buf[0:3], buf[3:6], NEED_AREA, fgeo, igeo, par[P.area_tol], fwork, iwork)
    s_eff = fwork[fwork.shape[0] - RESULT_SEFF]
    s_d, s_d_dot, s_d_ddot = reference_values(ref, t)
    e_e = s_d - s_eff
    e_s = sun_error_scalar(v0, v1, v2, k0, k1, k2, n0, n1, n2)
    out[OUT.S_eff] = s_eff
    out[OUT.S_d] = s_d
    out[OUT.S_d_dot] = s_d_dot
    out[OUT.S_d_ddot] = s_d_ddot
    out[OUT.e_e] = e_e
    out[OUT.e_s] = e_s
    out[OUT.sun_projection] = n0 * k0 + n1 * k1 + n2 * k2
    out[OUT.mode] = fwork[fwork.shape[0] - RESULT_MODE]
    out[OUT.t] = t
    out[OUT.non_finite] = 0.0
    out[OUT.tumbled] = 1.0 if math.sqrt(w0 * w0 + w1 * w1 + w2 * w2) > par[P.max_rate] else 0.0
    out[OUT.truncated] = 1.0 if state[S.step] >= par[P.max_steps] else 0.0
    feats = buf[6 : 6 + F.size]
    scaled_features(feats, q0, q1, q2, q3, w0, w1, w2, e_e, e_s, s_d, s_d_dot, s_d_ddot)
    if not features_finite(par, feats):
        mark_non_finite(par, state, obs, out)
        return
    write_observation(par, feats, obs)


@nb.njit(inline="always", **_JIT)
def write_observation(par, feats, obs):
    """``obs[i]`` = feature ``obs_index[i]`` clipped into the Box."""
    for i in range(int(par[P.obs_dim])):
        x = feats[int(par[P.obs_index + i])]
        obs[i] = min(max(x, par[P.obs_low + i]), par[P.obs_high + i])


@nb.njit(inline="always", **_JIT)
def apply_action(par, action, out):
    """Clip the action into [-1, 1]^3, write the torque; returns (clipped count, |a|^2)."""
    n_clipped = 0
    effort = 0.0
    for i in range(3):
        a = action[i]
        if a > 1.0:
            a = 1.0
            n_clipped += 1
        elif a < -1.0:
            a = -1.0
            n_clipped += 1
        out[OUT.torque + i] = a * par[P.torque_limit]
        effort += a * a
    return n_clipped, effort


@nb.njit(inline="always", **_JIT)
def write_reward(par, out, effort):
    """``(1 - w_e)[w_t / (1 + (e_e/sigma_e)^2) + w_s (1 - e_s/2)] + w_e (1 - |a|^2/3)``
    and its three terms (:class:`~seff_gym.envs.attitude.config.RewardConfig`); all zero
    for a non-finite row."""
    if out[OUT.non_finite] > 0.0:
        out[OUT.reward] = 0.0
        out[OUT.reward_track] = 0.0
        out[OUT.reward_sun] = 0.0
        out[OUT.reward_effort] = 0.0
        return
    x = out[OUT.e_e] / par[P.sigma_e]
    track = par[P.track_weight] / (1.0 + x * x)
    sun = par[P.sun_weight] * (1.0 - 0.5 * out[OUT.e_s])
    keep = 1.0 - par[P.effort_weight]
    rest = par[P.effort_weight] * (1.0 - effort / 3.0)
    out[OUT.reward] = keep * (track + sun) + rest
    out[OUT.reward_track] = keep * track
    out[OUT.reward_sun] = keep * sun
    out[OUT.reward_effort] = rest


@nb.njit(**_JIT)
def step_one(state, action, par, ref, fgeo, igeo, fwork, iwork, buf, obs, out):
    """Advance one satellite by one control period with a finite ``action``, observe it
    and compute the reward (all outputs written)."""
    n_clipped, effort = apply_action(par, action, out)
    i9 = par[P.inertia : P.inertia + 9]
    v9 = par[P.inertia_inv : P.inertia_inv + 9]
    q0, q1, q2, q3, w0, w1, w2 = rk4_hold(
        i9,
        v9,
        state[S.q],
        state[S.q + 1],
        state[S.q + 2],
        state[S.q + 3],
        state[S.w],
        state[S.w + 1],
        state[S.w + 2],
        out[OUT.torque],
        out[OUT.torque + 1],
        out[OUT.torque + 2],
        par[P.dt],
        int(par[P.substeps]),
    )
    state[S.q], state[S.q + 1], state[S.q + 2], state[S.q + 3] = q0, q1, q2, q3
    state[S.w], state[S.w + 1], state[S.w + 2] = w0, w1, w2
    state[S.step] += 1.0
    state[S.t] = state[S.step] * int(par[P.substeps]) * par[P.dt]
    observe(state, par, ref, fgeo, igeo, fwork, iwork, buf, obs, out)
    out[OUT.saturated] = n_clipped
    write_reward(par, out, effort)


@nb.njit(**_JIT)
def step_single(state, action, par, ref, fgeo, igeo, fwork, iwork, buf, obs, out, hist):
    """:func:`step_one` for the single environment: False (nothing changed) for a
    non-finite action; ``hist`` (3, K) receives ``[t, S_eff, S_d]`` at column ``step``
    while it fits (the renderer's trace)."""
    for i in range(3):
        if not math.isfinite(action[i]):
            return False
    step_one(state, action, par, ref, fgeo, igeo, fwork, iwork, buf, obs, out)
    k = int(state[S.step])
    if k < hist.shape[1]:
        hist[0, k] = out[OUT.t]
        hist[1, k] = out[OUT.S_eff]
        hist[2, k] = out[OUT.S_d]
    return True


@nb.njit(inline="always", **_JIT)
def observe_reset(state, par, ref, fgeo, igeo, fwork, iwork, buf, obs, out):
    """Observe a row that starts a new episode: no reward, torque or flags."""
    for i in range(OUT.size):
        out[i] = 0.0
    observe(state, par, ref, fgeo, igeo, fwork, iwork, buf, obs, out)
    out[OUT.tumbled] = 0.0
    out[OUT.truncated] = 0.0


@nb.njit(**_JIT)
def _rows(
    lo,
    hi,
    states,
    actions,
    reset_mask,
    step_others,
    par,
    refs,
    fgeo,
    igeo,
    n_fwork,
    n_iwork,
    obs,
    out,
):
    """Rows ``lo:hi`` of :func:`step_rows`, with their own scratch arrays."""
    fwork = np.zeros(n_fwork)
    iwork = np.zeros(n_iwork, np.int64)
    buf = np.zeros(FEATURE_BUFFER)
    for i in range(lo, hi):
        if reset_mask[i]:
            observe_reset(states[i], par, refs[i], fgeo, igeo, fwork, iwork, buf, obs[i], out[i])
        elif step_others:
            step_one(
                states[i], actions[i], par, refs[i], fgeo, igeo, fwork, iwork, buf, obs[i], out[i]
            )


@nb.njit(**_JIT)
def step_rows(
    states,
    actions,
    reset_mask,
    step_others,
    par,
    refs,
    fgeo,
    igeo,
    n_fwork,
    n_iwork,
    obs,
    out,
    n_chunks,
):
    """Step ``N`` satellites on the calling thread.

    Rows with ``reset_mask`` are only observed (the caller has written the new episode's
    start into their state): reward 0, zero torque, no saturation, cleared flags. With
    ``step_others`` False the other rows are left untouched (a partial reset). Actions
    must be finite. ``n_chunks`` is unused (same signature as the parallel kernel).
    """
    _rows(
        0,
        states.shape[0],
        states,
        actions,
        reset_mask,
        step_others,
        par,
        refs,
        fgeo,
        igeo,
        n_fwork,
        n_iwork,
        obs,
        out,
    )


@nb.njit(cache=True, fastmath=False, error_model="numpy", parallel=True)
def step_rows_parallel(
    states,
    actions,
    reset_mask,
    step_others,
    par,
    refs,
    fgeo,
    igeo,
    n_fwork,
    n_iwork,
    obs,
    out,
    n_chunks,
):
    """:func:`step_rows` in parallel over ``n_chunks`` chunks (``numba.prange``)."""
    n = states.shape[0]
    for ch in nb.prange(n_chunks):
        _rows(
            (ch * n) // n_chunks,
            ((ch + 1) * n) // n_chunks,
            states,
            actions,
            reset_mask,
            step_others,
            par,
            refs,
            fgeo,
            igeo,
            n_fwork,
            n_iwork,
            obs,
            out,
        )


# --------------------------------------------------------------------------- tiers
@dataclass(frozen=True)
class Tier:
    """One tier's compiled entry points (numba dispatchers; each compiles, or loads from
    the cache, at its first call). ``home`` (``"module:attribute"``) is where the tier
    lives: a tier pickles (with a model or an environment) as that name."""

    name: str
    home: str
    observe: Any
    step_one: Any
    observe_reset: Any
    step_single: Any
    step_rows: Any
    step_rows_parallel: Any

    def __reduce__(self) -> tuple[Any, tuple[str]]:
        return _load_tier, (self.home,)


def _load_tier(home: str) -> Tier:
    """The tier at ``home`` (``"module:attribute"``)."""
    module, attribute = home.split(":")
    return getattr(importlib.import_module(module), attribute)


def retarget(tier: str, drivers: tuple[Any, ...], callees: Mapping[str, Any]) -> dict[str, Any]:
    """Copies of the jitted ``drivers`` (of one module) compiled against ``callees``.

    Each copy runs its driver's code with the module's globals, except that the names in
    ``callees`` (global name -> jitted function) and the drivers' own names (calls between
    drivers) are bound to ``callees`` and the copies. A copy has its driver's compile
    options and its own cache entry (``<tier>.<name>``), and compiles at its first call;
    returns name -> copy.
    """
    module = drivers[0].py_func.__globals__
    if any(d.py_func.__globals__ is not module for d in drivers):
        raise ValueError("drivers must come from one module")
    namespace = {**module, **callees}
    copies: dict[str, Any] = {}
    for driver in drivers:
        fn = driver.py_func
        copy = types.FunctionType(
            fn.__code__, namespace, fn.__name__, fn.__defaults__, fn.__closure__
        )
        copy.__qualname__ = f"{tier}.{fn.__qualname__}"
        copy.__doc__ = fn.__doc__
        options = {k: v for k, v in driver.targetoptions.items() if k != "nopython"}
        copies[fn.__name__] = namespace[fn.__name__] = nb.njit(cache=True, **options)(copy)
    return copies


DRIVERS: tuple[Any, ...] = (observe_reset, step_single, _rows, step_rows, step_rows_parallel)
"""The drivers over a tier's ``observe`` and ``step_one``, written against the ideal's."""


def make_tier(name: str, home: str, observe: Any, step_one: Any) -> Tier:
    """The tier ``name`` at ``home`` (``"module:attribute"``) whose drivers are
    :data:`DRIVERS` compiled against ``observe`` and ``step_one`` (jitted, with the
    signatures of this module's)."""
    d = retarget(name, DRIVERS, {"observe": observe, "step_one": step_one})
    return Tier(
        name,
        home,
        observe,
        step_one,
        d["observe_reset"],
        d["step_single"],
        d["step_rows"],
        d["step_rows_parallel"],
    )


IDEAL = Tier(
    "ideal",
    f"{__name__}:IDEAL",
    observe,
    step_one,
    observe_reset,
    step_single,
    step_rows,
    step_rows_parallel,
)
"""The ideal tier: this module's kernels."""
