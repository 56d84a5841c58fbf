"""The real training runs behind the shipped agents: PPO and SAC x the env ids x seeds.

    python -m training.campaign [--jobs 2] [--envs ...] [--seeds ...] [--algos sac ppo]
                                [--ppo-steps N] [--sac-steps N]
                                [--agents training/agents] [--dry-run]

The plan (:data:`PLAN`: env id -> algo -> seeds) is data; ``--envs``, ``--algos`` and
``--seeds`` narrow or override it. Budgets are the hyperparameter files' ``n_timesteps``
per env id (``training/hyperparams``) unless ``--ppo-steps`` / ``--sac-steps`` override
them.

Runs ``seff-gym train ... --ship-to training/agents`` for each (algo, env, seed) in
``--jobs`` parallel worker processes (one torch thread each), longest first, with one
log per run in ``runs/logs/``. A run that already has a shipped model is skipped, and an
interrupted run resumes from its newest checkpoint (a SAC run with its replay buffer),
so the campaign can simply be started again after a crash or in a later session. It
first prints its plan: how many agents are already shipped (in a fresh clone: all of
them, so it trains nothing and says so) and which runs it starts (``--dry-run``: only
the plan).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from seff_gym.envs import ENV_IDS
from seff_gym.envs.registration import FORMATION_ID
from training.algorithms import OFF_POLICY
from training.artifacts import env_short, holds_run, latest_checkpoint, run_dir
from training.options import agents_options, runs_options

__all__ = ["ENVS", "PLAN", "plan", "main"]

ENVS: tuple[str, ...] = (*ENV_IDS, FORMATION_ID)
"""Every benchmark id: both tiers of the attitude task, then the formation env."""

_FIVE, _THREE = (0, 1, 2, 3, 4), (0, 1, 2)
PLAN: dict[str, dict[str, tuple[int, ...]]] = {
    "seff_gym/SeffTracking-v0": {"sac": _FIVE, "ppo": _FIVE},
    "seff_gym/SeffSunTracking-v0": {"sac": _FIVE, "ppo": _FIVE},
    "seff_gym/SeffTrackingFlight-v0": {"sac": _FIVE, "ppo": _FIVE},
    "seff_gym/SeffSunTrackingFlight-v0": {"sac": _FIVE, "ppo": _FIVE},
    FORMATION_ID: {"sac": _THREE, "ppo": _THREE},
}
"""The shipped agents: env id -> algo -> training seeds. SAC runs 110-150 env-steps/s on
one core (17-22 min per 150 k-step run); the formation env has 3 seeds of each."""


def _run(cmd: list[str], log: Path) -> int:
    log.parent.mkdir(parents=True, exist_ok=True)
    with log.open("a") as fh:
        fh.write(f"$ {' '.join(cmd)}\n")
        fh.flush()
        return subprocess.call(cmd, stdout=fh, stderr=subprocess.STDOUT)


def plan(args: argparse.Namespace) -> tuple[list[tuple[list[str], Path]], list[str]]:
    """The runs to launch (command, log) and the agents already shipped (skipped)."""
    jobs, shipped = [], []
    for algo in args.algos:  # SAC first: the longest runs start first
        steps = args.sac_steps if algo == "sac" else args.ppo_steps
        for env_id in args.envs:
            seeds = PLAN[env_id].get(algo, ()) if args.seeds is None else args.seeds
            for seed in seeds:
                short = env_short(env_id)
                if (args.agents_dir / short / algo / f"seed{seed}" / "model.zip").exists():
                    shipped.append(f"{short}/{algo}/seed{seed}")
                    continue
                folder = run_dir(args.out_dir, env_id, algo, seed)
                cmd = [
                    sys.executable,
                    "-m",
                    "training",
                    "train",
                    "--algo",
                    algo,
                    "--env",
                    env_id,
                    "--seed",
                    str(seed),
                    "--out-dir",
                    str(args.out_dir),
                    "--ship-to",
                    str(args.agents_dir),
                    "--no-progress-bar",
                ]
                if steps is not None:
                    cmd += ["--timesteps", str(steps)]
                if algo in OFF_POLICY:  # checkpoint the replay buffer: a resumed run keeps it
                    cmd += ["--save-replay-buffer"]
                if latest_checkpoint(folder) is not None:
                    cmd += ["--resume", str(folder)]
                elif holds_run(folder):  # a start that wrote no checkpoint: begin again
                    cmd += ["--overwrite"]
                jobs.append((cmd, args.out_dir / "logs" / f"{short}-{algo}-seed{seed}.log"))
    return jobs, shipped


def main(argv: list[str] | None = None) -> int:
    """Print the plan, then run it (``--dry-run``: only print it)."""
    p = argparse.ArgumentParser(
        prog="python -m training.campaign",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        parents=[runs_options(), agents_options()],
    )
    p.add_argument("--jobs", type=int, default=2, help="parallel training processes")
    p.add_argument(
        "--ppo-steps", type=int, default=None, help="PPO budget per run (default: the file's)"
    )
    p.add_argument(
        "--sac-steps", type=int, default=None, help="SAC budget per run (default: the file's)"
    )
    p.add_argument(
        "--envs", nargs="+", default=list(ENVS), choices=list(ENVS), help="env ids (default all)"
    )
    p.add_argument(
        "--seeds",
        type=int,
        nargs="+",
        default=None,
        help="training seeds of every env id and algo (default: the plan's, PLAN)",
    )
    p.add_argument("--algos", nargs="+", default=["sac", "ppo"], help="algorithms, in order")
    p.add_argument("--dry-run", action="store_true", help="print the plan and stop")
    args = p.parse_args(argv)
    jobs, shipped = plan(args)
    total = len(jobs) + len(shipped)
    print(
        f"campaign: {total} agents ({', '.join(args.algos)} x {len(args.envs)} envs); "
        f"{len(shipped)} already shipped under {args.agents_dir} "
        f"(skipped), {len(jobs)} to train into {args.out_dir}/"
    )
    for cmd, log in jobs:
        resumed = " (resumes its checkpoint)" if "--resume" in cmd else ""
        print(f"  {log.stem}{resumed}: log {log}")
    if not jobs:
        print(
            "nothing to train: every agent is shipped. To retrain one, remove its folder "
            f"under {args.agents_dir} or pass --agents <another folder>."
        )
        return 0
    if args.dry_run:
        return 0
    t0 = time.time()
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        codes = list(pool.map(lambda job: _run(*job), jobs))
    for (_cmd, log), code in zip(jobs, codes, strict=True):
        print(f"{'ok ' if code == 0 else 'FAILED'} {log.name} (exit {code})")
    print(f"{len(jobs)} runs in {(time.time() - t0) / 60:.1f} min")
    return 0 if all(c == 0 for c in codes) else 1


if __name__ == "__main__":
    raise SystemExit(main())
