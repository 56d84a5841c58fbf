"""Cold-start figures: seconds from a fresh process to a first step, with an empty cache.

``python -m seff_gym.bench.compile [--quick] [--json FILE]``. For each registered id
(:data:`seff_gym.envs.registration.ALL_IDS`; ``--quick``: one ideal and one flight id) a
fresh Python process with an empty temporary ``NUMBA_CACHE_DIR`` runs::

    import seff_gym, gymnasium as gym
    e = gym.make(id); e.reset(seed=0); e.step(e.action_space.sample())

and its wall and CPU seconds (user + system of the child) are recorded: what a newcomer
waits for at the first run of a new source (the numba compiles dominate; later runs load
the kernels from the cache, :mod:`seff_gym.compile_cache`). Each figure's reference is the
flight tier's (an ideal id's flight twin, else ``SeffTrackingFlight-v0``): an ideal-tier
user compiles no flight kernel, so the ratio ideal / flight should be well below 1.
Rows follow :func:`seff_gym.bench.core.figure_row`.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from typing import Any

from seff_gym.bench.core import figure_row

__all__ = ["COLD_START", "cold_start", "compile_figures", "main"]

COLD_START = (
    "import sys, seff_gym, gymnasium as gym\n"
    "e = gym.make(sys.argv[1]); e.reset(seed=0); e.step(e.action_space.sample())\n"
)
"""What each fresh process runs (the id is ``sys.argv[1]``)."""

FLIGHT_REFERENCE = "seff_gym/SeffTrackingFlight-v0"
"""The reference of the ids that have no flight twin (flight ids, the formation)."""

RATIO_TARGET = 0.5
"""An ideal id's cold start against its flight twin's: at most this ratio."""


def cold_start(env_id: str) -> tuple[float, float]:
    """``(wall, cpu)`` seconds of :data:`COLD_START` for ``env_id`` in a fresh process with
    an empty temporary ``NUMBA_CACHE_DIR`` (the child's stderr, e.g. the compile progress
    line, passes through)."""
    with tempfile.TemporaryDirectory(prefix="seff-gym-cold-") as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run(
            [sys.executable, "-c", COLD_START, env_id],
            env=env,
            check=True,
            stdout=subprocess.DEVNULL,
        )
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def _ids(quick: bool) -> tuple[str, ...]:
    from seff_gym.envs.registration import ALL_IDS, FLIGHT_OF, TRACKING_ID

    if quick:
        return (TRACKING_ID, FLIGHT_OF[TRACKING_ID])
    return ALL_IDS


def compile_figures(quick: bool = False) -> list[dict[str, Any]]:
    """Cold-start wall and CPU seconds of every id (``quick``: ``SeffTracking-v0`` and its
    flight twin), each against the flight tier's figure."""
    from seff_gym.envs.registration import FLIGHT_OF

    ids = _ids(quick)
    measured = {env_id: cold_start(env_id) for env_id in ids}
    if FLIGHT_REFERENCE not in measured:
        measured[FLIGHT_REFERENCE] = cold_start(FLIGHT_REFERENCE)
    rows = []
    for env_id in ids:
        ref_id = FLIGHT_OF.get(env_id, FLIGHT_REFERENCE)
        ideal = env_id in FLIGHT_OF
        name = env_id.split("/")[-1]
        for k, what in enumerate(("wall", "CPU")):
            value, ref = measured[env_id][k], measured[ref_id][k]
            rows.append(
                figure_row(
                    f"cold start {name} ({what})",
                    value,
                    "s",
                    f"{ref_id.split('/')[-1]}",
                    ref,
                    value / ref,
                    f"<= {RATIO_TARGET} x flight" if ideal else "-",
                    (value / ref <= RATIO_TARGET) if ideal else None,
                )
            )
    return rows


def main(argv: list[str] | None = None) -> int:
    """Print the cold-start figures (``--json FILE`` also writes them)."""
    parser = argparse.ArgumentParser(
        prog="python -m seff_gym.bench.compile", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--quick", action="store_true", help="one ideal and one flight id")
    parser.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = parser.parse_args(argv)
    rows = compile_figures(args.quick)
    print(f"{'figure':44s} {'value':>8s} {'unit':4s} {'reference':26s} {'ref':>8s} {'ratio':>6s}")
    for r in rows:
        print(
            f"{r['figure']:44s} {r['value']:8.1f} {r['unit']:4s} {r['reference']:26s} "
            f"{r['reference_value']:8.1f} {r['ratio']:6.2f}"
        )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
