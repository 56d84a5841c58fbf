"""Interval estimates over training seeds: the stratified bootstrap of rliable, in NumPy.

Agarwal et al. (2021, "Deep RL at the edge of the statistical precipice", the rliable
library) estimate an aggregate score from a ``(runs x tasks)`` matrix and its 95 %
confidence interval with a *stratified* bootstrap: each replicate resamples the runs
(here: training seeds) with replacement independently within every task (here:
evaluation episode), recomputes the aggregate, and the interval is the 2.5-97.5
percentile range of the replicates (percentile bootstrap). With a single run there is
nothing to resample across seeds, and :func:`stratified_bootstrap_ci` falls back to
resampling the tasks (episodes) instead, which is what a single-seed policy's row
reports.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["stratified_bootstrap_ci", "bootstrap_mean_ci_over_seeds"]


def _nanmean(x: NDArray[np.float64], axis: int | tuple[int, ...] | None = None) -> NDArray:
    with np.errstate(invalid="ignore"):
        cnt = np.sum(np.isfinite(x), axis=axis)
        tot = np.sum(np.where(np.isfinite(x), x, 0.0), axis=axis)
        return np.where(cnt > 0, tot / np.maximum(cnt, 1), np.nan)


def stratified_bootstrap_ci(
    scores: ArrayLike,
    *,
    statistic: Callable[[NDArray[np.float64]], float] | None = None,
    n_boot: int = 2000,
    confidence: float = 0.95,
    seed: int = 0,
) -> tuple[float, float, float, str]:
    """Point estimate and percentile confidence interval of an aggregate score.

    Parameters
    ----------
    scores : array_like, shape (n_runs, n_tasks)
        One score per training seed (row) and evaluation episode (column). NaN entries are
        ignored by the default statistic.
    statistic : callable, optional
        Aggregate of a ``(n_runs, n_tasks)`` matrix; default: the mean of the finite
        entries (rows and columns are balanced, so this is the mean over seeds of the
        per-seed mean).
    n_boot : int
        Bootstrap replicates.
    confidence : float
        Coverage of the interval, in (0, 1).
    seed : int
        Seed of the resampling (the result is deterministic under it).

    Returns
    -------
    (estimate, low, high, method) :
        ``method`` is ``'stratified-bootstrap-over-seeds'`` with two or more runs,
        ``'bootstrap-over-episodes'`` with one run, ``'none'`` with a single number.
    """
    x = np.asarray(scores, dtype=np.float64)
    if x.ndim != 2 or x.size == 0:
        raise ValueError(f"scores must be a non-empty (n_runs, n_tasks) matrix, got {x.shape}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    if n_boot < 1:
        raise ValueError(f"n_boot must be >= 1, got {n_boot!r}")
    stat = statistic if statistic is not None else (lambda m: float(_nanmean(m)))
    est = float(stat(x))
    n_runs, n_tasks = x.shape
    if not np.any(np.isfinite(x)):
        return est, float("nan"), float("nan"), "none"
    rng = np.random.default_rng(seed)
    if n_runs >= 2:
        method = "stratified-bootstrap-over-seeds"
        idx = rng.integers(0, n_runs, size=(n_boot, n_runs, n_tasks))
        samples = x[idx, np.arange(n_tasks)[None, None, :]]  # (n_boot, n_runs, n_tasks)
    elif n_tasks >= 2:
        method = "bootstrap-over-episodes"
        idx = rng.integers(0, n_tasks, size=(n_boot, 1, n_tasks))
        samples = x[0][idx]
    else:
        return est, est, est, "none"
    if statistic is None:
        reps = _nanmean(samples, axis=(1, 2))
    else:
        reps = np.array([stat(s) for s in samples])
    reps = reps[np.isfinite(reps)]
    if reps.size == 0:
        return est, float("nan"), float("nan"), method
    alpha = (1.0 - confidence) / 2.0
    lo, hi = np.quantile(reps, [alpha, 1.0 - alpha])
    return est, float(lo), float(hi), method


def bootstrap_mean_ci_over_seeds(
    curves: ArrayLike, *, n_boot: int = 2000, confidence: float = 0.95, seed: int = 0
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Mean and percentile-bootstrap CI over seeds of learning curves.

    Parameters
    ----------
    curves : array_like, shape (n_seeds, n_points)
        One curve per seed on a common x grid.

    Returns
    -------
    (mean, low, high) : arrays of shape (n_points,)
        With one seed ``low = high = mean``.
    """
    c = np.asarray(curves, dtype=np.float64)
    if c.ndim != 2 or c.size == 0:
        raise ValueError(f"curves must be (n_seeds, n_points), got {c.shape}")
    mean = c.mean(axis=0)
    if c.shape[0] < 2:
        return mean, mean.copy(), mean.copy()
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, c.shape[0], size=(n_boot, c.shape[0]))
    reps = c[idx].mean(axis=1)  # (n_boot, n_points)
    alpha = (1.0 - confidence) / 2.0
    lo, hi = np.quantile(reps, [alpha, 1.0 - alpha], axis=0)
    return mean, lo, hi
