"""Speed figures of ``DragFormation-v0`` (``python -m seff_gym.bench_formation``).

Printed with a reference measured in the same run and the ratio, like
:mod:`seff_gym.bench` (whose row format this follows):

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
import json
import time
from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["formation_figures", "main"]

FORMATION_ID = "seff_gym/DragFormation-v0"


class _ZeroTorque:
    """Inner controller that commands no torque (the attitude simulation's own cost)."""

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.zeros(3, np.float32), state


def _best(fn: Callable[[], Any], number: int, repeat: int = 3) -> float:
    """Best mean seconds per call over ``repeat`` runs of ``number`` calls (after a warm-up)."""
    fn()
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def _row(name, value, unit, ref_name, ref_value, ratio, target) -> dict[str, Any]:
    return {
        "figure": name,
        "value": float(value),
        "unit": unit,
        "reference": ref_name,
        "reference_value": float(ref_value),
        "ratio": float(ratio),
        "target": target,
    }


def formation_figures(
    quick: bool = False, inner_controller: Any = None, attitude_steps: int = 3
) -> list[dict[str, Any]]:
    """Measure the figures (rows of :mod:`seff_gym.bench`'s format)."""
    import gymnasium as gym

    from .envs.formation import FormationEnv
    from .envs.formation_vector import FormationVectorEnv

    n_steps = 5_000 if quick else 50_000

    def steps_per_second(make: Callable[[], Any]) -> float:
        env = make()
        env.reset(seed=0)
        action = np.zeros(env.action_space.shape, env.action_space.dtype)

        def run() -> None:
            for _ in range(n_steps):
                _, _, term, trunc, _ = env.step(action)
                if term or trunc:
                    env.reset()

        return n_steps / _best(run, 1)

    pend = steps_per_second(lambda: gym.make("Pendulum-v1"))
    ideal = steps_per_second(lambda: gym.make(FORMATION_ID))
    rows = [_row("DragFormation-v0 'ideal' single-env step", ideal / 1e3, "k steps/s",
                 "Pendulum-v1", pend / 1e3, ideal / pend, ">= 50 k steps/s")]  # fmt: skip

    n = 1024
    venv = FormationVectorEnv(n)
    venv.reset(seed=0)
    actions = np.zeros((n, 1), np.float32)
    reps = 20 if quick else 200
    rate = n / _best(lambda: venv.step(actions), reps)
    rows.append(_row(f"FormationVectorEnv, {n} envs", rate / 1e3, "k env-steps/s",
                     "single env (gym.make)", ideal / 1e3, rate / ideal, "-"))  # fmt: skip

    name = inner_controller if isinstance(inner_controller, str) else "zero torque"
    att = FormationEnv(inner_loop="attitude", inner_controller=inner_controller or _ZeroTorque())
    att.reset(seed=0)
    a = np.zeros(1, np.float32)
    cost = _best(lambda: att.step(a), max(1, attitude_steps), repeat=1 if quick else 2)
    rows.append(_row(f"'attitude' outer step ({name})", cost * 1e3, "ms/step",
                     "'ideal' step", 1e3 / ideal, cost * ideal, "-"))  # fmt: skip
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m seff_gym.bench_formation",
                                     description=__doc__.splitlines()[0])  # fmt: skip
    parser.add_argument("--quick", action="store_true", help="fewer repeats (noisier)")
    parser.add_argument("--inner-controller", metavar="MODULE:ATTR", default=None,
                        help="inner controller of the 'attitude' figure, e.g. "
                        "baselines:BacksteppingTracking (default: zero torque)")  # fmt: skip
    parser.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = parser.parse_args(argv)
    rows = formation_figures(args.quick, args.inner_controller)
    print(f"{'figure':58s} {'value':>10s} {'unit':14s} {'reference':22s} "
          f"{'ref value':>10s} {'ratio':>9s}  target")  # fmt: skip
    for r in rows:
        print(f"{r['figure']:58s} {r['value']:10.3f} {r['unit']:14s} {r['reference']:22s} "
              f"{r['reference_value']:10.3f} {r['ratio']:9.2f}  {r['target']}")  # fmt: skip
    if args.json:
        from .io import atomic_write_text

        atomic_write_text(args.json, json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
