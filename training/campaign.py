"""The real training runs behind the shipped agents: PPO and SAC x both envs x 3 seeds.

    python -m training.campaign [--jobs 2] [--ppo-steps 1500000] [--sac-steps 150000]

Runs ``seff-gym train ... --ship-to training/agents`` for each (algo, env, seed) in
``--jobs`` parallel worker processes (one torch thread each), longest first, with one
log per run in ``runs/logs/``. A run that already has a shipped model is skipped, and
an interrupted run resumes from its newest checkpoint, so the campaign can simply be
started again after a crash. Budgeted for a 2-core machine (about an hour).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

__all__ = ["main"]

ENVS = ("seff_gym/SeffTracking-v0", "seff_gym/SeffSunTracking-v0")


def _run(cmd: list[str], log: Path) -> int:
    log.parent.mkdir(parents=True, exist_ok=True)
    with log.open("a") as fh:
        fh.write(f"$ {' '.join(cmd)}\n")
        fh.flush()
        return subprocess.call(cmd, stdout=fh, stderr=subprocess.STDOUT)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m training.campaign", description=__doc__)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--ppo-steps", type=int, default=1_500_000)
    p.add_argument("--sac-steps", type=int, default=150_000)
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--algos", nargs="+", default=["sac", "ppo"])
    p.add_argument("--out-dir", type=Path, default=Path("runs"))
    p.add_argument("--agents", type=Path, default=Path("training/agents"))
    args = p.parse_args(argv)
    jobs = []
    for algo in args.algos:  # SAC first: the longest runs start first
        steps = args.sac_steps if algo == "sac" else args.ppo_steps
        for env_id in ENVS:
            for seed in args.seeds:
                short = env_id.split("/")[-1]
                if (args.agents / short / algo / f"seed{seed}" / "model.zip").exists():
                    continue
                run_dir = args.out_dir / short / algo / f"seed{seed}"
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
                    "--timesteps",
                    str(steps),
                    "--out-dir",
                    str(args.out_dir),
                    "--ship-to",
                    str(args.agents),
                    "--no-progress-bar",
                ]
                if (run_dir / "checkpoints").exists():
                    cmd += ["--resume", str(run_dir)]
                jobs.append((cmd, args.out_dir / "logs" / f"{short}-{algo}-seed{seed}.log"))
    t0 = time.time()
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        codes = list(pool.map(lambda job: _run(*job), jobs))
    for (_cmd, log), code in zip(jobs, codes, strict=True):
        print(f"{'ok ' if code == 0 else 'FAILED'} {log.name} (exit {code})")
    print(f"{len(jobs)} runs in {(time.time() - t0) / 60:.1f} min")
    return 0 if all(c == 0 for c in codes) else 1


if __name__ == "__main__":
    raise SystemExit(main())
