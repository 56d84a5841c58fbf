"""The native env shell: one single and one vector Gymnasium env over a family's model.

A family (:mod:`seff_gym.envs.attitude`, :mod:`seff_gym.envs.formation`) supplies a model
(:class:`EnvModel`): packed parameters, episode drawing, compiled steps and the decoding of
outputs into ``info``, with no Gymnasium in it. :class:`ModelEnv` and
:class:`ModelVectorEnv` hold what every id shares, written once:

* keyword overrides of the config (:func:`make_config`; an unknown keyword is a
  ``TypeError`` in Python's wording, ``"SeffEnv got an unexpected keyword argument
  'frameskip'"``, which wrappers such as TorchRL's ``GymEnv`` rely on);
* reset options checked against the model's table of accepted keys (:func:`check_options`);
* seeds (:func:`seed_list`: an int ``s`` seeds sub-env ``i`` with ``s + i``; a list; None;
  a bool is refused), reset masks (:func:`check_reset_mask`), the ``max_episode_steps`` cap;
* action checks (shape; NaN or inf raises ``ValueError``; out-of-range components are
  clipped and counted by the model in ``info['saturated']``);
* the vector env's ``'_key'`` info masks and Gymnasium's three autoreset modes
  (``NEXT_STEP``, ``SAME_STEP``, ``DISABLED``; :class:`ModelVectorEnv`).

Sub-env ``i`` of a vector env draws from its own generator exactly what a single env seeded
alike draws, so every mode is bit-identical to ``SyncVectorEnv`` over the single env.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import Any, ClassVar, Protocol

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

__all__ = [
    "AUTORESET_MODES",
    "EnvModel",
    "ModelEnv",
    "ModelVectorEnv",
    "OptionCheck",
    "check_autoreset_mode",
    "check_max_episode_steps",
    "check_options",
    "check_reset_mask",
    "levels_to_actions",
    "make_config",
    "seed_list",
]

AUTORESET_MODES: tuple[AutoresetMode, ...] = (
    AutoresetMode.NEXT_STEP,
    AutoresetMode.SAME_STEP,
    AutoresetMode.DISABLED,
)
"""The autoreset modes of :class:`ModelVectorEnv` (all of Gymnasium 1.x's)."""

OptionCheck = Callable[[str, Any], Any]
"""A reset option's validator: ``check(name, value)`` returns the value to use, or raises
``ValueError`` naming ``name`` (e.g. ``"options['reference']"``)."""


class EnvModel(Protocol):
    """What the shells need of a family's model (no Gymnasium in it).

    A model is built once per configuration (:meth:`from_config`) and shared by the
    environments' buffers: an *episode* (one environment, :meth:`new_episode`) or *rows*
    (``n`` sub-environments, :meth:`new_rows`). Actions reach it as real arrays of
    ``action_dim`` (one env) or finite float64 ``(n, action_dim)`` (rows); the model
    clips them to [-1, 1] and counts the clipped components in ``info['saturated']``.
    ``info`` holds numpy scalars (one env) or arrays with a leading ``n`` (rows) of the
    same keys and dtypes, at reset and at every step. A model with an ``action_levels``
    attribute ``L`` (not None) has discrete actions: the shells give it a
    ``MultiDiscrete([L] * action_dim)`` space and turn each level ``i`` into the action
    ``2 i / (L - 1) - 1`` (:func:`levels_to_actions`) before the model sees it.
    """

    config: Any
    obs_low: NDArray[Any]
    obs_high: NDArray[Any]
    action_dim: int
    reset_options: Mapping[str, OptionCheck]
    info_doc: Mapping[str, str]
    """Unit and meaning of every ``info`` key the model can emit (``"[m^2] ..."``)."""

    def observation_labels(self) -> list[str]:
        """The feature of each observation entry, in order."""

    @classmethod
    def from_config(cls, config: Any) -> EnvModel:
        """The model of ``config``."""

    def cap_episode_steps(self, steps: int) -> None:
        """Truncate episodes after at most ``steps`` steps."""

    # one environment
    def new_episode(self) -> Any:
        """One environment's buffers, holding a valid start drawn without randomness."""

    def start_episode(
        self, episode: Any, rng: np.random.Generator, options: dict[str, Any]
    ) -> None:
        """Draw a new episode from ``rng`` (checked ``options``) and observe its start."""

    def step_episode(self, episode: Any, action: NDArray[Any]) -> bool:
        """One step; ``action`` is ``(action_dim,)`` of a real dtype (float32 from most
        agents); False (nothing changed) when it is not finite."""

    def episode_observation(self, episode: Any) -> NDArray[np.float32]:
        """A fresh copy of the observation."""

    def episode_outcome(self, episode: Any) -> tuple[float, bool, bool]:
        """``(reward, terminated, truncated)`` of the last step."""

    def episode_info(self, episode: Any) -> dict[str, Any]:
        """``info`` of the last step or start."""

    # n sub-environments
    def new_rows(self, n: int) -> Any:
        """Buffers of ``n`` sub-environments (``ValueError`` if the config has no batch)."""

    def draw_row(
        self, rows: Any, i: int, rng: np.random.Generator, options: dict[str, Any]
    ) -> None:
        """Draw row ``i``'s new episode from ``rng`` (the single env's draws, in order)."""

    def run_rows(
        self,
        rows: Any,
        actions: NDArray[np.float64],
        reset_mask: NDArray[np.bool_],
        step_others: bool,
    ) -> None:
        """Observe the rows of ``reset_mask`` as episode starts (reward 0, no flags) and,
        with ``step_others``, step the other rows."""

    def rows_observation(self, rows: Any) -> NDArray[np.float32]:
        """A fresh ``(n, obs_dim)`` float32 array of the observations."""

    def rows_outcome(
        self, rows: Any
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]:
        """Fresh ``(rewards, terminated, truncated)`` arrays of the last run."""

    def rows_info(self, rows: Any) -> dict[str, Any]:
        """``info`` of every row: fresh arrays with a leading ``n``."""


# ---------------------------------------------------------------------- checks
def make_config(config_class: type, config: Any, overrides: dict[str, Any], owner: str) -> Any:
    """``config`` (default ``config_class()``) with keyword ``overrides`` of its fields.

    An unknown keyword raises ``TypeError`` in Python's wording (``"<owner> got an
    unexpected keyword argument 'frameskip'"``); a bad value raises ``ValueError`` naming
    the field (the config's own validation).
    """
    config = config_class() if config is None else config
    if not isinstance(config, config_class):
        raise ValueError(f"config must be a {config_class.__name__} or None, got {config!r}")
    if overrides:
        names = config_class.field_names()
        unknown = [key for key in overrides if key not in names]
        if unknown:
            raise TypeError(
                f"{owner} got an unexpected keyword argument {unknown[0]!r} "
                f"({config_class.__name__} fields: {', '.join(names)})"
            )
        config = dataclasses.replace(config, **overrides)
    return config


def check_options(table: Mapping[str, OptionCheck], options: Any) -> dict[str, Any]:
    """Reset ``options`` checked against ``table`` (accepted key -> validator).

    Returns a new dict of the given keys' checked values; ``ValueError`` for a non-dict,
    an unknown key (listing the accepted ones) or a bad value (naming the option).
    """
    if options is None:
        return {}
    if not isinstance(options, dict):
        raise ValueError(f"options must be a dict or None, got {options!r}")
    unknown = sorted(set(options) - set(table), key=str)
    if unknown:
        raise ValueError(f"unknown reset option(s) {unknown}; accepted: {list(table)}")
    return {
        key: check(f"options[{key!r}]", options[key])
        for key, check in table.items()
        if key in options
    }


def _is_seed(seed: Any) -> bool:
    return isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) and seed >= 0


def seed_list(seed: Any, n: int) -> list[int | None]:
    """One seed per sub-env: ``seed + i`` for an int, the list as given, or None each
    (``ValueError`` for a bool, a negative seed or a list of another length)."""
    if seed is None:
        return [None] * n
    if _is_seed(seed):
        return [int(seed) + i for i in range(n)]
    if isinstance(seed, (list, tuple, np.ndarray)) and len(seed) == n:
        if all(s is None or _is_seed(s) for s in seed):
            return [None if s is None else int(s) for s in seed]
    raise ValueError(
        f"seed must be None, a non-negative int or a list of {n} such ints or None, got {seed!r}"
    )


def check_reset_mask(mask: Any, n: int) -> NDArray[np.bool_]:
    """``options['reset_mask']`` as a bool array of shape ``(n,)`` (None: all rows)."""
    if mask is None:
        return np.ones(n, bool)
    out = np.asarray(mask)
    if out.shape != (n,) or out.dtype != np.bool_:
        raise ValueError(
            f"options['reset_mask'] must be a bool array of shape ({n},), got {mask!r}"
        )
    return out.copy()


def check_max_episode_steps(steps: Any) -> int | None:
    """``max_episode_steps`` as an int >= 1, or None."""
    if steps is None:
        return None
    ok = isinstance(steps, (int, np.integer, float)) and not isinstance(steps, bool)
    if not ok or not np.isfinite(steps) or steps != int(steps) or steps < 1:
        raise ValueError(f"max_episode_steps must be an integer >= 1 or None, got {steps!r}")
    return int(steps)


def check_autoreset_mode(mode: Any) -> AutoresetMode:
    """``mode`` (an :class:`AutoresetMode` or its value, e.g. ``'SameStep'``) as the enum."""
    try:
        return AutoresetMode(mode)
    except ValueError:
        raise ValueError(
            f"autoreset_mode must be one of {[m.value for m in AUTORESET_MODES]}, got {mode!r}"
        ) from None


def _spaces(model: EnvModel) -> tuple[spaces.Box, spaces.Space]:
    """One env's observation and action spaces (float32, actions in [-1, 1], or levels
    ``0 .. L - 1`` for a model with ``action_levels``)."""
    obs = spaces.Box(
        np.asarray(model.obs_low).astype(np.float32),
        np.asarray(model.obs_high).astype(np.float32),
        dtype=np.float32,
    )
    levels = getattr(model, "action_levels", None)
    if levels is not None:
        return obs, spaces.MultiDiscrete(np.full(model.action_dim, levels, np.int64))
    return obs, spaces.Box(-1.0, 1.0, shape=(model.action_dim,), dtype=np.float32)


def levels_to_actions(levels: NDArray[Any], n_levels: int, name: str) -> NDArray[np.float64]:
    """Discrete actions (whole numbers in ``[0, n_levels - 1]``) as the evenly spaced
    actions ``2 i / (n_levels - 1) - 1`` in [-1, 1]; ValueError naming ``name`` for any
    other value (a level is not clipped: it is a choice, not a magnitude)."""
    a = np.asarray(levels, dtype=np.float64)
    bad = ~np.isfinite(a) | (a != np.round(a)) | (a < 0) | (a > n_levels - 1)
    if bad.any():
        raise ValueError(
            f"{name} must be whole numbers in [0, {n_levels - 1}] (action_levels={n_levels}), "
            f"got {levels!r}"
        )
    return 2.0 * a / (n_levels - 1) - 1.0


# ---------------------------------------------------------------------- single env
class ModelEnv(gym.Env[NDArray[np.float32], NDArray[np.float32]]):
    """One environment over a model (a family subclasses it and sets the class attributes).

    Parameters
    ----------
    config : optional
        The family's config (default ``config_class()``).
    render_mode : str, optional
        One of ``metadata['render_modes']``.
    max_episode_steps : int, optional
        Extra truncation cap (the episode also ends at the config's own length).
    **overrides
        Fields of the config to replace; an unknown name raises ``TypeError``.

    Attributes
    ----------
    model : EnvModel
        The model, built once.
    episode : object
        The model's buffers of this environment (:meth:`EnvModel.new_episode`).
    """

    config_class: ClassVar[type]
    model_class: ClassVar[type]
    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        config: Any = None,
        render_mode: str | None = None,
        *,
        max_episode_steps: int | None = None,
        **overrides: Any,
    ) -> None:
        self.config = make_config(self.config_class, config, overrides, type(self).__name__)
        modes = self.metadata["render_modes"]
        if render_mode is not None and render_mode not in modes:
            raise ValueError(f"render_mode must be None or one of {modes}, got {render_mode!r}")
        self.render_mode = render_mode
        self.model: Any = self.model_class.from_config(self.config)
        steps = check_max_episode_steps(max_episode_steps)
        if steps is not None:
            self.model.cap_episode_steps(steps)
        self.observation_space, self.action_space = _spaces(self.model)
        self.episode: Any = self.model.new_episode()

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Start an episode (``options``: the model's reset options, for this episode)."""
        if isinstance(seed, bool):
            raise ValueError(f"seed must be None or a non-negative int, got {seed!r}")
        super().reset(seed=seed)
        opts = check_options(self.model.reset_options, options)
        self.model.start_episode(self.episode, self.np_random, opts)
        if self.render_mode == "human":
            self.render()
        return self.model.episode_observation(self.episode), self.model.episode_info(self.episode)

    def step(
        self, action: NDArray[np.float32]
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """One step; components outside [-1, 1] are clipped (and counted), NaN or inf
        raises ``ValueError``."""
        d = self.model.action_dim
        a = _real_array("action", action, f"{d} real number(s)")
        if a.shape != (d,):
            if a.size != d:
                raise ValueError(f"action must have shape ({d},), got {a.shape}")
            a = a.reshape(d)
        levels = getattr(self.model, "action_levels", None)
        if levels is not None:
            a = levels_to_actions(a, levels, "action")
        model, episode = self.model, self.episode
        if not model.step_episode(episode, a):
            raise ValueError(f"action must be finite, got {action!r}")
        reward, terminated, truncated = model.episode_outcome(episode)
        obs = model.episode_observation(episode)
        info = model.episode_info(episode)
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, truncated, info


def _real_array(name: str, value: Any, expected: str) -> NDArray:
    """``value`` as a numpy array of real numbers (bool, int or float), or ValueError
    naming ``name``: strings, dicts, object arrays and complex numbers are refused (numpy
    would raise its own error or drop the imaginary part)."""
    try:
        a = value if type(value) is np.ndarray else np.asarray(value)
    except (TypeError, ValueError):
        a = None
    if a is None or a.dtype.kind not in "fiub":
        raise ValueError(f"{name} must be {expected}, got {value!r}")
    return a


# ---------------------------------------------------------------------- vector env
class ModelVectorEnv(VectorEnv):
    """``num_envs`` environments over one model, stepped together by its batched kernel.

    Sub-env ``i`` behaves exactly like the family's single env with the same config
    seeded ``seed + i``. Observations ``(num_envs, obs_dim)`` float32, rewards float64,
    terminations and truncations bool; ``info`` holds the single env's keys as arrays with
    a leading ``num_envs``, each with its ``'_key'`` mask.

    Autoreset follows Gymnasium 1.x (``autoreset_mode``, also in ``metadata``), each mode
    bit-identical to ``SyncVectorEnv`` over the single env:

    * ``NEXT_STEP`` (default): after a step in which sub-env ``i`` ended, the next
      ``step`` ignores its action, starts its new episode and returns that episode's first
      observation with reward 0, ``terminated = truncated = False`` and the reset's info.
    * ``SAME_STEP``: an ending sub-env is reset within the same ``step``; the returned
      observation and info are the new episode's, the last observation and info of the
      old one are in ``info['final_obs']`` (object array) and ``info['final_info']``.
    * ``DISABLED``: nothing is reset automatically; call
      ``reset(options={'reset_mask': mask})``. Stepping an ended sub-env raises.

    Parameters
    ----------
    num_envs : int
        Number of sub-environments.
    config : optional
        The family's config, shared by all sub-environments.
    max_episode_steps : int, optional
        Extra truncation cap (``gym.make_vec`` passes the id's, if any).
    autoreset_mode : AutoresetMode or str, optional
        ``'NextStep'`` (default), ``'SameStep'`` or ``'Disabled'``:
        ``gym.make_vec(id, n, vectorization_mode="vector_entry_point",
        autoreset_mode=...)``. (Gymnasium itself refuses ``vector_kwargs`` for a vector
        entry point.)
    render_mode : None
        The batched env does not render (use the single env).
    **overrides
        Fields of the config to replace; an unknown name raises ``TypeError``.
    """

    config_class: ClassVar[type]
    model_class: ClassVar[type]
    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int = 1,
        config: Any = None,
        *,
        max_episode_steps: int | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
        **overrides: Any,
    ) -> None:
        name = type(self).__name__
        if (
            isinstance(num_envs, bool)
            or not isinstance(num_envs, (int, np.integer))
            or num_envs < 1
        ):
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        if render_mode is not None:
            raise ValueError(f"{name} does not render; use the single env with a render_mode")
        self.autoreset_mode = check_autoreset_mode(autoreset_mode)
        self.metadata = {**self.metadata, "autoreset_mode": self.autoreset_mode}
        self.config = make_config(self.config_class, config, overrides, name)
        self.num_envs = n = int(num_envs)
        self.render_mode = None
        self.model: Any = self.model_class.from_config(self.config)
        steps = check_max_episode_steps(max_episode_steps)
        if steps is not None:
            self.model.cap_episode_steps(steps)
        self.single_observation_space, self.single_action_space = _spaces(self.model)
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)
        self.rows: Any = self.model.new_rows(n)
        self._actions = np.zeros((n, self.model.action_dim))
        self._ended = np.zeros(n, bool)
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._all = np.ones(n, bool)
        self._all.flags.writeable = False

    def _draw(self, i: int, options: dict[str, Any]) -> None:
        """Draw sub-env ``i``'s next episode from its generator (unseeded: a fresh one)."""
        if self._rngs[i] is None:
            self._rngs[i], _ = seeding.np_random()
        self.model.draw_row(self.rows, i, self._rngs[i], options)

    def _info(self, mask: NDArray[np.bool_] | None = None) -> dict[str, Any]:
        """The rows' info, each key with its ``'_key'`` mask (default: all rows); rows
        outside ``mask`` hold zeros, as in ``SyncVectorEnv``."""
        info = self.model.rows_info(self.rows)
        for key in list(info):
            if mask is None:
                info["_" + key] = self._all
            else:
                info[key][~mask] = 0
                info["_" + key] = mask.copy()
        return info

    def reset(
        self,
        *,
        seed: int | list[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Reset the sub-environments (all, or those of ``options['reset_mask']``).

        ``seed``: None, an int (sub-env ``i`` gets ``seed + i``) or one seed (or None)
        per sub-env; ``options``: the single env's reset options, applied to every reset
        sub-env for this episode only, plus Gymnasium's ``'reset_mask'``.
        """
        if options is not None and not isinstance(options, dict):
            raise ValueError(f"options must be a dict or None, got {options!r}")
        options = dict(options) if options else {}
        n = self.num_envs
        mask = check_reset_mask(options.pop("reset_mask", None), n)
        opts = check_options(self.model.reset_options, options)
        seeds = seed_list(seed, n)
        for i in np.flatnonzero(mask):
            if seeds[i] is not None:
                self._rngs[i], _ = seeding.np_random(seeds[i])
            self._draw(int(i), opts)
        self.model.run_rows(self.rows, self._actions, mask, False)
        self._ended[mask] = False
        return self.model.rows_observation(self.rows), self._info()

    def _check_actions(self, actions: Any) -> NDArray[np.float64]:
        n, d = self.num_envs, self.model.action_dim
        a = _real_array("actions", actions, f"a ({n}, {d}) array of real numbers")
        a = a.astype(np.float64, copy=False)
        if a.shape != (n, d):
            if d != 1 or a.shape != (n,):
                raise ValueError(f"actions must have shape ({n}, {d}), got {a.shape}")
            a = a.reshape(n, 1)
        if not np.isfinite(a).all():
            bad = np.flatnonzero(~np.isfinite(a).all(axis=1)).tolist()
            raise ValueError(f"actions must be finite (rows {bad} are not)")
        levels = getattr(self.model, "action_levels", None)
        if levels is not None:
            a = levels_to_actions(a, levels, "actions")
        return a

    def step(
        self, actions: NDArray[np.float32]
    ) -> tuple[
        NDArray[np.float32], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_], dict
    ]:
        """Step every sub-environment (autoreset as ``autoreset_mode``, see the class)."""
        a = self._check_actions(actions)
        mode = self.autoreset_mode
        if mode == AutoresetMode.DISABLED and self._ended.any():
            raise ValueError(
                f"sub-envs {np.flatnonzero(self._ended).tolist()} have ended; with "
                "autoreset_mode DISABLED reset them with reset(options={'reset_mask': mask})"
            )
        self._actions[:] = a
        if mode == AutoresetMode.NEXT_STEP:
            reset = self._ended.copy()
        else:
            reset = np.zeros(self.num_envs, bool)
        for i in np.flatnonzero(reset):
            self._draw(int(i), {})
        self.model.run_rows(self.rows, self._actions, reset, True)
        rewards, terminated, truncated = self.model.rows_outcome(self.rows)
        ended = terminated | truncated
        if mode == AutoresetMode.SAME_STEP and ended.any():
            return self._same_step_reset(ended, rewards, terminated, truncated)
        self._ended = ended
        return self.model.rows_observation(self.rows), rewards, terminated, truncated, self._info()

    def _same_step_reset(
        self,
        ended: NDArray[np.bool_],
        rewards: NDArray[np.float64],
        terminated: NDArray[np.bool_],
        truncated: NDArray[np.bool_],
    ) -> tuple[
        NDArray[np.float32], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_], dict
    ]:
        """SAME_STEP: keep the ended rows' last observation and info, then reset them."""
        last = self.model.rows_observation(self.rows)
        final_obs = np.full(self.num_envs, None, dtype=object)
        for i in np.flatnonzero(ended):
            final_obs[i] = last[i].copy()
        final_info = self._info(ended)
        for i in np.flatnonzero(ended):
            self._draw(int(i), {})
        self.model.run_rows(self.rows, self._actions, ended, False)
        self._ended = np.zeros(self.num_envs, bool)
        info = self._info()
        info["final_obs"], info["_final_obs"] = final_obs, ended.copy()
        info["final_info"], info["_final_info"] = final_info, ended.copy()
        return self.model.rows_observation(self.rows), rewards, terminated, truncated, info

    def close_extras(self, **kwargs: Any) -> None:
        """Nothing to release."""
