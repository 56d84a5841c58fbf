"""Native batched vector environment: all sub-environments step in one parallel kernel.

:class:`SeffVectorEnv` is the ``vector_entry_point`` of both ids
(``gym.make_vec(id, num_envs, vectorization_mode="vector_entry_point")``). Sub-environment
``i`` behaves exactly like a :class:`~seff_gym.envs.attitude.env.SeffEnv` with the same
config, seeded with ``seed + i`` (its own generator, the same draws in the same order), so
references and initial states differ between sub-environments under ``'random'``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from seff_gym.envs.attitude.config import EnvConfig
from seff_gym.envs.attitude.env import make_config
from seff_gym.envs.attitude.episode import check_reset_options
from seff_gym.envs.attitude.layout import OUTPUTS
from seff_gym.envs.attitude.model import Model
from seff_gym.envs.attitude.references import Reference

__all__ = ["SeffVectorEnv"]

_AUTORESET_MODES = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP, AutoresetMode.DISABLED)


class SeffVectorEnv(VectorEnv):
    """``num_envs`` S_eff environments stepped together by one compiled kernel.

    Observations ``(num_envs, obs_dim)`` float32, rewards ``(num_envs,)`` float64,
    terminations/truncations bool, as :class:`~seff_gym.envs.attitude.env.SeffEnv`. ``info`` is
    a dict of arrays with the single env's keys (``torque`` is ``(num_envs, 3)``), each
    with the usual ``'_key'`` mask (all True: every sub-env reports every key).

    Autoreset follows the three modes of Gymnasium 1.x (``autoreset_mode``, also in
    ``metadata``), each bit-identical to ``SyncVectorEnv`` over ``SeffEnv``:

    * ``NEXT_STEP`` (default): after a step in which sub-env ``i`` ended, the next
      ``step`` ignores its action, starts its new episode and returns the new episode's
      first observation with reward 0, ``terminated = truncated = False`` and the reset's
      info.
    * ``SAME_STEP``: an ending sub-env is reset within the same ``step``; the returned
      observation and info are the new episode's, the last observation and info of the
      old one are in ``info['final_obs']`` (object array) and ``info['final_info']``.
    * ``DISABLED``: nothing is reset automatically; call
      ``reset(options={'reset_mask': mask})``. Stepping an ended sub-env raises.

    Parameters
    ----------
    num_envs : int
        Number of sub-environments.
    config : EnvConfig, optional
        Configuration shared by all sub-environments.
    max_episode_steps : int, optional
        Extra truncation cap; the episode also ends at ``config.episode_seconds``.
    autoreset_mode : AutoresetMode or str, optional
        ``'NextStep'`` (default), ``'SameStep'`` or ``'Disabled'``; ``gym.make_vec``
        passes it through ``vector_kwargs={'autoreset_mode': ...}``.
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
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
        **overrides: Any,
    ) -> None:
        if (
            isinstance(num_envs, bool)
            or not isinstance(num_envs, (int, np.integer))
            or num_envs < 1
        ):
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        if render_mode is not None:
            raise ValueError("SeffVectorEnv does not render; use SeffEnv with a render_mode")
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise ValueError(
                f"autoreset_mode must be one of {[m.value for m in _AUTORESET_MODES]}, "
                f"got {autoreset_mode!r}"
            ) from None
        self.autoreset_mode = mode
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        self.config = make_config(config, overrides, owner="SeffVectorEnv")
        cfg = self.config
        self.num_envs = int(num_envs)
        self.render_mode = None
        self.model = Model.from_config(cfg)
        self.satellite = self.model.satellite
        self.area_range = self.model.area_range
        if max_episode_steps is not None:
            if (
                isinstance(max_episode_steps, bool)
                or int(max_episode_steps) != max_episode_steps
                or max_episode_steps < 1
            ):
                raise ValueError(f"max_episode_steps must be >= 1, got {max_episode_steps!r}")
            self.model.cap_episode_steps(int(max_episode_steps))

        self.single_observation_space = spaces.Box(
            self.model.obs_low.astype(np.float32),
            self.model.obs_high.astype(np.float32),
            dtype=np.float32,
        )
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

        n = self.num_envs
        self._states = np.zeros((n, self.model.state_size))
        self._refs = np.zeros((n, self.model.reference_width()))
        self._obs = np.zeros((n, cfg.obs_dim), np.float32)
        self._out = np.zeros((n, OUTPUTS.size))
        self._actions = np.zeros((n, 3))
        self._ended = np.zeros(n, bool)
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._references: list[Reference | None] = [None] * n
        self._builders: list[Callable[[], Reference] | None] = [None] * n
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
            self._rngs[i], _ = seeding.np_random()
        return self._rngs[i]  # type: ignore[return-value]

    def _begin(self, i: int, opts: dict[str, Any]) -> None:
        """Draw sub-env ``i``'s next episode (as ``SeffEnv.reset`` does) into its rows."""
        q0, w0, packed_ref, build = self.model.draw_episode(self._rng(i), opts)
        if packed_ref.size > self._refs.shape[1]:
            grown = np.zeros((self.num_envs, packed_ref.size))
            grown[:, : self._refs.shape[1]] = self._refs
            self._refs = grown
        self._refs[i, : packed_ref.size] = packed_ref
        self._builders[i] = build
        self._references[i] = None
        self.model.write_start(self._states[i], q0, w0, self.model.draw_plant(self._rng(i)))

    def _run(self, reset_mask: NDArray[np.bool_], step_others: bool) -> None:
        self.model.step_rows(
            self._states, self._actions, self._refs, self._obs, self._out, reset_mask, step_others
        )

    def _info(self, rows: NDArray[np.float64] | None = None) -> dict[str, Any]:
        out = self._out if rows is None else rows
        info = self.model.batch_info(out)
        info.update(self.model.flight_info(out))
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
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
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
                self._rngs[i], _ = seeding.np_random(seeds[i])
            self._begin(int(i), opts)
        self._run(mask, False)
        self._ended[mask] = False
        return self._obs.copy(), self._info()

    def step(
        self, actions: NDArray[np.float32]
    ) -> tuple[
        NDArray[np.float32], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_], dict
    ]:
        """Step every sub-environment (autoreset as ``autoreset_mode``, see the class)."""
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (self.num_envs, 3):
            raise ValueError(f"actions must have shape ({self.num_envs}, 3), got {a.shape}")
        if not np.isfinite(a).all():
            bad = np.flatnonzero(~np.isfinite(a).all(axis=1))
            raise ValueError(f"actions must be finite (rows {bad.tolist()} are not)")
        mode = self.autoreset_mode
        if mode == AutoresetMode.DISABLED and self._ended.any():
            raise ValueError(
                f"sub-envs {np.flatnonzero(self._ended).tolist()} have ended; with "
                "autoreset_mode DISABLED reset them with reset(options={'reset_mask': mask})"
            )
        self._actions[:] = a
        reset = (
            self._ended.copy() if mode == AutoresetMode.NEXT_STEP else np.zeros_like(self._ended)
        )
        for i in np.flatnonzero(reset):
            self._begin(int(i), {})
        self._run(reset, True)
        o = self._out
        terminated = o[:, OUTPUTS.tumbled] > 0.0
        truncated = o[:, OUTPUTS.truncated] > 0.0
        rewards = o[:, OUTPUTS.reward].copy()
        ended = terminated | truncated
        if mode == AutoresetMode.SAME_STEP and ended.any():
            return self._obs_after_same_step_reset(ended, rewards, terminated, truncated)
        self._ended = ended
        return self._obs.copy(), rewards, terminated, truncated, self._info()

    def _obs_after_same_step_reset(self, ended, rewards, terminated, truncated):
        """SAME_STEP: keep the ended rows' last observation and info, then reset them."""
        rows = np.flatnonzero(ended)
        final_obs = np.full(self.num_envs, None, dtype=object)
        for i in rows:
            final_obs[i] = self._obs[i].copy()
        final_info = self.model.batch_info(self._out)
        final_info.update(self.model.flight_info(self._out))
        for key in list(final_info):
            final_info["_" + key] = ended.copy()
        for i in rows:
            self._begin(int(i), {})
        self._run(ended, False)
        self._ended = np.zeros_like(ended)
        info = self._info()
        info["final_obs"], info["_final_obs"] = final_obs, ended.copy()
        info["final_info"], info["_final_info"] = final_info, ended.copy()
        return self._obs.copy(), rewards, terminated, truncated, info

    def close_extras(self, **kwargs: Any) -> None:
        """Nothing to release."""
