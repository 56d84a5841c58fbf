"""Tests for the learning-curve windows (training.curves)."""

from __future__ import annotations

import numpy as np
import pytest

from training.curves import continued_curve, main, window_means
from training.options import AGENTS_DIR, LONG_AGENTS_DIR


def _write(path, steps, results):
    np.savez(path, timesteps=np.asarray(steps), results=np.asarray(results, float))
    return path


def test_window_means_average_each_window_and_keep_the_overshoot_in_the_last():
    steps = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.5])
    means = np.array([10.0, 20.0, 30.0, 40.0, 50.0, 70.0])
    got = window_means(steps, means, [0.0, 2.0, 3.0, 5.0, 6.0])
    assert got[:3] == [15.0, 30.0, 45.0]
    assert got[3] == 70.0  # (5, 6] is empty, but 6.5 lies past the budget's end
    assert np.isnan(window_means(steps, means, [10.0, 11.0, 12.0])[0])


def test_a_continued_run_follows_its_first_part(tmp_path):
    a = _write(tmp_path / "a.npz", [1, 2], [[1.0, 3.0], [5.0, 7.0]])
    b = _write(tmp_path / "b.npz", [3], [[9.0, 11.0]])
    steps, means = continued_curve(a, b)
    np.testing.assert_array_equal(steps, [1, 2, 3])
    np.testing.assert_array_equal(means, [2.0, 6.0, 10.0])
    with pytest.raises(ValueError, match="before the run before it ends"):
        continued_curve(b, a)
    bad = _write(tmp_path / "bad.npz", [1, 2], [1.0, 2.0])
    with pytest.raises(ValueError, match="n_evaluations"):
        continued_curve(bad)


def test_the_shipped_continuations_print_one_row_per_seed(capsys):
    """The table of docs/learning.md from the shipped agents: each row's first window is
    the mean return of the shipped agent's evaluations in (0.5, 1] M steps."""
    assert main(["--env", "SeffTracking-v0"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    seeds = sorted((LONG_AGENTS_DIR / "SeffTracking-v0" / "ppo").glob("seed*"))
    assert len(lines) == 2 + len(seeds) == 7
    with np.load(AGENTS_DIR / "SeffTracking-v0/ppo/seed0/evaluations.npz") as d:
        t, r = d["timesteps"], d["results"].mean(axis=1)
    first = float(r[(t > 0.5e6) & (t <= 1e6)].mean())
    assert lines[2].split("|")[2].strip() == f"{first:.1f}"


def test_runs_from_scratch_are_read_on_their_own(tmp_path, capsys):
    """``--from-scratch``: a run trained from the start to the longer budget is its own
    curve; without the flag the missing first part is an error, not a silent default."""
    run = tmp_path / "runs" / "SeffTracking-v0" / "sac" / "seed3"
    run.mkdir(parents=True)
    _write(run / "evaluations.npz", [1e5, 2e5, 3e5], [[10.0], [20.0], [40.0]])
    args = ["--env", "SeffTracking-v0", "--algo", "sac", "--continued", str(tmp_path / "runs")]
    assert main([*args, "--from-scratch", "--edges", "0", "0.15", "0.3"]) == 0
    assert capsys.readouterr().out.strip().splitlines()[2] == "| 3 | 10.0 | 30.0 |"
    assert main([*args, "--from-scratch", "--edges", "0", "0.3", "0.6", "1"]) == 0
    assert capsys.readouterr().out.strip().splitlines()[2] == "| 3 | 23.3 | - | - |"
    with pytest.raises((FileNotFoundError, OSError)):
        main([*args, "--shipped", str(tmp_path / "nowhere"), "--edges", "0", "0.3"])
