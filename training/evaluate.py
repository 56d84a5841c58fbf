"""``seff-gym evaluate``: every policy on both environments, on the same fixed episodes.

The project's main job. For each env id (``seff_gym/SeffTracking-v0``,
``seff_gym/SeffSunTracking-v0``) it scores

* the paper's two controllers (``backstepping-tracking``, ``backstepping-sun``;
  model-based, they read the true state),
* every shipped agent ``training/agents/<env-short>/<algo>/seed<N>/model.zip`` with its
  ``vecnormalize.pkl`` (``ppo``, ``sac``; none shipped: a note, and the rest runs),
* ``zero`` (no torque) and ``random`` (seeded uniform actions), for scale,

on one fixed episode set (:func:`episode_specs`): the paper's case of that env (its
reference, its initial state ``q0``, ``w0 = 0``) plus ``--episodes`` episodes with random
references and random initial attitudes drawn from seeds ``--seed + 1 ..``. Every policy
sees the env's default actuator limit (5 mN m per axis) and control period (0.1 s):
those are not configurable here, and an agent trained with a different limit, rate,
observation or reward is skipped with a note.

Per episode it records the trajectory from ``info`` and computes
:func:`seff_gym.metrics.trajectory_metrics` plus the return and the tumble flag. A row per
env x policy x seed (``seed`` = training seed, ``None`` for the others) holds the means
over episodes (``return``, ``rms_e_e_cm2``, ..., ``tumble_rate``) and the paper case's
figures (``paper_case_<metric>``). ``summary.json`` gives, per env and policy, the mean
and 95 % interval of every metric: stratified bootstrap over training seeds within each
episode for the learned agents (rliable's method, :mod:`training.stats`), bootstrap over
episodes for single-seed policies.

Outputs in ``--out`` (default ``results/``), each written atomically: ``results.json``,
``summary.json``, ``episodes.json`` (per-episode figures), ``results.md`` (also printed)
and ``plots/`` (:mod:`training.plots`). All numbers are deterministic under the seeds.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from seff_gym.io import atomic_write_text
from seff_gym.metrics import trajectory_metrics

from .artifacts import ShippedAgent, discover_agents, env_short
from .policies import BASELINE_POLICIES, AgentPolicy, RandomPolicy, ZeroPolicy, make_backstepping
from .stats import stratified_bootstrap_ci
from .train import ensure_registered

__all__ = [
    "ENV_IDS",
    "POLICY_NAMES",
    "ROW_METRICS",
    "DEFAULT_AGENTS_DIR",
    "EpisodeSpec",
    "Trajectory",
    "EvalConfig",
    "episode_specs",
    "run_episodes",
    "episode_figures",
    "evaluate",
    "summarize",
    "markdown_table",
    "build_parser",
    "main",
]

ENV_IDS: tuple[str, ...] = ("seff_gym/SeffTracking-v0", "seff_gym/SeffSunTracking-v0")
"""The environments scored, in table order."""

POLICY_NAMES: tuple[str, ...] = (
    "backstepping-tracking",
    "backstepping-sun",
    "ppo",
    "sac",
    "zero",
    "random",
)
"""Policy names, in table order."""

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

DEFAULT_AGENTS_DIR: Path = Path(__file__).resolve().parent / "agents"
"""Where the shipped agents live."""

_DISTRIBUTION_KEYS = frozenset(
    {
        "reference",
        "initial_state",
        "initial_rate",
        "paper_reference_probability",
        "reference_margin",
        "reference_components",
        "reference_min_frequency",
        "reference_max_frequency",
        "reference_steps",
        "reference_rise_time",
        "episode_seconds",
    }
)
"""Env kwargs that only change which episodes are drawn (or how long they last); an agent
trained with other values is still scored on the common episode set."""


@dataclass(frozen=True)
class EpisodeSpec:
    """One evaluation episode: reset seed and options, and whether it is the paper's case."""

    index: int
    seed: int
    options: dict[str, Any]
    paper_case: bool


@dataclass
class Trajectory:
    """A recorded episode (SI units), ``n + 1`` samples for ``n`` actions.

    ``torque[k]`` is the torque held on ``[t[k], t[k+1])``; its last row repeats the last
    applied torque (zero-order hold) so that every array has ``n + 1`` rows.
    """

    t: np.ndarray
    S_eff: np.ndarray
    S_d: np.ndarray
    e_e: np.ndarray
    e_s: np.ndarray
    sun_projection: np.ndarray
    torque: np.ndarray
    mode: np.ndarray
    saturated: np.ndarray
    reward: np.ndarray
    tumbled: bool


@dataclass
class EvalConfig:
    """Options of :func:`evaluate` (see ``seff-gym evaluate --help``)."""

    out: Path | None = Path("results")
    agents_dir: Path = DEFAULT_AGENTS_DIR
    episodes: int = 8
    seed: int = 2024
    envs: tuple[str, ...] = ENV_IDS
    policies: tuple[str, ...] = POLICY_NAMES
    reference: str = "random"
    episode_seconds: float | None = None
    n_boot: int = 2000
    episode_indices: tuple[int, ...] | None = None
    plots: bool = True
    quiet: bool = False
    extra_agents: list[ShippedAgent] = field(default_factory=list)


def episode_specs(episodes: int, seed: int, reference: str = "random") -> list[EpisodeSpec]:
    """The fixed episode set: the paper's case, then ``episodes`` seeded random ones."""
    if isinstance(episodes, bool) or int(episodes) != episodes or episodes < 0:
        raise ValueError(f"episodes must be a non-negative integer, got {episodes!r}")
    specs = [EpisodeSpec(0, int(seed), {"initial_state": "paper", "reference": "paper"}, True)]
    for i in range(1, int(episodes) + 1):
        specs.append(
            EpisodeSpec(i, int(seed) + i, {"initial_state": "random", "reference": reference},
                        False)
        )
    return specs


def _make_envs(env_id: str, n: int, env_kwargs: dict[str, Any]) -> list[Any]:
    import gymnasium as gym

    ensure_registered(env_id)
    return [gym.make(env_id, **env_kwargs).unwrapped for _ in range(n)]


def run_episodes(policy: Any, envs: list[Any], specs: list[EpisodeSpec]) -> list[Trajectory]:
    """Run ``policy`` on one env per episode, all in lock-step (one batched predict per step).

    Episodes that end early (tumbling) keep their last observation in the batch; their
    actions are ignored.
    """
    if len(envs) != len(specs):
        raise ValueError("need one env per episode spec")
    if hasattr(policy, "reset"):
        policy.reset()
    n = len(envs)
    obs = []
    logs: list[dict[str, list[Any]]] = []
    keys = ("t", "S_eff", "S_d", "e_e", "e_s", "sun_projection", "mode")
    for env, spec in zip(envs, specs, strict=True):
        o, info = env.reset(seed=spec.seed, options=dict(spec.options))
        obs.append(o)
        log = {k: [info[k]] for k in keys}
        log.update(torque=[], saturated=[], reward=[], tumbled=[False])
        logs.append(log)
    obs_b = np.stack(obs)
    done = np.zeros(n, dtype=bool)
    episode_start = np.ones(n, dtype=bool)
    state = None
    while not done.all():
        actions, state = policy.predict(obs_b, state=state, episode_start=episode_start,
                                        deterministic=True)
        actions = np.asarray(actions, dtype=np.float32).reshape(n, 3)
        episode_start = np.zeros(n, dtype=bool)
        for i in np.flatnonzero(~done):
            o, r, term, trunc, info = envs[i].step(actions[i])
            obs_b[i] = o
            log = logs[i]
            for k in keys:
                log[k].append(info[k])
            log["torque"].append(np.asarray(info["torque"], dtype=np.float64))
            log["saturated"].append(int(info["saturated"]))
            log["reward"].append(float(r))
            log["tumbled"][0] = bool(info["tumbled"])
            if term or trunc:
                done[i] = True
    out = []
    for log in logs:
        tau = np.array(log["torque"]).reshape(-1, 3)
        tau = np.vstack([tau, tau[-1:]]) if len(tau) else np.zeros((1, 3))
        out.append(
            Trajectory(
                t=np.asarray(log["t"], dtype=np.float64),
                S_eff=np.asarray(log["S_eff"], dtype=np.float64),
                S_d=np.asarray(log["S_d"], dtype=np.float64),
                e_e=np.asarray(log["e_e"], dtype=np.float64),
                e_s=np.asarray(log["e_s"], dtype=np.float64),
                sun_projection=np.asarray(log["sun_projection"], dtype=np.float64),
                torque=tau,
                mode=np.asarray(log["mode"], dtype=np.int64),
                saturated=np.asarray(log["saturated"], dtype=np.int64),
                reward=np.asarray(log["reward"], dtype=np.float64),
                tumbled=bool(log["tumbled"][0]),
            )
        )
    return out


def episode_figures(traj: Trajectory, torque_limit: float) -> dict[str, float]:
    """Metrics of one episode: :func:`~seff_gym.metrics.trajectory_metrics` and more.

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
    m["saturation_fraction"] = (
        float(np.mean(traj.saturated > 0)) if traj.saturated.size else 0.0
    )
    m["return"] = float(np.sum(traj.reward))
    m["tumble_rate"] = 1.0 if traj.tumbled else 0.0
    m["episode_steps"] = int(traj.reward.size)
    return m


def _clean(x: Any) -> Any:
    """NaN/inf -> None, numpy scalars -> Python, recursively (strict JSON)."""
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, (np.floating, float)):
        v = float(x)
        return v if math.isfinite(v) else None
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def _mean(values: list[float]) -> float:
    a = np.asarray([np.nan if v is None else v for v in values], dtype=np.float64)
    a = a[np.isfinite(a)]
    return float(a.mean()) if a.size else float("nan")


def _agent_problem(agent: ShippedAgent, env: Any) -> str | None:
    """Why an agent cannot be scored fairly on ``env``, or None."""
    if agent.config_path is not None:
        try:
            cfg = json.loads(agent.config_path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            return f"unreadable config.json ({exc})"
        kwargs = (cfg.get("resolved") or {}).get("env_kwargs") or {}
        for key, value in kwargs.items():
            if key in _DISTRIBUTION_KEYS:
                continue
            ours = getattr(env.config, key, None)
            if not _same(value, ours):
                return f"trained with {key}={value!r}, evaluation uses {ours!r}"
    return None


def _sb3_missing() -> str | None:
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        return "stable-baselines3 is not installed (pip install 'seff-gym[train]')"
    return None


def _same(a: Any, b: Any) -> bool:
    try:
        return bool(np.allclose(np.asarray(a, dtype=float), np.asarray(b, dtype=float)))
    except (TypeError, ValueError):
        return a == b


def evaluate(config: EvalConfig) -> dict[str, Any]:
    """Score the policies; write the outputs into ``config.out`` (unless None).

    Returns
    -------
    dict
        ``rows`` (results.json), ``summary``, ``episodes``, ``notes``, ``markdown`` and
        ``traces`` (paper-case trajectories for the plots).

    Raises
    ------
    ValueError
        Unknown env id or policy name, bad episode count, an unreadable shipped agent.
    """
    for env_id in config.envs:
        if env_id not in ENV_IDS:
            ensure_registered(env_id)  # raises for unknown ids
            raise ValueError(f"env {env_id!r} is not one of the benchmark ids {ENV_IDS}")
    for name in config.policies:
        if name not in POLICY_NAMES:
            raise ValueError(f"unknown policy {name!r}; choose from {', '.join(POLICY_NAMES)}")
    specs = episode_specs(config.episodes, config.seed, config.reference)
    if config.episode_indices is not None:  # a subset (reproduction checks)
        bad = sorted(set(config.episode_indices) - {s.index for s in specs})
        if bad:
            raise ValueError(f"episode indices {bad} not in 0..{len(specs) - 1}")
        specs = [s for s in specs if s.index in set(config.episode_indices)]
    env_kwargs: dict[str, Any] = {}
    if config.episode_seconds is not None:
        from seff_gym.envs import EnvConfig

        default = EnvConfig()
        env_kwargs["episode_seconds"] = float(config.episode_seconds)
        fit = 0.4 * float(config.episode_seconds) / (default.reference_steps + 1)
        if fit < default.reference_rise_time:  # smoothed steps must fit the short episode
            env_kwargs["reference_rise_time"] = fit
    agents = [a for a in discover_agents(config.agents_dir, tuple(config.envs))
              if a.algo in config.policies]
    agents += [a for a in config.extra_agents if a.algo in config.policies]
    notes: list[str] = []
    if {"ppo", "sac"} & set(config.policies) and not agents:
        notes.append(f"no trained agents found under {config.agents_dir}; "
                     "learned policies are not in this table")
    rows: list[dict[str, Any]] = []
    episodes_out: list[dict[str, Any]] = []
    traces: dict[str, dict[str, list[tuple[Any, Trajectory]]]] = {}
    t0 = time.perf_counter()
    for env_id in config.envs:
        envs = _make_envs(env_id, len(specs), env_kwargs)
        limit = float(envs[0].config.torque_limit)
        traces[env_id] = {}
        entries: list[tuple[str, Any, Any]] = []
        for name in config.policies:
            if name in BASELINE_POLICIES:
                try:
                    entries.append((name, None, make_backstepping(name, envs[0])))
                except ImportError as exc:
                    notes.append(f"{name}: baselines.backstepping unavailable ({exc})")
            elif name == "zero":
                entries.append((name, None, ZeroPolicy()))
            elif name == "random":
                entries.append((name, None, RandomPolicy(config.seed)))
        for agent in (a for a in agents if a.env_id == env_id):
            problem = _agent_problem(agent, envs[0]) or _sb3_missing()
            if problem is None:
                pol = AgentPolicy(agent.algo, agent.model_path, agent.vecnormalize_path)
                if pol.observation_space.shape != envs[0].observation_space.shape:
                    problem = (f"observation shape {pol.observation_space.shape} != "
                               f"{envs[0].observation_space.shape}")
            if problem is not None:
                notes.append(f"skipped {agent.model_path}: {problem}")
                continue
            entries.append((agent.algo, agent.seed, pol))
        order = {n: i for i, n in enumerate(POLICY_NAMES)}
        entries.sort(key=lambda e: (order[e[0]], -1 if e[1] is None else e[1]))
        for name, seed, policy in entries:
            trajs = run_episodes(policy, envs, specs)
            figs = [episode_figures(tr, limit) for tr in trajs]
            row: dict[str, Any] = {"env": env_id, "policy": name, "seed": seed}
            for key in ROW_METRICS:
                row[key] = _mean([f[key] for f in figs])
            for key in ROW_METRICS:
                row[f"paper_case_{key}"] = figs[0][key]
            row["episodes"] = len(specs)
            rows.append(row)
            for spec, f in zip(specs, figs, strict=True):
                episodes_out.append({"env": env_id, "policy": name, "seed": seed,
                                     "episode": spec.index, "episode_seed": spec.seed,
                                     "paper_case": spec.paper_case, **f})
            traces[env_id].setdefault(name, []).append((seed, trajs[0]))
        for env in envs:
            env.close()
    elapsed = time.perf_counter() - t0
    summary = summarize(rows, episodes_out, n_boot=config.n_boot, seed=config.seed)
    summary["meta"] = {
        "seed": config.seed,
        "random_episodes": config.episodes,
        "episode_seeds": [s.seed for s in specs],
        "episodes": len(specs),
        "random_reference": config.reference,
        "episode_seconds": config.episode_seconds,
        "torque_limit_Nm": None,
        "notes": notes,
    }
    if config.envs:
        probe = _make_envs(config.envs[0], 1, env_kwargs)[0]
        summary["meta"]["torque_limit_Nm"] = float(probe.config.torque_limit)
        summary["meta"]["control_period_s"] = float(probe.config.control_period)
        summary["meta"]["episode_seconds"] = float(probe.config.episode_seconds)
        probe.close()
    md = markdown_table(rows, summary, notes)
    result = {"rows": _clean(rows), "summary": _clean(summary), "episodes": _clean(episodes_out),
              "notes": notes, "markdown": md, "traces": traces, "elapsed_s": elapsed}
    if config.out is not None:
        out = Path(config.out)
        out.mkdir(parents=True, exist_ok=True)
        dump = {"allow_nan": False, "indent": 1}
        atomic_write_text(out / "results.json", json.dumps(result["rows"], **dump) + "\n")
        atomic_write_text(out / "summary.json", json.dumps(result["summary"], **dump) + "\n")
        atomic_write_text(out / "episodes.json", json.dumps(result["episodes"], **dump) + "\n")
        atomic_write_text(out / "results.md", md)
        if config.plots:
            from .plots import write_plots

            write_plots(out / "plots", rows, traces, agents, config.envs)
    return result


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
                eps = [e for e in episodes
                       if e["env"] == env_id and e["policy"] == policy and e["seed"] == s]
                eps.sort(key=lambda e: e["episode"])
                mat.append([np.nan if e[key] is None else e[key] for e in eps])
            est, lo, hi, method = stratified_bootstrap_ci(
                np.asarray(mat, dtype=np.float64), n_boot=n_boot, seed=seed + k
            )
            entry[key] = {"mean": est, "ci95": [lo, hi], "method": method}
        out.setdefault(env_id, {})[policy] = entry
    return out


_TABLE_COLS: tuple[tuple[str, str, str], ...] = (
    ("return", "return", "{:.1f}"),
    ("rms_e_e_cm2", "RMS e_e [cm²]", "{:.1f}"),
    ("max_abs_e_e_cm2", "max e_e [cm²]", "{:.0f}"),
    ("rms_e_s", "RMS e_s", "{:.3f}"),
    ("mean_sun_projection", "Sun proj.", "{:.3f}"),
    ("effort_N2m2s", "effort [N²m²s]", "{:.2e}"),
    ("saturation_fraction", "sat.", "{:.2f}"),
    ("tumble_rate", "tumble", "{:.2f}"),
    ("torque_tv_per_s", "TV [N m/s]", "{:.2e}"),
    ("torque_hf_ratio", "HF", "{:.2f}"),
    ("mode_switches_per_s", "switch/s", "{:.2f}"),
)


def _fmt(fmt: str, v: Any) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return fmt.format(v)


def markdown_table(
    rows: list[dict[str, Any]], summary: dict[str, Any], notes: list[str] | None = None
) -> str:
    """Markdown: per env, one line per policy (learned agents: mean [95 % CI] over seeds),
    then the paper-case RMS e_e per row."""
    lines: list[str] = []
    for env_id in dict.fromkeys(r["env"] for r in rows):
        lines.append(f"### {env_short(env_id)}\n")
        head = ["policy", "seeds"] + [c[1] for c in _TABLE_COLS] + ["paper RMS e_e"]
        lines.append("| " + " | ".join(head) + " |")
        lines.append("|" + "|".join(["---"] * len(head)) + "|")
        for policy, entry in summary.get(env_id, {}).items():
            prow = [r for r in rows if r["env"] == env_id and r["policy"] == policy]
            cells = [policy, str(entry["n_seeds"]) if prow[0]["seed"] is not None else "-"]
            learned = prow[0]["seed"] is not None
            for key, _, fmt in _TABLE_COLS:
                s = entry[key]
                text = _fmt(fmt, s["mean"])
                if learned and len(prow) > 1 and s["ci95"][0] is not None and text != "-":
                    text += f" [{_fmt(fmt, s['ci95'][0])}, {_fmt(fmt, s['ci95'][1])}]"
                cells.append(text)
            cells.append(_fmt("{:.1f}", _mean([r["paper_case_rms_e_e_cm2"] for r in prow])))
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    n_eps = rows[0]["episodes"] if rows else 0
    lines.append(
        f"Means over {n_eps} episodes (the paper's case + {max(n_eps - 1, 0)} seeded random "
        "references and initial attitudes); learned agents: mean over training seeds "
        "[95 % stratified-bootstrap CI]. TV = torque total variation per second (headline "
        "chattering metric); HF = share of torque energy above 2 Hz."
    )
    for note in notes or []:
        lines.append(f"\n> note: {note}")
    return "\n".join(lines) + "\n"


def build_parser() -> argparse.ArgumentParser:
    """Argument parser of ``seff-gym evaluate``."""
    d = EvalConfig()
    p = argparse.ArgumentParser(
        prog="seff-gym evaluate",
        description="Score the backstepping baselines, the shipped agents, zero and random "
        "policies on the same fixed episodes of both environments.",
    )
    p.add_argument("--out", type=Path, default=d.out, help="output folder (default results/)")
    p.add_argument("--agents", dest="agents_dir", type=Path, default=d.agents_dir,
                   help="folder of trained agents (<env-short>/<algo>/seed<N>/model.zip)")
    p.add_argument("--model", action="append", default=[], metavar="ENV:ALGO:SEED:PATH",
                   help="also score this model zip (its vecnormalize.pkl next to it)")
    p.add_argument("--episodes", type=int, default=d.episodes,
                   help="random episodes besides the paper's case (default 8)")
    p.add_argument("--seed", type=int, default=d.seed, help="seed of the episode set")
    p.add_argument("--envs", nargs="+", default=list(d.envs))
    p.add_argument("--policies", nargs="+", default=list(d.policies))
    p.add_argument("--reference", default=d.reference,
                   help="reference mode of the random episodes (random, mixed, steps)")
    p.add_argument("--episode-seconds", type=float, default=None,
                   help="shorter episodes (smoke tests only)")
    p.add_argument("--n-boot", type=int, default=d.n_boot)
    p.add_argument("--no-plots", dest="plots", action="store_false")
    p.add_argument("--quiet", action="store_true")
    return p


def _parse_model(text: str) -> ShippedAgent:
    from .artifacts import ALGOS, companion_paths

    parts = text.split(":", 3)
    if len(parts) != 4:
        raise ValueError(f"--model wants ENV:ALGO:SEED:PATH, got {text!r}")
    env_id, algo, seed, path = parts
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
    return ShippedAgent(env_id, algo, seed_i, p, vn if vn.is_file() else None, None,
                        cfg if cfg.is_file() else None)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``seff-gym evaluate``: print the table, write the files; return 0."""
    args = build_parser().parse_args(argv)
    extra = [_parse_model(m) for m in args.model]
    cfg = EvalConfig(
        out=args.out,
        agents_dir=args.agents_dir,
        episodes=args.episodes,
        seed=args.seed,
        envs=tuple(args.envs),
        policies=tuple(args.policies),
        reference=args.reference,
        episode_seconds=args.episode_seconds,
        n_boot=args.n_boot,
        plots=args.plots,
        quiet=args.quiet,
        extra_agents=extra,
    )
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:  # baselines, zero and random need no torch
        pass
    result = evaluate(cfg)
    if not cfg.quiet:
        print(result["markdown"])
        print(f"wrote {cfg.out}/ (results.json, summary.json, results.md"
              f"{', plots/' if cfg.plots else ''}) in {result['elapsed_s']:.1f} s",
              file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
