"""``constellation_v0``: ``DragConstellation-v0`` as a PettingZoo ``ParallelEnv``.

One agent per satellite (``"sat_0"`` ... in release order); each observes its own 8
features of the centralised observation (its phase error, relative drift, charge, its
neighbours' gaps and drifts, the elapsed share; :class:`~seff_gym.envs.constellation.env.
ConstellationEnv`) and commands its own area, ``Box(-1, 1, (1,))``. The reward is the
fleet's (cooperative: every agent gets the team reward), and every agent terminates or
truncates with the episode. It steps the Gymnasium id's model
(:class:`~seff_gym.envs.constellation.model.ConstellationModel`), so both views of a seed
give the same trajectory.

SuperSuit gives SB3 a shared-parameter route (tested; build the model with ``seed=None``,
as SuperSuit's vector env has no ``seed``)::

    import supersuit as ss
    venv = ss.pettingzoo_env_to_vec_env_v1(parallel_env(n=12))
    venv = ss.concat_vec_envs_v1(venv, 4, base_class="stable_baselines3")
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv

from seff_gym.envs.constellation.config import OBS_BOUND, OBS_PER_SATELLITE, ConstellationConfig
from seff_gym.envs.constellation.model import ConstellationModel
from seff_gym.envs.shell import levels_to_actions, make_config

__all__ = ["ConstellationParallelEnv", "parallel_env"]


class ConstellationParallelEnv(ParallelEnv):
    """See the module docstring; ``n`` sets ``n_satellites``, other keywords are
    :class:`~seff_gym.envs.constellation.config.ConstellationConfig` fields."""

    metadata = {"name": "constellation_v0", "render_modes": [], "is_parallelizable": True}

    def __init__(self, n: int | None = None, config: ConstellationConfig | None = None, **kw):
        if n is not None:
            kw["n_satellites"] = n
        self.config = make_config(ConstellationConfig, config, kw, "constellation_v0")
        self.model = ConstellationModel.from_config(self.config)
        self.possible_agents = [f"sat_{k}" for k in range(self.config.n_satellites)]
        self.agents: list[str] = []
        self.render_mode = None
        self._episode = self.model.new_episode()
        self._rng, _ = seeding.np_random()

    @functools.cache  # noqa: B019 - PettingZoo's own idiom: one space per agent
    def observation_space(self, agent: str) -> spaces.Box:
        return spaces.Box(-OBS_BOUND, OBS_BOUND, (OBS_PER_SATELLITE,), np.float32)

    @functools.cache  # noqa: B019
    def action_space(self, agent: str) -> spaces.Space:
        if self.model.action_levels is not None:  # one level per satellite
            return spaces.Discrete(self.model.action_levels)
        return spaces.Box(-1.0, 1.0, (1,), np.float32)

    def _observations(self) -> dict[str, np.ndarray]:
        obs = self.model.episode_observation(self._episode).reshape(-1, OBS_PER_SATELLITE)
        return {a: obs[k].copy() for k, a in enumerate(self.possible_agents) if a in self.agents}

    def _infos(self) -> dict[str, dict[str, Any]]:
        info = self.model.episode_info(self._episode)
        out = {}
        for k, a in enumerate(self.possible_agents):
            if a in self.agents:
                out[a] = {key: (v[k] if np.ndim(v) == 1 else v) for key, v in info.items()}
        return out

    def reset(self, seed: int | None = None, options: dict | None = None):
        """A new episode (``options`` are accepted and unused: the model has none, and
        PettingZoo's API test passes some)."""
        if seed is not None:
            self._rng, _ = seeding.np_random(seed)
        self.agents = list(self.possible_agents)
        self.model.start_episode(self._episode, self._rng, {})
        return self._observations(), self._infos()

    def step(self, actions: dict[str, Any]):
        if not self.agents:
            raise ValueError("the episode has ended: call reset()")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"actions missing for agents {missing}")
        vector = np.zeros(len(self.possible_agents))
        for k, a in enumerate(self.possible_agents):
            value = np.asarray(actions[a], dtype=np.float64).reshape(-1)
            if value.size != 1:
                raise ValueError(f"action of {a} must be one number, got {actions[a]!r}")
            vector[k] = value[0]
        if self.model.action_levels is not None:
            vector = levels_to_actions(vector, self.model.action_levels, "actions")
        if not self.model.step_episode(self._episode, vector):
            raise ValueError(f"actions must be finite, got {actions!r}")
        reward, terminated, truncated = self.model.episode_outcome(self._episode)
        obs, infos = self._observations(), self._infos()
        rewards = {a: reward for a in self.agents}
        terms = {a: terminated for a in self.agents}
        truncs = {a: truncated for a in self.agents}
        if terminated or truncated:
            self.agents = []
        return obs, rewards, terms, truncs, infos

    def state(self) -> np.ndarray:
        """The centralised observation (the Gymnasium id's)."""
        return self.model.episode_observation(self._episode)

    def close(self) -> None:
        """Nothing to release."""


def parallel_env(n: int | None = None, **kwargs: Any) -> ConstellationParallelEnv:
    """The PettingZoo ``ParallelEnv`` of ``DragConstellation-v0`` (``n`` satellites)."""
    return ConstellationParallelEnv(n, **kwargs)
