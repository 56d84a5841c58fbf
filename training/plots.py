"""Figures of ``seff-gym evaluate`` (matplotlib, Agg backend, atomic PNG writes).

* ``learning_curves.png``: per env, the mean evaluation return of each algorithm against
  env steps (from the shipped ``evaluations.npz``), with a 95 % bootstrap band over
  training seeds, and the return level of that env's backstepping baseline on the
  evaluation episodes as a horizontal line;
* ``traces_<env-short>.png``: the paper's case of that env, one column per policy:
  S_eff against S_d [cm^2], on the Sun env also the Sun projection and e_s, and the
  largest torque component against the limit [mN m]; the training seeds of an algorithm
  are overlaid, each with its own line style and label;
* ``chattering_vs_error.png``: torque total variation per second (headline chattering
  metric) against RMS e_e, one point per env x policy x seed; the zero policy (TV = 0)
  is marked at the axis edge.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np

from seff_gym.io import atomic_write_bytes
from training.artifacts import ShippedAgent, env_short
from training.statistics import bootstrap_mean_ci_over_seeds

__all__ = ["write_plots", "learning_curves", "paper_traces", "chattering_scatter"]

_COLORS = {
    "backstepping-tracking": "tab:blue",
    "backstepping-sun": "tab:cyan",
    "backstepping-smooth": "tab:purple",
    "mppi": "tab:brown",
    "ppo": "tab:orange",
    "sac": "tab:green",
    "zero": "tab:gray",
    "random": "tab:red",
}


def _baseline_of(env_id: str) -> str:
    """The paper's law of an env's task: the Sun law where the task points at the Sun."""
    from seff_gym.envs import ENV_IDS

    return "backstepping-sun" if ENV_IDS[env_id].get("sun_pointing") else "backstepping-tracking"


def _save(fig: Any, path: Path) -> Path:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())


def _figure(
    nrows: int, ncols: int, size: tuple[float, float], sharey: str | bool = False
) -> tuple[Any, np.ndarray]:
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(nrows, ncols, figsize=size, squeeze=False, sharey=sharey)
    return fig, axes


def learning_curves(
    path: Path, rows: list[dict[str, Any]], agents: list[ShippedAgent], envs: tuple[str, ...]
) -> Path | None:
    """Learning curves with bootstrap bands; None when no agent of ``envs`` has
    ``evaluations.npz`` (so also when ``envs`` is empty)."""
    with_curves = [a for a in agents if a.evaluations_path is not None and a.env_id in envs]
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
            if r["env"] == env_id and r["policy"] == _baseline_of(env_id):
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


_SEED_STYLES: tuple[str, ...] = ("-", "--", ":", "-.")
"""Line style per training seed (in order), so that overlaid seeds stay apart."""


def _trace_rows(env_id: str) -> list[tuple[str, str]]:
    """``(quantity, y label)`` per panel row: the Sun env adds the Sun projection and e_s."""
    rows = [("area", "area [cm²]")]
    if "Sun" in env_id:
        rows += [("sun_projection", "Sun projection"), ("e_s", "e_s")]
    rows.append(("torque", "|τ|∞ [mN m]"))
    return rows


def _seed_label(seed: Any) -> str:
    return "" if seed is None else f"seed {seed}"


def paper_traces(
    path: Path,
    env_id: str,
    traces: dict[str, list[tuple[Any, Any]]],
    torque_limit: float | None = None,
) -> Path:
    """The paper's case, one column per policy: S_eff against S_d, the Sun projection and
    e_s (Sun env), and the largest torque component against the limit. Training seeds of
    one algorithm are overlaid with their own line style and labelled."""
    names = list(traces) or [""]
    rows = _trace_rows(env_id)
    size = (3.6 * len(names), 2.3 * len(rows) + 0.6)
    fig, axes = _figure(len(rows), len(names), size, sharey="row")  # one scale per quantity
    for col, name in enumerate(names):
        runs = traces.get(name, [])
        color = _COLORS.get(name, "tab:purple")
        for r, (quantity, ylabel) in enumerate(rows):
            ax = axes[r, col]
            if quantity == "area" and runs:
                ref = runs[0][1]
                ax.plot(ref.t, ref.S_d * 1e4, color="k", ls="--", lw=1.0, label="S_d")
            if quantity == "torque" and torque_limit is not None:
                ax.axhline(torque_limit * 1e3, color="k", lw=0.8, ls=":", label="limit")
            for k, (seed, tr) in enumerate(runs):
                y = {
                    "area": lambda tr=tr: tr.S_eff * 1e4,
                    "sun_projection": lambda tr=tr: tr.sun_projection,
                    "e_s": lambda tr=tr: tr.e_s,
                    "torque": lambda tr=tr: np.max(np.abs(tr.torque), axis=1) * 1e3,
                }[quantity]()
                label = ("S_eff " if quantity == "area" else "") + _seed_label(seed)
                draw = ax.step if quantity == "torque" else ax.plot
                kw = {"where": "post"} if quantity == "torque" else {}
                draw(
                    tr.t,
                    y,
                    color=color,
                    lw=1.0,
                    ls=_SEED_STYLES[k % len(_SEED_STYLES)],
                    label=label.strip() or None,
                    **kw,
                )
            if r == 0:
                ax.set_title(name)
            if r == len(rows) - 1:
                ax.set_xlabel("t [s]")
            if col == 0:
                ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
            if ax.get_legend_handles_labels()[0] and (r == 0 or len(runs) > 1):
                ax.legend(fontsize=6, loc="best")
    fig.suptitle(f"{env_short(env_id)}: the paper's case")
    fig.tight_layout()
    return _save(fig, path)


def chattering_scatter(path: Path, rows: list[dict[str, Any]], envs: tuple[str, ...]) -> Path:
    """Torque TV per second against RMS e_e, one point per row (log TV axis).

    A policy with no torque variation at all (``zero``: TV = 0) has no place on a log axis;
    it is marked at the axis' lower edge with a downward triangle and named "TV = 0",
    rather than drawn at an arbitrary tiny value that would stretch the axis.
    """
    fig, axes = _figure(1, len(envs), (5.5 * len(envs), 4.2))
    for ax, env_id in zip(axes[0], envs, strict=True):
        pts = [
            r
            for r in rows
            if r["env"] == env_id
            and r["rms_e_e_cm2"] is not None
            and r["torque_tv_per_s"] is not None
        ]
        positive = [r["torque_tv_per_s"] for r in pts if r["torque_tv_per_s"] > 0]
        lo = min(positive) / 3.0 if positive else 1e-4
        hi = max(positive) * 3.0 if positive else 1.0
        seen = set()
        for r in pts:
            name = r["policy"]
            x, y = r["rms_e_e_cm2"], r["torque_tv_per_s"]
            at_edge = y <= 0
            label = None if name in seen else (f"{name} (TV = 0)" if at_edge else name)
            ax.scatter(
                [x],
                [lo if at_edge else y],
                color=_COLORS.get(name, "tab:purple"),
                label=label,
                s=44 if at_edge else 36,
                clip_on=False,
                zorder=3,
                marker="v" if at_edge else ("o" if r["seed"] is None else "^"),
            )
            if at_edge:
                ax.annotate(
                    "TV = 0",
                    (x, lo),
                    textcoords="offset points",
                    xytext=(-6, 5),
                    ha="right",
                    fontsize=7,
                    color=_COLORS.get(name, "tab:purple"),
                )
            seen.add(name)
        ax.set_yscale("log")
        ax.set_ylim(lo, hi)
        ax.set_xlabel("RMS e_e [cm²] (lower: better tracking)")
        ax.set_ylabel("torque TV [N m/s] (lower: less chattering)")
        ax.set_title(env_short(env_id))
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def performance_profiles(path: Path, protocol: dict[str, Any]) -> Path:
    """Protocol v2's performance profiles of RMS e_e, one panel per env id: the fraction
    of held-out episode runs with RMS e_e <= tau (higher and further left is better)."""
    envs = list(protocol["envs"])
    taus = np.asarray(protocol["taus_cm2"])
    fig, axes = _figure(1, len(envs), (4.6 * len(envs), 3.8), sharey=True)
    for ax, env_id in zip(axes[0], envs, strict=True):
        for name, p in protocol["envs"][env_id]["policies"].items():
            style = "-" if p["learned"] else "--"
            ax.plot(taus, p["profile"], style, color=_COLORS.get(name), label=name)
        ax.set_xscale("log")
        ax.set_xlabel("tau: RMS e_e [cm²]")
        ax.set_title(env_short(env_id), fontsize=10)
        ax.grid(alpha=0.3, which="both")
    axes[0][0].set_ylabel("fraction of runs with RMS e_e <= tau")
    axes[0][-1].legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, path)


def write_plots(
    folder: Path,
    rows: list[dict[str, Any]],
    traces: dict[str, dict[str, list[tuple[Any, Any]]]],
    agents: list[ShippedAgent],
    envs: tuple[str, ...],
    torque_limit: float | None = None,
    protocol: dict[str, Any] | None = None,
) -> list[Path]:
    """All figures of the attitude ids in ``envs`` into ``folder`` (and, with protocol
    v2's summary, the performance profiles); returns the paths written (none when
    ``envs`` holds no attitude id: the formation env draws its own figures)."""
    from seff_gym.envs import ENV_IDS

    folder = Path(folder)
    envs = tuple(e for e in envs if e in ENV_IDS)
    out = []
    if protocol is not None and protocol["envs"]:
        out.append(performance_profiles(folder / "performance_profiles.png", protocol))
    lc = learning_curves(folder / "learning_curves.png", rows, agents, envs)
    if lc is not None:
        out.append(lc)
    for env_id in envs:
        if traces.get(env_id):
            out.append(
                paper_traces(folder / f"traces_{env_short(env_id)}.png", env_id, traces[env_id])
            )
    if rows and envs:
        out.append(chattering_scatter(folder / "chattering_vs_error.png", rows, envs))
    return out
