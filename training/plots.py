"""Figures of ``seff-gym evaluate`` (matplotlib, Agg backend, atomic PNG writes).

* ``learning_curves.png``: per env, the mean evaluation return of each algorithm against
  env steps (from the shipped ``evaluations.npz``), with a 95 % bootstrap band over
  training seeds, and the return level of that env's backstepping baseline on the
  evaluation episodes as a horizontal line;
* ``traces_<env-short>.png``: S_eff against S_d [cm^2] over the paper's case of that env,
  one panel per policy (all training seeds of an algorithm overlaid);
* ``chattering_vs_error.png``: torque total variation per second (headline chattering
  metric) against RMS e_e, one point per env x policy x seed.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np

from seff_gym.io import atomic_write_bytes

from .artifacts import ShippedAgent, env_short
from .stats import bootstrap_mean_ci_over_seeds

__all__ = ["write_plots", "learning_curves", "paper_traces", "chattering_scatter"]

_COLORS = {
    "backstepping-tracking": "tab:blue",
    "backstepping-sun": "tab:cyan",
    "ppo": "tab:orange",
    "sac": "tab:green",
    "zero": "tab:gray",
    "random": "tab:red",
}
_BASELINE_OF = {
    "seff_gym/SeffTracking-v0": "backstepping-tracking",
    "seff_gym/SeffSunTracking-v0": "backstepping-sun",
}


def _save(fig: Any, path: Path) -> Path:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())


def _figure(nrows: int, ncols: int, size: tuple[float, float]) -> tuple[Any, np.ndarray]:
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(nrows, ncols, figsize=size, squeeze=False)
    return fig, axes


def learning_curves(
    path: Path, rows: list[dict[str, Any]], agents: list[ShippedAgent], envs: tuple[str, ...]
) -> Path | None:
    """Learning curves with bootstrap bands; None when no agent has ``evaluations.npz``."""
    with_curves = [a for a in agents if a.evaluations_path is not None]
    if not with_curves:
        return None
    fig, axes = _figure(1, len(envs), (6.0 * len(envs), 4.2))
    for ax, env_id in zip(axes[0], envs, strict=True):
        for algo in ("ppo", "sac"):
            curves = []
            for a in with_curves:
                if a.env_id != env_id or a.algo != algo:
                    continue
                with np.load(a.evaluations_path) as d:
                    curves.append((d["timesteps"].astype(float), d["results"].mean(axis=1)))
            if not curves:
                continue
            x_max = min(c[0][-1] for c in curves)
            grid = np.unique(np.concatenate([c[0][c[0] <= x_max] for c in curves]))
            ys = np.array([np.interp(grid, x, y) for x, y in curves])
            mean, lo, hi = bootstrap_mean_ci_over_seeds(ys, seed=0)
            color = _COLORS[algo]
            n = len(curves)
            ax.plot(
                grid, mean, color=color, label=f"{algo.upper()} ({n} seed{'s' if n > 1 else ''})"
            )
            ax.fill_between(grid, lo, hi, color=color, alpha=0.25, linewidth=0)
        for r in rows:
            if r["env"] == env_id and r["policy"] == _BASELINE_OF.get(env_id):
                ax.axhline(
                    r["return"],
                    color=_COLORS[r["policy"]],
                    ls="--",
                    label=f"{r['policy']} (evaluation episodes)",
                )
            if r["env"] == env_id and r["policy"] == "zero":
                ax.axhline(r["return"], color=_COLORS["zero"], ls=":", label="zero torque")
        ax.set_title(env_short(env_id))
        ax.set_xlabel("env steps")
        ax.set_ylabel("evaluation return (mean over episodes)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def paper_traces(path: Path, env_id: str, traces: dict[str, list[tuple[Any, Any]]]) -> Path:
    """S_eff vs S_d on the paper's case, one panel per policy."""
    names = list(traces)
    ncols = min(3, max(1, len(names)))
    nrows = int(np.ceil(len(names) / ncols)) if names else 1
    fig, axes = _figure(nrows, ncols, (5.0 * ncols, 3.2 * nrows))
    flat = axes.ravel()
    for ax, name in zip(flat, names, strict=False):
        runs = traces[name]
        ref = runs[0][1]
        ax.plot(ref.t, ref.S_d * 1e4, color="k", ls="--", lw=1.2, label="S_d")
        for seed, tr in runs:
            label = "S_eff" if seed is None else f"S_eff seed {seed}"
            ax.plot(
                tr.t,
                tr.S_eff * 1e4,
                color=_COLORS.get(name, "tab:purple"),
                lw=1.0,
                alpha=0.9 if len(runs) == 1 else 0.6,
                label=label,
            )
        ax.set_title(name)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("area [cm²]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
    for ax in flat[len(names) :]:
        ax.axis("off")
    fig.suptitle(f"{env_short(env_id)}: the paper's case")
    fig.tight_layout()
    return _save(fig, path)


def chattering_scatter(path: Path, rows: list[dict[str, Any]], envs: tuple[str, ...]) -> Path:
    """Torque TV per second against RMS e_e, one point per row."""
    fig, axes = _figure(1, len(envs), (5.5 * len(envs), 4.2))
    for ax, env_id in zip(axes[0], envs, strict=True):
        seen = set()
        for r in rows:
            if r["env"] != env_id:
                continue
            x, y = r["rms_e_e_cm2"], r["torque_tv_per_s"]
            if x is None or y is None:
                continue
            name = r["policy"]
            ax.scatter(
                [x],
                [max(y, 1e-9)],
                color=_COLORS.get(name, "tab:purple"),
                label=None if name in seen else name,
                s=36,
                marker="o" if r["seed"] is None else "^",
            )
            seen.add(name)
        ax.set_yscale("log")
        ax.set_xlabel("RMS e_e [cm²] (lower: better tracking)")
        ax.set_ylabel("torque TV [N m/s] (lower: less chattering)")
        ax.set_title(env_short(env_id))
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def write_plots(
    folder: Path,
    rows: list[dict[str, Any]],
    traces: dict[str, dict[str, list[tuple[Any, Any]]]],
    agents: list[ShippedAgent],
    envs: tuple[str, ...],
) -> list[Path]:
    """All figures into ``folder``; returns the paths written."""
    folder = Path(folder)
    out = []
    lc = learning_curves(folder / "learning_curves.png", rows, agents, envs)
    if lc is not None:
        out.append(lc)
    for env_id in envs:
        if traces.get(env_id):
            out.append(
                paper_traces(folder / f"traces_{env_short(env_id)}.png", env_id, traces[env_id])
            )
    if rows:
        out.append(chattering_scatter(folder / "chattering_vs_error.png", rows, envs))
    return out
