"""Compiled step of the flight tier (numba): its own entry points, compiled only for it.

:func:`observe_flight` and :func:`step_flight` are the flight tier's ``observe`` and
``step_one`` (:mod:`seff_gym.envs.attitude.kernel` has the ideal tier's); :data:`FLIGHT`
adds the shared drivers compiled against them
(:func:`~seff_gym.envs.attitude.kernel.make_tier`), so a model of the ideal tier never
compiles anything here. One control period: the (optionally delayed) command through the
reaction wheels (:func:`seff_gym.dynamics.wheels.wheel_command`), the body + wheels + drag
+ gravity-gradient equations over the period (:func:`seff_gym.dynamics.flight.flight_rk4`),
then the flow direction on the orbit, the eclipse, the drag torque held over the next
period (:func:`seff_gym.dynamics.disturbances.aerodynamic_force_torque`, through the
silhouette centroid) and, when configured, the solar-pressure torque held likewise (the
same engine along the Sun line,
:func:`seff_gym.dynamics.disturbances.solar_pressure_force_torque`), the sensors'
measurement and the observation built from it, and the ideal tier's reward. The scratch
past the features in the per-thread buffer is
:data:`~seff_gym.envs.attitude.kernel.FLIGHT_SCRATCH`.
"""

from __future__ import annotations

import math

import numba as nb

from seff_gym.dynamics.attitude import rotate_to_body
from seff_gym.dynamics.disturbances import aerodynamic_force_torque, solar_pressure_force_torque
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
from seff_gym.envs.attitude.kernel import (
    FLIGHT_SCRATCH,
    FLIGHT_SCRATCH_START,
    apply_action,
    features_finite,
    make_tier,
    mark_non_finite,
    reference_values,
    scaled_features,
    state_is_finite,
    write_observation,
    write_reward,
)
from seff_gym.envs.attitude.layout import MAX_WHEELS, OBSERVATION, OUTPUTS, PARAMS, STATE

__all__ = ["FLIGHT", "observe_flight", "step_flight"]

P, S, OUT, F, FS = PARAMS, STATE, OUTPUTS, OBSERVATION, FLIGHT_SCRATCH

_JIT = {"cache": True, "fastmath": False, "error_model": "numpy"}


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
def area_and_centroid(par, fgeo, igeo, fwork, iwork, buf, v0, v1, v2, need):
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
def observe_flight(state, par, ref, fgeo, igeo, fwork, iwork, buf, obs, out):
    """:func:`~seff_gym.envs.attitude.kernel.observe` in the flight tier: flow direction
    from the orbit, eclipse, the drag torque to hold over the next period (from this
    S_eff), the sensors' measurement (which advances the gyro bias) and the observation
    built from it."""
    if not state_is_finite(state):
        mark_non_finite(par, state, obs, out)
        return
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
    s_eff, mode, c0, c1, c2 = area_and_centroid(
        par, fgeo, igeo, fwork, iwork, buf, v0, v1, v2, need
    )
    eclipse = par[P.eclipse] > 0.0 and in_shadow(r0, r1, r2, ki0, ki1, ki2, par[P.shadow_ratio])
    # in the shadow there is no Sun to point at: e_s = 1, as where it is undefined
    e_s = 1.0 if eclipse else sun_error_scalar(v0, v1, v2, k0, k1, k2, n0, n1, n2)
    s_d, s_d_dot, s_d_ddot = reference_values(ref, t)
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
    # solar pressure on the lit silhouette (the engine along the Sun line), held likewise;
    # none in the shadow
    p0 = p1 = p2 = s0 = s1 = s2 = 0.0
    if par[P.srp] > 0.0 and not eclipse:
        need_lit = NEED_AREA | NEED_CENTROID
        lit, _, l0, l1, l2 = area_and_centroid(
            par, fgeo, igeo, fwork, iwork, buf, k0, k1, k2, need_lit
        )
        m = S.center_of_mass
        p0, p1, p2, s0, s1, s2 = solar_pressure_force_torque(
            par[P.srp], lit, k0, k1, k2, l0, l1, l2, state[m], state[m + 1], state[m + 2]
        )
    state[S.srp_torque], state[S.srp_torque + 1], state[S.srp_torque + 2] = s0, s1, s2
    out[OUT.srp_force], out[OUT.srp_force + 1], out[OUT.srp_force + 2] = p0, p1, p2
    out[OUT.srp_torque], out[OUT.srp_torque + 1], out[OUT.srp_torque + 2] = s0, s1, s2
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
        ms_eff = area_and_centroid(par, fgeo, igeo, fwork, iwork, buf, mv0, mv1, mv2, NEED_AREA)[0]
        me_e = s_d - ms_eff
        if not eclipse:
            me_s = sun_error_scalar(mv0, mv1, mv2, mk0, mk1, mk2, n0, n1, n2)
    feats = buf[6 : 6 + F.size]
    scaled_features(feats, mq0, mq1, mq2, mq3, mw0, mw1, mw2, me_e, me_s, s_d, s_d_dot, s_d_ddot)
    feats[F.eclipse] = 1.0 if eclipse else 0.0
    for i in range(n_wheels):
        feats[F.wheel_momentum + i] = state[S.wheel_momentum + i] / state[S.wheel_max_momentum]
    if not features_finite(par, feats):
        mark_non_finite(par, state, obs, out)
        return
    write_observation(par, feats, obs)


@nb.njit(**_JIT)
def step_flight(state, action, par, ref, fgeo, igeo, fwork, iwork, buf, obs, out):
    """:func:`~seff_gym.envs.attitude.kernel.step_one` in the flight tier: the (delayed)
    command through the wheels, the body + wheels + drag + gravity-gradient equations
    (:func:`seff_gym.dynamics.flight.flight_rk4`) over one control period, then
    :func:`observe_flight` and the reward."""
    n_clipped, effort = apply_action(par, action, out)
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
    if par[P.srp] > 0.0:
        hold[0] += state[S.srp_torque]
        hold[1] += state[S.srp_torque + 1]
        hold[2] += state[S.srp_torque + 2]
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
    observe_flight(state, par, ref, fgeo, igeo, fwork, iwork, buf, obs, out)
    out[OUT.saturated] = n_clipped
    out[OUT.wheel_clipped] = n_wheel_clipped
    out[OUT.wheel_saturated] = n_wheel_saturated
    write_reward(par, out, effort)


FLIGHT = make_tier("flight", f"{__name__}:FLIGHT", observe_flight, step_flight)
"""The flight tier: its ``observe`` and ``step_one``, and the shared drivers over them."""
