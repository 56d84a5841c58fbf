"""CAPS action-smoothness regularisation for PPO and SAC (Mysore et al. 2021).

Mysore, Mabsout, Mancuso and Saenko, "Regularizing Action Policies for Smooth Control
with Reinforcement Learning" (ICRA 2021), add two penalties to the policy objective, on
the deterministic action ``mu(s)`` (PPO: the Gaussian mean; SAC: the squashed mean):

* temporal, ``L_T = E || mu(s_t) - mu(s_{t+1}) ||_2`` over consecutive states of one
  episode: the action should not jump from one step to the next;
* spatial, ``L_S = E || mu(s) - mu(s~) ||_2`` with ``s~ ~ N(s, sigma^2 I)``: similar states
  should get similar actions;

minimising ``loss + lambda_T L_T + lambda_S L_S``. States are those the policy sees (after
``VecNormalize``), so ``sigma`` is in normalised units.

:class:`CapsPPO` and :class:`CapsSAC` take three extra constructor arguments
``caps_temporal`` (lambda_T), ``caps_spatial`` (lambda_S) and ``caps_sigma``. They hook the
policy optimiser's ``zero_grad`` during ``train()``: right after the gradients are
cleared, the CAPS loss of a fresh minibatch is back-propagated, and the algorithm's own
loss then adds its gradient, so gradient clipping and the step apply to the sum. PPO
draws its pairs from the rollout buffer (consecutive steps of one env, not across an
episode start), SAC from its replay buffer (``observations``, ``next_observations``).
In a zoo file or on the command line they are ordinary hyperparameters
(``seff-gym train --hyperparams caps_temporal=0.01 caps_spatial=0.05``):
:func:`algo_class` picks the CAPS class when one is given. Saved models are plain
PPO/SAC files (the coefficients are saved as attributes; a model loaded with
``PPO.load`` trains on without the penalty).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from stable_baselines3 import PPO, SAC

from training.algorithms import sb3_class

__all__ = ["CAPS_KEYS", "CapsPPO", "CapsSAC", "algo_class"]

CAPS_KEYS: tuple[str, ...] = ("caps_temporal", "caps_spatial", "caps_sigma")
"""The extra constructor arguments (hyperparameters) of the CAPS classes."""


def _check(temporal: float, spatial: float, sigma: float) -> tuple[float, float, float]:
    for name, v in (("caps_temporal", temporal), ("caps_spatial", spatial), ("caps_sigma", sigma)):
        if isinstance(v, bool) or not np.isfinite(float(v)) or float(v) < 0:
            raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
    if float(spatial) > 0 and float(sigma) == 0:
        raise ValueError("caps_sigma must be > 0 when caps_spatial > 0")
    return float(temporal), float(spatial), float(sigma)


class _CapsMixin:
    """The hook and the losses, shared by both algorithms."""

    caps_temporal: float
    caps_spatial: float
    caps_sigma: float
    _caps_rng: np.random.Generator | None = None

    def __init__(
        self,
        *args: Any,
        caps_temporal: float = 0.0,
        caps_spatial: float = 0.0,
        caps_sigma: float = 0.05,
        **kwargs: Any,
    ) -> None:
        """The CAPS coefficients (checked), then the algorithm's own arguments."""
        self.caps_temporal, self.caps_spatial, self.caps_sigma = _check(
            caps_temporal, caps_spatial, caps_sigma
        )
        super().__init__(*args, **kwargs)  # type: ignore[call-arg]
        self._caps_rng = None

    @property
    def caps_rng(self) -> np.random.Generator:
        """Draws PPO's CAPS minibatches, seeded with the model's seed at first use."""
        if self._caps_rng is None:
            self._caps_rng = np.random.default_rng(self.seed)  # type: ignore[attr-defined]
        return self._caps_rng

    @caps_rng.setter
    def caps_rng(self, rng: np.random.Generator) -> None:
        self._caps_rng = rng

    def _excluded_save_params(self) -> list[str]:
        """The generator is not saved (SB3 would cloudpickle it, which seff-gym's loader
        refuses); a loaded or resumed model re-seeds it from its seed."""
        return [*super()._excluded_save_params(), "_caps_rng"]  # type: ignore[misc]

    def _caps_batch(self) -> tuple[th.Tensor, th.Tensor, th.Tensor] | None:
        """``(s, s_next, s_for_spatial)`` float tensors, or None when nothing to draw."""
        raise NotImplementedError

    def _caps_action(self, obs: th.Tensor) -> th.Tensor:
        raise NotImplementedError

    def _caps_optimizer(self) -> th.optim.Optimizer:
        raise NotImplementedError

    def caps_loss(self) -> tuple[th.Tensor, float, float] | None:
        """``(lambda_T L_T + lambda_S L_S, L_T, L_S)`` on a fresh minibatch (None: none)."""
        batch = self._caps_batch()
        if batch is None:
            return None
        s, s_next, s_sp = batch
        a = self._caps_action(th.cat([s, s_sp]))
        a_t, a_sp = a[: len(s)], a[len(s) :]
        l_t = th.linalg.vector_norm(a_t - self._caps_action(s_next), dim=-1).mean()
        noisy = s_sp + self.caps_sigma * th.randn_like(s_sp)
        l_s = th.linalg.vector_norm(a_sp - self._caps_action(noisy), dim=-1).mean()
        total = self.caps_temporal * l_t + self.caps_spatial * l_s
        return total, float(l_t.detach()), float(l_s.detach())

    def train(self, *args: Any, **kwargs: Any) -> None:  # noqa: D102 (the algorithm's)
        if self.caps_temporal == 0 and self.caps_spatial == 0:
            return super().train(*args, **kwargs)  # type: ignore[misc]
        opt = self._caps_optimizer()
        clear = opt.zero_grad
        seen: list[tuple[float, float]] = []

        def zero_grad(set_to_none: bool = True) -> None:
            clear(set_to_none=set_to_none)
            out = self.caps_loss()
            if out is not None:
                out[0].backward()
                seen.append(out[1:])

        opt.zero_grad = zero_grad  # type: ignore[method-assign]
        try:
            super().train(*args, **kwargs)  # type: ignore[misc]
        finally:
            del opt.zero_grad  # the optimiser's own method again
        if seen:
            lt, ls = np.mean(seen, axis=0)
            self.logger.record("train/caps_temporal", float(lt))  # type: ignore[attr-defined]
            self.logger.record("train/caps_spatial", float(ls))  # type: ignore[attr-defined]


class CapsPPO(_CapsMixin, PPO):
    """PPO with the CAPS penalties (module docstring); other arguments as ``PPO``."""

    def _caps_optimizer(self) -> th.optim.Optimizer:
        return self.policy.optimizer

    def _caps_action(self, obs: th.Tensor) -> th.Tensor:
        return self.policy.get_distribution(obs).mode()

    def _caps_batch(self) -> tuple[th.Tensor, th.Tensor, th.Tensor] | None:
        buf = self.rollout_buffer
        if not buf.generator_ready:  # observations still (n_steps, n_envs, ...)
            return None
        n_steps, n_envs = buf.buffer_size, buf.n_envs
        # flattened row of (step, env) is env * n_steps + step (SB3's swap_and_flatten)
        ok = np.zeros((n_steps, n_envs), bool)
        ok[:-1] = buf.episode_starts[1:] == 0  # step -> step + 1 inside one episode
        step, env = np.nonzero(ok)
        if step.size == 0:
            return None
        rows = env * n_steps + step
        k = min(int(self.batch_size), rows.size)
        pick = rows[self.caps_rng.integers(0, rows.size, size=k)]
        obs = buf.observations
        sp = self.caps_rng.integers(0, obs.shape[0], size=k)
        t = self.policy.obs_to_tensor
        return t(obs[pick])[0], t(obs[pick + 1])[0], t(obs[sp])[0]


class CapsSAC(_CapsMixin, SAC):
    """SAC with the CAPS penalties on the actor (module docstring); others as ``SAC``."""

    def _caps_optimizer(self) -> th.optim.Optimizer:
        return self.actor.optimizer

    def _caps_action(self, obs: th.Tensor) -> th.Tensor:
        return self.actor(obs, deterministic=True)

    def _caps_batch(self) -> tuple[th.Tensor, th.Tensor, th.Tensor] | None:
        if self.replay_buffer is None or self.replay_buffer.size() == 0:
            return None
        data = self.replay_buffer.sample(int(self.batch_size), env=self._vec_normalize_env)
        spatial = self.replay_buffer.sample(int(self.batch_size), env=self._vec_normalize_env)
        return data.observations, data.next_observations, spatial.observations


def algo_class(algo: str, algo_kwargs: dict[str, Any]) -> type:
    """The algorithm's class (:func:`training.algorithms.sb3_class`), or ``CapsPPO`` /
    ``CapsSAC`` when ``algo_kwargs`` has a CAPS key (only PPO and SAC have one)."""
    if not any(k in algo_kwargs for k in CAPS_KEYS):
        return sb3_class(algo)
    caps = {"ppo": CapsPPO, "sac": CapsSAC}
    if algo not in caps:
        raise ValueError(f"the CAPS hyperparameters apply to PPO and SAC only, not {algo!r}")
    return caps[algo]
