"""Tracking and chattering metrics of a recorded trajectory (pure NumPy).

The paper (Section 5) reports that its tracking law chatters once the state slides along a
switching surface of ``G`` (docs/physics.md "The paper's cases": case 1 below about
200 cm^2). These metrics quantify that, on a trajectory sampled at times ``t`` (normally a
uniform step ``dt``; the torque is held constant over each step):

* **Headline chattering metric: torque total variation per second**
  ``TV/T = sum_k |tau_{k+1} - tau_k|_1 / T`` [N m/s] (:func:`torque_total_variation_rate`).
  It grows with both the amplitude and the frequency of torque switching (a square wave of
  amplitude A switching f times per second gives ``2 A f``), is defined for any sampling
  (uniform or not, no window or cutoff to choose), is zero for constant torque and small
  for smooth torque, and is what reaction-wheel/actuator wear follows.
* High-frequency energy ratio (:func:`torque_hf_ratio`): share of the mean-removed torque's
  spectral energy above ``hf_cutoff_hz`` (default 2 Hz, ten times above the paper's
  0.05 Hz reference, well below the 50 Hz Nyquist frequency of ``h = 0.01`` s). Needs
  uniform sampling; it measures *how* spiky the torque is, independent of its size.
* Face-visibility mode switches per second (:func:`mode_switches_per_s`): changes of an
  integer mode id (e.g. which faces are in the silhouette, i.e. which ``G_i`` is active).
* Tracking: RMS and max ``|e_e|`` reported in cm^2 (inputs in m^2, docs/physics.md "Conventions"),
  RMS ``e_s``, mean Sun projection ``n^b . k^b``; control effort ``int |tau|^2 dt``
  [N^2 m^2 s]; saturation fraction.

``T = t[-1] - t[0]`` throughout. :func:`trajectory_metrics` returns all of them with stable
keys; a metric whose input was not given is ``nan``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "METRIC_KEYS",
    "torque_total_variation_rate",
    "torque_hf_ratio",
    "mode_switches_per_s",
    "rms",
    "max_abs",
    "control_effort",
    "saturation_fraction",
    "trajectory_metrics",
]

M2_TO_CM2 = 1e4

METRIC_KEYS: tuple[str, ...] = (
    "rms_e_e_cm2",
    "max_abs_e_e_cm2",
    "max_abs_torque_Nm",
    "rms_e_s",
    "mean_sun_projection",
    "torque_tv_per_s",
    "torque_hf_ratio",
    "mode_switches_per_s",
    "effort_N2m2s",
    "saturation_fraction",
)
"""Keys of :func:`trajectory_metrics`, in order."""


def _as_time(t: ArrayLike) -> NDArray[np.float64]:
    arr = np.asarray(t, dtype=np.float64)
    if arr.ndim != 1:
        raise ValueError(f"t must be one-dimensional, got shape {arr.shape}")
    if arr.size < 2:
        raise ValueError(f"t needs at least 2 samples, got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("t contains NaN or inf")
    if np.any(np.diff(arr) <= 0):
        raise ValueError("t must be strictly increasing")
    return arr


def _as_series(name: str, x: ArrayLike, n: int, *, vector: bool = False) -> NDArray[np.float64]:
    arr = np.asarray(x, dtype=np.float64)
    if vector and arr.ndim == 1:
        arr = arr[:, None]
    want = 2 if vector else 1
    if arr.ndim != want:
        raise ValueError(f"{name} must be {want}-dimensional, got shape {arr.shape}")
    if arr.shape[0] != n:
        raise ValueError(f"{name} has {arr.shape[0]} samples but t has {n}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or inf")
    return arr


def _duration(t: NDArray[np.float64]) -> float:
    return float(t[-1] - t[0])


def torque_total_variation_rate(t: ArrayLike, tau: ArrayLike) -> float:
    """Torque total variation per second ``sum_k |tau_{k+1} - tau_k|_1 / T`` [N m/s].

    Parameters
    ----------
    t : array_like, shape (N,)
        Strictly increasing sample times [s], ``N >= 2``.
    tau : array_like, shape (N,) or (N, m)
        Torque samples [N m].

    Returns
    -------
    float
        Total variation divided by ``T = t[-1] - t[0]``.
    """
    tt = _as_time(t)
    x = _as_series("tau", tau, tt.size, vector=True)
    return float(np.abs(np.diff(x, axis=0)).sum() / _duration(tt))


def torque_hf_ratio(t: ArrayLike, tau: ArrayLike, cutoff_hz: float = 2.0) -> float:
    """Fraction of the mean-removed torque energy at frequencies strictly above a cutoff.

    Computed per axis from the one-sided FFT (Parseval-weighted: interior bins count twice)
    and summed over axes: ``sum_axes E(f > cutoff) / sum_axes E(f > 0)``.

    Parameters
    ----------
    t : array_like, shape (N,)
        Uniformly spaced sample times [s] (relative spacing error below 1e-6).
    tau : array_like, shape (N,) or (N, m)
        Torque samples [N m].
    cutoff_hz : float, optional
        Cutoff frequency [Hz] (> 0).

    Returns
    -------
    float
        Ratio in [0, 1]; 0 for a constant torque (an axis whose deviation from its mean
        is below 1e-12 of its magnitude counts as constant).

    Raises
    ------
    ValueError
        For non-uniform sampling, a nonpositive cutoff or bad inputs.
    """
    tt = _as_time(t)
    x = _as_series("tau", tau, tt.size, vector=True)
    if not (np.isfinite(cutoff_hz) and cutoff_hz > 0):
        raise ValueError(f"cutoff_hz must be > 0, got {cutoff_hz!r}")
    dts = np.diff(tt)
    dt = float(dts.mean())
    if np.max(np.abs(dts - dt)) > 1e-6 * dt:
        raise ValueError("t must be uniformly spaced for torque_hf_ratio")
    n = tt.size
    r = x - x.mean(axis=0)
    # axes that are constant up to round-off of the mean carry no energy
    r[:, np.max(np.abs(r), axis=0) <= 1e-12 * np.max(np.abs(x), axis=0)] = 0.0
    spec = np.abs(np.fft.rfft(r, axis=0)) ** 2
    freqs = np.fft.rfftfreq(n, d=dt)
    weight = np.full(freqs.size, 2.0)
    weight[0] = 1.0
    if n % 2 == 0:
        weight[-1] = 1.0
    energy = spec * weight[:, None]
    total = float(energy.sum())
    if total <= 0.0:
        return 0.0
    return float(energy[freqs > cutoff_hz].sum() / total)


def mode_switches_per_s(t: ArrayLike, mode: ArrayLike) -> float:
    """Number of changes of an integer mode id per second.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times [s].
    mode : array_like of int, shape (N,)
        Mode id per sample (e.g. a bit mask of the faces in the silhouette).

    Returns
    -------
    float
        ``count(mode[k+1] != mode[k]) / T`` [1/s].
    """
    tt = _as_time(t)
    m = np.asarray(mode)
    if m.ndim != 1 or m.shape[0] != tt.size:
        raise ValueError(f"mode must have shape ({tt.size},), got {m.shape}")
    if m.dtype.kind == "f" and not np.all(np.isfinite(m)):
        raise ValueError("mode contains NaN or inf")
    return float(np.count_nonzero(m[1:] != m[:-1]) / _duration(tt))


def rms(x: ArrayLike) -> float:
    """Root mean square over all samples (and components).

    Parameters
    ----------
    x : array_like
        Samples (no NaN).

    Returns
    -------
    float
        ``sqrt(mean(x^2))``.
    """
    arr = np.asarray(x, dtype=np.float64)
    if arr.size == 0 or not np.all(np.isfinite(arr)):
        raise ValueError("x must be non-empty and finite")
    return float(np.sqrt(np.mean(arr**2)))


def max_abs(x: ArrayLike) -> float:
    """Maximum absolute value over all samples (and components).

    Parameters
    ----------
    x : array_like
        Samples (no NaN).

    Returns
    -------
    float
        ``max |x|``.
    """
    arr = np.asarray(x, dtype=np.float64)
    if arr.size == 0 or not np.all(np.isfinite(arr)):
        raise ValueError("x must be non-empty and finite")
    return float(np.max(np.abs(arr)))


def control_effort(t: ArrayLike, tau: ArrayLike) -> float:
    """Control effort ``int |tau|^2 dt`` [N^2 m^2 s] for zero-order-hold torque.

    ``tau[k]`` is held over ``[t[k], t[k+1])``, so the last sample does not contribute:
    ``sum_{k < N-1} |tau_k|^2 (t_{k+1} - t_k)``.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times [s].
    tau : array_like, shape (N,) or (N, m)
        Torque samples [N m].

    Returns
    -------
    float
        Effort integral.
    """
    tt = _as_time(t)
    x = _as_series("tau", tau, tt.size, vector=True)
    return float(np.sum(np.sum(x[:-1] ** 2, axis=1) * np.diff(tt)))


def saturation_fraction(
    tau: ArrayLike, torque_limit: float | ArrayLike, rtol: float = 1e-9
) -> float:
    """Fraction of samples where any torque component is at (or beyond) its limit.

    Parameters
    ----------
    tau : array_like, shape (N,) or (N, m)
        Torque samples [N m].
    torque_limit : float or array_like, shape (m,)
        Positive limit(s) [N m]; component ``i`` is saturated when
        ``|tau_i| >= limit_i (1 - rtol)``.
    rtol : float, optional
        Relative tolerance for "at the limit".

    Returns
    -------
    float
        Value in [0, 1].
    """
    x = np.asarray(tau, dtype=np.float64)
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2 or x.shape[0] == 0:
        raise ValueError(f"tau must have shape (N,) or (N, m), got {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError("tau contains NaN or inf")
    lim = np.broadcast_to(np.asarray(torque_limit, dtype=np.float64), (x.shape[1],))
    if not np.all(np.isfinite(lim)) or np.any(lim <= 0):
        raise ValueError(f"torque_limit must be positive and finite, got {torque_limit!r}")
    sat = np.any(np.abs(x) >= lim * (1.0 - rtol), axis=1)
    return float(np.mean(sat))


def trajectory_metrics(
    t: ArrayLike,
    e_e: ArrayLike,
    tau: ArrayLike,
    *,
    e_s: ArrayLike | None = None,
    sun_projection: ArrayLike | None = None,
    mode: ArrayLike | None = None,
    torque_limit: float | ArrayLike | None = None,
    hf_cutoff_hz: float = 2.0,
) -> dict[str, float]:
    """All metrics of one trajectory, keyed by :data:`METRIC_KEYS`.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times [s], strictly increasing, ``N >= 2`` (uniform for the HF ratio;
        otherwise ``torque_hf_ratio`` is ``nan``).
    e_e : array_like, shape (N,)
        Area error ``S_d - S_eff`` [m^2].
    tau : array_like, shape (N,) or (N, m)
        Applied torque [N m].
    e_s : array_like, shape (N,), optional
        Sun-pointing error.
    sun_projection : array_like, shape (N,), optional
        Panels' Sun projection ``n^b . k^b``.
    mode : array_like of int, shape (N,), optional
        Face-visibility mode id.
    torque_limit : float or array_like, optional
        Actuator limit [N m] for the saturation fraction.
    hf_cutoff_hz : float, optional
        Cutoff of the high-frequency energy ratio [Hz].

    Returns
    -------
    dict of str to float
        ``rms_e_e_cm2``, ``max_abs_e_e_cm2``, ``max_abs_torque_Nm``, ``rms_e_s``,
        ``mean_sun_projection``, ``torque_tv_per_s``, ``torque_hf_ratio``,
        ``mode_switches_per_s``, ``effort_N2m2s``, ``saturation_fraction``; ``nan`` where
        the needed input is missing.

    Raises
    ------
    ValueError
        For mismatched lengths, fewer than 2 samples or NaN/inf in any input.
    """
    tt = _as_time(t)
    n = tt.size
    ee = _as_series("e_e", e_e, n)
    x = _as_series("tau", tau, n, vector=True)
    nan = float("nan")
    out: dict[str, float] = dict.fromkeys(METRIC_KEYS, nan)
    out["rms_e_e_cm2"] = rms(ee) * M2_TO_CM2
    out["max_abs_e_e_cm2"] = max_abs(ee) * M2_TO_CM2
    out["max_abs_torque_Nm"] = max_abs(x)
    out["torque_tv_per_s"] = torque_total_variation_rate(tt, x)
    out["effort_N2m2s"] = control_effort(tt, x)
    dts = np.diff(tt)
    if np.max(np.abs(dts - dts.mean())) <= 1e-6 * dts.mean():
        out["torque_hf_ratio"] = torque_hf_ratio(tt, x, hf_cutoff_hz)
    elif not (np.isfinite(hf_cutoff_hz) and hf_cutoff_hz > 0):
        raise ValueError(f"hf_cutoff_hz must be > 0, got {hf_cutoff_hz!r}")
    if e_s is not None:
        out["rms_e_s"] = rms(_as_series("e_s", e_s, n))
    if sun_projection is not None:
        out["mean_sun_projection"] = float(np.mean(_as_series("sun_projection", sun_projection, n)))
    if mode is not None:
        out["mode_switches_per_s"] = mode_switches_per_s(tt, mode)
    if torque_limit is not None:
        out["saturation_fraction"] = saturation_fraction(x, torque_limit)
    return out
