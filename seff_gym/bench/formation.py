"""Speed figures of ``DragFormation-v0`` (``python -m seff_gym.bench.formation``).

Printed with a reference measured in the same run and the ratio, like
:mod:`seff_gym.bench.core` (whose row format this follows):

* ``'ideal'`` single-env step through ``gym.make`` against ``Pendulum-v1`` (target
  >= 50 k steps/s);
* the native vector env at 1,024 envs (env-steps/s, against the single env);
* one ``'attitude'`` outer step (60 s of attitude simulation at 100 Hz with an inner
  controller), against the ideal step. The inner controller is given by name
  (``--inner-controller module:attribute``; ``seff_gym`` does not import ``baselines``);
  without one, a zero-torque controller measures the simulation alone.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from seff_gym.bench.core import best_time, figure_row, print_rows, steps_per_second, write_rows
from seff_gym.envs.registration import FORMATION_ID

__all__ = ["formation_figures", "main"]


class _ZeroTorque:
    """Inner controller that commands no torque (the attitude simulation's own cost)."""

    def predict(
        self, obs: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> tuple[np.ndarray, Any]:
        return np.zeros(3, np.float32), state


def formation_figures(
    quick: bool = False, inner_controller: Any = None, attitude_steps: int = 3
) -> list[dict[str, Any]]:
    """Measure the figures (rows of :mod:`seff_gym.bench.core`'s format)."""
    import gymnasium as gym

    from seff_gym.envs.formation.env import FormationEnv
    from seff_gym.envs.formation.vector import FormationVectorEnv

    n_steps = 5_000 if quick else 50_000
    pend = steps_per_second(gym.make("Pendulum-v1"), n_steps, repeat=5)
    ideal = steps_per_second(gym.make(FORMATION_ID), n_steps, repeat=5)
    rows = [
        figure_row(
            "DragFormation-v0 'ideal' single-env step",
            ideal / 1e3,
            "k steps/s",
            "Pendulum-v1",
            pend / 1e3,
            ideal / pend,
            ">= 50 k steps/s",
            met=ideal >= 5e4,
        )
    ]

    n = 1024
    venv = FormationVectorEnv(n)
    venv.reset(seed=0)
    actions = np.zeros((n, 1), np.float32)
    reps = 20 if quick else 200
    rate = n / best_time(lambda: venv.step(actions), reps)
    rows.append(
        figure_row(
            f"FormationVectorEnv, {n} envs",
            rate / 1e3,
            "k env-steps/s",
            "single env (gym.make)",
            ideal / 1e3,
            rate / ideal,
            "-",
        )
    )

    name = inner_controller if isinstance(inner_controller, str) else "zero torque"
    att = FormationEnv(inner_loop="attitude", inner_controller=inner_controller or _ZeroTorque())
    att.reset(seed=0)
    a = np.zeros(1, np.float32)
    cost = best_time(lambda: att.step(a), max(1, attitude_steps), repeat=1 if quick else 2)
    rows.append(
        figure_row(
            f"'attitude' outer step ({name})",
            cost * 1e3,
            "ms/step",
            "'ideal' step",
            1e3 / ideal,
            cost * ideal,
            "-",
        )
    )
    return rows


def main(argv: list[str] | None = None) -> int:
    """``python -m seff_gym.bench.formation``: print the figures (``seff-gym bench --only
    formation`` measures them with the zero-torque inner controller)."""
    parser = argparse.ArgumentParser(
        prog="python -m seff_gym.bench.formation", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--quick", action="store_true", help="fewer repeats (noisier)")
    parser.add_argument(
        "--inner-controller",
        metavar="MODULE:ATTR",
        default=None,
        help="inner controller of the 'attitude' figure, e.g. "
        "baselines:BacksteppingTracking (default: zero torque)",
    )
    parser.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = parser.parse_args(argv)
    rows = formation_figures(args.quick, args.inner_controller)
    print_rows(rows)
    if args.json:
        write_rows(args.json, rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
