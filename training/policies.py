"""Every policy the benchmark scores, behind the one SB3 ``predict`` interface.

``predict(obs, state=None, episode_start=None, deterministic=True) -> (action, state)``
with ``obs`` the env's raw observation, shape ``(obs_dim,)`` or ``(n, obs_dim)``, and
``action`` the env's normalised action in [-1, 1]^3 of the same leading shape:

* :class:`ZeroPolicy`: no torque (the satellite drifts; the scale's lower end);
* :class:`RandomPolicy`: uniform actions from a seeded generator (deterministic);
* :class:`AgentPolicy`: a trained SB3 model with its saved ``VecNormalize`` statistics,
  applied to the raw observation before the network, deterministic actions (nothing
  unpickled: :mod:`training.serialization`);
* :class:`CompiledMlpPolicy`: a PPO agent's deterministic actor exported to one compiled
  (numba) kernel, normalisation included (the same actions to float rounding, without
  SB3's and numpy's per-call overhead: what a flight computer or a cost-per-decision
  figure would run);
* :func:`make_backstepping`: the paper's controllers from :mod:`baselines.backstepping`
  (model-based: they decode the true state from the raw observation).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from training.algorithms import OFF_POLICY
from training.serialization import (
    ObsNormalizer,
    load_algo,
    load_obs_normalizer,
    normalize_into,
)

__all__ = [
    "BASELINE_POLICIES",
    "ZeroPolicy",
    "RandomPolicy",
    "AgentPolicy",
    "CompiledMlpPolicy",
    "make_backstepping",
]

BASELINE_POLICIES: tuple[str, ...] = (
    "backstepping-tracking",
    "backstepping-sun",
    "backstepping-smooth",
    "mppi",
)
"""The model-based policies ``seff-gym evaluate`` scores (names of
:data:`baselines.POLICY_REGISTRY`)."""


def _batch(obs: Any) -> tuple[NDArray[np.float32], bool]:
    o = np.asarray(obs, dtype=np.float32)
    if o.ndim == 1:
        return o[None, :], True
    if o.ndim != 2:
        raise ValueError(f"obs must have shape (obs_dim,) or (n, obs_dim), got {o.shape}")
    return o, False


class _ObservationFreePolicy:
    """A policy whose actions do not depend on the observation (only on how many)."""

    def _actions(self, n: int) -> NDArray[np.float32]:
        """``(n, 3)`` normalised actions."""
        raise NotImplementedError

    def predict(
        self,
        obs: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.float32], Any]:
        o, single = _batch(obs)
        a = self._actions(o.shape[0])
        return (a[0] if single else a), state


class ZeroPolicy(_ObservationFreePolicy):
    """Zero torque, always."""

    def _actions(self, n: int) -> NDArray[np.float32]:
        return np.zeros((n, 3), dtype=np.float32)


class RandomPolicy(_ObservationFreePolicy):
    """Uniform random actions in [-1, 1]^3 from ``numpy.random.default_rng(seed)``."""

    def __init__(self, seed: int = 0) -> None:
        self.seed = int(seed)
        self.rng = np.random.default_rng(self.seed)

    def reset(self) -> None:
        """Restart the generator (same actions again)."""
        self.rng = np.random.default_rng(self.seed)

    def _actions(self, n: int) -> NDArray[np.float32]:
        return self.rng.uniform(-1.0, 1.0, size=(n, 3)).astype(np.float32)


class AgentPolicy:
    """A trained SB3 agent with its frozen observation normalisation.

    The zip is read without unpickling anything (:func:`training.serialization.load_algo`),
    the statistics from their ``.npz``.

    Parameters
    ----------
    algo : str
        One of :data:`training.algorithms.ALGOS`.
    model_path : path
        The model zip.
    vecnormalize_path : path, optional
        Its ``vecnormalize.npz`` (``None``: the agent was trained on raw observations).
    spaces : (observation_space, action_space)
        The spaces of the env it acts in (the model's must have the same shapes).
    device : str
        Torch device.

    Raises
    ------
    ValueError
        Missing or corrupt model file or statistics, or spaces that do not match.
    """

    def __init__(
        self,
        algo: str,
        model_path: str | Path,
        vecnormalize_path: str | Path | None = None,
        *,
        spaces: tuple[Any, Any],
        device: str = "cpu",
    ) -> None:
        self.algo = algo
        self.model = load_algo(algo, model_path, spaces=spaces, device=device)
        self.observation_space = self.model.observation_space
        self.vec_normalize: ObsNormalizer | None = (
            None
            if vecnormalize_path is None
            else load_obs_normalizer(vecnormalize_path, self.observation_space.shape)
        )

    def normalize(self, obs: Any) -> NDArray[np.float32]:
        """The observation as the network saw it in training."""
        o = np.asarray(obs, dtype=np.float32)
        if self.vec_normalize is None:
            return o
        return self.vec_normalize.normalize_obs(o)

    def predict(
        self,
        obs: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.float32], Any]:
        o = self.normalize(obs)
        if o.ndim == 1:
            action, state = self.model.predict(
                o, state=state, episode_start=episode_start, deterministic=deterministic
            )
            return np.asarray(action, dtype=np.float32), state
        # Row by row: a batched matmul rounds differently for different batch sizes, and
        # the evaluation must give the same figures whichever episodes run together.
        rows = [self.model.predict(x, deterministic=deterministic)[0] for x in o]
        return np.asarray(rows, dtype=np.float32).reshape(len(o), -1), state


#: Activations of :func:`mlp_actions` (one code per layer: applied after its linear map).
ACT_NONE, ACT_TANH, ACT_RELU = 0, 1, 2


@njit(cache=True, inline="always")
def _dense(x, w, bias, activation, out):
    """``out = act(x @ w + bias)`` for ``w`` (n_in, n_out), row by row of ``w``."""
    n_in, n_out = w.shape
    for j in range(n_out):
        out[j] = bias[j]
    for i in range(n_in):
        xi = x[i]
        for j in range(n_out):
            out[j] += xi * w[i, j]
    if activation == ACT_TANH:
        for j in range(n_out):
            out[j] = np.tanh(out[j])
    elif activation == ACT_RELU:
        for j in range(n_out):
            out[j] = max(out[j], np.float32(0.0))


@njit(cache=True)
def mlp_actions(obs, mean, std, clip_obs, sizes, activation, params, out):
    """The actions ``clip(mlp(z), -1, 1)`` of observations ``obs`` (n, d) into ``out``
    (n, k), ``z`` the normalised observation (SB3's ``VecNormalize`` formula,
    :func:`training.serialization.normalize_into`; ``mean = 0``, ``std = 1`` and ``clip_obs
    = inf`` for raw observations). Layer ``l`` maps ``sizes[l]`` to
    ``sizes[l + 1]`` features: its weights (``sizes[l] x sizes[l + 1]``, row-major) then
    its bias, one after the other in ``params`` (float32), then ``activation[l]``
    (:data:`ACT_TANH`, ...)."""
    width = 0
    for s in sizes:
        width = max(width, s)
    even = np.empty(width, np.float32)  # the input of layers 0, 2, ...
    odd = np.empty(width, np.float32)
    n_layers = sizes.shape[0] - 1
    for r in range(obs.shape[0]):
        normalize_into(obs[r], mean, std, clip_obs, even)
        at = 0
        for layer in range(n_layers):
            n_in, n_out = sizes[layer], sizes[layer + 1]
            w = params[at : at + n_in * n_out].reshape(n_in, n_out)
            bias = params[at + n_in * n_out : at + n_in * n_out + n_out]
            if layer % 2 == 0:
                _dense(even, w, bias, activation[layer], odd)
            else:
                _dense(odd, w, bias, activation[layer], even)
            at += n_in * n_out + n_out
        last = odd if n_layers % 2 == 1 else even
        for j in range(sizes[-1]):
            out[r, j] = min(max(last[j], np.float32(-1.0)), np.float32(1.0))


class CompiledMlpPolicy:
    """The deterministic actor of a PPO, SAC or TQC :class:`AgentPolicy` as one compiled
    kernel (:func:`mlp_actions`): the normalisation, then for PPO the
    ``mlp_extractor.policy_net`` layers and ``action_net`` followed by the clip into [-1, 1]
    that SB3 applies to a Box action, for SAC and TQC the actor's ``latent_pi`` layers and
    ``mu`` followed by the tanh of the squashed Gaussian's mode (SB3's deterministic action
    on a [-1, 1] Box).

    Raises
    ------
    ValueError
        For another algorithm, a SAC/TQC actor with state-dependent exploration, or an
        actor that is not Linear/Tanh/ReLU layers.
    """

    _ACTIVATIONS = {"Tanh": ACT_TANH, "ReLU": ACT_RELU}

    def __init__(self, agent: AgentPolicy) -> None:
        policy = agent.model.policy
        if agent.algo == "ppo":
            modules, squash = [*policy.mlp_extractor.policy_net, policy.action_net], False
        elif agent.algo in OFF_POLICY:
            if policy.actor.use_sde:
                raise ValueError("a SAC/TQC actor with gSDE (use_sde) does not export")
            modules, squash = [*policy.actor.latent_pi, policy.actor.mu], True
        else:
            raise ValueError(f"only PPO, SAC and TQC actors export, got {agent.algo!r}")
        sizes: list[int] = []
        activation: list[int] = []
        params: list[NDArray[np.float32]] = []
        for module in modules:
            kind = type(module).__name__
            if kind == "Linear":
                w = module.weight.detach().cpu().numpy().astype(np.float32)
                if not sizes:
                    sizes.append(w.shape[1])
                sizes.append(w.shape[0])
                activation.append(ACT_NONE)
                params += [w.T.reshape(-1), module.bias.detach().cpu().numpy().astype(np.float32)]
            elif kind in self._ACTIVATIONS and activation and activation[-1] == ACT_NONE:
                activation[-1] = self._ACTIVATIONS[kind]
            else:
                raise ValueError(f"cannot export a {kind} layer here")
        if squash:  # the mode of SB3's squashed Gaussian: tanh(mu)
            activation[-1] = ACT_TANH
        d = sizes[0]
        norm = agent.vec_normalize
        if norm is None or not norm.norm_obs:
            mean, std, clip_obs = np.zeros(d), np.ones(d), np.inf
        else:
            mean, std = np.asarray(norm.mean, np.float64), norm.std
            clip_obs = float(norm.clip_obs)
        self._kernel_args = (
            mean,
            std,
            clip_obs,
            np.array(sizes, np.int64),
            np.array(activation, np.int64),
            np.concatenate(params).astype(np.float32),
        )
        self._n_actions = sizes[-1]
        self.agent = agent

    def predict(
        self,
        obs: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.float32], Any]:
        o, single = _batch(obs)
        width = self._kernel_args[0].shape[0]
        if o.shape[1] != width:  # the kernel reads exactly this many features
            raise ValueError(f"obs must have {width} features, got {o.shape[1]}")
        out = np.empty((o.shape[0], self._n_actions), np.float32)
        mlp_actions(np.ascontiguousarray(o), *self._kernel_args, out)
        return (out[0] if single else out), state


def make_backstepping(name: str, env: Any) -> Any:
    """The baseline controller ``name`` for ``env`` (a ``SeffEnv``, unwrapped or not).

    Raises
    ------
    ValueError
        Unknown baseline name.
    """
    if name not in BASELINE_POLICIES:
        raise ValueError(f"unknown baseline {name!r}; choose from {', '.join(BASELINE_POLICIES)}")
    from baselines import POLICY_REGISTRY

    return POLICY_REGISTRY[name](getattr(env, "unwrapped", env))
