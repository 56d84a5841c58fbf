"""The differential-drag formation environment ``seff_gym/DragFormation-v0``.

The outer loop of the project: a follower CubeSat (the paper's, by default) keeps or
changes its along-track position relative to a leader on the same circular orbit by
commanding its drag area ``S_eff`` within its achievable range; the relative motion is
:mod:`seff_gym.dynamics.relative_orbit` (HCW, or Schweighart-Sedwick), the density
:mod:`seff_gym.dynamics.atmosphere`. The inner loop that realises the command is selectable:
``'ideal'`` (lag + slew-rate limit, compiled, fast: for learning) or ``'attitude'`` (the full
attitude simulation under an inner controller: for evaluation).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from seff_gym.dynamics.relative_orbit import discretize
from seff_gym.envs.formation import kernel as K
from seff_gym.envs.formation.config import (
    OBS_BOUND,
    OBS_DIM,
    POS_SCALE,
    FormationConfig,
    FormationTask,
    check_task,
    resolve_controller,
)
from seff_gym.envs.formation.inner_loop import AttitudeInnerLoop, initial_area

__all__ = [
    "FormationEnv",
    "make_formation_config",
    "draw_episode",
    "begin_state",
    "check_formation_options",
]

RESET_OPTION_KEYS: tuple[str, ...] = ("task", "initial_state", "target")


def make_formation_config(
    config: FormationConfig | None, overrides: dict[str, Any]
) -> FormationConfig:
    """``config`` (default ``FormationConfig()``) with keyword ``overrides`` of its fields;
    an unknown keyword raises ``TypeError``."""
    config = FormationConfig() if config is None else config
    if not isinstance(config, FormationConfig):
        raise ValueError(f"config must be a FormationConfig or None, got {config!r}")
    if overrides:
        unknown = set(overrides) - set(FormationConfig.field_names())
        if unknown:
            raise TypeError(
                f"unknown FormationConfig field(s) {sorted(unknown)}; "
                "see FormationConfig.field_names()"
            )
        config = dataclasses.replace(config, **overrides)
    return config


def check_formation_options(options: dict[str, Any] | None) -> dict[str, Any]:
    """Validate ``reset`` options ``{'task', 'initial_state', 'target'}``."""
    if options is None:
        return {}
    if not isinstance(options, dict):
        raise ValueError(f"options must be a dict or None, got {options!r}")
    unknown = set(options) - set(RESET_OPTION_KEYS)
    if unknown:
        raise ValueError(
            f"unknown reset option(s) {sorted(unknown)}; accepted: {RESET_OPTION_KEYS}"
        )
    out: dict[str, Any] = {}
    if "task" in options:
        out["task"] = check_task("options['task']", options["task"])
    if "initial_state" in options:
        x0 = np.asarray(options["initial_state"], dtype=np.float64)
        if x0.shape != (6,) or not np.all(np.isfinite(x0)):
            raise ValueError(
                f"options['initial_state'] must be a finite 6-vector [x, y, z, x', y', z'] "
                f"(m, m/s), got {options['initial_state']!r}"
            )
        out["initial_state"] = x0
    if "target" in options:
        y = float(options["target"])
        if not np.isfinite(y):
            raise ValueError(f"options['target'] must be finite, got {options['target']!r}")
        out["target"] = y
    return out


def draw_episode(
    rng: np.random.Generator | None, config: FormationConfig, opts: dict[str, Any]
) -> tuple[float, NDArray[np.float64], float, NDArray[np.float64], FormationTask]:
    """``(target, x0, log density scale, OU noise of every step, task)`` of an episode.

    Draw order (fixed, shared with the vector env): target magnitude and sign, start
    magnitude and sign, radial offset, drift error, density log-scale, step noises.
    ``rng=None`` gives the deterministic mid-range episode (used before the first reset).
    """
    task = opts.get("task", config.task)
    n = config.mean_motion
    steps = config.max_episode_steps
    if rng is None:
        target = float(np.mean(task.target_range))
        start = float(np.mean(task.start_range))
        x0 = np.array([0.0, target + start, 0.0, 0.0, 0.0, 0.0])
        return target, x0, 0.0, np.zeros(steps + 1), task
    target = float(rng.uniform(*task.target_range)) * (1.0 if rng.random() < 0.5 else -1.0)
    start = float(rng.uniform(*task.start_range)) * (1.0 if rng.random() < 0.5 else -1.0)
    radial = float(rng.normal(0.0, task.radial_std)) if task.radial_std > 0 else 0.0
    drift = float(rng.normal(0.0, task.drift_std)) if task.drift_std > 0 else 0.0
    lo, hi = config.density_scale_range
    log_scale = float(rng.uniform(np.log(lo), np.log(hi)))
    noise = rng.standard_normal(steps + 1)
    if "target" in opts:
        target = opts["target"]
    x0 = np.array([radial, target + start, 0.0, 0.0, -2.0 * n * radial + drift, 0.0])
    if "initial_state" in opts:
        x0 = opts["initial_state"].copy()
    if not task.density_uncertainty:
        log_scale = 0.0
    return target, x0, log_scale, noise, task


def begin_state(
    state: NDArray[np.float64],
    x0: NDArray[np.float64],
    target: float,
    log_scale: float,
    area: float,
    command_range: tuple[float, float],
) -> None:
    """Fill a kernel state vector for the start of an episode."""
    state[:] = 0.0
    state[K.S_X : K.S_X + 6] = x0
    state[K.S_AREA] = area
    lo, hi = command_range
    state[K.S_CMD] = min(max((2.0 * area - lo - hi) / (hi - lo), -1.0), 1.0)
    state[K.S_LOGSCALE] = log_scale
    state[K.S_TARGET] = target


class FormationEnv(gym.Env[NDArray[np.float32], NDArray[np.float32]]):
    """Steer a follower CubeSat along-track relative to a leader with its drag area.

    **Dynamics.** Relative motion in the leader's LVLH frame (x radial, y along-track, z
    cross-track), HCW by default (``dynamics='ss'``: Schweighart-Sedwick with J2), exact
    zero-order hold over the outer control period (60 s). The only input is the along-track
    differential drag ``-1/2 rho v^2 C_D (S_f / m_f - S_l / m_l)`` of the step-mean area
    (:mod:`seff_gym.dynamics.relative_orbit`); at 400 km it spans about +-2e-6 m/s^2 for the
    paper's CubeSat against a leader of mid-range area.

    **Observation** ``Box(float32, (9,))``
    (:mod:`~seff_gym.envs.formation.config`): the position relative to the target
    ``[x, y - y*, z]`` / 1 km, the velocity / 1 m/s, the current ``S_eff`` and the previous
    command normalised to [-1, 1] over the command range, and ``y*`` / 1 km.

    **Action** ``Box(float32, [-1, 1], (1,))``: the area command
    ``S_c = (S_lo + S_hi) / 2 + a (S_hi - S_lo) / 2`` on the command range ``[S_lo, S_hi]``,
    the achievable range less 5 % at both ends (``command_margin``; paper CubeSat:
    [125.4, 583.0] cm^2). Outside [-1, 1] (beyond float32 rounding) or non-finite:
    ``ValueError``.

    **Reward** in [0, 1]: ``(1 - w_c) / (1 + e) + w_c (1 - |a_k - a_{k-1}| / 2)`` with the
    relative-state error ``e = sqrt(|r - r*|^2 + |v / n|^2) / L`` (``L`` = 100 m,
    ``w_c`` = 0.05); ``|v| / n`` is the size of the relative orbit that the velocity alone
    would draw, so ``e`` measures position and drift on one scale.

    **Episode**: 2 days (2,880 steps); terminates when the follower is farther than
    ``lost_distance`` (50 km) from the target (``info['lost']``) or the state is
    non-finite (``info['nonfinite']``).

    **Tasks** (reset option ``'task'`` or config ``task``): ``'rendezvous'``, from 2-8 km
    along-track to the leader; ``'station_keeping'``, hold a 0.5-2 km offset from within
    100 m under density uncertainty: a per-episode scale (log-uniform in [0.7, 1.4]) times
    a slow log-normal Ornstein-Uhlenbeck factor (std 0.2, 3 h), neither observed.
    Other reset options: ``'initial_state'`` (6-vector, m and m/s) and ``'target'`` (m).

    **info**: ``S_eff``, ``S_cmd``, ``S_mean`` [m^2]; ``acceleration`` [m/s^2];
    ``density`` (true) and ``density_factor``; ``position_error`` [m]; ``drift_rate``
    ``-3 (y' + 2 n x)`` [m/s] (HCW secular along-track drift); ``altitude_loss_leader``,
    ``altitude_loss_follower`` [m]; ``lost``; ``nonfinite``; ``t`` [s]; in ``'attitude'``
    mode ``saturated`` (clipped torque components so far).

    Parameters
    ----------
    config : FormationConfig, optional
    render_mode : {None, 'rgb_array'}
    **overrides
        :class:`FormationConfig` fields; unknown names raise ``TypeError``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(
        self, config: FormationConfig | None = None, render_mode: str | None = None, **overrides
    ) -> None:
        self.config = make_formation_config(config, overrides)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        cfg = self.config
        self.area_range = cfg.area_range
        self.command_range = cfg.command_range
        self._par = K.pack_parameters(cfg)
        self._ad, self._bd = discretize(cfg.mean_motion, cfg.control_period, cfg.ss_c)
        self._area0 = initial_area(cfg.inner)
        self._rho_nominal = cfg.nominal_density
        self._n = cfg.mean_motion
        self._inner: AttitudeInnerLoop | None = None
        if cfg.inner_loop == "attitude":
            controller = resolve_controller(cfg.inner_controller, cfg.inner)
            self._inner = AttitudeInnerLoop(cfg.inner, controller, cfg.rise_time)
        high = np.full(OBS_DIM, OBS_BOUND, np.float32)
        high[6:8] = 1.0
        high[8] = cfg.lost_distance / POS_SCALE
        self.observation_space = spaces.Box(-high, high, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self._state = np.zeros(K.STATE_SIZE)
        self._obs = np.zeros(OBS_DIM, np.float32)
        self._out = np.zeros(K.OUT_SIZE)
        self._hist = np.zeros((cfg.max_episode_steps + 1, 5))
        self.task: FormationTask = cfg.task
        self._begin(*draw_episode(None, cfg, {}))

    # ------------------------------------------------------------------ episode
    def _begin(self, target, x0, log_scale, noise, task) -> None:
        area = self._inner.reset() if self._inner is not None else self._area0
        begin_state(self._state, x0, target, log_scale, area, self.command_range)
        self._noise = noise
        self.task = task
        self._out[:] = 0.0
        self._out[K.O_FACTOR] = np.exp(log_scale)
        self._out[K.O_AREA_MEAN] = area
        K.observe(self._state, self._par, self._obs, self._out)
        self._hist[0] = 0.0, x0[0], x0[1], area, area

    @property
    def state(self) -> NDArray[np.float64]:
        """Copy of the relative state ``[x, y, z, x', y', z']`` (m, m/s)."""
        return self._state[K.S_X : K.S_X + 6].copy()

    @property
    def target(self) -> float:
        """The episode's target along-track offset ``y*`` [m]."""
        return float(self._state[K.S_TARGET])

    def command_area(self, action: float) -> float:
        """Area [m^2] of a normalised command."""
        lo, hi = self.command_range
        return 0.5 * (lo + hi) + float(action) * 0.5 * (hi - lo)

    def _info(self) -> dict[str, Any]:
        s, o = self._state.tolist(), self._out.tolist()
        x, y, z, _, vy, _ = s[K.S_X : K.S_X + 6]
        dy = y - s[K.S_TARGET]
        lo, hi = self.command_range
        info = {
            "S_eff": s[K.S_AREA],
            "S_cmd": 0.5 * (lo + hi) + s[K.S_CMD] * 0.5 * (hi - lo),
            "S_mean": o[K.O_AREA_MEAN],
            "acceleration": o[K.O_ACC],
            "density": self._rho_nominal * o[K.O_FACTOR],
            "density_factor": o[K.O_FACTOR],
            "position_error": (x * x + dy * dy + z * z) ** 0.5,
            "drift_rate": -3.0 * (vy + 2.0 * self._n * x),
            "altitude_loss_leader": s[K.S_LOSS_L],
            "altitude_loss_follower": s[K.S_LOSS_F],
            "lost": o[K.O_LOST] > 0.0,
            "nonfinite": o[K.O_NONFINITE] > 0.0,
            "t": s[K.S_T],
        }
        if self._inner is not None:
            info["saturated"] = self._inner.saturated
        return info

    # ------------------------------------------------------------------ gymnasium API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Start an episode; ``options``: ``'task'``, ``'initial_state'``, ``'target'``."""
        super().reset(seed=seed)
        opts = check_formation_options(options)
        self._begin(*draw_episode(self.np_random, self.config, opts))
        return self._obs.copy(), self._info()

    def step(
        self, action: NDArray[np.float32]
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """Command the area for one outer control period."""
        if type(action) is np.ndarray and action.shape == (1,):
            cmd = float(action[0])
        else:
            try:
                (cmd,) = np.ravel(np.asarray(action, dtype=np.float64)).tolist()
            except (TypeError, ValueError):
                raise ValueError(f"action must be one real number, got {action!r}") from None
        if not -1.0 - 1e-6 <= cmd <= 1.0 + 1e-6:  # also rejects NaN
            raise ValueError(f"action must be finite and in [-1, 1], got {action!r}")
        cmd = min(max(cmd, -1.0), 1.0)
        if self._inner is None:
            K.ideal_step(
                self._state,
                cmd,
                self._par,
                self._ad,
                self._bd,
                self._noise,
                self._obs,
                self._out,
                self._hist,
            )
        else:
            k = int(self._state[K.S_K])
            noise = self._noise[min(k, self._noise.shape[0] - 1)]
            s_end, s_mean, _ = self._inner.advance(
                self.command_area(cmd), self.config.control_period
            )
            K.orbit_step(
                self._state,
                cmd,
                s_end,
                s_mean,
                self._par,
                self._ad,
                self._bd,
                noise,
                self._obs,
                self._out,
            )
            s = self._state
            row = min(k + 1, self._hist.shape[0] - 1)
            self._hist[row] = s[K.S_T], s[K.S_X], s[K.S_X + 1], s[K.S_AREA], self.command_area(cmd)
        o = self._out
        return (
            self._obs.copy(),
            float(o[K.O_REWARD]),
            bool(o[K.O_TERM] > 0.0),
            bool(o[K.O_TRUNC] > 0.0),
            self._info(),
        )

    def history(self) -> NDArray[np.float64]:
        """Rows ``(t, x, y, S_eff, S_cmd)`` of the episode so far."""
        k = min(int(self._state[K.S_K]), self._hist.shape[0] - 1)
        return self._hist[: k + 1].copy()

    def render(self) -> NDArray[np.uint8] | None:
        """An RGB frame of the trajectory and the area command (``'rgb_array'``)."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; use render_mode='rgb_array'")
            return None
        from seff_gym.envs.formation.rendering import render_frame

        return render_frame(self.history(), self.target, self.command_range)
