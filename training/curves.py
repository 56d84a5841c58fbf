"""Where a learning curve flattens: evaluation returns averaged over windows of steps.

A run's ``evaluations.npz`` (SB3's ``EvalCallback``: ``timesteps`` and the return of each
evaluation episode, ``results``) holds its learning curve. A run continued to a longer
budget (``seff-gym train --resume``) has its own file from the step it resumed at; the
curve of the whole run is the shipped agent's file then the continued one's.
:func:`window_means` averages the mean evaluation return over windows of steps, which is
how ``docs/learning.md`` reports where the curves flatten::

    python -m training.curves --env SeffTracking-v0 --continued training/long_agents \\
        --edges 0.5 1 1.5 2.5 3.5 4.5 5

prints one row per seed (a markdown table, ``-`` for a window that a shorter run does not
reach); ``--from-scratch`` reads runs trained from the start to the longer budget
(``--continued runs/sac_long --algo sac``) on their own. Nothing
is unpickled (``allow_pickle=False``).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from training.options import AGENTS_DIR, LONG_AGENTS_DIR

__all__ = ["continued_curve", "window_means", "main"]


def _curve(path: Path) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    with np.load(path, allow_pickle=False) as data:
        steps = np.asarray(data["timesteps"], np.float64)
        results = np.asarray(data["results"], np.float64)
    if results.ndim != 2 or results.shape[0] != steps.shape[0]:
        raise ValueError(f"{path}: results must be (n_evaluations, n_episodes)")
    return steps, results.mean(axis=1)


def continued_curve(
    *paths: str | Path,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(timesteps, mean return)`` of the ``evaluations.npz`` files of one run and its
    continuations, in order; each file must start after the one before it ends."""
    steps: list[NDArray[np.float64]] = []
    means: list[NDArray[np.float64]] = []
    for path in paths:
        t, r = _curve(Path(path))
        if steps and t.size and t[0] <= steps[-1][-1]:
            raise ValueError(f"{path} starts at step {t[0]:.0f}, before the run before it ends")
        steps.append(t)
        means.append(r)
    return np.concatenate(steps), np.concatenate(means)


def window_means(
    steps: NDArray[np.float64], means: NDArray[np.float64], edges: Sequence[float]
) -> list[float]:
    """The mean of ``means`` over each window ``(edges[k], edges[k + 1]]`` of ``steps``,
    the last window open to the end (a run stops at the end of the rollout that crosses
    its budget, so its last evaluations can lie past it); NaN for an empty window."""
    out = []
    bounds = [*edges[:-1], np.inf]
    for lo, hi in zip(bounds[:-1], bounds[1:], strict=True):
        inside = (steps > lo) & (steps <= hi)
        out.append(float(means[inside].mean()) if inside.any() else float("nan"))
    return out


def main(argv: list[str] | None = None) -> int:
    """Print the window means of every seed of an id (see the module docstring)."""
    parser = argparse.ArgumentParser(prog="python -m training.curves")
    parser.add_argument("--env", required=True, help="short id, e.g. SeffTracking-v0")
    parser.add_argument("--algo", default="ppo")
    parser.add_argument("--shipped", type=Path, default=AGENTS_DIR, help="the first runs")
    parser.add_argument(
        "--continued", type=Path, default=LONG_AGENTS_DIR, help="their continuations"
    )
    parser.add_argument(
        "--from-scratch",
        action="store_true",
        help="the runs in --continued are whole runs, not continuations of --shipped ones",
    )
    parser.add_argument(
        "--edges", type=float, nargs="+", default=[0.5, 1, 1.5, 2.5, 3.5, 4.5, 5], help="M steps"
    )
    args = parser.parse_args(argv)
    edges = [e * 1e6 for e in args.edges]
    seeds = sorted((args.continued / args.env / args.algo).glob("seed*/evaluations.npz"))
    if not seeds:
        parser.error(f"no {args.continued}/{args.env}/{args.algo}/seed*/evaluations.npz")
    labels = [f"{a:g}-{b:g} M" for a, b in zip(args.edges[:-1], args.edges[1:], strict=True)]
    print("| seed | " + " | ".join(labels) + " |")
    print("|---|" + "---|" * len(labels))
    for continued in seeds:
        seed = continued.parent.name
        first = args.shipped / args.env / args.algo / seed / "evaluations.npz"
        parts = (continued,) if args.from_scratch else (first, continued)
        row = window_means(*continued_curve(*parts), edges)
        cells = ("-" if np.isnan(x) else f"{x:.1f}" for x in row)  # "-": past the run's end
        print(f"| {seed.removeprefix('seed')} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
