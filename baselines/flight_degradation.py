"""How the backstepping baselines degrade on the flight tier, component by component.

``python -m baselines.flight_degradation [--seeds N]`` runs each law (nominal parameters,
measured observation, unchanged) from the paper's start on the ideal plant, on the ideal
plant with the flight tier's 1 mN m torque limit, and on the flight tier with its
components added one by one, and prints the mean over seeds of the return, the mean
``|e_e|`` and ``e_s`` over the second half of the episode and the peak wheel momentum.
"""

from __future__ import annotations

import argparse
import dataclasses
from typing import Any

import numpy as np

from baselines.backstepping import BacksteppingSunTracking, BacksteppingTracking
from seff_gym.dynamics.flight import FlightConfig
from seff_gym.dynamics.wheels import DEFAULT_WHEEL_MAX_TORQUE
from seff_gym.envs import ENV_IDS, SUN_TRACKING_FLIGHT_ID, TRACKING_FLIGHT_ID, EnvConfig, SeffEnv

__all__ = ["plants", "run_episode", "main"]


def plants(sun_pointing: bool) -> dict[str, EnvConfig]:
    """The plants compared, from the ideal one to the flight tier's id."""
    limit = DEFAULT_WHEEL_MAX_TORQUE
    full = FlightConfig()
    wheels_only = FlightConfig(
        orbit=None,
        aerodynamics=None,
        gravity_gradient=False,
        eclipse=False,
        sensors=None,
        randomization=None,
    )
    flight_id = SUN_TRACKING_FLIGHT_ID if sun_pointing else TRACKING_FLIGHT_ID
    return {
        "ideal, 5 mN m box": EnvConfig(sun_pointing=sun_pointing),
        "ideal, 1 mN m box": EnvConfig(sun_pointing=sun_pointing, torque_limit=limit),
        "+ wheels (1 mN m, 10 mN m s)": EnvConfig(
            sun_pointing=sun_pointing, torque_limit=limit, flight=wheels_only
        ),
        "+ orbit, eclipse, drag, gravity gradient": EnvConfig(
            sun_pointing=sun_pointing,
            torque_limit=limit,
            flight=dataclasses.replace(full, sensors=None, randomization=None),
        ),
        "+ sensors": EnvConfig(
            sun_pointing=sun_pointing,
            torque_limit=limit,
            flight=dataclasses.replace(full, randomization=None),
        ),
        "+ randomisation (= the flight id)": EnvConfig(**ENV_IDS[flight_id]),
    }


def run_episode(config: EnvConfig, seed: int) -> dict[str, float]:
    """One episode of the matching backstepping law from the paper's start."""
    env = SeffEnv(config)
    law = (BacksteppingSunTracking if config.sun_pointing else BacksteppingTracking).from_env(env)
    obs, info = env.reset(seed=seed)
    ret, e_e, e_s, h_max, done = 0.0, [], [], 0.0, False
    while not done:
        obs, r, term, trunc, info = env.step(law(obs))
        ret += r
        e_e.append(abs(float(info["e_e"])))
        e_s.append(float(info["e_s"]))
        if "wheel_momentum" in info:
            h_max = max(h_max, float(np.abs(info["wheel_momentum"]).max()))
        done = term or trunc
    half = len(e_e) // 2
    return {
        "return": ret,
        "e_e_cm2": 1e4 * float(np.mean(e_e[half:])),
        "e_s": float(np.mean(e_s[half:])),
        "h_max_mNms": 1e3 * h_max,
        "tumbled": float(bool(info["tumbled"])),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=2, help="episodes per plant (default 2)")
    args = parser.parse_args(argv)
    if args.seeds < 1:
        parser.error("--seeds must be >= 1")
    for sun in (False, True):
        print(f"\n{'Sun tracking' if sun else 'Tracking'} (backstepping, {args.seeds} seeds)")
        print(
            f"{'plant':44s} {'return':>7s} {'|e_e| 20-40 s':>14s} {'e_s 20-40 s':>12s} "
            f"{'max |h|':>9s} {'tumbled':>8s}"
        )
        for name, cfg in plants(sun).items():
            runs: list[dict[str, Any]] = [run_episode(cfg, s) for s in range(args.seeds)]
            m = {k: float(np.mean([r[k] for r in runs])) for k in runs[0]}
            print(
                f"{name:44s} {m['return']:7.1f} {m['e_e_cm2']:10.1f} cm2 {m['e_s']:12.3f} "
                f"{m['h_max_mNms']:5.2f} mNms {m['tumbled']:8.2f}"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
