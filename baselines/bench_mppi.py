"""Compute per control step of the model-based baselines (``python -m baselines.bench_mppi``).

Rows in the format of :mod:`seff_gym.bench.core` (``figure, value, unit, reference,
reference_value, ratio, target``): the time of one ``predict`` call on one observation,
single-threaded (the MPPI rollouts and the laws run on the calling thread), against the
paper's tracking law measured in the same run. Target for MPPI: <= 20 ms per step, real
time at the environments' 0.1 s control period with a factor 5 to spare.

Registered as the bench part ``mppi`` (pyproject.toml): ``seff-gym bench --only mppi``
measures it in a fresh process; ``python -m baselines.bench_mppi [--quick] [--json FILE]``
in this one.
"""

from __future__ import annotations

import sys
from typing import Any

from seff_gym.bench.core import best_time, figure_row

__all__ = ["mppi_figures", "main"]


def mppi_figures(quick: bool = False) -> list[dict[str, Any]]:
    """Milliseconds per ``predict`` of MPPI and the smooth law on both environments."""
    from baselines.backstepping import BacksteppingSunTracking, BacksteppingTracking
    from baselines.mppi import MPPI
    from baselines.smooth_backstepping import BacksteppingSmooth
    from seff_gym.envs.attitude.config import EnvConfig
    from seff_gym.envs.attitude.env import SeffEnv

    n = 20 if quick else 100
    rows = []
    for sun in (False, True):
        env = SeffEnv(EnvConfig(sun_pointing=sun))
        obs, _ = env.reset(seed=0, options={"initial_state": "paper", "reference": "paper"})
        name = "SeffSunTracking-v0" if sun else "SeffTracking-v0"
        paper = (BacksteppingSunTracking if sun else BacksteppingTracking).from_config(env.config)
        t_ref = best_time(lambda p=paper, o=obs: p.predict(o), n)
        mppi = MPPI.from_config(env.config)
        cfg = mppi.config
        t_mppi = best_time(lambda m=mppi, o=obs: m.predict(o), max(5, n // 5))
        rows.append(
            figure_row(
                f"MPPI predict, {name} (K={cfg.samples}, H={cfg.horizon})",
                t_mppi * 1e3,
                "ms/step",
                "paper's law predict",
                t_ref * 1e3,
                t_mppi / t_ref,
                "<= 20 ms",
                t_mppi <= 0.02,
            )
        )
        smooth = BacksteppingSmooth.from_config(env.config)
        t_s = best_time(lambda s=smooth, o=obs: s.predict(o), n)
        rows.append(
            figure_row(
                f"backstepping-smooth predict, {name}",
                t_s * 1e3,
                "ms/step",
                "paper's law predict",
                t_ref * 1e3,
                t_s / t_ref,
                "<= 20 ms",
                t_s <= 0.02,
            )
        )
    return rows


def main(argv: list[str] | None = None) -> int:
    """Print the figures through :func:`seff_gym.bench.main` (``--target``, this process)."""
    from seff_gym.bench import main as bench_main

    argv = sys.argv[1:] if argv is None else argv
    return bench_main(["--target", "baselines.bench_mppi:mppi_figures", *argv])


if __name__ == "__main__":
    raise SystemExit(main())
