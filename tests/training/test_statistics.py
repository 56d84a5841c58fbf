"""Protocol-v2 statistics against hand-computed values."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from training.statistics import (
    iqm,
    performance_profile,
    probability_of_improvement,
    stratified_bootstrap_ci,
    stratified_bootstrap_replicates,
)


def test_iqm_by_hand():
    assert iqm([1, 2, 3, 4, 5, 6, 7, 8]) == 4.5  # drop 1, 2 and 7, 8
    assert iqm([10, 1, 2, 3, 100]) == 5.0  # n = 5: drop one each end -> mean(2, 3, 10)
    assert iqm([3.0]) == 3.0 and iqm([1, 2, 3]) == 2.0  # n < 4: nothing dropped
    # a matrix pools all runs of all tasks; a mapping allows unequal run counts
    assert iqm([[1, 5], [2, 6], [3, 7], [4, 8]]) == 4.5
    assert iqm({"a": [1, 2, 3], "b": [4, 5, 6, 7, 8]}) == 4.5
    # robust to one outlier, unlike the mean
    assert iqm([1, 2, 3, 4, 5, 6, 7, 1e9]) == 4.5


def test_bad_scores_raise():
    for bad in ([], [[1.0, np.nan]], np.zeros((2, 2, 2)), {"a": []}):
        with pytest.raises(ValueError, match="scores"):
            iqm(bad)
    with pytest.raises(ValueError, match="statistic"):
        stratified_bootstrap_ci([1, 2], "max")
    with pytest.raises(ValueError, match="confidence"):
        stratified_bootstrap_ci([1, 2], confidence=1.0)
    with pytest.raises(ValueError, match="n_boot"):
        stratified_bootstrap_replicates([1, 2], n_boot=0)
    with pytest.raises(ValueError, match="same tasks"):
        probability_of_improvement([[1, 2]], [[1, 2, 3]])


def test_bootstrap_is_stratified_per_task():
    """Task A's runs all score 0 and task B's all 10: a stratified resample always holds
    three of each, so the pooled mean is exactly 5 in every replicate (a pooled,
    unstratified bootstrap would vary between 0 and 10)."""
    scores = {"A": [0.0, 0.0, 0.0], "B": [10.0, 10.0, 10.0]}
    reps = stratified_bootstrap_replicates(scores, "mean", n_boot=500, seed=3)
    assert np.all(reps == 5.0)
    assert stratified_bootstrap_ci(scores, "mean") == (5.0, 5.0, 5.0)


def test_bootstrap_distribution_by_hand():
    """One task, runs [0, 1]: a resample's mean is 0, 1/2 or 1 with probabilities 1/4,
    1/2, 1/4, so the 95 % percentile interval is [0, 1]; with runs [0, 0, 1] and the
    median, P(median = 1) = P(at least two 1s) = 3 (1/3)^2 (2/3) + (1/3)^3 = 7/27."""
    reps = stratified_bootstrap_replicates([0.0, 1.0], "mean", n_boot=20_000, seed=0)
    values, counts = np.unique(reps, return_counts=True)
    assert values.tolist() == [0.0, 0.5, 1.0]
    assert counts / counts.sum() == pytest.approx([0.25, 0.5, 0.25], abs=0.01)
    assert stratified_bootstrap_ci([0.0, 1.0], "mean", n_boot=20_000) == (0.5, 0.0, 1.0)
    med = stratified_bootstrap_replicates([0.0, 0.0, 1.0], "median", n_boot=20_000, seed=1)
    assert np.mean(med == 1.0) == pytest.approx(7 / 27, abs=0.01)


def test_bootstrap_is_seeded_and_iqm_default():
    rng = np.random.default_rng(0)
    scores = rng.normal(size=(5, 3))
    a = stratified_bootstrap_ci(scores, seed=4)
    assert a == stratified_bootstrap_ci(scores, seed=4)
    assert a != stratified_bootstrap_ci(scores, seed=5)
    est, lo, hi = a
    assert est == iqm(scores) and lo < est < hi


def test_performance_profile_by_hand():
    # RMS errors, lower is better: fraction of runs <= tau
    prof = performance_profile([0.1, 0.2, 0.3, 0.4], [0.05, 0.15, 0.3, 1.0])
    assert prof.tolist() == [0.0, 0.25, 0.75, 1.0]
    # returns, higher is better: fraction of runs > tau (rliable's convention)
    prof = performance_profile([0.1, 0.2, 0.3, 0.4], [0.2], lower_is_better=False)
    assert prof.tolist() == [0.5]
    # averaged over tasks, each task weighing the same: task a 1/2, task b 1/4
    prof = performance_profile({"a": [1, 3], "b": [1, 3, 3, 3]}, [2])
    assert prof.tolist() == [pytest.approx(0.375)]
    p, lo, hi = performance_profile([[0.1], [0.2], [0.3], [0.4]], [0.25], n_boot=4000)
    assert p.tolist() == [0.5] and lo[0] < 0.5 < hi[0]
    with pytest.raises(ValueError, match="taus"):
        performance_profile([1.0], [])


def test_probability_of_improvement_by_hand():
    assert probability_of_improvement([1, 2, 3], [2, 2]) == 0.5  # 2 wins, 2 ties, 2 losses
    assert probability_of_improvement([3, 4], [1, 2]) == 1.0
    assert probability_of_improvement([1, 3], [2]) == 0.5
    assert probability_of_improvement([1, 2, 3], [2, 2], lower_is_better=True) == 0.5
    assert probability_of_improvement([1, 2], [3, 4], lower_is_better=True) == 1.0
    # two tasks, averaged: task 1 has 2 > 1 (P = 1), task 2 has 5 = 5 (a tie, P = 1/2)
    assert probability_of_improvement([[2, 5]], [[1, 5]]) == 0.75
    # matches the Mann-Whitney count by brute force
    rng = np.random.default_rng(2)
    x, y = rng.integers(0, 5, 7), rng.integers(0, 5, 6)
    wins = sum((a > b) + 0.5 * (a == b) for a, b in itertools.product(x, y))
    assert probability_of_improvement(x, y) == pytest.approx(wins / 42)
    p, lo, hi = probability_of_improvement(x, y, n_boot=2000, seed=1)
    assert lo <= p <= hi and 0.0 <= lo and hi <= 1.0
    assert probability_of_improvement(x, y, n_boot=2000, seed=1) == (p, lo, hi)
