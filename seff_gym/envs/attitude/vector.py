"""Native batched vector environment: all sub-environments step in one parallel kernel.

:class:`SeffVectorEnv` is the ``vector_entry_point`` of the attitude ids
(``gym.make_vec(id, num_envs, vectorization_mode="vector_entry_point")``), the shell
:class:`~seff_gym.envs.shell.ModelVectorEnv` over :class:`~seff_gym.envs.attitude.model.Model`.
Sub-environment ``i`` behaves exactly like a :class:`~seff_gym.envs.attitude.env.SeffEnv`
with the same config, seeded with ``seed + i`` (its own generator, the same draws in the
same order), so references and initial states differ between sub-environments under
``'random'``.
"""

from __future__ import annotations

from seff_gym.engine.geometry import Satellite
from seff_gym.envs.attitude.config import EnvConfig
from seff_gym.envs.attitude.model import Model
from seff_gym.envs.attitude.references import Reference
from seff_gym.envs.shell import ModelVectorEnv

__all__ = ["SeffVectorEnv"]


class SeffVectorEnv(ModelVectorEnv):
    """``num_envs`` S_eff environments stepped together by one compiled kernel.

    Observations ``(num_envs, obs_dim)`` float32, rewards ``(num_envs,)`` float64,
    terminations/truncations bool, as :class:`~seff_gym.envs.attitude.env.SeffEnv`. ``info`` is
    a dict of arrays with the single env's keys (``torque`` is ``(num_envs, 3)``), each
    with the usual ``'_key'`` mask. Autoreset modes, seeds, reset masks and errors: see
    :class:`~seff_gym.envs.shell.ModelVectorEnv`.

    Parameters
    ----------
    num_envs : int
        Number of sub-environments.
    config : EnvConfig, optional
        Configuration shared by all sub-environments.
    max_episode_steps : int, optional
        Extra truncation cap; the episode also ends at ``config.episode_seconds``.
    autoreset_mode : AutoresetMode or str, optional
        ``'NextStep'`` (default), ``'SameStep'`` or ``'Disabled'``.
    render_mode : None
        Rendering is not supported by the batched env (use ``SeffEnv``).
    **overrides
        :class:`EnvConfig` fields to replace.
    """

    config_class = EnvConfig
    model_class = Model

    @property
    def satellite(self) -> Satellite:
        """The satellite of the config."""
        return self.model.satellite

    @property
    def area_range(self) -> tuple[float, float]:
        """The achievable ``S_eff`` range [m^2]."""
        return self.model.area_range

    @property
    def references(self) -> list[Reference | None]:
        """The current reference of every sub-environment (None before the first reset)."""
        rows = self.rows
        for i, build in enumerate(rows.builders):
            if rows.references[i] is None and build is not None:
                rows.references[i] = build()
        return list(rows.references)
