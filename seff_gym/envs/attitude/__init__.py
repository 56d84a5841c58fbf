"""The S_eff tracking environments (ideal and flight tier) over one compiled model.

:class:`~seff_gym.envs.attitude.model.Model` holds the packed parameters, the layouts and
the compiled step; :class:`SeffEnv`, :class:`SeffVectorEnv` and the batched
:func:`~seff_gym.envs.attitude.rollout.rollout` are shells over it.
"""

from seff_gym.envs.attitude.config import EnvConfig, RewardConfig
from seff_gym.envs.attitude.env import SeffEnv
from seff_gym.envs.attitude.model import Model
from seff_gym.envs.attitude.vector import SeffVectorEnv

__all__ = ["EnvConfig", "Model", "RewardConfig", "SeffEnv", "SeffVectorEnv"]
