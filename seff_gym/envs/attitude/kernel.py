"""Compiled step of the S_eff environments (numba), shared by every shell over the model.

One control period: ``control_substeps`` RK4 steps of ``I w' - S(I w) w = tau``,
``q' = T(q) w`` with the torque held (:func:`seff_gym.dynamics.attitude.rk4_hold`), then the body
directions ``v^b = R(q)^T v^i`` and ``k^b = R(q)^T k^i``
(:func:`seff_gym.dynamics.attitude.rotate_to_body`), the exact ``S_eff`` and face-visibility mode
(:func:`seff_gym.engine.area.eval_one`), the Sun error ``e_s = 1 - k_perp . n_perp``
(:func:`seff_gym.engine.sun.sun_error_scalar`), the reference ``S_d, S_d', S_d''``
(:mod:`seff_gym.envs.attitude.references` kernels), the reward and its terms, the tumble,
time-limit and
non-finite flags and the scaled, clipped observation. Nothing here re-implements physics:
it composes the physics modules' inline primitives.

The kernels take flat ``float64`` arrays indexed by the named layouts of
:mod:`seff_gym.envs.attitude.layout` (``PARAMS``, ``STATE``, ``OUTPUTS``, ``OBSERVATION``).
:func:`step_rows` steps a batch of satellites (optionally with ``numba.prange``),
resetting the rows flagged for a new episode. A state that becomes NaN or inf (for example
under an absurd torque) is never propagated: the row's observation is zeroed,
``OUTPUTS.non_finite`` is set and the episode terminates.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from numpy.typing import NDArray

from seff_gym.dynamics.attitude import rk4_hold, rotate_to_body
from seff_gym.dynamics.disturbances import aerodynamic_force_torque
from seff_gym.dynamics.earth import R_EARTH
from seff_gym.dynamics.flight import flight_rk4
from seff_gym.dynamics.orbit import gravity_gradient_torque, in_shadow, orbit_directions
from seff_gym.dynamics.sensors import NOISE_SIZE, counter_normals, gyro_sample, star_tracker_sample
from seff_gym.dynamics.wheels import wheel_command
from seff_gym.engine.area import (
    NEED_AREA,
    NEED_CENTROID,
    RESULT_CENTROID,
    RESULT_MODE,
    RESULT_SEFF,
    eval_one,
)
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
    "pack_parameters",
    "pack_reference",
    "observation_bounds",
    "observe",
    "observe_reset",
    "step_one",
    "step_single",
    "step_rows",
    "step_rows_parallel",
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
def _reference(ref, t):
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
def _state_is_finite(state):
    for i in range(S.size):
        if not math.isfinite(state[i]):
            return False
    return True


@nb.njit(inline="always", **_JIT)
def _mark_non_finite(par, state, obs, out):
    """A row whose state is not finite: nothing is evaluated on it, its observation is
    zero, ``non_finite`` and ``tumbled`` (which terminates the episode) are set."""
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
        obs[i] = 0.0


@nb.njit(inline="always", **_JIT)
def _scaled_features(feats, q0, q1, q2, q3, w0, w1, w2, e_e, e_s, s_d, s_d_dot, s_d_ddot):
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
    if not _state_is_finite(state):
        _mark_non_finite(par, state, obs, out)
        return
    if par[P.flight] > 0.0:
        _observe_flight(state, par, ref, fgeo, igeo, fwork, iwork, buf, obs, out)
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
    eval_one(buf[0:3], buf[3:6], 0, fgeo, igeo, par[P.area_tol], fwork, iwork)
    result = fwork.shape[0] - 8
    s_eff = fwork[result]
    s_d, s_d_dot, s_d_ddot = _reference(ref, t)
    e_e = s_d - s_eff
    e_s = sun_error_scalar(v0, v1, v2, k0, k1, k2, n0, n1, n2)
    out[OUT.S_eff] = s_eff
    out[OUT.S_d] = s_d
    out[OUT.S_d_dot] = s_d_dot
    out[OUT.S_d_ddot] = s_d_ddot
    out[OUT.e_e] = e_e
    out[OUT.e_s] = e_s
    out[OUT.sun_projection] = n0 * k0 + n1 * k1 + n2 * k2
    out[OUT.mode] = fwork[result + 7]
    out[OUT.t] = t
    out[OUT.non_finite] = 0.0
    out[OUT.tumbled] = 1.0 if math.sqrt(w0 * w0 + w1 * w1 + w2 * w2) > par[P.max_rate] else 0.0
    out[OUT.truncated] = 1.0 if state[S.step] >= par[P.max_steps] else 0.0
    feats = buf[6 : 6 + F.size]
    _scaled_features(feats, q0, q1, q2, q3, w0, w1, w2, e_e, e_s, s_d, s_d_dot, s_d_ddot)
    _write_observation(par, feats, obs)


@nb.njit(inline="always", **_JIT)
def _write_observation(par, feats, obs):
    """``obs[i]`` = feature ``obs_index[i]`` clipped into the Box."""
    for i in range(int(par[P.obs_dim])):
        x = feats[int(par[P.obs_index + i])]
        obs[i] = min(max(x, par[P.obs_low + i]), par[P.obs_high + i])


@nb.njit(inline="always", **_JIT)
def _apply_action(par, action, out):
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
def _reward(par, out, effort):
    """``(1 - w_e)[w_t / (1 + (e_e/sigma_e)^2) + w_s (1 - e_s/2)] + w_e (1 - |a|^2/3)``
    and its three terms (:class:`~seff_gym.envs.attitude.config.RewardConfig`)."""
    x = out[OUT.e_e] / par[P.sigma_e]
    track = par[P.track_weight] / (1.0 + x * x)
    sun = par[P.sun_weight] * (1.0 - 0.5 * out[OUT.e_s])
    keep = 1.0 - par[P.effort_weight]
    rest = par[P.effort_weight] * (1.0 - effort / 3.0)
    out[OUT.reward] = keep * (track + sun) + rest
    out[OUT.reward_track] = keep * track
    out[OUT.reward_sun] = keep * sun
    out[OUT.reward_effort] = rest


# --------------------------------------------------------------------------- flight tier
FS = FLIGHT_SCRATCH


@nb.njit(inline="always", **_JIT)
def _flow_direction(par, t):
    """``(r_hat^i, v^i)`` at time ``t``: the orbit's, or (0, fixed v^i) without one."""
    if par[P.orbit_on] > 0.0:
        o = P.orbit
        return orbit_directions(
            t,
            par[o],
            par[o + 1],
            par[o + 2],
            par[o + 3],
            par[o + 4],
            par[o + 5],
            par[o + 6],
            par[o + 7],
        )
    return 0.0, 0.0, 0.0, par[P.velocity], par[P.velocity + 1], par[P.velocity + 2]


@nb.njit(inline="always", **_JIT)
def _area(par, fgeo, igeo, fwork, iwork, buf, v0, v1, v2, need):
    """``(S_eff, mode, c0, c1, c2)`` along body direction ``v`` from one call of the area
    engine; the silhouette centroid ``c`` (body axes) only with ``need`` including
    :data:`~seff_gym.engine.area.NEED_CENTROID` (else zeros)."""
    buf[0], buf[1], buf[2] = v0, v1, v2
    buf[3], buf[4], buf[5] = 0.0, 0.0, 0.0
    eval_one(buf[0:3], buf[3:6], need, fgeo, igeo, par[P.area_tol], fwork, iwork)
    end = fwork.shape[0]
    c0 = c1 = c2 = 0.0
    if need & NEED_CENTROID:
        c = end - RESULT_CENTROID
        c0, c1, c2 = fwork[c], fwork[c + 1], fwork[c + 2]
    return fwork[end - RESULT_SEFF], fwork[end - RESULT_MODE], c0, c1, c2


@nb.njit(**_JIT)
def _observe_flight(state, par, ref, fgeo, igeo, fwork, iwork, buf, obs, out):
    """:func:`observe` in the flight tier: flow direction from the orbit, eclipse, the
    drag torque to hold over the next period (from this S_eff), the sensors' measurement
    (which advances the gyro bias) and the observation built from it."""
    q0, q1, q2, q3 = state[S.q], state[S.q + 1], state[S.q + 2], state[S.q + 3]
    w0, w1, w2 = state[S.w], state[S.w + 1], state[S.w + 2]
    t = state[S.t]
    r0, r1, r2, vi0, vi1, vi2 = _flow_direction(par, t)
    ki0, ki1, ki2 = par[P.sun], par[P.sun + 1], par[P.sun + 2]
    v0, v1, v2 = rotate_to_body(q0, q1, q2, q3, vi0, vi1, vi2)
    k0, k1, k2 = rotate_to_body(q0, q1, q2, q3, ki0, ki1, ki2)
    n0, n1, n2 = par[P.panel_normal], par[P.panel_normal + 1], par[P.panel_normal + 2]
    aero = par[P.aero] > 0.0
    # S_eff and, for the drag torque, the centre of pressure (the silhouette centroid)
    need = NEED_AREA | NEED_CENTROID if aero else NEED_AREA
    s_eff, mode, c0, c1, c2 = _area(par, fgeo, igeo, fwork, iwork, buf, v0, v1, v2, need)
    eclipse = par[P.eclipse] > 0.0 and in_shadow(r0, r1, r2, ki0, ki1, ki2, par[P.shadow_ratio])
    # in the shadow there is no Sun to point at: e_s = 1, as where it is undefined
    e_s = 1.0 if eclipse else sun_error_scalar(v0, v1, v2, k0, k1, k2, n0, n1, n2)
    s_d, s_d_dot, s_d_ddot = _reference(ref, t)
    e_e = s_d - s_eff
    # drag through the centre of pressure, held over the next period
    f0 = f1 = f2 = a0 = a1 = a2 = 0.0
    if aero:
        m = S.center_of_mass
        f0, f1, f2, a0, a1, a2 = aerodynamic_force_torque(
            state[S.density],
            state[S.drag_coefficient],
            s_eff,
            par[P.orbit_speed],
            v0,
            v1,
            v2,
            c0,
            c1,
            c2,
            state[m],
            state[m + 1],
            state[m + 2],
        )
    state[S.aero_torque], state[S.aero_torque + 1], state[S.aero_torque + 2] = a0, a1, a2
    out[OUT.S_eff] = s_eff
    out[OUT.S_d] = s_d
    out[OUT.S_d_dot] = s_d_dot
    out[OUT.S_d_ddot] = s_d_ddot
    out[OUT.e_e] = e_e
    out[OUT.e_s] = e_s
    out[OUT.sun_projection] = n0 * k0 + n1 * k1 + n2 * k2
    out[OUT.mode] = mode
    out[OUT.t] = t
    out[OUT.non_finite] = 0.0
    out[OUT.tumbled] = 1.0 if math.sqrt(w0 * w0 + w1 * w1 + w2 * w2) > par[P.max_rate] else 0.0
    out[OUT.truncated] = 1.0 if state[S.step] >= par[P.max_steps] else 0.0
    out[OUT.eclipse] = 1.0 if eclipse else 0.0
    out[OUT.density] = state[S.density] if par[P.aero] > 0.0 else 0.0
    out[OUT.drag_force], out[OUT.drag_force + 1], out[OUT.drag_force + 2] = f0, f1, f2
    out[OUT.aero_torque], out[OUT.aero_torque + 1], out[OUT.aero_torque + 2] = a0, a1, a2
    g0 = g1 = g2 = 0.0
    if par[P.gravity_gradient] > 0.0:
        rb0, rb1, rb2 = rotate_to_body(q0, q1, q2, q3, r0, r1, r2)
        i9 = state[S.inertia : S.inertia + 9]
        g0, g1, g2 = gravity_gradient_torque(rb0, rb1, rb2, i9, par[P.orbit + 1])
    out[OUT.gravity_torque], out[OUT.gravity_torque + 1], out[OUT.gravity_torque + 2] = g0, g1, g2
    out[OUT.q_true], out[OUT.q_true + 1], out[OUT.q_true + 2], out[OUT.q_true + 3] = q0, q1, q2, q3
    out[OUT.w_true], out[OUT.w_true + 1], out[OUT.w_true + 2] = w0, w1, w2
    n_wheels = int(par[P.n_wheels])
    for i in range(MAX_WHEELS):
        out[OUT.wheel_momentum + i] = state[S.wheel_momentum + i] if i < n_wheels else 0.0
    # what the sensors see
    mq0, mq1, mq2, mq3 = q0, q1, q2, q3
    mw0, mw1, mw2 = w0, w1, w2
    me_e, me_s = e_e, e_s
    if par[P.sensors] > 0.0:
        fs = buf[FLIGHT_SCRATCH_START:]
        noise = fs[FS.noise : FS.noise + NOISE_SIZE + 1]
        counter_normals(state[S.noise_seed], state[S.step], noise)
        k = state[S.noise_scale]
        sg = P.star_sigma
        mq0, mq1, mq2, mq3 = star_tracker_sample(
            q0,
            q1,
            q2,
            q3,
            k * par[sg],
            k * par[sg + 1],
            k * par[sg + 2],
            noise[0],
            noise[1],
            noise[2],
        )
        period = par[P.dt] * par[P.substeps]
        b = S.gyro_bias
        arw, rrw = k * par[P.gyro_arw], k * par[P.gyro_rrw]
        mw0, state[b] = gyro_sample(w0, state[b], noise[3], noise[6], arw, rrw, period)
        mw1, state[b + 1] = gyro_sample(w1, state[b + 1], noise[4], noise[7], arw, rrw, period)
        mw2, state[b + 2] = gyro_sample(w2, state[b + 2], noise[5], noise[8], arw, rrw, period)
        mv0, mv1, mv2 = rotate_to_body(mq0, mq1, mq2, mq3, vi0, vi1, vi2)
        mk0, mk1, mk2 = rotate_to_body(mq0, mq1, mq2, mq3, ki0, ki1, ki2)
        ms_eff = _area(par, fgeo, igeo, fwork, iwork, buf, mv0, mv1, mv2, NEED_AREA)[0]
        me_e = s_d - ms_eff
        if not eclipse:
            me_s = sun_error_scalar(mv0, mv1, mv2, mk0, mk1, mk2, n0, n1, n2)
    feats = buf[6 : 6 + F.size]
    _scaled_features(feats, mq0, mq1, mq2, mq3, mw0, mw1, mw2, me_e, me_s, s_d, s_d_dot, s_d_ddot)
    feats[F.eclipse] = 1.0 if eclipse else 0.0
    for i in range(n_wheels):
        feats[F.wheel_momentum + i] = state[S.wheel_momentum + i] / state[S.wheel_max_momentum]
    _write_observation(par, feats, obs)


@nb.njit(**_JIT)
def _step_flight(state, action, par, ref, fgeo, igeo, fwork, iwork, buf, obs, out):
    """:func:`step_one` in the flight tier: the (delayed) command through the wheels, the
    body + wheels + drag + gravity-gradient equations (:func:`seff_gym.dynamics.flight.flight_rk4`)
    over one control period, then :func:`_observe_flight` and the reward."""
    n_clipped, effort = _apply_action(par, action, out)
    c0, c1, c2 = out[OUT.torque], out[OUT.torque + 1], out[OUT.torque + 2]
    if par[P.delay] > 0.0:  # apply last period's command, keep this one for the next
        pa = S.pending_action
        c0, state[pa] = state[pa], c0
        c1, state[pa + 1] = state[pa + 1], c1
        c2, state[pa + 2] = state[pa + 2], c2
    n = int(par[P.n_wheels])
    substeps = int(par[P.substeps])
    dt = par[P.dt]
    fs = buf[FLIGHT_SCRATCH_START:]
    motor = fs[FS.motor : FS.motor + n]
    hold = fs[FS.hold : FS.hold + 3]
    x = fs[FS.x : FS.x + 7 + n]
    work = fs[FS.work : FS.work + 5 * (7 + n)].reshape((5, 7 + n))
    # (3, MAX_WHEELS), C-contiguous: the wheel loops run over the n momenta only
    axes = par[P.wheel_axes : P.wheel_axes + 3 * MAX_WHEELS].reshape((3, MAX_WHEELS))
    hold[0] = state[S.aero_torque]
    hold[1] = state[S.aero_torque + 1]
    hold[2] = state[S.aero_torque + 2]
    h = state[S.wheel_momentum : S.wheel_momentum + n]
    n_wheel_clipped = 0
    n_wheel_saturated = 0
    if n > 0:
        cmd = par[P.wheel_command : P.wheel_command + 3 * MAX_WHEELS].reshape((MAX_WHEELS, 3))
        n_wheel_clipped, n_wheel_saturated = wheel_command(
            c0,
            c1,
            c2,
            cmd[:n],
            h,
            state[S.wheel_max_torque],
            state[S.wheel_max_momentum],
            substeps * dt,
            motor,
        )
        t0 = t1 = t2 = 0.0
        for i in range(n):  # the body feels -A u
            t0 -= axes[0, i] * motor[i]
            t1 -= axes[1, i] * motor[i]
            t2 -= axes[2, i] * motor[i]
        out[OUT.torque], out[OUT.torque + 1], out[OUT.torque + 2] = t0, t1, t2
    else:  # the ideal torque box
        hold[0] += c0
        hold[1] += c1
        hold[2] += c2
        out[OUT.torque], out[OUT.torque + 1], out[OUT.torque + 2] = c0, c1, c2
    for i in range(7):
        x[i] = state[S.q + i]  # q then w
    for i in range(n):
        x[7 + i] = h[i]
    flight_rk4(
        x,
        motor,
        state[S.t],
        dt,
        substeps,
        state[S.inertia : S.inertia + 9],
        state[S.inertia_inv : S.inertia_inv + 9],
        axes,
        par[P.wheel_friction : P.wheel_friction + 3],
        hold,
        par[P.orbit : P.orbit + 8],
        par[P.gravity_gradient] > 0.0,
        work,
    )
    for i in range(7):
        state[S.q + i] = x[i]
    for i in range(n):
        h[i] = x[7 + i]
    state[S.step] += 1.0
    state[S.t] = state[S.step] * substeps * dt
    observe(state, par, ref, fgeo, igeo, fwork, iwork, buf, obs, out)
    out[OUT.saturated] = n_clipped
    out[OUT.wheel_clipped] = n_wheel_clipped
    out[OUT.wheel_saturated] = n_wheel_saturated
    if out[OUT.non_finite] > 0.0:
        out[OUT.reward] = 0.0
        out[OUT.reward_track] = 0.0
        out[OUT.reward_sun] = 0.0
        out[OUT.reward_effort] = 0.0
    else:
        _reward(par, out, effort)


@nb.njit(**_JIT)
def step_one(state, action, par, ref, fgeo, igeo, fwork, iwork, buf, obs, out):
    """Advance one satellite by one control period with a finite ``action``, observe it
    and compute the reward (all outputs written)."""
    if par[P.flight] > 0.0:
        _step_flight(state, action, par, ref, fgeo, igeo, fwork, iwork, buf, obs, out)
        return
    n_clipped, effort = _apply_action(par, action, out)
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
    if out[OUT.non_finite] > 0.0:
        out[OUT.reward] = 0.0
        out[OUT.reward_track] = 0.0
        out[OUT.reward_sun] = 0.0
        out[OUT.reward_effort] = 0.0
    else:
        _reward(par, out, effort)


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
