"""``seff_gym/DragFormation-v0``: a follower steers its along-track separation from a leader
by differential drag, the area command realised by an attitude inner loop.

:class:`~seff_gym.envs.formation.model.FormationEnvModel` holds the packed parameters and
the compiled steps; :class:`FormationEnv` and :class:`FormationVectorEnv` are the shells
(:mod:`seff_gym.envs.shell`) over it.
"""

from seff_gym.envs.formation.config import FormationConfig
from seff_gym.envs.formation.env import FormationEnv
from seff_gym.envs.formation.model import FormationEnvModel
from seff_gym.envs.formation.vector import FormationVectorEnv

__all__ = ["FormationConfig", "FormationEnv", "FormationEnvModel", "FormationVectorEnv"]
