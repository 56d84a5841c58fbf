"""Gymnasium environments of seff-gym and their registration.

``import seff_gym`` registers:

* ``seff_gym/SeffTracking-v0``: track the drag-area reference (paper case 1);
* ``seff_gym/SeffSunTracking-v0``: track it and point the panels at the Sun (case 2);
* ``seff_gym/SeffTrackingFlight-v0``, ``seff_gym/SeffSunTrackingFlight-v0``: the same tasks
  on the flight-grade plant (:class:`~seff_gym.flight.FlightConfig`: reaction wheels,
  orbit and eclipse, drag and gravity-gradient torques, sensor noise, randomisation; a
  full action commands the wheels' 1 mN m).

All use :class:`SeffEnv` (``entry_point``) and :class:`SeffVectorEnv`
(``vector_entry_point``, ``gym.make_vec(id, n, vectorization_mode="vector_entry_point")``).
The ids register no ``max_episode_steps``: the environment truncates by itself after
``episode_seconds`` (400 steps by default, whatever ``dt`` and ``control_substeps``), so
no ``TimeLimit`` wrapper can disagree with it. ``max_episode_steps`` passed to
``gym.make`` still adds a (shorter) ``TimeLimit``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from ..flight import FlightConfig
from ..wheels import DEFAULT_WHEEL_MAX_TORQUE
from .config import EnvConfig, RewardConfig
from .seff_env import SeffEnv
from .vector import SeffVectorEnv

__all__ = [
    "EnvConfig",
    "RewardConfig",
    "SeffEnv",
    "SeffVectorEnv",
    "ENV_IDS",
    "TRACKING_ID",
    "SUN_TRACKING_ID",
    "TRACKING_FLIGHT_ID",
    "SUN_TRACKING_FLIGHT_ID",
    "FLIGHT_OF",
    "register_envs",
]

TRACKING_ID = "seff_gym/SeffTracking-v0"
SUN_TRACKING_ID = "seff_gym/SeffSunTracking-v0"
TRACKING_FLIGHT_ID = "seff_gym/SeffTrackingFlight-v0"
SUN_TRACKING_FLIGHT_ID = "seff_gym/SeffSunTrackingFlight-v0"

_FLIGHT: dict[str, Any] = {"flight": FlightConfig(), "torque_limit": DEFAULT_WHEEL_MAX_TORQUE}
"""The flight tier: every component on, a full action = the wheels' torque limit."""

FLIGHT_OF: dict[str, str] = {
    TRACKING_ID: TRACKING_FLIGHT_ID,
    SUN_TRACKING_ID: SUN_TRACKING_FLIGHT_ID,
}
"""The flight-tier id of each ideal id."""

ENV_IDS: dict[str, dict[str, Any]] = {
    TRACKING_ID: {"sun_pointing": False},
    SUN_TRACKING_ID: {"sun_pointing": True},
    TRACKING_FLIGHT_ID: {"sun_pointing": False, **_FLIGHT},
    SUN_TRACKING_FLIGHT_ID: {"sun_pointing": True, **_FLIGHT},
}
"""Registered ids and their keyword arguments (the one home of the ids)."""


def register_envs() -> None:
    """Register the ids (idempotent)."""
    for env_id, kwargs in ENV_IDS.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point="seff_gym.envs.seff_env:SeffEnv",
            vector_entry_point="seff_gym.envs.vector:SeffVectorEnv",
            kwargs=dict(kwargs),
        )
    from .formation_registration import register_formation  # DragFormation-v0

    register_formation()
