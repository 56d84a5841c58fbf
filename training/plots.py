"""Figures of ``seff-gym evaluate`` (matplotlib, Agg backend, atomic PNG writes).

* ``learning_curves.png``: per env, the mean evaluation return of each algorithm against
  env steps, one curve per row (PPO, SAC, each residual row, each ``--model``
  label; from the shipped ``evaluations.npz``), with its 95 % bootstrap confidence
  band over training seeds (shaded, in the legend), and the return of that env's best
  model-based baseline (highest return in the evaluation rows) as a dashed line;
* ``traces_<env-short>.png``: the paper's reference and initial state on that env, one
  row per policy: S_eff against S_d [cm^2], on the Sun env also the Sun projection and
  e_s, and the largest torque component against the limit [mN m]; the training seeds of
  an algorithm are overlaid, each with its own colour shade and line style;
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
from training.algorithms import ALGOS
from training.artifacts import ShippedAgent, env_short
from training.policies import BASELINE_POLICIES
from training.statistics import bootstrap_mean_ci_over_seeds

__all__ = ["write_plots", "learning_curves", "paper_traces", "chattering_scatter"]

_COLORS = {
    "backstepping-tracking": "tab:blue",
    "backstepping-sun": "tab:cyan",
    "backstepping-smooth": "tab:purple",
    "mppi": "tab:brown",
    "ppo": "tab:orange",
    "sac": "tab:green",
    "tqc": "darkgreen",
    "residual": "tab:olive",
    "residual-sac": "tab:pink",
    "residual-tqc": "deeppink",
    "zero": "tab:gray",
    "random": "tab:red",
}


OUTSIDE_RIGHT: dict[str, Any] = {
    "loc": "upper left",
    "bbox_to_anchor": (1.01, 1.0),
    "fontsize": 7,
    "frameon": False,
}
"""Legend keywords that put a legend beside its axes, off the data."""


def _best_baseline_row(rows: list[dict[str, Any]], env_id: str) -> dict[str, Any] | None:
    """The model-based row of ``env_id`` with the highest return (None if there is none)."""
    candidates = [r for r in rows if r["env"] == env_id and r["policy"] in BASELINE_POLICIES]
    return max(candidates, key=lambda r: r["return"]) if candidates else None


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

    fig, axes = plt.subplots(
        nrows, ncols, figsize=size, squeeze=False, sharey=sharey, layout="constrained"
    )
    return fig, axes


def learning_curves(
    path: Path, rows: list[dict[str, Any]], agents: list[ShippedAgent], envs: tuple[str, ...]
) -> Path | None:
    """Learning curves with bootstrap bands; None when no agent of ``envs`` has
    ``evaluations.npz`` (so also when ``envs`` is empty)."""
    with_curves = [a for a in agents if a.evaluations_path is not None and a.env_id in envs]
    if not with_curves:
        return None
    ncols = min(2, len(envs))
    nrows = -(-len(envs) // ncols)
    fig, axes = _figure(nrows, ncols, (6.2 * ncols, 3.6 * nrows + 0.4))
    for ax in axes.flat[len(envs) :]:
        ax.set_visible(False)
    for ax, env_id in zip(axes.flat, envs, strict=False):
        # one curve per row (a residual PPO agent is not a PPO agent's seed)
        for policy in dict.fromkeys(a.policy for a in with_curves if a.env_id == env_id):
            curves = []
            for a in with_curves:
                if a.env_id != env_id or a.policy != policy:
                    continue
                with np.load(a.evaluations_path) as d:
                    curves.append((d["timesteps"].astype(float), d["results"].mean(axis=1)))
            if not curves:
                continue
            x_max = min(c[0][-1] for c in curves)
            grid = np.unique(np.concatenate([c[0][c[0] <= x_max] for c in curves]))
            ys = np.array([np.interp(grid, x, y) for x, y in curves])
            mean, lo, hi = bootstrap_mean_ci_over_seeds(ys, seed=0)
            color = _COLORS.get(policy)
            n = len(curves)
            name = policy.upper() if policy in ALGOS else policy
            (line,) = ax.plot(
                grid, mean, color=color, label=f"{name} ({n} seed{'s' if n > 1 else ''})"
            )
            color = line.get_color()
            ax.fill_between(
                grid, lo, hi, color=color, alpha=0.25, linewidth=0, label="95 % CI over seeds"
            )
        best = _best_baseline_row(rows, env_id)
        if best is not None:
            ax.axhline(
                best["return"],
                color=_COLORS[best["policy"]],
                ls="--",
                label=f"best baseline: {best['policy']}",
            )
        for r in rows:
            if r["env"] == env_id and r["policy"] == "zero":
                ax.axhline(r["return"], color=_COLORS["zero"], ls=":", label="zero torque")
        ax.set_title(env_short(env_id), fontsize=10)
        ax.set_xlabel("env steps")
        ax.set_ylabel("evaluation return")
        ax.grid(alpha=0.3)
        ax.legend(**OUTSIDE_RIGHT)
    return _save(fig, path)


_SEED_STYLES: tuple[Any, ...] = ("-", "--", ":", "-.", (0, (5, 1, 1, 1, 1, 1)))
"""Line style per training seed (in order), so that overlaid seeds stay apart."""


def _seed_style(k: int, color: str) -> dict[str, Any]:
    """Colour shade and line style of the ``k``-th overlaid seed: no two seeds alike."""
    from matplotlib.colors import to_rgb

    shade = 0.75 ** (k // len(_SEED_STYLES) + k % 2)
    rgb = tuple(min(1.0, c * shade) for c in to_rgb(color))
    return {"color": rgb, "ls": _SEED_STYLES[k % len(_SEED_STYLES)]}


def _trace_rows(env_id: str) -> list[tuple[str, str]]:
    """``(quantity, y label)`` per panel: the Sun env adds the Sun projection and e_s."""
    rows = [("area", "area [cm²]")]
    if "Sun" in env_id:
        rows += [("sun_projection", "Sun projection"), ("e_s", "e_s")]
    rows.append(("torque", "|τ|∞ [mN m]"))
    return rows


def _seed_label(seed: Any) -> str:
    return "" if seed is None else f"seed {seed}"


def _trace_title(env_id: str) -> str:
    from seff_gym.envs import ENV_IDS

    if ENV_IDS[env_id].get("flight") is not None:
        return (
            f"{env_short(env_id)}: the paper's reference and initial state\n"
            "on the flight plant (randomised: one draw per episode)"
        )
    return f"{env_short(env_id)}: the paper's case"


def paper_traces(
    path: Path,
    env_id: str,
    traces: dict[str, list[tuple[Any, Any]]],
    torque_limit: float | None = None,
) -> Path:
    """The paper's reference and start, one row per policy (one column per quantity):
    S_eff against S_d, the Sun projection and e_s (Sun env), and the largest torque
    component against the limit. Training seeds of one algorithm are overlaid, each with
    its own shade and line style, named in the legend beside the row."""
    names = list(traces) or [""]
    quantities = _trace_rows(env_id)
    size = (2.9 * len(quantities) + 1.6, 1.55 * len(names) + 0.8)
    fig, axes = _figure(len(names), len(quantities), size, sharey="col")
    for row, name in enumerate(names):
        runs = traces.get(name, [])
        color = _COLORS.get(name, "tab:purple")
        for col, (quantity, ylabel) in enumerate(quantities):
            ax = axes[row, col]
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
                label = _seed_label(seed) or ("S_eff" if quantity == "area" else name)
                draw = ax.step if quantity == "torque" else ax.plot
                kw = {"where": "post"} if quantity == "torque" else {}
                style = _seed_style(k, color) if len(runs) > 1 else {"color": color, "ls": "-"}
                draw(tr.t, y, lw=1.0, label=label if quantity == "area" else None, **style, **kw)
            if row == 0:
                ax.set_title(ylabel, fontsize=9)
            if row == len(names) - 1:
                ax.set_xlabel("t [s]")
            else:
                ax.tick_params(labelbottom=False)
            if col == 0:
                ax.set_ylabel(name, fontsize=9)
            ax.grid(alpha=0.3)
        handles, labels = axes[row, 0].get_legend_handles_labels()
        if torque_limit is not None:
            h, lab = axes[row, -1].get_legend_handles_labels()
            handles, labels = handles + h[:1], labels + lab[:1]
        if handles:
            axes[row, -1].legend(handles, labels, **OUTSIDE_RIGHT)
    fig.suptitle(_trace_title(env_id), fontsize=10)
    return _save(fig, path)


def chattering_scatter(path: Path, rows: list[dict[str, Any]], envs: tuple[str, ...]) -> Path:
    """Torque TV per second against RMS e_e, one point per row (log TV axis).

    A policy with no torque variation at all (``zero``: TV = 0) has no place on a log axis;
    it is marked at the axis' lower edge with a downward triangle and named "TV = 0",
    rather than drawn at an arbitrary tiny value that would stretch the axis.
    """
    ncols = min(2, len(envs))
    nrows = -(-len(envs) // ncols)
    fig, axes = _figure(nrows, ncols, (6.4 * ncols, 3.9 * nrows))
    for ax in axes.flat[len(envs) :]:
        ax.set_visible(False)
    for ax, env_id in zip(axes.flat, envs, strict=False):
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
        ax.set_title(env_short(env_id), fontsize=10)
        ax.grid(alpha=0.3, which="both")
        ax.legend(**OUTSIDE_RIGHT)
    return _save(fig, path)


def performance_profiles(path: Path, protocol: dict[str, Any]) -> Path:
    """Protocol v2's performance profiles of RMS e_e, one panel per env id: the fraction
    of held-out episode runs with RMS e_e <= tau (higher and further left is better)."""
    envs = list(protocol["envs"])
    taus = np.asarray(protocol["taus_cm2"])
    ncols = min(2, len(envs))
    nrows = -(-len(envs) // ncols)
    fig, axes = _figure(nrows, ncols, (5.2 * ncols + 1.6, 3.4 * nrows), sharey=True)
    for ax in axes.flat[len(envs) :]:
        ax.set_visible(False)
    for ax, env_id in zip(axes.flat, envs, strict=False):
        for name, p in protocol["envs"][env_id]["policies"].items():
            style = "-" if p["learned"] else "--"
            ax.plot(taus, p["profile"], style, color=_COLORS.get(name), label=name)
        ax.set_xscale("log")
        ax.set_xlabel("tau: RMS e_e [cm²]")
        ax.set_title(env_short(env_id), fontsize=10)
        ax.grid(alpha=0.3, which="both")
    for ax in axes[:, 0]:
        ax.set_ylabel("fraction of runs\nwith RMS e_e <= tau")
    axes[0][-1].legend(**OUTSIDE_RIGHT)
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
