"""Compiled outer step of the formation environment (numba), single and batched.

One step: the inner loop moves ``S_eff`` towards the command (``'ideal'``:
:func:`lag_slew_response`, closed form; ``'attitude'``: computed outside and passed in),
the differential-drag acceleration of the step-mean area drives the exact zero-order-hold
relative dynamics (:func:`seff_gym.dynamics.relative_orbit.zoh_step`), the density factor takes an
Ornstein-Uhlenbeck step, the altitude losses accumulate, and the reward, the flags and the
scaled observation are written. The ``P_*``, ``S_*`` and ``O_*`` constants index the flat
parameter, state and output vectors.

Using the step-mean area for the whole step is exact for the impulse delivered and first
order in ``lag / control_period`` for its timing (3 s against 60 s by default).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from seff_gym.dynamics.relative_orbit import (
    differential_drag_acceleration,
    discretize,
    ou_step,
    zoh_step,
)
from seff_gym.envs.formation.config import OBS_BOUND, POS_SCALE, VEL_SCALE, FormationConfig

__all__ = [
    "INFO_KEYS",
    "pack_parameters",
    "lag_slew_response",
    "clip_command",
    "ideal_step",
    "orbit_step",
    "ideal_batch",
]

# parameter vector
P_T, P_LAG, P_SLEW = 0, 1, 2  # control period, lag [s], slew rate [m^2/s]
P_SMIN, P_SMAX = 3, 4
P_RHO, P_V, P_CD = 5, 16, 17  # nominal density, orbital speed, drag coefficient
P_SL_ML, P_MF = 6, 7  # leader S/m [m^2/kg], follower mass [kg]
P_SL, P_ML = 18, 19  # leader area [m^2] and mass [kg]
P_N, P_L, P_WC, P_LOST = 8, 9, 10, 11  # mean motion, reward width, command weight, lost
P_SIGMA, P_TAU = 12, 13  # OU log-density factor
P_DECAY = 14  # rho_nominal C_D sqrt(mu a): da/dt = -P_DECAY * factor * S / m
P_MAXSTEPS = 15
P_AD, P_BD = 20, 56  # the exact zero-order-hold matrices A_d (6x6) and B_d (6x3), row-major
P_SIZE = 74

# state vector
S_X = 0  # 6: x, y, z, x', y', z'
S_AREA, S_CMD = 6, 7  # S_eff [m^2], previous normalised command
S_XI, S_LOGSCALE = 8, 9  # OU log factor, per-episode log scale (0 without uncertainty)
S_TARGET = 10  # y* [m]
S_LOSS_L, S_LOSS_F = 11, 12  # altitude lost by the leader and the follower [m]
S_T, S_K = 13, 14
STATE_SIZE = 15

# outputs
O_REWARD, O_TERM, O_TRUNC, O_NONFINITE, O_LOST = 0, 1, 2, 3, 4
O_AREA_MEAN, O_ACC, O_FACTOR, O_ERROR = 5, 6, 7, 8
O_SATURATED = 9  # 1.0 if the last command was outside [-1, 1] (and clipped)
O_INFO = 10  # the float64 info values, in the order of INFO_KEYS (written by observe)
INFO_KEYS = (
    "S_eff",  # state[S_AREA], m^2
    "S_cmd",  # the area commanded, m^2
    "S_mean",  # mean S_eff over the last step, m^2
    "acceleration",  # differential-drag acceleration, m/s^2
    "density",  # nominal density x factor, kg/m^3
    "density_factor",
    "position_error",  # |r - r*|, m
    "drift_rate",  # -3 (y' + 2 n x), m/s: the secular along-track drift
    "altitude_loss_leader",  # m
    "altitude_loss_follower",  # m
    "t",  # s
)
OUT_SIZE = O_INFO + len(INFO_KEYS)

_JIT = {"cache": True, "fastmath": False, "error_model": "numpy"}


def pack_parameters(config: FormationConfig) -> np.ndarray:
    """The parameter vector of a config (with the discrete relative dynamics, so that a
    step's compiled call takes few arguments: numba's dispatch cost grows with them)."""
    from seff_gym.dynamics.earth import MU_EARTH, R_EARTH

    p = np.zeros(P_SIZE)
    s_min, s_max = config.command_range
    rho = config.nominal_density
    p[P_T] = config.control_period
    p[P_LAG], p[P_SLEW] = config.lag_time_constant, config.slew_rate
    p[P_SMIN], p[P_SMAX] = s_min, s_max
    p[P_RHO], p[P_V], p[P_CD] = rho, config.orbital_speed, config.drag_coefficient
    p[P_SL], p[P_ML] = config.leader_area_m2, config.leader_mass
    p[P_SL_ML] = config.leader_area_m2 / config.leader_mass
    p[P_MF] = config.follower_mass_kg
    p[P_N] = config.mean_motion
    p[P_L] = config.position_scale
    p[P_WC] = config.command_weight
    p[P_LOST] = config.lost_distance
    p[P_SIGMA] = config.density_sigma if config.task.density_uncertainty else 0.0
    p[P_TAU] = config.density_tau
    p[P_DECAY] = rho * config.drag_coefficient * math.sqrt(MU_EARTH * (R_EARTH + config.altitude_m))
    p[P_MAXSTEPS] = config.max_episode_steps
    ad, bd = discretize(config.mean_motion, config.control_period, config.ss_c)
    p[P_AD : P_AD + 36] = ad.ravel()
    p[P_BD : P_BD + 18] = bd.ravel()
    return p


@nb.njit(inline="always", **_JIT)
def lag_slew_response(s0, cmd, tau, rate, period):  # pragma: no cover (compiled)
    """``(S(T), mean of S over [0, T])`` of ``S' = clip((cmd - S) / tau, -rate, rate)``.

    While ``|cmd - S| > rate tau`` the area moves at the slew rate (a line), then the error
    decays exponentially from ``rate tau``; both phases have closed forms.
    """
    err = cmd - s0
    sign = 1.0 if err >= 0.0 else -1.0
    knee = rate * tau
    t1 = 0.0
    integral = 0.0
    e1 = err
    if abs(err) > knee:
        t1 = (abs(err) - knee) / rate
        if period <= t1:
            return s0 + sign * rate * period, s0 + 0.5 * sign * rate * period
        integral = t1 * s0 + 0.5 * sign * rate * t1 * t1
        e1 = sign * knee
    rest = period - t1
    decay = math.exp(-rest / tau)
    s_end = cmd - e1 * decay
    integral += rest * cmd - e1 * tau * (1.0 - decay)
    return s_end, integral / period


@nb.njit(**_JIT)
def orbit_step(state, cmd_norm, area_end, area_mean, par, noise, obs, out):
    """Advance the relative orbit one outer step given the inner loop's area.

    ``cmd_norm`` is the normalised command in [-1, 1] (for the reward and the observation);
    ``area_end``/``area_mean`` the inner loop's area at the end of and over the step.
    """  # pragma: no cover (compiled)
    period = par[P_T]
    factor = math.exp(state[S_XI] + state[S_LOGSCALE])
    acc = differential_drag_acceleration(
        factor * par[P_RHO], par[P_V], par[P_CD], area_mean, par[P_MF], par[P_SL], par[P_ML]
    )
    u = np.zeros(3)
    u[1] = acc
    x_new = np.zeros(6)
    ad = par[P_AD : P_AD + 36].reshape((6, 6))
    bd = par[P_BD : P_BD + 18].reshape((6, 3))
    zoh_step(ad, bd, state[S_X : S_X + 6], u, x_new)
    dcmd = abs(cmd_norm - state[S_CMD])
    state[S_X : S_X + 6] = x_new
    state[S_AREA] = area_end
    state[S_CMD] = cmd_norm
    state[S_XI] = ou_step(state[S_XI], period, par[P_TAU], par[P_SIGMA], noise)
    decay = par[P_DECAY] * factor * period
    state[S_LOSS_L] += decay * par[P_SL_ML]
    state[S_LOSS_F] += decay * area_mean / par[P_MF]
    state[S_T] += period
    state[S_K] += 1.0
    out[O_AREA_MEAN] = area_mean
    out[O_ACC] = acc
    out[O_FACTOR] = factor
    observe(state, par, obs, out)
    w = par[P_WC]
    out[O_REWARD] = (1.0 - w) / (1.0 + out[O_ERROR]) + w * (1.0 - 0.5 * dcmd)
    if out[O_NONFINITE] > 0.0:
        out[O_REWARD] = 0.0
    out[O_TRUNC] = 1.0 if state[S_K] >= par[P_MAXSTEPS] else 0.0


@nb.njit(**_JIT)
def observe(state, par, obs, out):  # pragma: no cover (compiled)
    """Scaled observation, normalised error, and the termination flags of ``state``."""
    n = par[P_N]
    finite = True
    for i in range(6):
        if not math.isfinite(state[S_X + i]):
            finite = False
    dy = state[S_X + 1] - state[S_TARGET]
    dist2 = state[S_X] ** 2 + dy * dy + state[S_X + 2] ** 2
    vel2 = state[S_X + 3] ** 2 + state[S_X + 4] ** 2 + state[S_X + 5] ** 2
    err = math.sqrt(dist2 + vel2 / (n * n)) / par[P_L]
    out[O_NONFINITE] = 0.0 if finite else 1.0
    out[O_LOST] = 1.0 if finite and dist2 > par[P_LOST] ** 2 else 0.0
    out[O_TERM] = 1.0 if (not finite or out[O_LOST] > 0.0) else 0.0
    out[O_ERROR] = err if finite else 0.0
    half = 0.5 * (par[P_SMAX] - par[P_SMIN])
    mid = 0.5 * (par[P_SMAX] + par[P_SMIN])
    for i in range(3):
        pos = state[S_X + i] - (state[S_TARGET] if i == 1 else 0.0)
        vel = state[S_X + 3 + i]
        obs[i] = min(max(pos / POS_SCALE, -OBS_BOUND), OBS_BOUND) if finite else 0.0
        obs[3 + i] = min(max(vel / VEL_SCALE, -OBS_BOUND), OBS_BOUND) if finite else 0.0
    obs[6] = min(max((state[S_AREA] - mid) / half, -1.0), 1.0)
    obs[7] = state[S_CMD]
    bound = par[P_LOST] / POS_SCALE
    obs[8] = min(max(state[S_TARGET] / POS_SCALE, -bound), bound)
    _write_info(state, par, out, math.sqrt(dist2), mid + state[S_CMD] * half)


@nb.njit(inline="always", **_JIT)
def _write_info(state, par, out, distance, area_cmd):  # pragma: no cover (compiled)
    """The float64 info values, ``out[O_INFO:]`` in the order of :data:`INFO_KEYS`."""
    info = out[O_INFO:]
    info[0] = state[S_AREA]
    info[1] = area_cmd
    info[2] = out[O_AREA_MEAN]
    info[3] = out[O_ACC]
    info[4] = par[P_RHO] * out[O_FACTOR]
    info[5] = out[O_FACTOR]
    info[6] = distance
    info[7] = -3.0 * (state[S_X + 4] + 2.0 * par[P_N] * state[S_X])
    info[8] = state[S_LOSS_L]
    info[9] = state[S_LOSS_F]
    info[10] = state[S_T]


@nb.njit(**_JIT)
def clip_command(cmd, out):  # pragma: no cover (compiled)
    """``cmd`` clipped to [-1, 1]; ``out[O_SATURATED]`` says whether it was outside."""
    out[O_SATURATED] = 1.0 if abs(cmd) > 1.0 else 0.0
    return min(max(cmd, -1.0), 1.0)


@nb.njit(inline="always", **_JIT)
def _ideal(state, cmd, par, noise, obs, out):  # pragma: no cover (compiled)
    """The ideal step of the raw command ``cmd``; returns the clipped command."""
    cmd_norm = clip_command(cmd, out)
    half = 0.5 * (par[P_SMAX] - par[P_SMIN])
    mid = 0.5 * (par[P_SMAX] + par[P_SMIN])
    s_end, s_mean = lag_slew_response(
        state[S_AREA], mid + cmd_norm * half, par[P_LAG], par[P_SLEW], par[P_T]
    )
    orbit_step(state, cmd_norm, s_end, s_mean, par, noise, obs, out)
    return cmd_norm


@nb.njit(**_JIT)
def ideal_step(state, cmd, par, noises, obs, out, hist):  # pragma: no cover
    """One outer step with the ``'ideal'`` inner loop for the command ``cmd`` (clipped to
    [-1, 1] and flagged, :func:`clip_command`); ``noises[k]`` is step ``k``'s OU draw; row
    ``k + 1`` of ``hist`` gets ``(t, x, y, S_eff, S_cmd)``. A non-finite ``cmd`` changes
    nothing and returns False."""
    if not math.isfinite(cmd):
        return False
    k = min(int(state[S_K]), noises.shape[0] - 1)
    cmd_norm = _ideal(state, cmd, par, noises[k], obs, out)
    row = min(k + 1, hist.shape[0] - 1)
    hist[row, 0] = state[S_T]
    hist[row, 1] = state[S_X]
    hist[row, 2] = state[S_X + 1]
    hist[row, 3] = state[S_AREA]
    hist[row, 4] = 0.5 * (par[P_SMAX] + par[P_SMIN]) + cmd_norm * 0.5 * (par[P_SMAX] - par[P_SMIN])
    return True


@nb.njit(**_JIT)
def ideal_batch(states, cmds, active, par, noises, obs, out):  # pragma: no cover
    """The ideal step for each row where ``active``; ``noises[i, k]`` is env ``i``'s draw
    at its step ``k``."""
    for i in range(states.shape[0]):
        if active[i]:
            k = min(int(states[i, S_K]), noises.shape[1] - 1)
            _ideal(states[i], cmds[i], par, noises[i, k], obs[i], out[i])
