"""Every policy the benchmark scores, behind the one SB3 ``predict`` interface.

``predict(obs, state=None, episode_start=None, deterministic=True) -> (action, state)``
with ``obs`` the env's raw observation, shape ``(obs_dim,)`` or ``(n, obs_dim)``, and
``action`` the env's normalised action in [-1, 1]^3 of the same leading shape:

* :class:`ZeroPolicy`: no torque (the satellite drifts; the scale's lower end);
* :class:`RandomPolicy`: uniform actions from a seeded generator (deterministic);
* :class:`AgentPolicy`: a trained SB3 model with its saved ``VecNormalize`` statistics,
  applied to the raw observation before the network, deterministic actions (nothing
  unpickled: :mod:`training.serialization`);
* :class:`NumpyMlpPolicy`: a PPO agent's deterministic actor exported to numpy (the same
  actions to float rounding, without SB3's per-call overhead: what a flight computer or a
  cost-per-decision figure would run);
* :func:`make_backstepping`: the paper's controllers from :mod:`baselines.backstepping`
  (model-based: they decode the true state from the raw observation).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from training.serialization import ObsNormalizer, load_algo, load_obs_normalizer

__all__ = [
    "BASELINE_POLICIES",
    "ZeroPolicy",
    "RandomPolicy",
    "AgentPolicy",
    "NumpyMlpPolicy",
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


class NumpyMlpPolicy:
    """The deterministic actor of a PPO :class:`AgentPolicy` in numpy: normalisation, the
    ``mlp_extractor.policy_net`` layers, ``action_net``, then the clip into [-1, 1] that
    SB3 applies to a Box action.

    Raises
    ------
    ValueError
        For an agent that is not PPO or whose actor is not Linear/Tanh/ReLU layers.
    """

    _ACTIVATIONS = {"Tanh": np.tanh, "ReLU": lambda x: np.maximum(x, 0.0)}

    def __init__(self, agent: AgentPolicy) -> None:
        if agent.algo != "ppo":
            raise ValueError(f"only PPO actors export, got {agent.algo!r}")
        policy = agent.model.policy
        layers: list[tuple[str, Any]] = []
        for module in [*policy.mlp_extractor.policy_net, policy.action_net]:
            kind = type(module).__name__
            if kind == "Linear":
                w = module.weight.detach().cpu().numpy().astype(np.float32)
                b = module.bias.detach().cpu().numpy().astype(np.float32)
                layers.append(("linear", (w.T.copy(), b)))
            elif kind in self._ACTIVATIONS:
                layers.append(("activation", self._ACTIVATIONS[kind]))
            else:
                raise ValueError(f"cannot export a {kind} layer")
        self.layers = layers
        self.agent = agent

    def predict(
        self,
        obs: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.float32], Any]:
        x = self.agent.normalize(obs)
        for kind, layer in self.layers:
            x = x @ layer[0] + layer[1] if kind == "linear" else layer(x)
        return np.clip(x, -1.0, 1.0).astype(np.float32), state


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
