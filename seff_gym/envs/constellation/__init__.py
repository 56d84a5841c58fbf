"""``seff_gym/DragConstellation-v0``: a fleet phased into along-track slots by differential
drag, with its batteries in the loop (:class:`ConstellationEnv`, its vector env, and the
PettingZoo view in :mod:`seff_gym.multiagent`)."""

from seff_gym.envs.constellation.config import ConstellationConfig
from seff_gym.envs.constellation.env import ConstellationEnv, ConstellationVectorEnv
from seff_gym.envs.constellation.model import ConstellationModel

__all__ = [
    "ConstellationConfig",
    "ConstellationEnv",
    "ConstellationModel",
    "ConstellationVectorEnv",
]
