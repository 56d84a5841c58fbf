"""``DragConstellation-v0``'s benchmark part (``seff-gym bench --only constellation``).

The native vector env stepping 64 fleets of 100 satellites (target >= 1 million
satellite-steps per second on 2 cores: a months-long 100-satellite episode, 4,320 hourly
decisions, in seconds), against the single env stepping one fleet of 100 in the same run.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from seff_gym.bench.core import best_time, figure_row

__all__ = ["constellation_figures"]

_FLEET = {"n_satellites": 100, "release_spacing_m": 500.0, "min_separation_m": 10.0}
"""100 satellites 500 m apart (the default 2 km spacing would wrap 12 satellites only)."""


def constellation_figures(quick: bool = False) -> list[dict[str, Any]]:
    """Satellite-steps per second of the vector env against the single env."""
    import gymnasium as gym

    import seff_gym  # noqa: F401  (registers the ids)

    n_envs, steps = (16, 10) if quick else (64, 50)
    venv = gym.make_vec(
        "seff_gym/DragConstellation-v0", n_envs, vectorization_mode="vector_entry_point", **_FLEET
    )
    venv.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-1, 1, (n_envs, 100)).astype(np.float32)

    def step_vector() -> None:
        for _ in range(steps):
            venv.step(actions)

    t_vec = best_time(step_vector, 1, 3)
    env = gym.make("seff_gym/DragConstellation-v0", **_FLEET)
    env.reset(seed=0)

    def step_single() -> None:
        for _ in range(steps):
            env.step(actions[0])

    t_one = best_time(step_single, 1, 3)
    vec_rate = n_envs * 100 * steps / t_vec
    one_rate = 100 * steps / t_one
    return [
        figure_row(
            f"DragConstellation-v0 vector, {n_envs} envs x 100 satellites",
            vec_rate / 1e6,
            "M sat-steps/s",
            "single env, 100 satellites",
            one_rate / 1e6,
            vec_rate / one_rate,
            ">= 1 M sat-steps/s",
            met=vec_rate >= 1e6 if not quick else None,
        )
    ]
