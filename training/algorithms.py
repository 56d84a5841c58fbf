"""The reinforcement-learning algorithms the trainer supports, and their classes.

* ``ppo`` and ``sac``: Stable-Baselines3's :class:`~stable_baselines3.PPO` and
  :class:`~stable_baselines3.SAC`.
* ``tqc``: sb3-contrib's :class:`~sb3_contrib.TQC` (Kuznetsov et al. 2020, "Controlling
  overestimation bias with truncated mixture of continuous distributional quantile
  critics"): SAC with a distributional critic, a mixture of ``n_critics`` quantile
  networks whose top ``top_quantiles_to_drop_per_net`` quantiles are dropped from the
  target. Same actor, replay buffer and checkpoint files as SAC.

The classes are imported when asked for, so that a machine without sb3-contrib can still
train and score PPO and SAC; asking for TQC there names the missing package.
"""

from __future__ import annotations

from typing import Any

__all__ = ["ALGOS", "OFF_POLICY", "sb3_class"]

ALGOS: tuple[str, ...] = ("ppo", "sac", "tqc")
"""Algorithms the trainer supports (Stable-Baselines3 names, lower case), in table order."""

OFF_POLICY: frozenset[str] = frozenset({"sac", "tqc"})
"""The off-policy algorithms: a replay buffer, and SAC's squashed-Gaussian actor
(``policy.actor``: ``latent_pi`` layers, ``mu``, tanh)."""


def sb3_class(algo: str) -> Any:
    """The Stable-Baselines3 (or sb3-contrib) class of ``algo``.

    Raises
    ------
    ValueError
        For an algorithm not in :data:`ALGOS`, or TQC without sb3-contrib installed.
    """
    if algo == "ppo":
        from stable_baselines3 import PPO

        return PPO
    if algo == "sac":
        from stable_baselines3 import SAC

        return SAC
    if algo == "tqc":
        try:
            from sb3_contrib import TQC
        except ImportError:
            raise ValueError(
                "algo 'tqc' needs sb3-contrib: pip install 'seff-gym[train]'"
            ) from None
        return TQC
    raise ValueError(f"unknown algo {algo!r}; choose from {', '.join(ALGOS)}")
