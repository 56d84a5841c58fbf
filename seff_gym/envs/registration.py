"""The registered ids and their keyword arguments: the one home of every id.

``import seff_gym`` calls :func:`register_envs`, which registers:

* ``seff_gym/SeffTracking-v0``: track the drag-area reference (paper case 1);
* ``seff_gym/SeffSunTracking-v0``: track it and point the panels at the Sun (case 2);
* ``seff_gym/SeffTrackingFlight-v0``, ``seff_gym/SeffSunTrackingFlight-v0``: the same tasks
  on the flight-grade plant (:class:`~seff_gym.dynamics.flight.FlightConfig`: reaction
  wheels, orbit and eclipse, drag and gravity-gradient torques, sensor noise,
  randomisation; a full action commands the wheels' 1 mN m);
* ``seff_gym/DragFormation-v0``: rendezvous and station keeping by differential drag;
* ``seff_gym/DragConstellation-v0``: a fleet phased into along-track slots by differential
  drag, its batteries in the loop (the PettingZoo view: :mod:`seff_gym.multiagent`).

Entry points are given by name, so registering imports no environment code. The ids
register no ``max_episode_steps``: every environment truncates by itself after its
``episode_seconds``, so no ``TimeLimit`` wrapper can disagree with it.
``max_episode_steps`` passed to ``gym.make`` still adds a (shorter) ``TimeLimit``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from seff_gym.dynamics.flight import FlightConfig
from seff_gym.dynamics.wheels import DEFAULT_WHEEL_MAX_TORQUE

__all__ = [
    "ALL_IDS",
    "CONSTELLATION_ID",
    "ENTRY_POINTS",
    "ENV_IDS",
    "FLIGHT_OF",
    "FORMATION_ID",
    "SUN_TRACKING_FLIGHT_ID",
    "SUN_TRACKING_ID",
    "TRACKING_FLIGHT_ID",
    "TRACKING_ID",
    "VERSION_HISTORY",
    "register_envs",
]

TRACKING_ID = "seff_gym/SeffTracking-v0"
SUN_TRACKING_ID = "seff_gym/SeffSunTracking-v0"
TRACKING_FLIGHT_ID = "seff_gym/SeffTrackingFlight-v0"
SUN_TRACKING_FLIGHT_ID = "seff_gym/SeffSunTrackingFlight-v0"
FORMATION_ID = "seff_gym/DragFormation-v0"
CONSTELLATION_ID = "seff_gym/DragConstellation-v0"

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
"""The attitude ids and their keyword arguments."""

ENTRY_POINTS: dict[str, tuple[str, str]] = {
    **{
        env_id: (
            "seff_gym.envs.attitude.env:SeffEnv",
            "seff_gym.envs.attitude.vector:SeffVectorEnv",
        )
        for env_id in ENV_IDS
    },
    FORMATION_ID: (
        "seff_gym.envs.formation.env:FormationEnv",
        "seff_gym.envs.formation.vector:FormationVectorEnv",
    ),
    CONSTELLATION_ID: (
        "seff_gym.envs.constellation.env:ConstellationEnv",
        "seff_gym.envs.constellation.env:ConstellationVectorEnv",
    ),
}
"""Every id's ``(entry_point, vector_entry_point)``."""

ALL_IDS: tuple[str, ...] = tuple(ENTRY_POINTS)
"""Every registered id, attitude ids first."""

VERSION_HISTORY: dict[str, tuple[str, ...]] = {
    TRACKING_ID: ("v0 (seff-gym 0.1.0): initial release, the paper's case 1.",),
    SUN_TRACKING_ID: ("v0 (seff-gym 0.1.0): initial release, the paper's case 2.",),
    TRACKING_FLIGHT_ID: ("v0 (seff-gym 0.1.0): initial release of the flight-grade tier.",),
    SUN_TRACKING_FLIGHT_ID: ("v0 (seff-gym 0.1.0): initial release of the flight-grade tier.",),
    FORMATION_ID: ("v0 (seff-gym 0.1.0): initial release.",),
    CONSTELLATION_ID: ("v0 (seff-gym 0.1.0): initial release.",),
}
"""What changed in each id's versions (a change of an id's dynamics, reward, spaces or
episode gets a new version, as Gymnasium's ids do); the env cards print it."""


def register_envs() -> None:
    """Register every id (idempotent)."""
    for env_id, (entry_point, vector_entry_point) in ENTRY_POINTS.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point=entry_point,
            vector_entry_point=vector_entry_point,
            kwargs=dict(ENV_IDS.get(env_id, {})),
        )
