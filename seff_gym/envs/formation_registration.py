"""Registration of ``seff_gym/DragFormation-v0`` (entry points by name: importing this
module imports no environment code)."""

from __future__ import annotations

import gymnasium as gym

__all__ = ["FORMATION_ID", "register_formation"]

FORMATION_ID: str = "seff_gym/DragFormation-v0"


def register_formation() -> None:
    """Register the id (idempotent). No ``TimeLimit``: the environment truncates itself at
    ``episode_seconds`` (2 days = 2,880 steps by default), whatever the config."""
    if FORMATION_ID in gym.registry:
        return
    gym.register(
        id=FORMATION_ID,
        entry_point="seff_gym.envs.formation:FormationEnv",
        vector_entry_point="seff_gym.envs.formation_vector:FormationVectorEnv",
    )
