"""The ``'attitude'`` inner loop of the formation environment, and how the ideal one is measured.

:class:`AttitudeInnerLoop` flies the follower's attitude (the tracking environment's model:
``I w' - S(I w) w = tau``, RK4 at ``inner.dt``, torque held over ``inner.control_period``)
under an inner controller with the SB3 interface, for one outer control period at a
time. Each new area command ``S_c`` becomes the reference ``S_d(t)``: a quintic smoothstep
(:func:`seff_gym.envs.attitude.references.eval_smooth_steps`) from the current ``S_eff`` to
``S_c`` over
``rise_time``, so that ``S_d'`` and ``S_d''`` exist, as the paper's laws need. The
controller sees the tracking environment's 12-feature observation
(:data:`seff_gym.envs.attitude.config.OBS_INDEX`).

The flow direction is held fixed in the attitude frame over the episode: the LVLH frame
turns at the orbital rate ``n`` = 1.1e-3 rad/s, three orders below the attitude loop's
bandwidth, and a nadir-tracking attitude offset would only add ``n`` to the commanded rate.

:func:`measure_inner_loop` gives the first-order-lag and slew-rate figures of the
``'ideal'`` loop from this one (:data:`~seff_gym.envs.formation.config.IDEAL_LAG_S`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from seff_gym.dynamics.attitude import body_vector, rk4_propagate
from seff_gym.envs.attitude.config import (
    AREA_ACC_SCALE,
    AREA_RATE_SCALE,
    AREA_SCALE,
    OBS_INDEX,
    PAPER_Q0,
    REFERENCE_DERIVATIVE_BOUND,
    W_SCALE,
    EnvConfig,
)
from seff_gym.envs.attitude.references import eval_smooth_steps

__all__ = ["AttitudeInnerLoop", "measure_inner_loop", "initial_area"]


def initial_area(inner: EnvConfig) -> float:
    """S_eff [m^2] of the follower at the paper's initial attitude (every episode's start)."""
    sat = inner.build_satellite()
    v_b = body_vector(np.asarray(PAPER_Q0), np.asarray(inner.velocity_inertial))
    return float(sat.effective_area(v_b))


class AttitudeInnerLoop:
    """Attitude simulation of the follower under an inner controller (SB3 ``predict``).

    Parameters
    ----------
    inner : EnvConfig
        Satellite, flow direction, torque limit, RK4 step and inner control period.
    controller : object
        ``predict(obs12) -> (action, state)`` with actions in [-1, 1]^3 (torque / limit).
    rise_time : float
        Duration of the smoothstep that shapes each command [s].
    """

    def __init__(self, inner: EnvConfig, controller: Any, rise_time: float = 10.0) -> None:
        self.inner = inner
        self.controller = controller
        self.rise_time = float(rise_time)
        self.satellite = inner.build_satellite()
        self._inertia = np.ascontiguousarray(self.satellite.require_inertia(), np.float64)
        self._inertia_inv = np.linalg.inv(self._inertia)
        self._v = np.asarray(inner.velocity_inertial, np.float64)
        self._obs = np.zeros(12, np.float32)
        self.saturated = 0
        self.reset()

    def reset(self) -> float:
        """Back to the paper's initial attitude at rest; returns its S_eff [m^2]."""
        self.q = np.array(PAPER_Q0, np.float64)
        self.w = np.zeros(3)
        self.area = self._area()
        self.saturated = 0
        return self.area

    def _area(self) -> float:
        return float(self.satellite.effective_area(body_vector(self.q, self._v)))

    def advance(
        self, command: float, period: float, trace: bool = False
    ) -> tuple[float, float, NDArray[np.float64] | None]:
        """Fly ``period`` seconds towards the area ``command`` [m^2].

        Returns ``(S_eff at the end, mean S_eff over the period, trace)``; ``trace`` is an
        ``(m + 1, 2)`` array of ``(t, S_eff)`` at the inner control instants when asked.
        """
        cfg = self.inner
        h, nsub = cfg.dt, cfg.control_substeps
        tc = cfg.control_period
        m = int(round(period / tc))
        levels = np.array([self.area, float(command)])
        times = np.zeros(1)
        obs = self._obs
        rows = [(0.0, self.area)] if trace else None
        s_prev = self.area
        integral = 0.0
        i_q, i_w = OBS_INDEX["q"], OBS_INDEX["w"]
        for k in range(m):
            s_d, ds, dds = eval_smooth_steps(k * tc, levels, times, self.rise_time)
            q = self.q if self.q[0] >= 0 else -self.q
            obs[i_q] = q
            obs[i_w] = self.w / W_SCALE
            obs[OBS_INDEX["e_e"]] = (s_d - s_prev) / AREA_SCALE
            obs[OBS_INDEX["e_s"]] = 0.0
            obs[OBS_INDEX["S_d"]] = s_d / AREA_SCALE
            bound = REFERENCE_DERIVATIVE_BOUND
            obs[OBS_INDEX["S_d_dot"]] = np.clip(ds / AREA_RATE_SCALE, -bound, bound)
            obs[OBS_INDEX["S_d_ddot"]] = np.clip(dds / AREA_ACC_SCALE, -bound, bound)
            action = np.asarray(self.controller.predict(obs)[0], np.float64).reshape(3)
            if not np.all(np.isfinite(action)):
                action = np.zeros(3)
            self.saturated += int(np.sum(np.abs(action) > 1.0))
            tau = np.clip(action, -1.0, 1.0) * cfg.torque_limit
            qs, ws = rk4_propagate(self.q, self.w, tau, self._inertia, self._inertia_inv, h, nsub)
            self.q, self.w = qs[-1].copy(), ws[-1].copy()
            s_new = self._area()
            integral += 0.5 * (s_prev + s_new) * tc
            s_prev = s_new
            if rows is not None:
                rows.append(((k + 1) * tc, s_new))
        self.area = s_prev
        return s_prev, integral / (m * tc), (np.array(rows) if rows is not None else None)


def measure_inner_loop(
    controller: Any, inner: EnvConfig | None = None, rise_time: float = 10.0, margin: float = 0.05
) -> dict[str, float]:
    """Lag and slew-rate figures of an inner loop, for the ``'ideal'`` model.

    From the paper's initial attitude, the loop first settles for 60 s on the middle of the
    range ``[S_min, S_max]``, then

    * a small step (+10 % of the range, 60 s): the lag ``tau = integral (S_c - S) dt /
      (S_c - S_0)``, which is exact for a first-order lag and makes the ideal loop deliver
      the same drag impulse;
    * a large step (from 10 % to 90 % of the range, 120 s): the slew rate
      ``0.8 (S_c - S_0) / (t_90 - t_10)`` between the 10 % and 90 % crossings.

    * a full swing between the ends of the command range (``margin`` of the range kept
      free at both ends, as :attr:`FormationConfig.command_range`): from the top, 60 s
      towards the bottom; ``low_end_shortfall`` is how far above it ``S_eff`` still is
      (the ideal loop has reached it).

    Returns ``{'lag_time_constant', 'slew_rate', 'small_step_final_error',
    'large_step_final_error', 'low_end_shortfall'}`` (SI).
    """
    from seff_gym.envs.attitude.config import achievable_area_range

    inner = EnvConfig() if inner is None else inner
    loop = AttitudeInnerLoop(inner, controller, rise_time)
    s_min, s_max = achievable_area_range(loop.satellite)
    span = s_max - s_min
    mid = s_min + 0.5 * span
    loop.advance(mid, 60.0)
    s0 = loop.area
    target = s0 + 0.1 * span
    _, _, tr = loop.advance(target, 60.0, trace=True)
    err = target - tr[:, 1]
    lag = float(np.sum(0.5 * (err[1:] + err[:-1]) * np.diff(tr[:, 0])) / (target - s0))
    small_final = float(abs(err[-1]))
    lo, hi = s_min + 0.1 * span, s_min + 0.9 * span
    loop.advance(lo, 60.0)
    s0 = loop.area
    _, _, tr = loop.advance(hi, 120.0, trace=True)
    frac = (tr[:, 1] - s0) / (hi - s0)
    t10 = float(np.interp(0.1, np.maximum.accumulate(frac), tr[:, 0]))
    t90 = float(np.interp(0.9, np.maximum.accumulate(frac), tr[:, 0]))
    large_final = float(abs(hi - tr[-1, 1]))
    low = s_min + margin * span
    loop.advance(s_max - margin * span, 60.0)
    end, _, _ = loop.advance(low, 60.0)
    return {
        "lag_time_constant": lag,
        "slew_rate": 0.8 * (hi - s0) / (t90 - t10),
        "small_step_final_error": small_final,
        "large_step_final_error": large_final,
        "low_end_shortfall": float(end - low),
    }
