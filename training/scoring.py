"""Figures of recorded episodes: per episode, per row (env x policy x seed), per policy.

* :func:`episode_figures`: :func:`seff_gym.envs.attitude.metrics.trajectory_metrics` of one
  episode plus
  its return, saturation share and tumble flag;
* :func:`score_rows`: one row (means over the episode set and the paper case's figures)
  and the per-episode records of one env x policy x seed;
* :func:`summarize`: per env and policy, the mean and 95 % interval of every metric:
  stratified bootstrap over training seeds within each episode for the learned agents
  (rliable's method, :mod:`training.statistics`), bootstrap over episodes for single-seed
  policies.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from seff_gym.envs.attitude.metrics import trajectory_metrics
from training.recording import EpisodeSpec, Trajectory
from training.statistics import seed_bootstrap_ci

__all__ = ["ROW_METRICS", "episode_figures", "score_rows", "summarize", "clean", "nan_mean"]

ROW_METRICS: tuple[str, ...] = (
    "return",
    "rms_e_e_cm2",
    "max_abs_e_e_cm2",
    "rms_e_s",
    "mean_sun_projection",
    "effort_N2m2s",
    "saturation_fraction",
    "tumble_rate",
    "torque_tv_per_s",
    "torque_hf_ratio",
    "mode_switches_per_s",
    "max_abs_torque_Nm",
)
"""Per-row figures (means over the episode set); each also as ``paper_case_<name>``."""


def episode_figures(traj: Trajectory, torque_limit: float) -> dict[str, float]:
    """Metrics of one episode: :func:`~seff_gym.envs.attitude.metrics.trajectory_metrics` and more.

    ``saturation_fraction`` is the env's own count (share of control steps with any
    clipped component); ``return`` the sum of rewards; ``tumble_rate`` 0 or 1.
    """
    m = trajectory_metrics(
        traj.t,
        traj.e_e,
        traj.torque,
        e_s=traj.e_s,
        sun_projection=traj.sun_projection,
        mode=traj.mode,
        torque_limit=torque_limit,
    )
    m["saturation_fraction"] = float(np.mean(traj.saturated > 0)) if traj.saturated.size else 0.0
    m["return"] = float(np.sum(traj.reward))
    m["tumble_rate"] = 1.0 if traj.tumbled else 0.0
    m["episode_steps"] = int(traj.reward.size)
    return m


def clean(x: Any) -> Any:
    """NaN/inf -> None, numpy scalars -> Python, recursively (strict JSON)."""
    if isinstance(x, dict):
        return {k: clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [clean(v) for v in x]
    if isinstance(x, (np.floating, float)):
        v = float(x)
        return v if math.isfinite(v) else None
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def nan_mean(values: list[float | None]) -> float:
    """Mean of the finite values (None counts as missing); NaN when there are none."""
    a = np.asarray([np.nan if v is None else v for v in values], dtype=np.float64)
    a = a[np.isfinite(a)]
    return float(a.mean()) if a.size else float("nan")


def score_rows(
    env_id: str,
    policy: str,
    seed: int | None,
    specs: list[EpisodeSpec],
    trajectories: list[Trajectory],
    torque_limit: float,
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The row of one env x policy x seed and its per-episode records.

    ``specs[0]`` must be the episode the ``paper_case_*`` figures come from (the paper's
    case when the full set is scored).
    """
    figs = [episode_figures(tr, torque_limit) for tr in trajectories]
    row: dict[str, Any] = {"env": env_id, "policy": policy, "seed": seed}
    for key in ROW_METRICS:
        row[key] = nan_mean([f[key] for f in figs])
    for key in ROW_METRICS:  # NaN when the set has no paper case (another satellite)
        row[f"paper_case_{key}"] = figs[0][key] if specs[0].paper_case else float("nan")
    row["episodes"] = len(specs)
    episodes = [
        {
            "env": env_id,
            "policy": policy,
            "seed": seed,
            "episode": spec.index,
            "episode_seed": spec.seed,
            "paper_case": spec.paper_case,
            **f,
        }
        for spec, f in zip(specs, figs, strict=True)
    ]
    return row, episodes


def summarize(
    rows: list[dict[str, Any]],
    episodes: list[dict[str, Any]],
    *,
    n_boot: int = 2000,
    seed: int = 0,
) -> dict[str, Any]:
    """Mean and 95 % interval per env x policy and metric (see the module docstring)."""
    out: dict[str, Any] = {}
    groups: dict[tuple[str, str], list[Any]] = {}
    for r in rows:
        groups.setdefault((r["env"], r["policy"]), []).append(r["seed"])
    for (env_id, policy), seeds in groups.items():
        entry: dict[str, Any] = {"seeds": seeds, "n_seeds": len(seeds)}
        for k, key in enumerate(ROW_METRICS):
            mat = []
            for s in seeds:
                eps = [
                    e
                    for e in episodes
                    if e["env"] == env_id and e["policy"] == policy and e["seed"] == s
                ]
                eps.sort(key=lambda e: e["episode"])
                mat.append([np.nan if e[key] is None else e[key] for e in eps])
            est, lo, hi, method = seed_bootstrap_ci(
                np.asarray(mat, dtype=np.float64), n_boot=n_boot, seed=seed + k
            )
            entry[key] = {"mean": est, "ci95": [lo, hi], "method": method}
        out.setdefault(env_id, {})[policy] = entry
    return out
