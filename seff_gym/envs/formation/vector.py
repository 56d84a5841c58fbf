"""Native batched vector environment of ``DragFormation-v0`` (``'ideal'`` inner loop).

:class:`FormationVectorEnv` is the id's ``vector_entry_point``
(``gym.make_vec("seff_gym/DragFormation-v0", n, vectorization_mode="vector_entry_point")``),
the shell :class:`~seff_gym.envs.shell.ModelVectorEnv` over
:class:`~seff_gym.envs.formation.model.FormationEnvModel`. All sub-environments step in one
compiled call (:func:`~seff_gym.envs.formation.kernel.ideal_batch`); sub-environment ``i``
behaves exactly like a :class:`~seff_gym.envs.formation.env.FormationEnv` with the same
config seeded ``seed + i``, in each of Gymnasium's three autoreset modes.
"""

from __future__ import annotations

from seff_gym.envs.formation.config import FormationConfig
from seff_gym.envs.formation.model import FormationEnvModel
from seff_gym.envs.shell import ModelVectorEnv

__all__ = ["FormationVectorEnv"]


class FormationVectorEnv(ModelVectorEnv):
    """``num_envs`` formation environments (``'ideal'`` inner loop) stepped together.

    Observations ``(num_envs, 9)`` float32, actions ``(num_envs, 1)`` (outside [-1, 1]:
    clipped and counted in ``info['saturated']``; non-finite: ``ValueError``), rewards
    float64, flags bool; ``info`` holds the single env's keys as arrays, each with its
    ``'_key'`` mask. Parameters, autoreset modes, seeds and reset masks: see
    :class:`~seff_gym.envs.shell.ModelVectorEnv`; ``config`` is a
    :class:`FormationConfig` with ``inner_loop='ideal'`` (otherwise ``ValueError``).
    """

    config_class = FormationConfig
    model_class = FormationEnvModel

    @property
    def area_range(self) -> tuple[float, float]:
        """The follower's achievable area range [m^2]."""
        return self.model.area_range

    @property
    def command_range(self) -> tuple[float, float]:
        """The command range [m^2] that actions in [-1, 1] span."""
        return self.model.command_range
