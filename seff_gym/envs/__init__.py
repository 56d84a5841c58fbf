"""Gymnasium environments of seff-gym, one subpackage per family over one shell.

* :mod:`seff_gym.envs.shell`: the native env shell (single and vector) over a model;
* :mod:`seff_gym.envs.attitude`: the S_eff tracking ids, ideal and flight tier;
* :mod:`seff_gym.envs.formation`: ``DragFormation-v0``, the differential-drag outer loop;
* :mod:`seff_gym.envs.registration`: the ids (their one home) and their registration.

Every id has a native vector env
(``gym.make_vec(id, n, vectorization_mode="vector_entry_point")``) with Gymnasium's three
autoreset modes.
"""

from __future__ import annotations

from seff_gym.envs.attitude.config import EnvConfig, RewardConfig
from seff_gym.envs.attitude.env import SeffEnv
from seff_gym.envs.attitude.vector import SeffVectorEnv
from seff_gym.envs.registration import (
    ALL_IDS,
    ENV_IDS,
    FLIGHT_OF,
    FORMATION_ID,
    SUN_TRACKING_FLIGHT_ID,
    SUN_TRACKING_ID,
    TRACKING_FLIGHT_ID,
    TRACKING_ID,
    register_envs,
)

__all__ = [
    "ALL_IDS",
    "ENV_IDS",
    "FLIGHT_OF",
    "FORMATION_ID",
    "SUN_TRACKING_FLIGHT_ID",
    "SUN_TRACKING_ID",
    "TRACKING_FLIGHT_ID",
    "TRACKING_ID",
    "EnvConfig",
    "RewardConfig",
    "SeffEnv",
    "SeffVectorEnv",
    "register_envs",
]
