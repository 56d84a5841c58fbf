"""Score the model-based baselines on both environments (``python -m baselines.score``).

Runs every policy of :data:`baselines.POLICY_REGISTRY` (or a chosen subset) on
``SeffTracking-v0`` and ``SeffSunTracking-v0`` at the environments' defaults (5 mN m
per axis, 0.1 s control period) on the evaluation's episode set: the paper's case
(``initial_state='paper'``, ``reference='paper'``) then ``episodes`` episodes with random
references and random initial attitudes, reset seeds ``seed + 1 .. seed + episodes``
(the construction of ``seff-gym evaluate``'s episode set; defaults 8 and 2024). Metrics
are :func:`seff_gym.envs.attitude.metrics.trajectory_metrics` plus the tumble flag and
``mode_reversals_per_s``: mode switches that return to the mode left within 1 s (a
chattering count; a sweep of the area range must cross some switching surfaces, a
reversal is a crossing undone), the RMS and max ``|e_e|`` from ``SETTLE_S`` = 5 s on, and
``rms_e_e_lower_bound_cm2``: the RMS of a lower bound of ``|e_e(t)|`` that no controller
within the torque limit can beat (:func:`error_lower_bound`; it only sees the initial
error, so it is 0 on episodes that start near the reference).

Writes ``<out>/scores.json`` (per-episode figures, means over the set, the paper case) and
``<out>/paper_case_<env>.png`` (``S_eff`` against ``S_d`` and the torque of every policy).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from seff_gym.envs.attitude.metrics import trajectory_metrics
from seff_gym.io import atomic_write_text

__all__ = [
    "ENV_IDS",
    "SETTLE_S",
    "episode_set",
    "run_episode",
    "mode_reversals_per_s",
    "error_lower_bound",
    "score",
    "markdown",
    "main",
]

ENV_IDS: tuple[str, ...] = ("seff_gym/SeffTracking-v0", "seff_gym/SeffSunTracking-v0")

SETTLE_S: float = 5.0
"""Start of the ``*_after_settle`` figures [s]: random episodes start up to 440 cm^2 off
the reference (the initial error is set by the drawn attitude, the same for every
policy), which no controller removes at once with 5 mN m."""


def episode_set(episodes: int = 8, seed: int = 2024) -> list[tuple[int, dict[str, Any]]]:
    """``[(reset seed, options)]``: the paper case, then ``episodes`` random ones."""
    out = [(int(seed), {"initial_state": "paper", "reference": "paper"})]
    out += [
        (int(seed) + i, {"initial_state": "random", "reference": "random"})
        for i in range(1, int(episodes) + 1)
    ]
    return out


def mode_reversals_per_s(t: np.ndarray, mode: np.ndarray, window: float = 1.0) -> float:
    """Switches ``a -> b`` followed by ``b -> a`` within ``window`` seconds, per second."""
    idx = np.flatnonzero(mode[1:] != mode[:-1]) + 1
    n = 0
    for j in range(1, idx.size):
        k0, k1 = idx[j - 1], idx[j]
        if mode[k1] == mode[k0 - 1] and t[k1] - t[k0] <= window:
            n += 1
    return n / float(t[-1] - t[0])


def _plant_bounds(env: Any) -> tuple[float, float, float]:
    """``(G_max, a_max, gamma)``: the largest ``|G|`` over 20,000 flow directions (times
    1.02 for the sampling), the largest ``|I^-1 tau|`` over the torque box and
    ``||I^-1|| ||I||`` (``|I^-1 ((I w) x w)| <= gamma |w|^2``)."""
    from seff_gym.envs.attitude.config import fibonacci_hemisphere

    sat = env.satellite
    g_max = 1.02 * float(
        np.max(np.linalg.norm(sat.area_jacobian(fibonacci_hemisphere(20000)), axis=1))
    )
    inertia = sat.require_inertia()
    inv = np.linalg.inv(inertia)
    lim = float(env.config.torque_limit)
    corners = np.array(np.meshgrid(*[[-lim, lim]] * 3)).reshape(3, -1).T
    a_max = float(np.max(np.linalg.norm(corners @ inv.T, axis=1)))
    gamma = float(np.linalg.norm(inv, 2) * np.linalg.norm(inertia, 2))
    return g_max, a_max, gamma


def error_lower_bound(
    t: np.ndarray,
    e0: float,
    w0: float,
    s_d_dot_abs_integral: np.ndarray,
    g_max: float,
    a_max: float,
    gamma: float,
) -> np.ndarray:
    """A lower bound of ``|e_e(t)|`` for any admissible torque (SI).

    ``|w'| <= a_max + gamma |w|^2`` gives ``|w(t)| <= u(t) = sqrt(a/gamma) tan(sqrt(a gamma) t
    + atan(|w0| sqrt(gamma/a)))`` (comparison lemma), ``|S_eff'| <= G_max |w|``, so
    ``|e_e(t)| >= |e_e(0)| - int_0^t |S_d'| - G_max int_0^t u``, clipped at 0.
    """
    a, g = a_max, gamma
    c = math.sqrt(a * g)
    phase = math.atan(w0 * math.sqrt(g / a))
    arg = c * t + phase
    # int_0^t u = -(1/gamma) ln(cos(arg) / cos(phase)), infinite beyond pi/2
    with np.errstate(invalid="ignore", divide="ignore"):
        integral = np.where(
            arg < 0.5 * math.pi,
            -np.log(np.cos(np.minimum(arg, 0.5 * math.pi)) / math.cos(phase)) / g,
            np.inf,
        )
    return np.maximum(0.0, abs(e0) - s_d_dot_abs_integral - g_max * integral)


def run_episode(
    policy: Any,
    env: Any,
    seed: int,
    options: dict[str, Any],
    bounds: tuple[float, float, float] | None = None,
) -> dict[str, Any]:
    """One episode; returns the trajectory arrays (SI), the per-step compute time and the
    lower bound of ``|e_e|`` (``bounds``: :func:`_plant_bounds` of ``env``, computed if None)."""
    obs, info = env.reset(seed=seed, options=dict(options))
    w0 = float(np.linalg.norm(env.state[1]))
    reference = env.reference
    if hasattr(policy, "reset"):
        policy.reset()
    keys = ("t", "e_e", "e_s", "sun_projection", "mode", "S_eff", "S_d")
    log: dict[str, list[Any]] = {k: [info[k]] for k in keys}
    torque: list[np.ndarray] = []
    tumbled = False
    start = True
    compute = 0.0
    while True:
        t0 = time.perf_counter()
        action, _ = policy.predict(obs, episode_start=start, deterministic=True)
        compute += time.perf_counter() - t0
        start = False
        obs, _, term, trunc, info = env.step(action)
        for k in keys:
            log[k].append(info[k])
        torque.append(np.asarray(info["torque"], dtype=np.float64))
        tumbled = bool(info["tumbled"])
        if term or trunc:
            break
    tau = np.array(torque + [torque[-1]])
    out = {k: np.asarray(v) for k, v in log.items()}
    out.update(torque=tau, tumbled=tumbled, compute_s_per_step=compute / len(torque))
    fine = np.linspace(0.0, float(out["t"][-1]), 100 * len(torque) + 1)
    rate = np.abs(np.asarray(reference.evaluate(fine)[1], dtype=np.float64))
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(fine))])
    out["bound"] = error_lower_bound(
        out["t"],
        float(out["e_e"][0]),
        w0,
        np.interp(out["t"], fine, cum),
        *(bounds or _plant_bounds(env)),
    )
    return out


def _figures(tr: dict[str, Any], limit: float) -> dict[str, float]:
    m = trajectory_metrics(
        tr["t"],
        tr["e_e"],
        tr["torque"],
        e_s=tr["e_s"],
        sun_projection=tr["sun_projection"],
        mode=tr["mode"],
        torque_limit=limit,
    )
    m["mode_reversals_per_s"] = mode_reversals_per_s(tr["t"], tr["mode"])
    late = tr["t"] >= SETTLE_S
    m["rms_e_e_after_settle_cm2"] = 1e4 * float(np.sqrt(np.mean(tr["e_e"][late] ** 2)))
    m["max_abs_e_e_after_settle_cm2"] = 1e4 * float(np.max(np.abs(tr["e_e"][late])))
    m["abs_e_e_initial_cm2"] = 1e4 * abs(float(tr["e_e"][0]))
    m["rms_e_e_lower_bound_cm2"] = 1e4 * float(np.sqrt(np.mean(tr["bound"] ** 2)))
    m["tumbled"] = 1.0 if tr["tumbled"] else 0.0
    m["compute_ms_per_step"] = 1e3 * tr["compute_s_per_step"]
    return m


def _clean(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(float(x)) else None
    return x


def score(
    policies: tuple[str, ...] | None = None,
    envs: tuple[str, ...] = ENV_IDS,
    episodes: int = 8,
    seed: int = 2024,
    out: Path | None = None,
    spread_seeds: tuple[int, ...] = (1, 2, 3, 4),
    mppi: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Run the policies; returns (and writes to ``out``) the figures. ``spread_seeds``:
    MPPI noise seeds re-run on the paper case (its figure's sensitivity to the draw);
    ``mppi``: :class:`~baselines.mppi.MPPIConfig` fields overriding the defaults."""
    import gymnasium as gym

    import seff_gym  # noqa: F401  (registers the ids)
    from baselines import POLICY_REGISTRY

    names = tuple(POLICY_REGISTRY) if policies is None else tuple(policies)
    unknown = set(names) - set(POLICY_REGISTRY)
    if unknown:
        raise ValueError(f"unknown policies {sorted(unknown)}; choose from {list(POLICY_REGISTRY)}")
    specs = episode_set(episodes, seed)
    result: dict[str, Any] = {"episodes": [[s, o] for s, o in specs], "envs": {}}
    traces: dict[str, dict[str, dict[str, Any]]] = {}
    for env_id in envs:
        env = gym.make(env_id).unwrapped
        limit = float(env.config.torque_limit)
        bounds = _plant_bounds(env)
        per_env: dict[str, Any] = {}
        traces[env_id] = {}
        for name in names:
            if name == "mppi" and mppi:
                from baselines.mppi import MPPI

                policy = MPPI.from_env(env, **mppi)
            else:
                policy = POLICY_REGISTRY[name](env)
            figs = []
            for s, o in specs:
                tr = run_episode(policy, env, s, o, bounds)
                figs.append(_figures(tr, limit))
                if o["reference"] == "paper":
                    traces[env_id][name] = tr
            keys = figs[0].keys()
            per_env[name] = {
                "paper_case": figs[0],
                "episode_set_mean": {k: float(np.mean([f[k] for f in figs])) for k in keys},
                "episode_set_max_abs_e_e_cm2": float(max(f["max_abs_e_e_cm2"] for f in figs)),
                "per_episode": figs,
            }
            print(
                f"{env_id} {name}: paper RMS e_e {figs[0]['rms_e_e_cm2']:.1f} cm2, set RMS "
                f"{per_env[name]['episode_set_mean']['rms_e_e_cm2']:.1f} cm2",
                flush=True,
            )
        result["envs"][env_id] = per_env
        if "mppi" in names and spread_seeds:
            from baselines.mppi import MPPI

            spread = []
            for k in spread_seeds:
                tr = run_episode(
                    MPPI.from_env(env, **{**(mppi or {}), "seed": k}), env, *specs[0], bounds
                )
                spread.append(_figures(tr, limit))
            result.setdefault("mppi_paper_case_seed_spread", {})[env_id] = {
                "seeds": list(spread_seeds),
                "rms_e_e_cm2": [f["rms_e_e_cm2"] for f in spread],
                "torque_tv_per_s": [f["torque_tv_per_s"] for f in spread],
            }
    if out is not None:
        out = Path(out)
        atomic_write_text(out / "scores.json", json.dumps(_clean(result), indent=1))
        atomic_write_text(out / "scores.md", markdown(result))
        _plot(traces, out)
    return result


_TABLE = (
    ("RMS e_e, paper case [cm^2]", "paper_case", "rms_e_e_cm2", "{:.1f}"),
    ("RMS e_e, episode set [cm^2]", "episode_set_mean", "rms_e_e_cm2", "{:.1f}"),
    ("  lower bound under 5 mN m [cm^2]", "episode_set_mean", "rms_e_e_lower_bound_cm2", "{:.1f}"),
    (
        "RMS e_e after 5 s, episode set [cm^2]",
        "episode_set_mean",
        "rms_e_e_after_settle_cm2",
        "{:.1f}",
    ),
    (
        "max e_e, episode set (mean of episodes) [cm^2]",
        "episode_set_mean",
        "max_abs_e_e_cm2",
        "{:.0f}",
    ),
    (
        "  initial error e_e(0), set mean [cm^2]",
        "episode_set_mean",
        "abs_e_e_initial_cm2",
        "{:.0f}",
    ),
    (
        "max e_e after 5 s, set mean [cm^2]",
        "episode_set_mean",
        "max_abs_e_e_after_settle_cm2",
        "{:.0f}",
    ),
    ("torque TV, episode set [N m/s]", "episode_set_mean", "torque_tv_per_s", "{:.2e}"),
    ("torque TV, paper case [N m/s]", "paper_case", "torque_tv_per_s", "{:.2e}"),
    ("mode switches, paper case [1/s]", "paper_case", "mode_switches_per_s", "{:.3f}"),
    ("mode reversals, paper case [1/s]", "paper_case", "mode_reversals_per_s", "{:.3f}"),
    ("mode switches, episode set [1/s]", "episode_set_mean", "mode_switches_per_s", "{:.3f}"),
    ("RMS e_s, paper case", "paper_case", "rms_e_s", "{:.3f}"),
    ("RMS e_s, episode set", "episode_set_mean", "rms_e_s", "{:.3f}"),
    ("tumble rate, episode set", "episode_set_mean", "tumbled", "{:.2f}"),
    ("compute per step (this run) [ms]", "episode_set_mean", "compute_ms_per_step", "{:.2f}"),
)


def markdown(result: dict[str, Any]) -> str:
    """The figures as one Markdown table per environment."""
    lines = []
    for env_id, per in result["envs"].items():
        names = list(per)
        lines += [
            f"### {env_id.split('/')[1]}",
            "",
            "| figure | " + " | ".join(names) + " |",
            "|---|" + "---|" * len(names),
        ]
        for label, part, key, fmt in _TABLE:
            vals = [per[n][part].get(key) for n in names]
            cells = ["" if v is None else fmt.format(v) for v in vals]
            lines.append(f"| {label} | " + " | ".join(cells) + " |")
        lines.append("")
        sp = result.get("mppi_paper_case_seed_spread", {}).get(env_id)
        if sp:
            vals = ", ".join(f"{v:.1f}" for v in sp["rms_e_e_cm2"])
            lines += [f"MPPI paper-case RMS e_e with noise seeds {sp['seeds']}: {vals} cm^2.", ""]
    return "\n".join(lines)


def _plot(traces: dict[str, dict[str, dict[str, Any]]], out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for env_id, per in traces.items():
        fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
        first = next(iter(per.values()))
        axes[0].plot(first["t"], first["S_d"] * 1e4, "k--", lw=1.5, label="S_d")
        for name, tr in per.items():
            axes[0].plot(tr["t"], tr["S_eff"] * 1e4, lw=1, label=name)
            axes[1].plot(tr["t"], np.abs(tr["torque"]).max(axis=1) * 1e3, lw=0.8, label=name)
        axes[0].set_ylabel("S_eff [cm^2]")
        axes[1].set_ylabel("max |tau_i| [mN m]")
        axes[1].set_xlabel("t [s]")
        axes[0].legend(fontsize=7, ncol=3)
        axes[0].set_title(f"{env_id.split('/')[1]}, paper case, 5 mN m, 0.1 s")
        fig.tight_layout()
        path = out / f"paper_case_{env_id.split('/')[1]}.png"
        tmp = path.with_suffix(".tmp.png")
        fig.savefig(tmp, dpi=110)
        plt.close(fig)
        tmp.replace(path)


def _overrides(items: list[str]) -> dict[str, Any]:
    import ast

    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep:
            raise ValueError(f"--mppi expects FIELD=VALUE, got {item!r}")
        out[key] = ast.literal_eval(value)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m baselines.score", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--policies", nargs="*", default=None)
    parser.add_argument("--envs", nargs="*", default=list(ENV_IDS))
    parser.add_argument("--episodes", type=int, default=8)
    parser.add_argument("--seed", type=int, default=2024)
    parser.add_argument("--out", type=Path, default=Path("results/baselines"))
    parser.add_argument(
        "--mppi",
        nargs="*",
        default=[],
        metavar="FIELD=VALUE",
        help="MPPIConfig overrides, e.g. basin_weight=0.2 horizon=15",
    )
    args = parser.parse_args(argv)
    score(
        None if args.policies is None else tuple(args.policies),
        tuple(args.envs),
        args.episodes,
        args.seed,
        args.out,
        mppi=_overrides(args.mppi),
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
