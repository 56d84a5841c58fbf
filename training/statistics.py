"""Evaluation protocol v2 statistics, in NumPy: IQM, stratified bootstrap, profiles, P(X > Y).

The estimators of Agarwal et al., "Deep Reinforcement Learning at the Edge of the
Statistical Precipice" (NeurIPS 2021), whose library (rliable) is archived. Scores come as
a ``(n_runs, n_tasks)`` matrix: one row per training seed, one column per task (an env id,
or an episode of a fixed set), or as a mapping ``task -> scores of its runs`` when the
tasks have different numbers of runs.

* :func:`iqm`: the interquartile mean, the mean of the middle 50 % of all scores (the
  ``floor(n / 4)`` smallest and largest dropped: ``scipy.stats.trim_mean(x, 0.25)``).
* :func:`stratified_bootstrap_ci`: percentile interval of an aggregate. Each replicate
  resamples the runs with replacement *within each task* (the strata), so every task
  keeps its number of runs.
* :func:`performance_profile`: for each threshold ``tau``, the fraction of runs whose
  score is at most ``tau`` (lower is better, e.g. RMS e_e) or above it (higher is
  better), averaged over tasks so each task weighs the same.
* :func:`probability_of_improvement`: ``P(X > Y) + P(X = Y) / 2`` over all pairs of a run
  of X and a run of Y (the Mann-Whitney U statistic over ``n m``), per task and averaged
  over tasks; with ``lower_is_better`` the event is ``X < Y``.

The evaluation table (``seff-gym evaluate``) reports means over training seeds with
:func:`seed_bootstrap_ci` (the same stratified bootstrap with the seeds as runs and the
episodes as strata, NaN-aware, falling back to resampling episodes for a single-seed
policy) and learning curves with :func:`bootstrap_mean_ci_over_seeds`.

All randomness comes from ``numpy.random.default_rng(seed)``: results are deterministic.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "iqm",
    "stratified_bootstrap_replicates",
    "stratified_bootstrap_ci",
    "performance_profile",
    "probability_of_improvement",
    "seed_bootstrap_ci",
    "bootstrap_mean_ci_over_seeds",
]

Scores = ArrayLike | Mapping[Any, ArrayLike]
"""A ``(n_runs, n_tasks)`` matrix, a 1-D array (one task) or ``{task: runs' scores}``."""


def _strata(scores: Scores, name: str = "scores") -> list[NDArray[np.float64]]:
    """One 1-D float array of run scores per task (ValueError on empty or non-finite)."""
    if isinstance(scores, Mapping):
        cols = [np.asarray(v, dtype=np.float64).reshape(-1) for v in scores.values()]
    else:
        x = np.asarray(scores, dtype=np.float64)
        if x.ndim == 1:
            x = x[:, None]
        if x.ndim != 2:
            raise ValueError(f"{name} must be (n_runs, n_tasks), 1-D or a mapping, got {x.shape}")
        cols = [x[:, j] for j in range(x.shape[1])]
    if not cols or any(c.size == 0 for c in cols):
        raise ValueError(f"{name} must have at least one task with at least one run")
    if not all(np.isfinite(c).all() for c in cols):
        raise ValueError(f"{name} must be finite (a NaN or inf would travel into the result)")
    return cols


def _trimmed_mean(x: NDArray[np.float64], axis: int = -1) -> NDArray[np.float64]:
    """Mean of the middle 50 % along ``axis`` (``floor(n / 4)`` cut at each end)."""
    n = x.shape[axis]
    k = n // 4
    s = np.sort(x, axis=axis)
    return np.take(s, np.arange(k, n - k), axis=axis).mean(axis=axis)


def iqm(scores: Scores) -> float:
    """Interquartile mean of all scores (every run of every task pooled).

    Example: ``iqm([1, 2, 3, 4, 5, 6, 7, 8]) = mean(3, 4, 5, 6) = 4.5``.
    """
    return float(_trimmed_mean(np.concatenate(_strata(scores))))


_STATISTICS: dict[str, Callable[[NDArray[np.float64]], NDArray[np.float64]]] = {
    "iqm": _trimmed_mean,
    "mean": lambda x: x.mean(axis=-1),
    "median": lambda x: np.median(x, axis=-1),
}


def stratified_bootstrap_replicates(
    scores: Scores, statistic: str = "iqm", *, n_boot: int = 2000, seed: int = 0
) -> NDArray[np.float64]:
    """``n_boot`` replicates of an aggregate under the stratified bootstrap.

    Replicate ``b`` draws, for every task independently, that task's ``n_runs`` scores
    with replacement from its own runs, pools them and applies ``statistic`` (``'iqm'``,
    ``'mean'`` or ``'median'`` of the pooled scores).
    """
    if statistic not in _STATISTICS:
        raise ValueError(f"statistic must be one of {sorted(_STATISTICS)}, got {statistic!r}")
    if isinstance(n_boot, bool) or int(n_boot) != n_boot or n_boot < 1:
        raise ValueError(f"n_boot must be a positive integer, got {n_boot!r}")
    cols = _strata(scores)
    rng = np.random.default_rng(seed)
    pooled = np.concatenate(
        [c[rng.integers(0, c.size, size=(int(n_boot), c.size))] for c in cols], axis=1
    )
    return _STATISTICS[statistic](pooled)


def stratified_bootstrap_ci(
    scores: Scores,
    statistic: str = "iqm",
    *,
    n_boot: int = 2000,
    confidence: float = 0.95,
    seed: int = 0,
) -> tuple[float, float, float]:
    """``(estimate, low, high)``: the aggregate and its percentile bootstrap interval.

    The interval is the ``(1 - confidence) / 2`` and ``(1 + confidence) / 2`` quantiles of
    :func:`stratified_bootstrap_replicates`. A task with one run contributes the same
    score to every replicate; with one run everywhere the interval has zero width.
    """
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    reps = stratified_bootstrap_replicates(scores, statistic, n_boot=n_boot, seed=seed)
    estimate = float(_STATISTICS[statistic](np.concatenate(_strata(scores))))
    alpha = (1.0 - confidence) / 2.0
    lo, hi = np.quantile(reps, [alpha, 1.0 - alpha])
    return estimate, float(lo), float(hi)


def performance_profile(
    scores: Scores,
    taus: ArrayLike,
    *,
    lower_is_better: bool = True,
    n_boot: int = 0,
    confidence: float = 0.95,
    seed: int = 0,
) -> NDArray[np.float64] | tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Fraction of runs reaching each threshold, averaged over tasks.

    With ``lower_is_better`` (an error such as RMS e_e) a run reaches ``tau`` when its
    score is ``<= tau``; otherwise when it is ``> tau`` (rliable's convention for
    returns). With ``n_boot > 0`` also the stratified-bootstrap band: returns
    ``(profile, low, high)``.
    """
    t = np.asarray(taus, dtype=np.float64).reshape(-1)
    if t.size == 0 or not np.isfinite(t).all():
        raise ValueError("taus must be a non-empty array of finite thresholds")
    cols = _strata(scores)

    def profile(columns: Sequence[NDArray[np.float64]]) -> NDArray[np.float64]:
        # columns: per task, (..., n_runs) -> (..., len(t)) fraction, then task mean
        fr = [
            ((c[..., None] <= t) if lower_is_better else (c[..., None] > t)).mean(axis=-2)
            for c in columns
        ]
        return np.mean(fr, axis=0)

    point = profile(cols)
    if not n_boot:
        return point
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    rng = np.random.default_rng(seed)
    reps = profile([c[rng.integers(0, c.size, size=(int(n_boot), c.size))] for c in cols])
    alpha = (1.0 - confidence) / 2.0
    lo, hi = np.quantile(reps, [alpha, 1.0 - alpha], axis=0)
    return point, lo, hi


def _poi_one(x: NDArray[np.float64], y: NDArray[np.float64], lower: bool) -> NDArray:
    """P(X better than Y) + P(tie) / 2 for run arrays ``(..., n)`` and ``(..., m)``."""
    d = x[..., :, None] - y[..., None, :]
    better = (d < 0) if lower else (d > 0)
    return better.mean(axis=(-2, -1)) + 0.5 * (d == 0).mean(axis=(-2, -1))


def probability_of_improvement(
    x: Scores,
    y: Scores,
    *,
    lower_is_better: bool = False,
    n_boot: int = 0,
    confidence: float = 0.95,
    seed: int = 0,
) -> float | tuple[float, float, float]:
    """Probability that a run of X beats a run of Y on a task, averaged over tasks.

    Per task ``P(X > Y) + P(X = Y) / 2`` over all ``n m`` pairs of runs (``X < Y`` with
    ``lower_is_better``); X and Y must have the same tasks (columns or mapping keys, in
    the same order). Example: X = [1, 2, 3], Y = [2, 2]: two wins, two ties, two losses
    of six pairs, P = (2 + 2 / 2) / 6 = 0.5. With ``n_boot > 0``, X's and Y's runs are
    resampled independently within each task: returns ``(p, low, high)``.
    """
    cx, cy = _strata(x, "x"), _strata(y, "y")
    if len(cx) != len(cy):
        raise ValueError(f"x and y must have the same tasks, got {len(cx)} and {len(cy)}")
    point = float(np.mean([_poi_one(a, b, lower_is_better) for a, b in zip(cx, cy, strict=True)]))
    if not n_boot:
        return point
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    rng = np.random.default_rng(seed)
    reps = np.mean(
        [
            _poi_one(
                a[rng.integers(0, a.size, size=(int(n_boot), a.size))],
                b[rng.integers(0, b.size, size=(int(n_boot), b.size))],
                lower_is_better,
            )
            for a, b in zip(cx, cy, strict=True)
        ],
        axis=0,
    )
    alpha = (1.0 - confidence) / 2.0
    lo, hi = np.quantile(reps, [alpha, 1.0 - alpha])
    return point, float(lo), float(hi)


# --------------------------------------------------------------------------- the table
def _nanmean(x: NDArray[np.float64], axis: int | tuple[int, ...] | None = None) -> NDArray:
    with np.errstate(invalid="ignore"):
        cnt = np.sum(np.isfinite(x), axis=axis)
        tot = np.sum(np.where(np.isfinite(x), x, 0.0), axis=axis)
        return np.where(cnt > 0, tot / np.maximum(cnt, 1), np.nan)


def seed_bootstrap_ci(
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
