"""Native batched vector environment: all sub-environments step in one parallel kernel.

:class:`SeffVectorEnv` is the ``vector_entry_point`` of both ids
(``gym.make_vec(id, num_envs, vectorization_mode="vector_entry_point")``). Sub-environment
``i`` behaves exactly like a :class:`~seff_gym.envs.seff_env.SeffEnv` with the same
config, seeded with ``seed + i`` (its own generator, the same draws in the same order), so
references and initial states differ between sub-environments under ``'random'``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numba
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from ..area import packed
from ..references import Reference
from . import kernel as K
from .config import EnvConfig, achievable_area_range
from .episode import check_reset_options, draw_reference, sample_initial_state
from .seff_env import make_config

__all__ = ["SeffVectorEnv"]

_PARALLEL_MIN_ENVS = 32
"""Below this many sub-environments the batch runs on the calling thread."""

_FLOAT_KEYS = {
    "S_eff": K.O_SEFF,
    "S_d": K.O_SD,
    "e_e": K.O_EE,
    "e_s": K.O_ES,
    "sun_projection": K.O_SUNPROJ,
    "t": K.O_T,
}


class SeffVectorEnv(VectorEnv):
    """``num_envs`` S_eff environments stepped together by one ``numba.prange`` kernel.

    Observations ``(num_envs, obs_dim)`` float32, rewards ``(num_envs,)`` float64,
    terminations/truncations bool, as :class:`~seff_gym.envs.seff_env.SeffEnv`. ``info`` is
    a dict of arrays with the single env's keys (``torque`` is ``(num_envs, 3)``), each
    with the usual ``'_key'`` mask (all True: every sub-env reports every key).

    Autoreset follows Gymnasium 1.x's default ``AutoresetMode.NEXT_STEP``: after a step
    in which sub-env ``i`` terminated or truncated, the next ``step`` ignores its action,
    starts its new episode and returns the new episode's first observation with reward 0,
    ``terminated = truncated = False`` and the reset's info.

    Parameters
    ----------
    num_envs : int
        Number of sub-environments.
    config : EnvConfig, optional
        Configuration shared by all sub-environments.
    max_episode_steps : int, optional
        Extra truncation cap (``gym.make_vec`` passes the id's 400); the episode also ends
        at ``config.episode_seconds``.
    render_mode : None
        Rendering is not supported by the batched env (use ``SeffEnv``).
    **overrides
        :class:`EnvConfig` fields to replace.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int = 1,
        config: EnvConfig | None = None,
        *,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
        **overrides: Any,
    ) -> None:
        if isinstance(num_envs, bool) or int(num_envs) != num_envs or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        if render_mode is not None:
            raise ValueError("SeffVectorEnv does not render; use SeffEnv with a render_mode")
        self.config = make_config(config, overrides)
        cfg = self.config
        self.num_envs = int(num_envs)
        self.render_mode = None
        self.satellite = cfg.build_satellite()
        self.area_range = achievable_area_range(self.satellite)
        fgeo, igeo, tol, fwork, iwork = packed(self.satellite)
        self._fgeo, self._igeo = fgeo, igeo
        self._n_fwork, self._n_iwork = fwork.shape[0], iwork.shape[0]
        self._par = K.pack_parameters(cfg, self.satellite.require_inertia(), tol, *self.area_range)
        if max_episode_steps is not None:
            if int(max_episode_steps) != max_episode_steps or max_episode_steps < 1:
                raise ValueError(f"max_episode_steps must be >= 1, got {max_episode_steps!r}")
            self._par[K.P_MAXSTEPS] = min(self._par[K.P_MAXSTEPS], int(max_episode_steps))

        low, high = K.observation_bounds(cfg, *self.area_range)
        self.single_observation_space = spaces.Box(
            low.astype(np.float32), high.astype(np.float32), dtype=np.float32
        )
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

        n = self.num_envs
        self._states = np.zeros((n, K.STATE_SIZE))
        k, m = cfg.reference_components, cfg.reference_steps
        self._refs = np.zeros((n, max(3 + 3 * k, 4 + 2 * m, 6)))
        self._obs = np.zeros((n, cfg.obs_dim), np.float32)
        self._out = np.zeros((n, K.OUT_SIZE))
        self._actions = np.zeros((n, 3))
        self._autoreset = np.zeros(n, bool)
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._seeds: list[int | None] = [None] * n
        self._references: list[Reference | None] = [None] * n
        self._builders: list[Callable[[], Reference] | None] = [None] * n
        self._episode_options: dict[str, Any] = {}
        self._mask = np.ones(n, bool)
        self._mask.flags.writeable = False

    # ------------------------------------------------------------------ helpers
    @property
    def references(self) -> list[Reference | None]:
        """The current reference of every sub-environment (None before the first reset)."""
        for i, build in enumerate(self._builders):
            if self._references[i] is None and build is not None:
                self._references[i] = build()
        return list(self._references)

    def _rng(self, i: int) -> np.random.Generator:
        if self._rngs[i] is None:
            self._rngs[i], self._seeds[i] = seeding.np_random()
        return self._rngs[i]  # type: ignore[return-value]

    def _begin(self, i: int, opts: dict[str, Any]) -> None:
        """Draw sub-env ``i``'s next episode (as ``SeffEnv.reset`` does) into its rows."""
        rng = self._rng(i)
        packed_ref, build = draw_reference(rng, self.config, self.area_range, opts.get("reference"))
        q0, w0 = sample_initial_state(rng, self.config, opts.get("initial_state"))
        if packed_ref.size > self._refs.shape[1]:
            grown = np.zeros((self.num_envs, packed_ref.size))
            grown[:, : self._refs.shape[1]] = self._refs
            self._refs = grown
        self._refs[i, : packed_ref.size] = packed_ref
        self._builders[i] = build
        self._references[i] = None
        s = self._states[i]
        s[K.S_Q : K.S_Q + 4] = q0
        s[K.S_W : K.S_W + 3] = w0
        s[K.S_T] = 0.0
        s[K.S_K] = 0.0

    def _run(self, reset_mask: NDArray[np.bool_], step_others: bool) -> None:
        n = self.num_envs
        if n < _PARALLEL_MIN_ENVS:
            kernel, n_chunks = K.step_batch_serial, 1
        else:
            kernel, n_chunks = K.step_batch, min(n, 4 * numba.get_num_threads())
        kernel(self._states, self._actions, reset_mask, step_others, self._par, self._refs,
               self._fgeo, self._igeo, self._n_fwork, self._n_iwork, self._obs, self._out,
               n_chunks)  # fmt: skip

    def _info(self) -> dict[str, Any]:
        o = self._out
        info: dict[str, Any] = {key: o[:, j].copy() for key, j in _FLOAT_KEYS.items()}
        info["torque"] = o[:, K.O_TAU : K.O_TAU + 3].copy()
        info["mode"] = o[:, K.O_MODE].astype(np.int64)
        info["saturated"] = o[:, K.O_SAT].astype(np.int64)
        info["tumbled"] = o[:, K.O_TUMBLED] > 0.0
        for key in list(info):
            info["_" + key] = self._mask
        return info

    # ------------------------------------------------------------------ gymnasium API
    def reset(
        self,
        *,
        seed: int | list[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Reset all sub-environments (seeded ``seed + i`` for an int ``seed``).

        ``options`` as :meth:`SeffEnv.reset` (applied to every sub-env, for this episode
        only), plus Gymnasium's ``'reset_mask'`` (bool array: reset only those sub-envs).
        """
        options = dict(options) if options else {}
        reset_mask = options.pop("reset_mask", None)
        opts = check_reset_options(options)
        n = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"seed must be an int or a list of {n} seeds, got {seed!r}")
        if reset_mask is None:
            mask = np.ones(n, bool)
        else:
            mask = np.asarray(reset_mask)
            if mask.shape != (n,) or mask.dtype != np.bool_:
                raise ValueError(f"options['reset_mask'] must be a bool array of shape ({n},)")
        for i in np.flatnonzero(mask):
            if seeds[i] is not None:
                self._rngs[i], self._seeds[i] = seeding.np_random(seeds[i])
            self._begin(int(i), opts)
        self._run(mask, False)
        self._autoreset[mask] = False
        return self._obs.copy(), self._info()

    def step(
        self, actions: NDArray[np.float32]
    ) -> tuple[
        NDArray[np.float32], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_], dict
    ]:
        """Step every sub-environment (NEXT_STEP autoreset, see the class docstring)."""
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (self.num_envs, 3):
            raise ValueError(f"actions must have shape ({self.num_envs}, 3), got {a.shape}")
        if not np.isfinite(a).all():
            bad = np.flatnonzero(~np.isfinite(a).all(axis=1))
            raise ValueError(f"actions must be finite (rows {bad.tolist()} are not)")
        self._actions[:] = a
        reset = self._autoreset.copy()
        for i in np.flatnonzero(reset):
            self._begin(int(i), {})
        self._run(reset, True)
        o = self._out
        terminated = o[:, K.O_TUMBLED] > 0.0
        truncated = o[:, K.O_TRUNC] > 0.0
        self._autoreset = terminated | truncated
        return (
            self._obs.copy(),
            o[:, K.O_REWARD].copy(),
            terminated,
            truncated,
            self._info(),
        )

    def close_extras(self, **kwargs: Any) -> None:
        """Nothing to release."""
