"""Residual policy learning (Silver et al. 2018; Johannink et al. 2019): the agent learns a
bounded correction on top of a model-based law.

:class:`ResidualAction` wraps an attitude env so that the agent's action ``a`` in
[-1, 1]^3 becomes the env action ``clip(law(obs) + scale * a, -1, 1)``, with ``law`` the
smooth backstepping law (or any :data:`baselines.POLICY_REGISTRY` name) evaluated on the
same raw observation. At ``a = 0`` the wrapped env flies the law exactly, so training
starts from the law's return and PPO/SAC only has to find what improves on it. ``info``
gains ``base_action`` (the law's) and ``residual`` (the applied correction), at reset and
at every step, and the observation is unchanged: the policy sees what the law sees.

``seff-gym train --residual-scale S`` trains in this wrapper (``--residual-law`` names
the law) and writes both into the run's ``config.json``; at evaluation
:class:`ResidualPolicy` puts the trained agent back on top of the same law, so that
``seff-gym evaluate --model ...`` scores what was trained.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = [
    "DEFAULT_LAW",
    "DEFAULT_SCALE",
    "RESIDUAL_LABELS",
    "ResidualAction",
    "ResidualPolicy",
    "check_residual",
    "make_residual_env",
    "residual_action",
    "residual_in",
    "residual_of",
    "residual_target",
]

DEFAULT_SCALE: float = 0.3
"""The correction's bound as a share of the full action (30 % of the torque limit)."""

DEFAULT_LAW: str = "backstepping-smooth"
"""The law the correction is added to."""

RESIDUAL_LABELS: dict[str, str] = {"ppo": "residual", "sac": "residual-sac", "tqc": "residual-tqc"}
"""``seff-gym evaluate``'s row of a shipped residual agent, by the algorithm that trained
it: ``residual`` for PPO (the first residual agents shipped, so their committed rows keep
their name), ``residual-sac`` for SAC and ``residual-tqc`` for TQC. One row per
algorithm, so that a PPO and a SAC agent of the same id and seed do not collide."""


def check_residual(law: Any, scale: Any) -> tuple[str, float]:
    """``(law, scale)`` checked: a :data:`baselines.POLICY_REGISTRY` name and a number in
    (0, 2]; ValueError naming the field otherwise."""
    from baselines import POLICY_REGISTRY

    if law not in POLICY_REGISTRY:
        raise ValueError(f"residual_law must be one of {list(POLICY_REGISTRY)}, got {law!r}")
    if isinstance(scale, bool) or not (isinstance(scale, (int, float)) and 0 < scale <= 2):
        raise ValueError(f"residual_scale must be in (0, 2], got {scale!r}")
    return str(law), float(scale)


@njit(cache=True, inline="always")
def _unit_clip(x):
    """``clip(x, -1, 1)``, NaN staying NaN (as ``np.clip``)."""
    if x > 1.0:
        return np.float32(1.0)
    if x < -1.0:
        return np.float32(-1.0)
    return x


@njit(cache=True)
def _residual_into(base, a, scale, out):
    for k in range(out.shape[0]):
        out[k] = _unit_clip(base[k] + scale * _unit_clip(a[k]))


def residual_action(base: NDArray[np.float32], a: Any, scale: float) -> NDArray[np.float32]:
    """The env action of a residual agent: ``clip(base + scale * clip(a, -1, 1), -1, 1)``
    in float32 (``scale`` rounded to float32, as numpy rounds a Python float against a
    float32 array), ``base`` the law's action; what training applies and evaluation
    scores, in one compiled call."""
    b = np.asarray(base, np.float32)
    x = np.asarray(a, np.float32)
    if b.shape != x.shape:
        raise ValueError(f"the correction's shape {x.shape} is not the law's {b.shape}")
    out = np.empty(b.shape, np.float32)
    _residual_into(b.reshape(-1), x.reshape(-1), np.float32(scale), out.reshape(-1))
    return out


def residual_target(base: Any, action: Any, scale: float) -> NDArray[np.float32]:
    """The correction that makes a residual agent fly ``action`` (an expert's) on top of
    the law's ``base``: ``clip((action - base) / scale, -1, 1)`` in float32, the inverse of
    :func:`residual_action` wherever the expert is within ``scale`` of the law (and the
    nearest correction where it is not). What a residual student is fitted to."""
    b = np.asarray(base, np.float32)
    x = np.asarray(action, np.float32)
    if b.shape != x.shape:
        raise ValueError(f"the expert's action shape {x.shape} is not the law's {b.shape}")
    return np.clip((x - b) / np.float32(scale), -1.0, 1.0).astype(np.float32)


def residual_in(fields: Mapping[str, Any]) -> tuple[str, float] | None:
    """``(law, scale)`` from a configuration's ``residual_scale`` and ``residual_law``
    fields (a training or distillation config, as a mapping), checked; None for a plain
    agent (no ``residual_scale``)."""
    scale = fields.get("residual_scale")
    if scale is None:
        return None
    return check_residual(fields.get("residual_law", DEFAULT_LAW), scale)


def residual_of(record: Mapping[str, Any]) -> tuple[str, float] | None:
    """``(law, scale)`` of a run trained as a residual (its ``config.json`` as a dict), or
    None for a plain agent."""
    return residual_in(record.get("train_config") or {})


class ResidualAction(gym.ActionWrapper):
    """``env``'s action is ``clip(law(obs) + scale * a, -1, 1)`` (see the module docstring).

    Raises
    ------
    ValueError
        For a ``scale`` outside (0, 2] or an unknown ``law``.
    """

    def __init__(self, env: gym.Env, law: str = DEFAULT_LAW, scale: float = DEFAULT_SCALE) -> None:
        super().__init__(env)
        from baselines import POLICY_REGISTRY

        law, self.scale = check_residual(law, scale)
        self.law = POLICY_REGISTRY[law](env)
        self._obs: NDArray[np.float32] | None = None
        self._base = np.zeros(env.action_space.shape, np.float32)

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self._obs = obs
        base, _ = self.law.predict(obs, deterministic=True)
        zero = np.zeros(self.action_space.shape, np.float32)
        # the same keys at reset as at step: the law's first action, no correction yet
        return obs, {**info, "base_action": np.asarray(base, np.float32), "residual": zero}

    def action(self, action: Any) -> NDArray[np.float32]:
        if self._obs is None:
            raise RuntimeError("reset() before step()")
        base, _ = self.law.predict(self._obs, deterministic=True)
        self._base = np.asarray(base, np.float32)
        return residual_action(self._base, action, self.scale)

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        env_action = self.action(action)
        obs, reward, terminated, truncated, info = self.env.step(env_action)
        self._obs = obs
        info = {**info, "base_action": self._base.copy(), "residual": env_action - self._base}
        return obs, reward, terminated, truncated, info


def make_residual_env(
    env_id: str, law: str = DEFAULT_LAW, scale: float = DEFAULT_SCALE, **kwargs: Any
) -> ResidualAction:
    """``gym.make(env_id, **kwargs)`` wrapped in :class:`ResidualAction`."""
    return ResidualAction(gym.make(env_id, **kwargs), law=law, scale=scale)


class ResidualPolicy:
    """A residual agent back on its law: ``clip(law(obs) + scale * clip(agent(obs)), -1, 1)``
    (SB3-style :meth:`predict`), the action :class:`ResidualAction` applied in training.

    ``agent`` is the trained policy (e.g. :class:`training.policies.AgentPolicy`), ``law``
    the model-based policy built for the env it acts in.
    """

    def __init__(self, agent: Any, law: Any, scale: float) -> None:
        self.agent = agent
        self.law = law
        self.scale = float(scale)

    def _one(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        base, _ = self.law.predict(obs, deterministic=True)
        a, _ = self.agent.predict(obs, deterministic=True)
        return residual_action(np.asarray(base, np.float32), a, self.scale)

    def predict(
        self, obs: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> tuple[NDArray[np.float32], Any]:
        o = np.asarray(obs, dtype=np.float32)
        if o.ndim == 1:
            return self._one(o), state
        return np.stack([self._one(x) for x in o]), state
