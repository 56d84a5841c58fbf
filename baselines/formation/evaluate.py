"""Evaluate the formation baselines on ``DragFormation-v0`` (``seff-gym formation``).

    seff-gym formation --out results/formation [--seeds 5] [--attitude-hours 2]
    python -m baselines.formation.evaluate --out results/formation

For every baseline (:mod:`baselines.formation.laws`, plus the passive drag-free command as a
floor) and task (``rendezvous``, ``station_keeping``), runs seeded episodes in the
``'ideal'`` inner loop and reports the mean and worst case of the metrics of
:mod:`seff_gym.envs.formation.metrics`. With ``attitude_hours > 0`` it also flies the first
hours of seed 0's station-keeping episode in the ``'attitude'`` mode (the paper's
backstepping law as the inner loop) and reports how far that trajectory departs from the
ideal one. Writes ``formation_results.json`` and ``formation_rendezvous_<baseline>.png``
into the output folder (atomic writes).
"""

from __future__ import annotations

import argparse
import io
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from baselines.formation.laws import (
    BacksteppingFormation,
    FormationModel,
    LeonardSwitching,
    SaturatedLQR,
)
from seff_gym.envs.formation.env import FormationEnv
from seff_gym.envs.formation.metrics import FORMATION_METRIC_KEYS, formation_metrics
from seff_gym.io import atomic_write_bytes, atomic_write_text, output_unit

__all__ = [
    "BASELINES",
    "PassiveDragFree",
    "decision_steps",
    "run_episode",
    "rendezvous_figure",
    "evaluate_formation",
    "main",
]


class PassiveDragFree:
    """Reference floor: always command the drag-free area ``S_eq`` (no control)."""

    def __init__(self, model: FormationModel) -> None:
        self.model = model

    @classmethod
    def from_env(cls, env: Any) -> PassiveDragFree:
        return cls(FormationModel.from_config(env.unwrapped.config))

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        a = np.array([self.model.action_of(self.model.s_eq)], np.float32)
        return (a if np.ndim(obs) == 1 else np.tile(a, (len(obs), 1))), state


BASELINES: dict[str, Any] = {
    "leonard_switching": LeonardSwitching,
    "saturated_lqr": SaturatedLQR,
    "backstepping": BacksteppingFormation,
    "passive": PassiveDragFree,
}
"""Name -> class with ``from_env``."""


def decision_steps(controller: Any, env_period: float) -> int:
    """Env steps per decision of ``controller``: ``controller.control_period / env_period``
    (1 without the attribute).

    Raises
    ------
    ValueError
        If the controller's period is not a positive whole multiple of the env's.
    """
    period = getattr(controller, "control_period", None)
    if period is None:
        return 1
    ratio = float(period) / float(env_period)
    hold = int(round(ratio))
    if hold < 1 or abs(ratio - hold) > 1e-9 * max(1.0, ratio):
        raise ValueError(
            f"control_period: the controller's {period!r} s is not a whole multiple of the "
            f"env's {env_period!r} s"
        )
    return hold


def run_episode(
    env: FormationEnv, controller: Any, seed: int, task: str, max_steps: int | None = None
) -> dict[str, Any]:
    """One episode; returns its series (``t, x, y, S_eff, S_cmd, position_error,
    drift_rate``), final info, and the return.

    A controller with a ``control_period`` attribute (seconds, a multiple of the env's)
    decides every ``control_period / env.config.control_period`` steps and its command is
    held in between (an agent trained at a coarser period, scored on the same episodes).
    """
    hold = decision_steps(controller, env.config.control_period)
    obs, info = env.reset(seed=seed, options={"task": task})
    rows = [
        (
            0.0,
            *env.state[:2],
            info["S_eff"],
            info["S_cmd"],
            info["position_error"],
            info["drift_rate"],
        )
    ]
    ret = 0.0
    k = 0
    while True:
        if k % hold == 0:
            action, _ = controller.predict(obs)
        obs, r, term, trunc, info = env.step(action)
        ret += r
        k += 1
        rows.append(
            (
                info["t"],
                *env.state[:2],
                info["S_eff"],
                info["S_cmd"],
                info["position_error"],
                info["drift_rate"],
            )
        )
        if term or trunc or (max_steps is not None and k >= max_steps):
            break
    return {"series": np.array(rows), "info": info, "return": ret, "target": env.target}


def _metrics(ep: dict[str, Any]) -> dict[str, float]:
    s, info = ep["series"], ep["info"]
    # command series from the first issued command (row 0 holds the initial area)
    m = formation_metrics(
        s[1:, 0],
        s[1:, 5],
        s[1:, 6],
        s[1:, 4],
        info["altitude_loss_leader"],
        info["altitude_loss_follower"],
    )
    m["return"] = ep["return"]
    m["lost"] = float(info["lost"])
    return m


def summarize_episodes(rows: list[dict[str, float]]) -> dict[str, Any]:
    """Mean and worst case of each metric over episodes, and the converged count."""
    out: dict[str, Any] = {}
    for key in (*FORMATION_METRIC_KEYS, "return", "lost"):
        vals = np.array([r[key] for r in rows], dtype=np.float64)
        finite = vals[np.isfinite(vals)]
        out[key] = {
            "mean": float(finite.mean()) if finite.size else None,
            "worst": float(finite.max() if key != "return" else finite.min())
            if finite.size
            else None,
            "n_finite": int(finite.size),
        }
    out["converged"] = int(np.sum(np.isfinite([r["time_to_converge_h"] for r in rows])))
    out["episodes"] = len(rows)
    return out


def rendezvous_figure(path: Path, name: str, ep: dict[str, Any], area_range) -> None:
    """The PNG of one rendezvous episode ``ep`` of policy ``name`` (trajectory and area)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from seff_gym.envs.formation.rendering import plot_formation

    s = ep["series"]
    policy, _, agent_seed = name.partition(" seed")
    who = f"{policy} (agent seed {agent_seed})" if agent_seed else name
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.6), layout="constrained")
    plot_formation(
        ax1, ax2, s[:, 0], s[:, 1], s[:, 2], s[:, 3], s[:, 4], ep["target"], area_range, label=who
    )
    fig.suptitle(f"DragFormation-v0 rendezvous: {who}, ideal inner loop, episode seed 0")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100, metadata={"Software": None})
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())


def evaluate_formation(
    out_dir: str | Path,
    seeds: int = 5,
    tasks: tuple[str, ...] = ("rendezvous", "station_keeping"),
    baselines: tuple[str, ...] = tuple(BASELINES),
    attitude_hours: float = 0.0,
    figures: bool = True,
    policies: dict[str, Any] | None = None,
    write: bool = True,
    **env_kwargs: Any,
) -> dict[str, Any]:
    """Score every baseline on every task over ``seeds`` seeded episodes; write the JSON
    (unless ``write`` is False) and the rendezvous figures into ``out_dir``; return the
    results.

    ``policies`` adds named objects with the SB3 ``predict`` (for example a trained agent,
    ``training.policies.AgentPolicy``), scored the same way; ``env_kwargs`` are
    :class:`FormationConfig` fields.
    """
    if isinstance(seeds, bool) or int(seeds) != seeds or seeds < 1:
        raise ValueError(f"seeds must be a positive integer, got {seeds!r}")
    unknown = set(baselines) - set(BASELINES)
    if unknown:
        raise ValueError(f"baselines: unknown {sorted(unknown)}; choose from {list(BASELINES)}")
    out = Path(out_dir)
    env = FormationEnv(**env_kwargs)
    cfg = env.config
    results: dict[str, Any] = {
        "env": "seff_gym/DragFormation-v0",
        "config": {
            "altitude_m": cfg.altitude_m,
            "control_period_s": cfg.control_period,
            "episode_h": cfg.episode_seconds / 3600.0,
            "dynamics": cfg.dynamics,
            "drag_authority_m_s2": list(cfg.drag_authority()),
            "area_range_m2": list(cfg.area_range),
            "command_range_m2": list(cfg.command_range),
            "time_scales": cfg.time_scales(),
        },
        "tolerances": {"position_m": 50.0, "drift_m_s": 1e-3},
        "seeds": list(range(int(seeds))),
        "results": {},
    }
    extra = dict(policies or {})
    clash = set(extra) & set(baselines)
    if clash:
        raise ValueError(f"policies: names {sorted(clash)} clash with the baselines")
    for name in (*baselines, *extra):
        ctl = extra[name] if name in extra else BASELINES[name].from_env(env)
        per_task = {}
        for task in tasks:
            eps = [run_episode(env, ctl, seed, task) for seed in range(int(seeds))]
            per_task[task] = {
                "summary": summarize_episodes([_metrics(e) for e in eps]),
                "episodes": [_metrics(e) for e in eps],
            }
            if task == "rendezvous" and figures:
                stem = "".join(c if c.isalnum() or c in "-_" else "_" for c in name)
                rendezvous_figure(
                    out / f"formation_rendezvous_{stem}.png", name, eps[0], env.command_range
                )
        results["results"][name] = per_task
    if attitude_hours > 0:
        results["attitude_check"] = _attitude_check(baselines, attitude_hours, env_kwargs)
    if write:
        write_formation_results(out, results)
    return results


def _strict(x: Any) -> Any:
    """``x`` with every non-finite float (a time to converge that never came) as None."""
    if isinstance(x, dict):
        return {k: _strict(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_strict(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def write_formation_results(out_dir: str | Path, results: dict[str, Any]) -> None:
    """``formation_results.json`` in ``out_dir`` (atomic, strict JSON: NaN as null)."""
    path = Path(out_dir) / "formation_results.json"
    text = json.dumps(_strict(results), indent=2, allow_nan=False)
    atomic_write_text(path, text + "\n")


def _attitude_check(baselines, hours: float, env_kwargs) -> dict[str, Any]:
    """Seed 0's station-keeping episode (where the baselines modulate the area; a
    rendezvous starts with hours of saturated command) for ``hours`` in both inner-loop
    modes: the largest position and area differences, and the wall time of one
    'attitude' outer step."""
    from baselines import BacksteppingTracking

    steps = max(1, int(round(hours * 3600.0 / FormationEnv(**env_kwargs).config.control_period)))
    out = {}
    for name in baselines:
        ideal = FormationEnv(**env_kwargs)
        att = FormationEnv(
            inner_loop="attitude", inner_controller=BacksteppingTracking, **env_kwargs
        )
        ctl = BASELINES[name].from_env(ideal)
        e_i = run_episode(ideal, ctl, 0, "station_keeping", steps)
        t0 = time.perf_counter()
        e_a = run_episode(att, ctl, 0, "station_keeping", steps)
        wall = time.perf_counter() - t0
        si, sa = e_i["series"], e_a["series"]
        out[name] = {
            "hours": hours,
            "max_position_difference_m": float(
                np.max(np.hypot(si[:, 1] - sa[:, 1], si[:, 2] - sa[:, 2]))
            ),
            "max_area_difference_cm2": float(np.max(np.abs(si[:, 3] - sa[:, 3])) * 1e4),
            "attitude_step_wall_s": wall / steps,
            "torque_saturations": int(e_a["info"].get("inner_saturated", 0)),
        }
    return out


def _fmt(v: float | None, spec: str) -> str:
    return "n/a" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)


def results_table(results: dict[str, Any]) -> str:
    """Markdown table of the summaries (means over seeds; worst case in brackets)."""
    lines = [
        "| policy | task | converged | time to converge [h] | final error [m] | "
        "final drift [mm/s] | command TV [cm^2] | altitude loss L / F [m] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, per_task in results["results"].items():
        for task, res in per_task.items():
            s = res["summary"]

            def g(key, stat="mean", s=s):
                v = s[key][stat]
                return v

            def pair(key, spec):
                return f"{_fmt(g(key), spec)} ({_fmt(g(key, 'worst'), spec)})"

            drift = g("final_drift_rate_m_s")
            lines.append(
                f"| {name} | {task} | {s['converged']}/{s['episodes']} | "
                f"{pair('time_to_converge_h', '.1f')} | {pair('final_position_error_m', '.1f')} | "
                f"{_fmt(None if drift is None else drift * 1e3, '.3f')} | "
                f"{_fmt(g('command_tv_cm2'), '.0f')} | {_fmt(g('altitude_loss_leader_m'), '.0f')}"
                f" / {_fmt(g('altitude_loss_follower_m'), '.0f')} |"
            )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="seff-gym formation", description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument("--seeds", type=int, default=5, help="episodes per task (seeds 0..n-1)")
    parser.add_argument(
        "--baselines",
        nargs="+",
        default=list(BASELINES),
        choices=list(BASELINES),
        help="baselines to score (default all)",
    )
    parser.add_argument(
        "--tasks",
        nargs="+",
        default=["rendezvous", "station_keeping"],
        choices=["rendezvous", "station_keeping"],
        help="formation tasks (default both)",
    )
    parser.add_argument(
        "--attitude-hours",
        type=float,
        default=0.0,
        help="also fly this many hours of seed 0's station keeping in 'attitude' mode",
    )
    parser.add_argument("--no-figures", action="store_true", help="skip the rendezvous figures")
    args = parser.parse_args(argv)
    with output_unit(args.out, "seff-gym formation"):  # locked; output-manifest.json last
        res = evaluate_formation(
            args.out,
            args.seeds,
            tuple(args.tasks),
            tuple(args.baselines),
            args.attitude_hours,
            not args.no_figures,
        )
    print(results_table(res))
    if "attitude_check" in res:
        print("\nattitude inner loop vs ideal (seed 0 station keeping):")
        for name, r in res["attitude_check"].items():
            print(
                f"  {name:18s} {r['hours']:.1f} h: max |dr| {r['max_position_difference_m']:.3f}"
                f" m, max |dS| {r['max_area_difference_cm2']:.3f} cm^2, "
                f"{r['attitude_step_wall_s']:.3f} s per outer step"
            )
    print(f"\nwrote {Path(args.out) / 'formation_results.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
