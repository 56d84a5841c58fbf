"""Closed-loop simulation of a model-based controller on the rigid body (paper Section 5).

The paper's set-up: RK4 with step ``h`` (:func:`seff_gym.dynamics.attitude.rk4_step`), torque
recomputed at every step and held over it (zero-order hold), no disturbances. An optional
actuator limit clips each torque component to ``[-limit, limit]`` before it is applied,
as the environment does with its normalised action.

Samples ``k = 0..n`` are taken at ``t_k = k h``; ``tau[k]`` is the torque applied over
``[t_k, t_k + h)`` (the last sample's torque is computed but not applied).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from baselines.laws import LawTerms, unit_directions
from seff_gym.dynamics.attitude import body_vector, rk4_step
from seff_gym.engine.geometry import Satellite
from seff_gym.engine.sun import sun_error, sun_projection
from seff_gym.envs.attitude.references import Reference

__all__ = ["ClosedLoopTrajectory", "simulate_closed_loop"]

#: ``law(t, q, w, s_d, s_d', s_d'') -> LawTerms``.
Law = Callable[[float, NDArray[np.float64], NDArray[np.float64], float, float, float], LawTerms]


@dataclass(frozen=True)
class ClosedLoopTrajectory:
    """Recorded closed-loop run, SI units, ``N = n_steps + 1`` samples.

    Attributes
    ----------
    t : (N,) [s]; q : (N, 4); w : (N, 3) [rad/s].
    tau_cmd : (N, 3) commanded torque [N m]; tau : (N, 3) applied (clipped) torque.
    s_eff, s_d, e_e : (N,) [m^2].
    e_s : (N,) Sun error; sun_projection : (N,) ``n^b . k^b``.
    v2 : (N,) Lyapunov function of the law.
    mode : (N,) face-visibility mode id.
    v_body : (N, 3) flow direction in {b}.
    torque_limit : the clip applied, or None.
    """

    t: NDArray[np.float64]
    q: NDArray[np.float64]
    w: NDArray[np.float64]
    tau_cmd: NDArray[np.float64]
    tau: NDArray[np.float64]
    s_eff: NDArray[np.float64]
    s_d: NDArray[np.float64]
    e_e: NDArray[np.float64]
    e_s: NDArray[np.float64]
    sun_projection: NDArray[np.float64]
    v2: NDArray[np.float64]
    mode: NDArray[np.int64]
    v_body: NDArray[np.float64]
    torque_limit: float | None


def simulate_closed_loop(
    law: Law,
    satellite: Satellite,
    reference: Reference,
    q0: ArrayLike,
    w0: ArrayLike = (0.0, 0.0, 0.0),
    *,
    t_final: float = 40.0,
    h: float = 0.01,
    torque_limit: float | None = None,
    v_inertial: ArrayLike = (1.0, 0.0, 0.0),
    k_inertial: ArrayLike = (0.0, 1.0, 1.0),
    n_body: ArrayLike | None = None,
) -> ClosedLoopTrajectory:
    """Run ``law`` in closed loop with RK4 and zero-order-hold torque.

    Parameters
    ----------
    law : callable
        ``law(t, q, w, s_d, s_d', s_d'') -> LawTerms`` (e.g. a controller's ``terms``).
    satellite : Satellite
        Geometry and inertia of the plant.
    reference : Reference
        ``S_d(t)`` with its derivatives.
    q0, w0 : array_like
        Initial quaternion (normalised here) and body rate [rad/s].
    t_final, h : float
        Horizon and step [s].
    torque_limit : float, optional
        Per-component clip [N m]; None applies the commanded torque (the paper).
    v_inertial, k_inertial : array_like
        Flow and Sun directions in {i} (for the logged ``e_s`` and Sun projection).
    n_body : array_like, optional
        Panel normal in {b}; default ``satellite.panel_normal``.

    Returns
    -------
    ClosedLoopTrajectory
        The recorded run.
    """
    n = int(round(t_final / h))
    if n < 1:
        raise ValueError(f"t_final/h must be >= 1, got {t_final}/{h}")
    inertia = satellite.require_inertia()
    inertia_inv = np.linalg.inv(inertia)
    vi, ki, nb = unit_directions(satellite, v_inertial, k_inertial, n_body)
    t = np.arange(n + 1) * h
    s_d, s_d_dot, s_d_ddot = (np.asarray(x, dtype=np.float64) for x in reference.evaluate(t))
    q = np.asarray(q0, dtype=np.float64)
    q = q / np.linalg.norm(q)
    w = np.asarray(w0, dtype=np.float64).copy()
    out_q = np.empty((n + 1, 4))
    out_w = np.empty((n + 1, 3))
    tau_cmd = np.empty((n + 1, 3))
    tau_app = np.empty((n + 1, 3))
    s_eff = np.empty(n + 1)
    v2 = np.empty(n + 1)
    for k in range(n + 1):
        terms = law(float(t[k]), q, w, float(s_d[k]), float(s_d_dot[k]), float(s_d_ddot[k]))
        cmd = terms.tau
        app = cmd if torque_limit is None else np.clip(cmd, -torque_limit, torque_limit)
        out_q[k], out_w[k] = q, w
        tau_cmd[k], tau_app[k] = cmd, app
        s_eff[k], v2[k] = terms.s_eff, terms.v2
        if k < n:
            q, w = rk4_step(q, w, app, inertia, inertia_inv, h)
    v_body = np.array([body_vector(qk, vi) for qk in out_q])
    k_body = np.array([body_vector(qk, ki) for qk in out_q])
    e_s = np.array([sun_error(vb, kb, nb) for vb, kb in zip(v_body, k_body, strict=True)])
    proj = np.array([sun_projection(nb, kb) for kb in k_body])
    mode = np.array([satellite.visibility_mode(vb) for vb in v_body], dtype=np.int64)
    return ClosedLoopTrajectory(
        t=t,
        q=out_q,
        w=out_w,
        tau_cmd=tau_cmd,
        tau=tau_app,
        s_eff=s_eff,
        s_d=s_d,
        e_e=s_d - s_eff,
        e_s=e_s,
        sun_projection=proj,
        v2=v2,
        mode=mode,
        v_body=v_body,
        torque_limit=torque_limit,
    )
