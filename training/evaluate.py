"""``seff-gym evaluate``: every policy on every environment, on the same fixed episodes.

The project's main job. For each attitude id (``seff_gym/SeffTracking-v0``,
``seff_gym/SeffSunTracking-v0`` and their flight tiers) it scores

* the paper's two controllers (``backstepping-tracking``, ``backstepping-sun``;
  model-based, they read the true state),
* every shipped agent ``training/agents/<env-short>/<algo>/seed<N>/model.zip`` with its
  ``vecnormalize.npz`` (``ppo``, ``sac``; checked against ``MANIFEST.sha256`` first; none
  shipped: a note, and the rest runs),
* each model named with ``--model`` in its own row (``--model-label``, default
  ``<algo>-user``), never pooled with the shipped agents,
* ``zero`` (no torque) and ``random`` (seeded uniform actions), for scale,

on one fixed episode set (:func:`~training.recording.episode_specs`): the paper's case of
that env plus ``--episodes`` episodes with random references and initial attitudes drawn
from seeds ``--seed + 1 ..``. Every policy sees the env's default actuator limit and
control period; an agent trained with a different limit, rate, observation or reward is
skipped with a note (the settings that only change which episodes are drawn, marked
``distribution`` in :class:`~seff_gym.envs.EnvConfig`, may differ).

The formation env (:mod:`training.formation_scoring`) and the constellation
(:mod:`training.constellation_scoring`: the phasing laws and the shared-parameter agents,
days to capture) are scored on episodes of their own, beside the attitude ids.

The steps live in their own modules: :mod:`training.recording` (episodes, recording),
:mod:`training.scoring` (figures, summary with bootstrap intervals), :mod:`training.report`
(table, files) and :mod:`training.plots`. Outputs go to ``--out`` (default
``seff-gym-results/``, outside the tracked tree; ``--update-committed`` rewrites the
repository's ``results/``). All numbers are deterministic under the seeds.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from seff_gym.envs import ENV_IDS as _REGISTERED
from seff_gym.envs import EnvConfig
from seff_gym.envs.registration import CONSTELLATION_ID, FORMATION_ID
from seff_gym.io import output_unit
from training.algorithms import ALGOS
from training.artifacts import ShippedAgent, companion_paths, discover_agents, env_short
from training.artifacts import verify_manifest as _verify_manifest
from training.options import AGENTS_DIR, RESIDUAL_AGENTS_DIR, agents_options
from training.policies import (
    BASELINE_POLICIES,
    AgentPolicy,
    RandomPolicy,
    ZeroPolicy,
    make_backstepping,
)
from training.recording import EpisodeSpec, Trajectory, episode_specs, make_envs, run_episodes
from training.report import markdown_table, write_results
from training.residual import RESIDUAL_LABELS, ResidualPolicy
from training.scoring import ROW_METRICS, clean, score_rows, summarize

__all__ = [
    "ENV_IDS",
    "EVAL_IDS",
    "PROTOCOLS",
    "POLICY_NAMES",
    "ROW_METRICS",
    "TRAINING_ONLY_KEYS",
    "DEFAULT_AGENTS_DIR",
    "DEFAULT_OUT",
    "COMMITTED_RESULTS",
    "EvalConfig",
    "resolve_env_id",
    "evaluate",
    "build_parser",
    "main",
]

ENV_IDS: tuple[str, ...] = tuple(_REGISTERED)
"""The attitude environments scored, in table order."""

EVAL_IDS: tuple[str, ...] = (*ENV_IDS, FORMATION_ID, CONSTELLATION_ID)
"""Everything ``seff-gym evaluate`` scores by default: the attitude ids, then the
formation env (:mod:`training.formation_scoring`) and the constellation
(:mod:`training.constellation_scoring`)."""

OWN_SCORING: tuple[str, ...] = (FORMATION_ID, CONSTELLATION_ID)
"""The ids scored by a module of their own (their own episodes and figures), not on the
attitude ids' episode set."""

POLICY_NAMES: tuple[str, ...] = (
    *BASELINE_POLICIES,
    *ALGOS,
    *RESIDUAL_LABELS.values(),
    "zero",
    "random",
)
"""Policy names, in table order (user models' rows come after the last algorithm's).
``residual``, ``residual-sac`` and ``residual-tqc``: the shipped residual agents
(:data:`~training.options.RESIDUAL_AGENTS_DIR`) trained with PPO, SAC and TQC
(:data:`~training.residual.RESIDUAL_LABELS`), each scored on its law
(:class:`~training.residual.ResidualPolicy`)."""

TRAINING_ONLY_KEYS: frozenset[str] = frozenset(
    f.name
    for f in dataclasses.fields(EnvConfig)
    if f.metadata.get("distribution") or f.metadata.get("training_signal")
)
"""EnvConfig fields that only change which episodes are drawn (or how long they last) or
the reward it was trained on; an agent trained with other values is still scored on the
common episode set, with the benchmark's reward."""

PROTOCOLS: tuple[str, ...] = ("quick", "full")
"""``quick``: the paper's case + ``episodes`` seeded episodes per attitude id, 5 episodes
per formation task (the default, a few minutes); ``full`` (protocol v2, the committed
results): the 50 held-out episodes per id of :mod:`training.heldout`, 50 per formation
task, and the protocol-v2 statistics (:mod:`training.protocol`)."""

FULL_FORMATION_SEEDS: int = 50
"""Episodes per formation task under the full protocol."""

DEFAULT_AGENTS_DIR: Path = AGENTS_DIR
"""Where the shipped agents live."""

DEFAULT_OUT: Path = Path("seff-gym-results")
"""Default output folder (relative to the working directory; ignored by git)."""

COMMITTED_RESULTS: Path = Path(__file__).resolve().parents[1] / "results"
"""The repository's committed results (written only with ``--update-committed``)."""


@dataclass
class EvalConfig:
    """Options of :func:`evaluate` (see ``seff-gym evaluate --help``)."""

    out: Path | None = DEFAULT_OUT
    agents_dir: Path = DEFAULT_AGENTS_DIR
    residual_dir: Path = RESIDUAL_AGENTS_DIR
    episodes: int = 8
    seed: int = 2024
    envs: tuple[str, ...] = EVAL_IDS
    formation_seeds: int = 5
    protocol: str = "quick"
    policies: tuple[str, ...] = POLICY_NAMES
    reference: str = "random"
    episode_seconds: float | None = None
    n_boot: int = 2000
    episode_indices: tuple[int, ...] | None = None
    plots: bool = True
    quiet: bool = False
    extra_agents: list[ShippedAgent] = field(default_factory=list)
    satellite: str | None = None
    verify_agents: bool = True


def resolve_env_id(env_id: str) -> str:
    """A benchmark id, given in full or by its short name (``SeffTracking-v0``).

    Raises
    ------
    ValueError
        For any other id.
    """
    for full in EVAL_IDS:
        if env_id in (full, env_short(full)):
            return full
    raise ValueError(f"unknown env id {env_id!r}; choose from {', '.join(EVAL_IDS)}")


def _sb3_missing() -> str | None:
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        return "stable-baselines3 is not installed (pip install 'seff-gym[train]')"
    return None


def _env_kwargs(episode_seconds: float | None) -> dict[str, Any]:
    """Env kwargs of the evaluation: the defaults, or shorter episodes (smoke tests)."""
    if episode_seconds is None:
        return {}
    default = EnvConfig()
    kwargs: dict[str, Any] = {"episode_seconds": float(episode_seconds)}
    fit = 0.4 * float(episode_seconds) / (default.reference_steps + 1)
    if fit < default.reference_rise_time:  # smoothed steps must fit the short episode
        kwargs["reference_rise_time"] = fit
    from training.train import check_env_kwargs

    check_env_kwargs(ENV_IDS[0], kwargs)
    return kwargs


def _check_user_models(config: EvalConfig) -> None:
    """Each ``--model`` on a scored env, with its own label and a seed of its own."""
    seen: dict[tuple[str, str, int], Path] = {}
    for a in config.extra_agents:
        if a.env_id not in config.envs:
            raise ValueError(f"--model {a.model_path}: env {a.env_id} is not among --envs")
        if a.policy in POLICY_NAMES:
            raise ValueError(f"--model-label {a.policy!r} is a built-in policy name")
        key = (a.env_id, a.policy, a.seed)
        if key in seen:
            raise ValueError(
                f"--model {a.model_path} and {seen[key]} are both {a.policy} seed {a.seed} on "
                f"{env_short(a.env_id)}: give each model of a row its own seed"
            )
        seen[key] = a.model_path


def _check(config: EvalConfig) -> list[EpisodeSpec]:
    """Validate the options; return the episode set (ValueError naming the option)."""
    for env_id in config.envs:
        if env_id not in EVAL_IDS:
            raise ValueError(f"unknown env id {env_id!r}; choose from {', '.join(EVAL_IDS)}")
    n = config.formation_seeds
    if isinstance(n, bool) or int(n) != n or n < 1:
        raise ValueError(f"formation_seeds must be a positive integer, got {n!r}")
    for name in config.policies:
        if name not in POLICY_NAMES:
            raise ValueError(f"unknown policy {name!r}; choose from {', '.join(POLICY_NAMES)}")
    if config.protocol not in PROTOCOLS:
        raise ValueError(f"protocol must be one of {PROTOCOLS}, got {config.protocol!r}")
    _check_user_models(config)
    if config.protocol == "full":
        specs = _heldout_specs(tuple(e for e in config.envs if e not in OWN_SCORING))
    else:
        specs = episode_specs(config.episodes, config.seed, config.reference)
    if config.episode_indices is not None:  # a subset (reproduction checks)
        bad = sorted(set(config.episode_indices) - {s.index for s in specs})
        if bad:
            raise ValueError(f"episode indices {bad} not in 0..{len(specs) - 1}")
        specs = [s for s in specs if s.index in set(config.episode_indices)]
    return specs


def _heldout_specs(env_ids: tuple[str, ...]) -> list[EpisodeSpec]:
    """The held-out set as episode specs (the same seeds and options for every id)."""
    from training.heldout import PAPER_EPISODE, heldout_episodes

    sets = [heldout_episodes(env_id) for env_id in env_ids] or [heldout_episodes(ENV_IDS[0])]
    if any(s != sets[0] for s in sets[1:]):
        raise ValueError("the held-out file holds different episodes for different ids")
    return [
        EpisodeSpec(k, e.seed, dict(e.options), e.name == PAPER_EPISODE)
        for k, e in enumerate(sets[0])
    ]


def _on_another_satellite(
    config: EvalConfig, specs: list[EpisodeSpec], notes: list[str]
) -> tuple[EvalConfig, list[EpisodeSpec], Any]:
    """The evaluation on ``config.satellite``: the attitude ids only, no shipped agent
    (they flew the paper's CubeSat), and the paper's S_d (cm^2 of that CubeSat) replaced
    by a random reference drawn in this satellite's range (its paper_case_* figures NaN)."""
    name = config.satellite
    try:
        sat = EnvConfig(satellite=name).satellite_model
    except ValueError as exc:
        raise ValueError(f"--satellite: {exc}") from None
    lo, hi = sat.area_range
    notes.append(
        f"satellite {name}: S_eff range {lo * 1e4:.2f}-{hi * 1e4:.2f} cm^2; every episode has "
        "a random reference in that range (the paper's case is the paper CubeSat's), and "
        "the shipped agents and the formation and constellation envs are not scored (the "
        "paper's CubeSat)"
    )
    envs = tuple(e for e in config.envs if e not in OWN_SCORING)
    policies = tuple(p for p in config.policies if p not in ALGOS)
    first = specs[0]
    if first.paper_case:
        options = {"initial_state": "paper", "reference": config.reference}
        specs = [dataclasses.replace(first, options=options, paper_case=False), *specs[1:]]
    return dataclasses.replace(config, envs=envs, policies=policies), specs, sat


def _select_agents(config: EvalConfig, notes: list[str]) -> list[ShippedAgent]:
    """Shipped agents of the asked algos (hash-checked), then the user's models."""
    learned = [p for p in config.policies if p in ALGOS]
    if learned and not Path(config.agents_dir).is_dir():
        raise ValueError(f"--agents {config.agents_dir}: no such folder")
    agents = [
        a for a in discover_agents(config.agents_dir, tuple(config.envs)) if a.algo in learned
    ]
    for a in agents:
        _verify_manifest(config.agents_dir, a.files(), required=config.verify_agents)
        problem = a.normalization_problem()
        if problem is not None:
            raise ValueError(f"{a.model_path}: {problem}")
    found = {a.algo for a in agents}
    missing = [p for p in learned if p not in found]
    where = f"under {config.agents_dir} for {', '.join(env_short(e) for e in config.envs)}"
    if missing and tuple(config.policies) != POLICY_NAMES:  # asked for by name: an error
        raise ValueError(
            f"no {' or '.join(missing)} agents {where}; train them, point --agents at them, "
            "or leave them out of --policies"
        )
    if missing:  # the default list: say so in the notes
        notes.append(f"no {' or '.join(missing)} agents {where}; not in this table")
    if any(p in RESIDUAL_LABELS.values() for p in config.policies):
        agents += _residual_agents(config, notes)
    return agents + list(config.extra_agents)


def _residual_agents(config: EvalConfig, notes: list[str]) -> list[ShippedAgent]:
    """The shipped residual agents of the scored ids and the asked rows (hash-checked;
    rows :data:`~training.residual.RESIDUAL_LABELS` by algorithm)."""
    root = Path(config.residual_dir)
    found = discover_agents(root, tuple(config.envs)) if root.is_dir() else []
    found = [a for a in found if RESIDUAL_LABELS.get(a.algo) in config.policies]
    for a in found:
        _verify_manifest(root, a.files(), required=config.verify_agents)
        if a.residual() is None:
            raise ValueError(f"{a.model_path}: not a residual agent (config.json names no law)")
    if not found:
        asked = " or ".join(p for p in config.policies if p in RESIDUAL_LABELS.values())
        notes.append(f"no {asked} agents under {root} for the scored ids; not in this table")
    return [dataclasses.replace(a, label=RESIDUAL_LABELS[a.algo]) for a in found]


def _policies_for(
    env_id: str, env: Any, config: EvalConfig, agents: list[ShippedAgent], notes: list[str]
) -> list[tuple[str, int | None, Any]]:
    """``(row label, training seed or None, policy)`` for one env, in table order."""
    entries: list[tuple[str, int | None, Any]] = []
    for name in config.policies:
        if name in BASELINE_POLICIES:
            entries.append((name, None, make_backstepping(name, env)))
        elif name == "zero":
            entries.append((name, None, ZeroPolicy()))
        elif name == "random":
            entries.append((name, None, RandomPolicy(config.seed)))
    spaces = (env.observation_space, env.action_space)
    for agent in (a for a in agents if a.env_id == env_id):
        problem = agent.config_mismatch(env.config, TRAINING_ONLY_KEYS) or _sb3_missing()
        if problem is not None:
            if agent in config.extra_agents:  # the user named it: an error, not a note
                raise ValueError(f"--model {agent.model_path}: {problem}")
            notes.append(f"skipped {agent.model_path}: {problem}")
            continue
        policy = AgentPolicy(agent.algo, agent.model_path, agent.vecnormalize_path, spaces=spaces)
        residual = agent.residual()
        if residual is not None:  # trained as a correction on a law: put it back on it
            law, scale = residual
            policy = ResidualPolicy(policy, make_backstepping(law, env), scale)
        entries.append((agent.policy, agent.seed, policy))
    order = {n: float(i) for i, n in enumerate(POLICY_NAMES)}
    user = order[ALGOS[-1]] + 0.5
    entries.sort(key=lambda e: (order.get(e[0], user), e[0], -1 if e[1] is None else e[1]))
    return entries


def _progress(config: EvalConfig, text: str) -> None:
    if not config.quiet:
        print(text, file=sys.stderr, flush=True)


def _meta(
    config: EvalConfig, specs: list[EpisodeSpec], env_kwargs: dict[str, Any], notes: list[str]
) -> dict[str, Any]:
    cfg = EnvConfig(**env_kwargs)
    return {
        "seed": config.seed,
        "random_episodes": config.episodes,
        "episode_seeds": [s.seed for s in specs],
        "episodes": len(specs),
        "random_reference": config.reference,
        "episode_seconds": float(cfg.episode_seconds),
        "torque_limit_Nm": float(cfg.torque_limit),
        "notes": notes,
        "control_period_s": float(cfg.control_period),
        "protocol": config.protocol,
    }


def evaluate(config: EvalConfig) -> dict[str, Any]:
    """Score the policies; write the outputs into ``config.out`` (unless None).

    The output folder is checked and locked before any rollout, and written as one unit
    (:func:`seff_gym.io.output_unit`: a second evaluate into it is refused, and its
    ``output-manifest.json``, written last, lists the files of this run). Progress goes to
    stderr (one line per env x policy) unless ``config.quiet``.

    Returns
    -------
    dict
        ``rows`` (results.json), ``summary``, ``episodes``, ``notes``, ``markdown``,
        ``traces`` (paper-case trajectories for the plots) and ``elapsed_s``.

    Raises
    ------
    ValueError
        Unknown env id or policy name, bad episode count, a user model that clashes or
        cannot be scored, an unreadable or altered shipped agent, an unusable output folder.
    """
    specs = _check(config)
    with contextlib.ExitStack() as unit:
        if config.out is not None:  # one unit: locked while written, its manifest last
            unit.enter_context(output_unit(config.out, "seff-gym evaluate"))
        return _score(config, specs)


def _score(config: EvalConfig, specs: list[EpisodeSpec]) -> dict[str, Any]:
    """:func:`evaluate` once its options are checked and its output folder is held."""
    env_kwargs = _env_kwargs(config.episode_seconds)
    notes: list[str] = []
    if config.satellite is not None:
        config, specs, sat = _on_another_satellite(config, specs, notes)
        # one loaded Satellite for every env: it is read and its range searched once
        env_kwargs["satellite"] = sat
    agents = _select_agents(config, notes)
    rows: list[dict[str, Any]] = []
    episodes: list[dict[str, Any]] = []
    traces: dict[str, dict[str, list[tuple[Any, Trajectory]]]] = {}
    t0 = time.perf_counter()
    for env_id in (e for e in config.envs if e not in OWN_SCORING):
        envs = make_envs(env_id, len(specs), env_kwargs)
        limit = float(envs[0].config.torque_limit)
        traces[env_id] = {}
        for name, seed, policy in _policies_for(env_id, envs[0], config, agents, notes):
            t1 = time.perf_counter()
            trajectories = run_episodes(policy, envs, specs)
            row, eps = score_rows(env_id, name, seed, specs, trajectories, limit)
            rows.append(row)
            episodes += eps
            traces[env_id].setdefault(name, []).append((seed, trajectories[0]))
            who = name if seed is None else f"{name} seed {seed}"
            _progress(
                config,
                f"  {env_short(env_id)}: {who} ({len(specs)} episodes, "
                f"{time.perf_counter() - t1:.1f} s)",
            )
        for env in envs:
            env.close()
    formation = _scored_apart(
        config,
        FORMATION_ID,
        lambda: _formation(config, agents, notes),
        lambda f: f"{len(f['results'])} rows ({len(f['seeds'])} episodes per task",
    )
    constellation = _scored_apart(
        config,
        CONSTELLATION_ID,
        lambda: _constellation(config, agents, notes),
        lambda c: f"{len(c['rows'])} rows ({len(c['episode_seeds'])} releases",
    )
    summary = summarize(rows, episodes, n_boot=config.n_boot, seed=config.seed)
    summary["meta"] = _meta(config, specs, env_kwargs, notes)
    md = markdown_table(rows, summary, notes) if rows else ""
    protocol = None
    if config.protocol == "full" and rows:
        from training.protocol import protocol_summary, verdict_lines

        protocol = protocol_summary(
            episodes, BASELINE_POLICIES, n_boot=config.n_boot, seed=config.seed
        )
        md += "\n" + "\n".join(verdict_lines(protocol))
    if formation is not None:
        from baselines.formation.evaluate import results_table

        md += f"\n### {env_short(FORMATION_ID)}\n\n{results_table(formation)}\n"
    if constellation is not None:
        from training.constellation_scoring import results_table as constellation_table

        head = f"{env_short(CONSTELLATION_ID)}: the phasing laws and the shared-parameter agents"
        md += f"\n### {head}\n\n{constellation_table(constellation)}\n"
    result = {
        "rows": clean(rows),
        "summary": clean(summary),
        "episodes": clean(episodes),
        "notes": notes,
        "markdown": md,
        "traces": traces,
        "formation": formation,
        "constellation": constellation,
        "protocol_v2": protocol,
        "elapsed_s": time.perf_counter() - t0,
    }
    if config.out is not None:
        write_results(config.out, result)
        if config.plots:
            from training.plots import write_plots

            limit = summary["meta"]["torque_limit_Nm"]
            write_plots(
                Path(config.out) / "plots", rows, traces, agents, config.envs, limit, protocol
            )
    return result


def _scored_apart(
    config: EvalConfig, env_id: str, score: Any, describe: Any
) -> dict[str, Any] | None:
    """``score()`` of an id of :data:`OWN_SCORING` when it is among ``config.envs`` (with
    the protocol recorded and a progress line, ``describe(result)`` and the seconds)."""
    if env_id not in config.envs:
        return None
    t1 = time.perf_counter()
    result = score()
    result["protocol"] = config.protocol
    _progress(
        config, f"  {env_short(env_id)}: {describe(result)}, {time.perf_counter() - t1:.1f} s)"
    )
    return result


def _formation(config: EvalConfig, agents: list[ShippedAgent], notes: list[str]) -> dict[str, Any]:
    """The formation rows (baselines, then the formation agents) on seeded episodes."""
    from training.formation_scoring import score_formation

    mine = [a for a in agents if a.env_id == FORMATION_ID]
    if _sb3_missing() is not None:
        mine = []
    out = None if config.out is None else Path(config.out) / "formation"
    seeds = FULL_FORMATION_SEEDS if config.protocol == "full" else config.formation_seeds
    return score_formation(out, mine, seeds, notes, figures=config.plots)


def _constellation(
    config: EvalConfig, agents: list[ShippedAgent], notes: list[str]
) -> dict[str, Any]:
    """The constellation rows (the laws, then the shared-parameter agents) on seeded
    releases (:mod:`training.constellation_scoring`)."""
    from training.constellation_scoring import FULL_SEEDS, score_constellation

    mine = [a for a in agents if a.env_id == CONSTELLATION_ID]
    if _sb3_missing() is not None:
        mine = []
    out = None if config.out is None else Path(config.out) / "constellation"
    seeds = FULL_SEEDS if config.protocol == "full" else config.formation_seeds
    return score_constellation(out, mine, seeds, notes, n_boot=config.n_boot, seed=config.seed)


def build_parser() -> argparse.ArgumentParser:
    """Argument parser of ``seff-gym evaluate``."""
    d = EvalConfig()
    p = argparse.ArgumentParser(
        prog="seff-gym evaluate",
        description="Score the backstepping baselines, the shipped agents, zero and random "
        "policies on the same fixed episodes of both environments.",
        parents=[agents_options()],
    )
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        help=f"output folder (default {d.out}/ in the working directory)",
    )
    p.add_argument(
        "--update-committed",
        action="store_true",
        help=f"write into the repository's committed results ({COMMITTED_RESULTS})",
    )
    p.add_argument(
        "--model",
        action="append",
        default=[],
        metavar="ENV:ALGO:SEED:PATH",
        help="also score this model zip (its vecnormalize.npz next to it) in its "
        "own row; repeat for more seeds",
    )
    p.add_argument(
        "--model-label",
        default=None,
        metavar="NAME",
        help="row label of the --model rows (default <algo>-user)",
    )
    p.add_argument(
        "--residual-agents",
        dest="residual_dir",
        type=Path,
        default=d.residual_dir,
        help="folder of the residual agents scored as 'residual' (default: the shipped "
        "ones, training/residual_agents)",
    )
    p.add_argument(
        "--episodes",
        type=int,
        default=d.episodes,
        help=f"random episodes besides the paper's case (default {d.episodes})",
    )
    p.add_argument(
        "--seed", type=int, default=d.seed, help=f"seed of the episode set (default {d.seed})"
    )
    p.add_argument(
        "--envs",
        nargs="+",
        default=list(d.envs),
        help=f"env ids, full or short (default all: {' '.join(env_short(e) for e in d.envs)})",
    )
    p.add_argument(
        "--protocol",
        choices=PROTOCOLS,
        default=d.protocol,
        help="quick (default: the paper's case + --episodes per id, a few minutes) or full "
        "(protocol v2: 50 held-out episodes per id, IQM, profiles, P(improvement); the "
        "committed results)",
    )
    p.add_argument(
        "--formation-seeds",
        type=int,
        default=d.formation_seeds,
        help=f"quick protocol: episodes per formation task and constellation releases "
        f"(default {d.formation_seeds}; the full protocol flies 50)",
    )
    p.add_argument(
        "--policies",
        nargs="+",
        default=list(d.policies),
        help=f"built-in policies to score (default all: {' '.join(POLICY_NAMES)})",
    )
    p.add_argument(
        "--reference",
        default=d.reference,
        help="reference mode of the random episodes (random, mixed, steps)",
    )
    p.add_argument(
        "--episode-seconds", type=float, default=None, help="shorter episodes (smoke tests only)"
    )
    p.add_argument(
        "--n-boot",
        type=int,
        default=d.n_boot,
        help=f"bootstrap replicates of the intervals (default {d.n_boot})",
    )
    p.add_argument(
        "--satellite",
        default=None,
        metavar="NAME",
        help="score the model-based policies on another satellite: a gallery name "
        "(6u-wings, 12u-dish, broadband-flat, 3u-drag-sail) or a geometry file",
    )
    p.add_argument(
        "--unverified-agents",
        action="store_true",
        help="load agents from a folder without MANIFEST.sha256 (their files unchecked)",
    )
    p.add_argument("--no-plots", dest="plots", action="store_false", help="skip the figures")
    p.add_argument("--quiet", action="store_true", help="print neither progress nor table")
    return p


def _parse_model(text: str, label: str | None) -> ShippedAgent:
    parts = text.split(":", 3)
    if len(parts) != 4:
        raise ValueError(f"--model wants ENV:ALGO:SEED:PATH, got {text!r}")
    env_id, algo, seed, path = parts
    env_id = resolve_env_id(env_id)
    if algo not in ALGOS:
        raise ValueError(f"unknown algo {algo!r}; choose from {', '.join(ALGOS)}")
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"model file not found: {p}")
    try:
        seed_i = int(seed)
    except ValueError:
        raise ValueError(f"--model seed must be an integer, got {seed!r}") from None
    vn = companion_paths(p)[0]
    cfg = p.parent / "config.json"
    agent = ShippedAgent(
        env_id,
        algo,
        seed_i,
        p,
        vn if vn.is_file() else None,
        None,
        cfg if cfg.is_file() else None,
        label or f"{algo}-user",
    )
    problem = agent.normalization_problem()
    if problem is not None:
        raise ValueError(f"--model {p}: {problem}")
    return agent


def _out_folder(args: argparse.Namespace) -> Path:
    """``--out`` / ``--update-committed`` -> the folder to write (ValueError on misuse)."""
    if args.update_committed:
        if not (COMMITTED_RESULTS.parent / "pyproject.toml").is_file():
            raise ValueError("--update-committed needs a source checkout of seff-gym")
        if args.out is not None and args.out.resolve() != COMMITTED_RESULTS:
            raise ValueError("--update-committed writes the committed results; drop --out")
        if args.satellite is not None:
            raise ValueError("--update-committed scores the paper's CubeSat; drop --satellite")
        return COMMITTED_RESULTS
    out = DEFAULT_OUT if args.out is None else args.out
    if out.resolve() == COMMITTED_RESULTS:
        raise ValueError(
            f"{out} holds the committed results; pass --update-committed to regenerate them"
        )
    return out


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``seff-gym evaluate``: print the table, write the files; return 0."""
    args = build_parser().parse_args(argv)
    extra = [_parse_model(m, args.model_label) for m in args.model]
    cfg = EvalConfig(
        out=_out_folder(args),
        agents_dir=args.agents_dir,
        residual_dir=args.residual_dir,
        episodes=args.episodes,
        seed=args.seed,
        envs=tuple(resolve_env_id(e) for e in args.envs),
        formation_seeds=args.formation_seeds,
        protocol=args.protocol,
        policies=tuple(args.policies),
        reference=args.reference,
        episode_seconds=args.episode_seconds,
        n_boot=args.n_boot,
        plots=args.plots,
        quiet=args.quiet,
        extra_agents=extra,
        satellite=args.satellite,
        verify_agents=not args.unverified_agents,
    )
    from training.threads import set_torch_threads

    try:
        set_torch_threads(1)
    except ImportError:  # baselines, zero and random need no torch
        pass
    result = evaluate(cfg)
    if not cfg.quiet:
        print(result["markdown"])
        print(
            f"wrote {cfg.out}/ (results.json, summary.json, episodes.json, results.md"
            f"{', plots/' if cfg.plots else ''}) in {result['elapsed_s']:.1f} s",
            file=sys.stderr,
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
