"""Gymnasium environments of seff-gym and their registration.

``import seff_gym`` registers:

* ``seff_gym/SeffTracking-v0``: track the drag-area reference (paper case 1);
* ``seff_gym/SeffSunTracking-v0``: track it and point the panels at the Sun (case 2).

Both use :class:`SeffEnv` (``entry_point``) and :class:`SeffVectorEnv`
(``vector_entry_point``, ``gym.make_vec(id, n, vectorization_mode="vector_entry_point")``).
``max_episode_steps`` = 400: the default 40 s at the default 0.1 s control period; pass
``max_episode_steps`` to ``gym.make`` when changing ``dt``, ``control_substeps`` or
``episode_seconds`` (the env also truncates by itself at ``episode_seconds``).
"""

from __future__ import annotations

import gymnasium as gym

from .config import EnvConfig, RewardConfig
from .seff_env import SeffEnv
from .vector import SeffVectorEnv

__all__ = ["EnvConfig", "RewardConfig", "SeffEnv", "SeffVectorEnv", "ENV_IDS", "register_envs"]

ENV_IDS: dict[str, dict[str, bool]] = {
    "seff_gym/SeffTracking-v0": {"sun_pointing": False},
    "seff_gym/SeffSunTracking-v0": {"sun_pointing": True},
}
"""Registered ids and their keyword arguments."""


def register_envs() -> None:
    """Register the ids (idempotent)."""
    steps = EnvConfig().max_episode_steps
    for env_id, kwargs in ENV_IDS.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point="seff_gym.envs.seff_env:SeffEnv",
            vector_entry_point="seff_gym.envs.vector:SeffVectorEnv",
            max_episode_steps=steps,
            kwargs=dict(kwargs),
        )
    from .formation_registration import register_formation  # DragFormation-v0

    register_formation()
