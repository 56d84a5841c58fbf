"""Metrics of a formation episode (pure NumPy), for ``DragFormation-v0``.

From the per-step series of an episode (the environment's ``info``):

* ``final_position_error_m``: ``|r - r*|`` at the end;
* ``final_drift_rate_m_s``: ``|-3 (y' + 2 n x)|`` at the end, the secular along-track
  drift of the HCW relative orbit;
* ``time_to_converge_h``: the first time after which the position error stays below
  ``tol_position`` (50 m) and the drift below ``tol_drift`` (1 mm/s, 86 m/day) until the
  end; ``nan`` if it never does;
* ``command_tv_m2``: total variation of the area command ``sum |S_c,k+1 - S_c,k|``
  [m^2] (cm^2 in :func:`formation_metrics`'s ``_cm2`` key), what the attitude loop must
  follow;
* ``altitude_loss_leader_m``, ``altitude_loss_follower_m``: what drag cost each satellite
  over the episode (differential drag is not free: both decay).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["FORMATION_METRIC_KEYS", "time_to_converge", "formation_metrics"]

FORMATION_METRIC_KEYS: tuple[str, ...] = (
    "final_position_error_m",
    "final_drift_rate_m_s",
    "time_to_converge_h",
    "command_tv_cm2",
    "altitude_loss_leader_m",
    "altitude_loss_follower_m",
)
"""Keys of :func:`formation_metrics`, in order."""


def time_to_converge(
    t: ArrayLike,
    position_error: ArrayLike,
    drift_rate: ArrayLike,
    tol_position: float,
    tol_drift: float,
) -> float:
    """First time [s] from which both errors stay within tolerance to the end; nan if never."""
    t = np.asarray(t, dtype=np.float64)
    ok = (np.abs(np.asarray(position_error)) < tol_position) & (
        np.abs(np.asarray(drift_rate)) < tol_drift
    )
    if ok.size == 0 or not ok[-1]:
        return math.nan
    bad = np.flatnonzero(~ok)
    return float(t[0] if bad.size == 0 else t[bad[-1] + 1])


def formation_metrics(
    t: ArrayLike,
    position_error: ArrayLike,
    drift_rate: ArrayLike,
    command: ArrayLike,
    altitude_loss_leader: float,
    altitude_loss_follower: float,
    tol_position: float = 50.0,
    tol_drift: float = 1e-3,
) -> dict[str, float]:
    """The :data:`FORMATION_METRIC_KEYS` of one episode (series sampled per step, SI)."""
    pe = np.asarray(position_error, dtype=np.float64)
    dr = np.asarray(drift_rate, dtype=np.float64)
    cmd = np.asarray(command, dtype=np.float64)
    if not (pe.shape == dr.shape == cmd.shape == np.shape(t)) or pe.size == 0:
        raise ValueError("t, position_error, drift_rate and command must be equal-length series")
    ttc = time_to_converge(t, pe, dr, tol_position, tol_drift)
    return {
        "final_position_error_m": float(pe[-1]),
        "final_drift_rate_m_s": float(abs(dr[-1])),
        "time_to_converge_h": ttc / 3600.0,
        "command_tv_cm2": float(np.sum(np.abs(np.diff(cmd)))) * 1e4,
        "altitude_loss_leader_m": float(altitude_loss_leader),
        "altitude_loss_follower_m": float(altitude_loss_follower),
    }
