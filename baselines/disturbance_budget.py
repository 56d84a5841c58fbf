"""The flight tier's disturbance torques side by side: drag, gravity gradient, solar pressure.

``python -m baselines.disturbance_budget [--seeds N] [--satellite NAME]`` flies the
tracking flight id with solar radiation pressure switched on
(:class:`~seff_gym.dynamics.disturbances.SolarPressureConfig`, reflectivity 0.3) under the
backstepping law, and prints for each disturbance torque of ``info`` (``aero_torque``,
``gravity_torque``, ``srp_torque``) the RMS and the peak of its magnitude over the
episodes, with the commanded torque's for scale. The paper's CubeSat flies from the
paper's start and reference; another satellite (a gallery name or a geometry file) from a
random start with a random reference in its own range.
"""

from __future__ import annotations

import argparse
import dataclasses
from typing import Any

import numpy as np

from baselines.backstepping import BacksteppingTracking
from seff_gym.dynamics.disturbances import SolarPressureConfig
from seff_gym.envs import ENV_IDS, TRACKING_FLIGHT_ID, EnvConfig, SeffEnv

__all__ = ["TORQUES", "budget", "config_with_solar_pressure", "main"]

#: The torques compared: ``info`` key -> label.
TORQUES: dict[str, str] = {
    "torque": "commanded (wheels)",
    "aero_torque": "drag",
    "gravity_torque": "gravity gradient",
    "srp_torque": "solar radiation pressure",
}


def config_with_solar_pressure(satellite: Any = None) -> EnvConfig:
    """The tracking flight id's config with solar pressure on (and, for another
    satellite, a random start and reference)."""
    kwargs = dict(ENV_IDS[TRACKING_FLIGHT_ID])
    base = EnvConfig(**kwargs)
    flight = dataclasses.replace(base.flight, solar_pressure=SolarPressureConfig())
    if satellite is None:
        return dataclasses.replace(base, flight=flight)
    return dataclasses.replace(
        base, flight=flight, satellite=satellite, reference="random", initial_state="random"
    )


def budget(config: EnvConfig, seeds: int) -> dict[str, tuple[float, float]]:
    """``{info key: (RMS |tau|, max |tau|)}`` [N m] over ``seeds`` episodes of the
    backstepping law on ``config``."""
    env = SeffEnv(config)
    law = BacksteppingTracking.from_env(env)
    norms: dict[str, list[float]] = {k: [] for k in TORQUES}
    for seed in range(seeds):
        obs, info = env.reset(seed=seed)
        done = False
        while not done:
            obs, _, term, trunc, info = env.step(law(obs))
            for key in TORQUES:
                norms[key].append(float(np.linalg.norm(info[key])))
            done = term or trunc
    return {k: (float(np.sqrt(np.mean(np.square(v)))), float(np.max(v))) for k, v in norms.items()}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=2, help="episodes (default 2)")
    parser.add_argument(
        "--satellite", default=None, help="a gallery name or geometry file (default: the paper's)"
    )
    parser.add_argument(
        "--episode-seconds", type=float, default=None, help="shorter episodes (smoke tests)"
    )
    args = parser.parse_args(argv)
    if args.seeds < 1:
        parser.error("--seeds must be >= 1")
    config = config_with_solar_pressure(args.satellite)
    if args.episode_seconds is not None:
        config = dataclasses.replace(config, episode_seconds=args.episode_seconds)
    name = args.satellite or "the paper's CubeSat"
    print(f"{TRACKING_FLIGHT_ID} with solar pressure, {name}, {args.seeds} episodes")
    print("| torque | RMS [N m] | max [N m] |")
    print("|---|---:|---:|")
    for key, (rms, peak) in budget(config, args.seeds).items():
        print(f"| {TORQUES[key]} (`{key}`) | {rms:.3g} | {peak:.3g} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
