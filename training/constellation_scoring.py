"""The constellation part of ``seff-gym evaluate``: the phasing laws and the shared-parameter
agents on ``seff_gym/DragConstellation-v0``, on the same seeded episodes.

Every policy flies the default scenario (12 paper CubeSats released at 510 km) from the
same releases, seeds ``EPISODE_SEED_BASE + k`` (no training run draws from these):
:class:`~baselines.constellation.MinimumTimeBangBang` and
:class:`~baselines.constellation.PlanetPhasing` (model-based: they read the state), and each
shipped agent ``training/agents/DragConstellation-v0/ppo/seed<N>/``
(:class:`~training.fleet_agents.FleetPolicy`: one network per satellite's observation).
Each episode is one :func:`baselines.constellation.fly`.

The score is the **days to capture** (every satellite in its slot, at rest, held for the
capture time; lower is better). An episode that ends without a capture (truncated at 180
days, or a collision or a re-entry) is scored as the episode's length, 180 days: worse
than every capture, and counted in the ``captured`` column. Per row: the interquartile
mean of the days over all its episodes (and training seeds) with a 95 % percentile
bootstrap interval over them, the worst episode, the mean ratio to the analytic lower
bound, the smallest separation and state of charge of any episode, and the probability
of improvement over Planet's scheme (``P(days < Planet's) + P(tie) / 2`` per episode,
averaged over the episodes: :func:`training.statistics.probability_of_improvement`).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from seff_gym.envs.registration import CONSTELLATION_ID
from training.artifacts import ShippedAgent
from training.statistics import probability_of_improvement, stratified_bootstrap_ci

__all__ = [
    "EPISODE_SEED_BASE",
    "FULL_SEEDS",
    "LAWS",
    "TRAINING_ONLY_KEYS",
    "constellation_agent",
    "main",
    "results_table",
    "score_constellation",
]

EPISODE_SEED_BASE: int = 10_000
"""Episode ``k`` is the release drawn from seed ``EPISODE_SEED_BASE + k``."""

FULL_SEEDS: int = 50
"""Episodes under the full protocol (the quick one flies ``formation_seeds``)."""

LAWS: tuple[str, ...] = ("MinimumTimeBangBang", "PlanetPhasing")
"""The model-based rows, in table order (:mod:`baselines.constellation`)."""

REFERENCE: str = "PlanetPhasing"
"""The row every other is compared with (P(improvement))."""

TRAINING_ONLY_KEYS: frozenset[str] = frozenset({"action_levels"})
"""ConstellationConfig fields an agent may have been trained with other values of: its
three levels command the same areas as the laws' -1, 0 and +1."""


def constellation_agent(
    agent: ShippedAgent, config: Any, command: str = "mean"
) -> tuple[Any, str | None]:
    """``(policy, None)`` for a shipped agent scored on an env built from ``config``
    (commanding the mean of its levels, or with ``command="level"`` the most probable
    one: :class:`~training.fleet_agents.FleetPolicy`), or ``(None, why not)``."""
    from training.fleet_agents import FleetPolicy

    problem = agent.config_mismatch(config, TRAINING_ONLY_KEYS)
    if problem is not None:
        return None, problem
    if agent.algo != "ppo":
        return None, f"a constellation agent must be PPO with discrete levels, got {agent.algo}"
    return FleetPolicy(agent.model_path, command=command), None


def _scored_days(record: dict[str, Any], limit: float) -> float:
    """An episode's score: its days to capture, or the episode's ``limit`` [days] without."""
    return record["days"] if record["captured"] else limit


def _row(
    name: str,
    recs: list[dict[str, Any]],
    ref: dict[int, float],
    limit: float,
    n_boot: int,
    seed: int,
) -> dict[str, Any]:
    days = np.array([_scored_days(r, limit) for r in recs])
    point, low, high = stratified_bootstrap_ci(days, n_boot=n_boot, seed=seed)
    row: dict[str, Any] = {
        "policy": name,
        "episodes": len(recs),
        "captured": int(sum(r["captured"] for r in recs)),
        "iqm_days": point,
        "iqm_days_ci": [low, high],
        "worst_days": float(days.max()),
        "mean_ratio_to_bound": float(np.mean(days / [r["bound_days"] for r in recs])),
        "min_separation_m": float(min(r["min_separation_m"] for r in recs)),
        "min_charge": float(min(r["min_charge"] for r in recs)),
        "collisions": int(sum(r["collision"] for r in recs)),
    }
    if name != REFERENCE:
        mine: dict[int, list[float]] = {}
        for d, r in zip(days, recs, strict=True):
            mine.setdefault(r["episode"], []).append(float(d))
        theirs = {k: [ref[k]] for k in mine}
        row["p_improvement_over_planet"] = probability_of_improvement(
            mine, theirs, lower_is_better=True
        )
    return row


def score_constellation(
    out_dir: Path | None,
    agents: list[ShippedAgent],
    episodes: int,
    notes: list[str],
    *,
    n_boot: int = 2000,
    seed: int = 0,
    command: str = "mean",
) -> dict[str, Any]:
    """Fly the laws and ``agents`` on ``episodes`` seeded releases; the rows (each law, each
    agent seed, then one pooled row per algo over its seeds), the per-episode records, and
    with ``out_dir`` its ``constellation_eval.json`` and ``.md``. ``command``: how the
    agents turn their levels into commands (rows of ``"level"`` are marked so)."""
    import gymnasium as gym

    from baselines.constellation import MinimumTimeBangBang, PlanetPhasing, fly

    env = gym.make(CONSTELLATION_ID)
    cfg = env.unwrapped.config
    policies: dict[str, Any] = {
        "MinimumTimeBangBang": MinimumTimeBangBang(env),
        "PlanetPhasing": PlanetPhasing(env),
    }
    groups: dict[str, list[str]] = {}
    for agent in agents:
        policy, problem = constellation_agent(agent, cfg, command)
        if policy is None:
            notes.append(f"skipped {agent.model_path}: {problem}")
            continue
        label = agent.policy if command == "mean" else f"{agent.policy} ({command})"
        name = f"{label} seed{agent.seed}"
        policies[name] = policy
        groups.setdefault(label, []).append(name)
    records: list[dict[str, Any]] = []
    for name, policy in policies.items():
        for k in range(int(episodes)):
            rec = fly(env, policy, seed=EPISODE_SEED_BASE + k)
            records.append({"policy": name, "episode": k, **rec})
    env.close()
    limit = cfg.episode_seconds / 86400.0
    by = {name: [r for r in records if r["policy"] == name] for name in policies}
    ref = {r["episode"]: _scored_days(r, limit) for r in by[REFERENCE]}
    rows = [_row(name, recs, ref, limit, n_boot, seed) for name, recs in by.items()]
    for algo, names in groups.items():
        if len(names) > 1:
            pooled = [r for n in names for r in by[n]]
            rows.append(_row(f"{algo} ({len(names)} seeds)", pooled, ref, limit, n_boot, seed))
    result = {
        "env_id": CONSTELLATION_ID,
        "agent_command": command,
        "episode_seeds": [EPISODE_SEED_BASE + k for k in range(int(episodes))],
        "rows": rows,
        "records": records,
    }
    if out_dir is not None:
        from seff_gym.io import atomic_write_text

        atomic_write_text(out_dir / "constellation_eval.json", json.dumps(result, indent=1) + "\n")
        atomic_write_text(out_dir / "constellation_eval.md", results_table(result))
    return result


def results_table(result: dict[str, Any]) -> str:
    """The Markdown table of :func:`score_constellation`'s rows."""
    n = len(result["episode_seeds"])
    lines = [
        f"{n} releases of 12 paper CubeSats at 510 km (seeds {result['episode_seeds'][0]}..); "
        "days to capture, lower is better; an episode without a capture counts as its "
        "180 days.",
        "",
        "| policy | captured | IQM days [95% CI] | worst | ratio to bound | "
        "P(better than Planet) | min sep. [m] | min charge |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in result["rows"]:
        low, high = r["iqm_days_ci"]
        p = r.get("p_improvement_over_planet")
        lines.append(
            f"| {r['policy']} | {r['captured']}/{r['episodes']} | {r['iqm_days']:.1f} "
            f"[{low:.1f}, {high:.1f}] | {r['worst_days']:.1f} | "
            f"{r['mean_ratio_to_bound']:.3f} | {'' if p is None else f'{p:.2f}'} | "
            f"{r['min_separation_m']:.0f} | {r['min_charge']:.3f} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """``python -m training.constellation_scoring [--episodes K] [--command level]
    [--out DIR]``: the laws and the shipped agents on ``K`` releases (default 50, the full
    protocol's), their table printed (and with ``--out``, written there)."""
    import argparse

    from seff_gym.io import check_output_folder
    from training.artifacts import discover_agents
    from training.fleet_agents import COMMANDS
    from training.options import AGENTS_DIR

    parser = argparse.ArgumentParser(prog="python -m training.constellation_scoring")
    parser.add_argument("--episodes", type=int, default=FULL_SEEDS, help="releases")
    parser.add_argument("--command", choices=COMMANDS, default="mean", help="agents' command")
    parser.add_argument("--agents", default=str(AGENTS_DIR), help="shipped agents' folder")
    parser.add_argument("--out", default=None, help="folder for the JSON and Markdown")
    args = parser.parse_args(argv)
    out = None if args.out is None else Path(args.out)
    if out is not None:
        check_output_folder(out)
    agents = discover_agents(args.agents, (CONSTELLATION_ID,))
    notes: list[str] = []
    result = score_constellation(out, agents, args.episodes, notes, command=args.command)
    print(results_table(result), end="")
    for note in notes:
        print(f"note: {note}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
