"""Native batched vector environment of ``DragFormation-v0`` (``'ideal'`` inner loop).

:class:`FormationVectorEnv` is the id's ``vector_entry_point``
(``gym.make_vec("seff_gym/DragFormation-v0", n, vectorization_mode="vector_entry_point")``).
All sub-environments step in one compiled call (:func:`formation_kernel.ideal_batch`);
sub-environment ``i`` behaves exactly like a
:class:`~seff_gym.envs.formation.env.FormationEnv` with the same config seeded ``seed + i``.
Autoreset: Gymnasium's ``NEXT_STEP`` (as :class:`~seff_gym.envs.attitude.vector.SeffVectorEnv`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from seff_gym.dynamics.relative_orbit import discretize
from seff_gym.envs.formation import kernel as K
from seff_gym.envs.formation.config import OBS_BOUND, OBS_DIM, POS_SCALE, FormationConfig
from seff_gym.envs.formation.env import (
    begin_state,
    check_formation_options,
    draw_episode,
    make_formation_config,
)
from seff_gym.envs.formation.inner_loop import initial_area

__all__ = ["FormationVectorEnv"]


class FormationVectorEnv(VectorEnv):
    """``num_envs`` formation environments (``'ideal'`` inner loop) stepped together.

    Observations ``(num_envs, 9)`` float32, actions ``(num_envs, 1)`` in [-1, 1] (outside
    or non-finite: ``ValueError``), rewards float64, flags bool; ``info`` holds arrays of
    the single env's numeric keys, each with its ``'_key'`` mask.

    Parameters
    ----------
    num_envs : int
    config : FormationConfig, optional
    max_episode_steps : int, optional
        Extra truncation cap (``gym.make_vec`` passes the id's).
    render_mode : None
    **overrides
        :class:`FormationConfig` fields (unknown: ``TypeError``).
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int = 1,
        config: FormationConfig | None = None,
        *,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
        **overrides: Any,
    ) -> None:
        if isinstance(num_envs, bool) or int(num_envs) != num_envs or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        if render_mode is not None:
            raise ValueError("FormationVectorEnv does not render; use FormationEnv")
        self.config = cfg = make_formation_config(config, overrides)
        if cfg.inner_loop != "ideal":
            raise ValueError("inner_loop: the vector env supports 'ideal' only")
        self.num_envs = n = int(num_envs)
        self.render_mode = None
        self.area_range = cfg.area_range
        self.command_range = cfg.command_range
        self._par = K.pack_parameters(cfg)
        if max_episode_steps is not None:
            if int(max_episode_steps) != max_episode_steps or max_episode_steps < 1:
                raise ValueError(f"max_episode_steps must be >= 1, got {max_episode_steps!r}")
            self._par[K.P_MAXSTEPS] = min(self._par[K.P_MAXSTEPS], int(max_episode_steps))
        self._ad, self._bd = discretize(cfg.mean_motion, cfg.control_period, cfg.ss_c)
        self._area0 = initial_area(cfg.inner)
        high = np.full(OBS_DIM, OBS_BOUND, np.float32)
        high[6:8] = 1.0
        high[8] = cfg.lost_distance / POS_SCALE
        self.single_observation_space = spaces.Box(-high, high, dtype=np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)
        self._states = np.zeros((n, K.STATE_SIZE))
        self._noise = np.zeros((n, cfg.max_episode_steps + 1))
        self._obs = np.zeros((n, OBS_DIM))
        self._out = np.zeros((n, K.OUT_SIZE))
        self._autoreset = np.zeros(n, bool)
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._mask = np.ones(n, bool)
        self._mask.flags.writeable = False

    def _begin(self, i: int, opts: dict[str, Any]) -> None:
        if self._rngs[i] is None:
            self._rngs[i], _ = seeding.np_random()
        target, x0, log_scale, noise, _ = draw_episode(self._rngs[i], self.config, opts)
        begin_state(self._states[i], x0, target, log_scale, self._area0, self.command_range)
        self._noise[i] = noise
        out = self._out[i]
        out[:] = 0.0
        out[K.O_FACTOR] = np.exp(log_scale)
        out[K.O_AREA_MEAN] = self._area0
        K.observe(self._states[i], self._par, self._obs[i], out)

    def _info(self) -> dict[str, Any]:
        s, o = self._states, self._out
        lo, hi = self.command_range
        dy = s[:, K.S_X + 1] - s[:, K.S_TARGET]
        n = self._par[K.P_N]
        info: dict[str, Any] = {
            "S_eff": s[:, K.S_AREA].copy(),
            "S_cmd": 0.5 * (lo + hi) + s[:, K.S_CMD] * 0.5 * (hi - lo),
            "S_mean": o[:, K.O_AREA_MEAN].copy(),
            "acceleration": o[:, K.O_ACC].copy(),
            "density_factor": o[:, K.O_FACTOR].copy(),
            "position_error": np.sqrt(s[:, K.S_X] ** 2 + dy**2 + s[:, K.S_X + 2] ** 2),
            "drift_rate": -3.0 * (s[:, K.S_X + 4] + 2.0 * n * s[:, K.S_X]),
            "altitude_loss_leader": s[:, K.S_LOSS_L].copy(),
            "altitude_loss_follower": s[:, K.S_LOSS_F].copy(),
            "lost": o[:, K.O_LOST] > 0.0,
            "nonfinite": o[:, K.O_NONFINITE] > 0.0,
            "t": s[:, K.S_T].copy(),
        }
        for key in list(info):
            info["_" + key] = self._mask
        return info

    def reset(
        self,
        *,
        seed: int | list[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Reset all sub-environments (seeded ``seed + i``); ``options`` as the single env's,
        plus ``'reset_mask'``."""
        options = dict(options) if options else {}
        reset_mask = options.pop("reset_mask", None)
        opts = check_formation_options(options)
        n = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"seed must be an int or a list of {n} seeds, got {seed!r}")
        mask = np.ones(n, bool) if reset_mask is None else np.asarray(reset_mask)
        if mask.shape != (n,) or mask.dtype != np.bool_:
            raise ValueError(f"options['reset_mask'] must be a bool array of shape ({n},)")
        for i in np.flatnonzero(mask):
            if seeds[i] is not None:
                self._rngs[i], _ = seeding.np_random(seeds[i])
            self._begin(int(i), opts)
        self._autoreset[mask] = False
        return self._obs.astype(np.float32), self._info()

    def step(
        self, actions: NDArray[np.float32]
    ) -> tuple[
        NDArray[np.float32], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_], dict
    ]:
        """Step every sub-environment (NEXT_STEP autoreset)."""
        a = np.asarray(actions, dtype=np.float64).reshape(-1)
        if a.shape != (self.num_envs,):
            raise ValueError(
                f"actions must have shape ({self.num_envs}, 1), got {np.shape(actions)}"
            )
        if not np.all(np.abs(a) <= 1.0 + 1e-6):  # also rejects NaN
            bad = np.flatnonzero(~(np.abs(a) <= 1.0 + 1e-6))
            raise ValueError(f"actions must be finite and in [-1, 1] (rows {bad.tolist()})")
        cmds = np.clip(a, -1.0, 1.0)
        reset = self._autoreset
        for i in np.flatnonzero(reset):
            self._begin(int(i), {})
        active = ~reset
        K.ideal_batch(
            self._states,
            cmds,
            active,
            self._par,
            self._ad,
            self._bd,
            self._noise,
            self._obs,
            self._out,
        )
        o = self._out
        reward = np.where(active, o[:, K.O_REWARD], 0.0)
        terminated = active & (o[:, K.O_TERM] > 0.0)
        truncated = active & (o[:, K.O_TRUNC] > 0.0)
        self._autoreset = terminated | truncated
        return self._obs.astype(np.float32), reward, terminated, truncated, self._info()

    def close_extras(self, **kwargs: Any) -> None:
        """Nothing to release."""
