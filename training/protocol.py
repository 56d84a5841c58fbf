"""Evaluation protocol v2: the statistics ``seff-gym evaluate --protocol full`` adds.

On the held-out episode set (:mod:`training.heldout`, 50 episodes per env id with the
paper's case among them), for every env id and the headline score, the per-episode RMS of
``e_e = S_d - S_eff`` [cm^2] (lower is better):

* **IQM** per policy with its 95 % stratified-bootstrap interval (episodes are the strata,
  training seeds the runs; a model-based policy, or a learned one with a single seed, has
  one run per episode, so its interval comes from the episodes alone:
  :func:`training.statistics.stratified_bootstrap_ci` with the episodes as runs);
* the **worst episode** per policy: the largest per-episode RMS e_e, for a learned policy
  the mean over its seeds of each seed's worst episode (and the worst seed's);
* the **performance profile**: the fraction of episode runs with RMS e_e <= tau on a
  fixed grid of tau;
* the **probability of improvement** of each learned policy over each model-based one:
  per episode ``P(X < Y) + P(X = Y) / 2`` over the seed x run pairs, averaged over the
  episodes, with its bootstrap interval;
* the **verdict**: the best model-based policy by IQM, and for each learned policy whether
  its IQM is below it and its worst episode no larger, with the gaps.

All randomness is seeded, each figure from its own stream named by the env id and the
policies it compares (:func:`stream_seed`), so a row's interval does not depend on which
other rows are scored; the figures are deterministic given the episode records.
"""

from __future__ import annotations

import zlib
from typing import Any

import numpy as np

from training.statistics import (
    performance_profile,
    probability_of_improvement,
    stratified_bootstrap_ci,
)

__all__ = ["SCORE", "PROFILE_TAUS", "protocol_summary", "stream_seed", "verdict_lines"]

SCORE: str = "rms_e_e_cm2"
"""The headline per-episode score of protocol v2."""

PROFILE_TAUS: tuple[float, ...] = tuple(float(t) for t in np.geomspace(2.0, 400.0, 24))
"""Thresholds [cm^2] of the RMS e_e performance profile (log-spaced)."""


def stream_seed(seed: int, *names: str) -> int:
    """The bootstrap seed of the figure named by ``names`` (an env id, policies): ``seed``
    plus the CRC-32 of the names, the same whatever else is scored."""
    return seed + zlib.crc32("\x1f".join(names).encode("utf-8"))


def _matrix(
    episodes: list[dict[str, Any]], env_id: str, policy: str
) -> tuple[list[Any], np.ndarray]:
    """``(seeds, (n_seeds, n_episodes) scores)`` of one env x policy, episodes in order."""
    mine = [e for e in episodes if e["env"] == env_id and e["policy"] == policy]
    seeds = sorted({e["seed"] for e in mine}, key=lambda s: -1 if s is None else s)
    index = sorted({e["episode"] for e in mine})
    mat = np.full((len(seeds), len(index)), np.nan)
    for e in mine:
        v = e[SCORE]
        mat[seeds.index(e["seed"]), index.index(e["episode"])] = np.nan if v is None else v
    return seeds, mat


def _by_episode(mat: np.ndarray) -> dict[int, np.ndarray]:
    """Strata for the statistics: per episode, the finite runs (seeds)."""
    return {j: mat[np.isfinite(mat[:, j]), j] for j in range(mat.shape[1])}


def protocol_summary(
    episodes: list[dict[str, Any]],
    model_based: tuple[str, ...],
    *,
    n_boot: int = 2000,
    seed: int = 0,
) -> dict[str, Any]:
    """Protocol v2 figures per env id (see the module docstring) from episode records
    (``training.scoring.score_rows``'s, with ``env``, ``policy``, ``seed``, ``episode``).

    A policy whose score is missing on some episode (a tumble gives no RMS) is scored on
    the episodes it has; the count is reported."""
    out: dict[str, Any] = {"score": SCORE, "taus_cm2": list(PROFILE_TAUS), "envs": {}}
    for env_id in dict.fromkeys(e["env"] for e in episodes):
        policies = list(dict.fromkeys(e["policy"] for e in episodes if e["env"] == env_id))
        per: dict[str, Any] = {}
        mats: dict[str, np.ndarray] = {}
        for policy in policies:
            seeds, mat = _matrix(episodes, env_id, policy)
            mats[policy] = mat
            learned = seeds != [None]
            if len(seeds) > 1:  # training seeds are the runs, episodes the strata
                strata: Any = {j: v for j, v in _by_episode(mat).items() if v.size}
            else:  # one run per episode: the episodes are the runs
                strata = mat[0][np.isfinite(mat[0])]
            est, lo, hi = stratified_bootstrap_ci(
                strata, "iqm", n_boot=n_boot, seed=stream_seed(seed, env_id, policy)
            )
            worst = np.nanmax(mat, axis=1)
            per[policy] = {
                "learned": learned,
                "seeds": seeds,
                "episodes_scored": int(np.isfinite(mat).any(axis=0).sum()),
                "iqm": est,
                "iqm_ci95": [lo, hi],
                "worst_episode": float(np.mean(worst)),
                "worst_episode_max_over_seeds": float(np.max(worst)),
                "profile": performance_profile(strata, PROFILE_TAUS).tolist(),
            }
        poi: dict[str, dict[str, Any]] = {}
        for x in (p for p in policies if per[p]["learned"]):
            for y in (p for p in policies if p in model_based):
                common = np.isfinite(mats[x]).any(axis=0) & np.isfinite(mats[y][0])
                xs = {j: v for j, v in _by_episode(mats[x][:, common]).items() if v.size}
                ys = {j: mats[y][0, common][[j]] for j in xs}
                p, lo, hi = probability_of_improvement(
                    xs,
                    ys,
                    lower_is_better=True,
                    n_boot=n_boot,
                    seed=stream_seed(seed, env_id, x, y),
                )
                poi.setdefault(x, {})[y] = {"p": p, "ci95": [lo, hi]}
        base = [p for p in policies if p in model_based]
        verdict: dict[str, Any] = {}
        if base:
            best = min(base, key=lambda p: per[p]["iqm"])
            best_worst = min(per[p]["worst_episode"] for p in base)
            verdict = {"best_model_based": best, "best_iqm": per[best]["iqm"], "learned": {}}
            verdict["best_worst_episode"] = best_worst
            for x in (p for p in policies if per[p]["learned"]):
                verdict["learned"][x] = {
                    "beats_best_iqm": bool(per[x]["iqm"] < per[best]["iqm"]),
                    "iqm_gap": per[x]["iqm"] - per[best]["iqm"],
                    "worst_no_larger": bool(per[x]["worst_episode"] <= best_worst),
                    "worst_gap": per[x]["worst_episode"] - best_worst,
                }
        out["envs"][env_id] = {"policies": per, "probability_of_improvement": poi}
        out["envs"][env_id]["verdict"] = verdict
    return out


def verdict_lines(summary: dict[str, Any]) -> list[str]:
    """Markdown: per env id, the IQM table and the verdict sentence."""
    lines: list[str] = []
    for env_id, entry in summary["envs"].items():
        per = entry["policies"]
        short = env_id.split("/")[-1]
        lines += [
            f"#### {short}: protocol v2 (RMS e_e [cm²] on {_n(per)} held-out episodes)\n",
            "| policy | seeds | IQM [95 % CI] | worst episode (mean over seeds; worst seed) |",
            "|---|---|---|---|",
        ]
        for name, p in per.items():
            seeds = str(len(p["seeds"])) if p["learned"] else "-"
            worst = f"{p['worst_episode']:.1f}"
            if p["learned"]:
                worst += f" ({p['worst_episode_max_over_seeds']:.1f})"
            lines.append(
                f"| {name} | {seeds} | {p['iqm']:.1f} [{p['iqm_ci95'][0]:.1f}, "
                f"{p['iqm_ci95'][1]:.1f}] | {worst} |"
            )
        v = entry["verdict"]
        if v and v["learned"]:
            lines.append("")
            for x, r in v["learned"].items():
                pbest = entry["probability_of_improvement"][x][v["best_model_based"]]
                lines.append(
                    f"- {x} vs the best model-based policy ({v['best_model_based']}, IQM "
                    f"{v['best_iqm']:.1f}): IQM {'below' if r['beats_best_iqm'] else 'above'} "
                    f"by {abs(r['iqm_gap']):.1f} cm², worst episode "
                    f"{'no larger' if r['worst_no_larger'] else 'larger'} "
                    f"({r['worst_gap']:+.1f} cm² against the best baseline's worst), "
                    f"P(improvement) {pbest['p']:.2f} [{pbest['ci95'][0]:.2f}, "
                    f"{pbest['ci95'][1]:.2f}]."
                )
        lines.append("")
    return lines


def _n(per: dict[str, Any]) -> int:
    return max(p["episodes_scored"] for p in per.values())
