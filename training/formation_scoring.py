"""The formation part of ``seff-gym evaluate``: baselines and trained agents on
``seff_gym/DragFormation-v0``, scored by :func:`baselines.formation.evaluate.evaluate_formation`.

Every policy flies the same seeded episodes of each task (``rendezvous``,
``station_keeping``) in the ``'ideal'`` inner loop at the env's default 60 s control
period. An agent trained at a coarser period (its ``config.json`` says which) decides every
``control_period / 60 s`` steps and its command is held in between
(:func:`baselines.formation.evaluate.decision_steps`); the episodes, the dynamics and the
metrics are the baselines' own. An agent trained with another physical setting (say, another
altitude or mass) is skipped with a note; the settings that only shape training (the task
distribution and length, the reward, the control period) may differ.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from training.artifacts import ShippedAgent
from training.policies import AgentPolicy

__all__ = ["TRAINING_ONLY_KEYS", "formation_agent", "score_formation", "pooled_rows"]

TRAINING_ONLY_KEYS: frozenset[str] = frozenset(
    {
        "task",
        "episode_seconds",
        "position_scale",
        "command_weight",
        "control_period",
        "lost_distance",
        "density_sigma",
        "density_tau",
        "density_scale_range",
    }
)
"""FormationConfig fields an agent may have been trained with other values of: they shape
the training episodes (their draw, length and density uncertainty) and the reward, not the
satellites, orbit and inner loop it is scored with."""


def formation_agent(agent: ShippedAgent, env: Any) -> tuple[AgentPolicy | None, str | None]:
    """``(policy, None)`` for a formation agent scored on ``env``, or ``(None, why not)``.

    The policy's ``control_period`` is the one it was trained at."""
    problem = agent.config_mismatch(env.config, TRAINING_ONLY_KEYS)
    if problem is not None:
        return None, problem
    kwargs = agent.env_kwargs()
    policy = AgentPolicy(
        agent.algo,
        agent.model_path,
        agent.vecnormalize_path,
        spaces=(env.observation_space, env.action_space),
    )
    policy.control_period = float(kwargs.get("control_period", env.config.control_period))
    return policy, None


def pooled_rows(results: dict[str, Any], groups: dict[str, list[str]]) -> None:
    """Add to ``results['results']`` one row per group (an algo) pooling the episodes of
    its members (the training seeds), with the same summary as every other row."""
    from baselines.formation.evaluate import summarize_episodes

    for label, names in groups.items():
        per_task: dict[str, Any] = {}
        for task in results["results"][names[0]]:
            eps = [e for n in names for e in results["results"][n][task]["episodes"]]
            per_task[task] = {"summary": summarize_episodes(eps), "episodes": eps}
        results["results"][label] = per_task


def score_formation(
    out_dir: Path | None,
    agents: list[ShippedAgent],
    seeds: int,
    notes: list[str],
    figures: bool = True,
) -> dict[str, Any]:
    """Score the formation baselines and ``agents`` (rows ``<algo> seed<N>``, then one
    pooled row ``<algo> (<k> seeds)`` per algo) on ``seeds`` episodes per task."""
    from baselines.formation.evaluate import evaluate_formation, write_formation_results
    from seff_gym.envs.formation.env import FormationEnv

    env = FormationEnv()
    policies: dict[str, Any] = {}
    groups: dict[str, list[str]] = {}
    for agent in agents:
        policy, problem = formation_agent(agent, env)
        if policy is None:
            notes.append(f"skipped {agent.model_path}: {problem}")
            continue
        name = f"{agent.policy} seed{agent.seed}"
        policies[name] = policy
        groups.setdefault(agent.policy, []).append(name)
    results = evaluate_formation(
        out_dir if out_dir is not None else Path("."),
        seeds=seeds,
        figures=figures and out_dir is not None,
        policies=policies,
        write=False,
    )
    pooled_rows(results, {f"{k} ({len(v)} seeds)": v for k, v in groups.items()})
    results["decision_period_s"] = {
        name: float(getattr(p, "control_period", env.config.control_period))
        for name, p in policies.items()
    }
    if out_dir is not None:
        write_formation_results(out_dir, results)
    return results
