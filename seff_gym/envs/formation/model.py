"""The model of ``DragFormation-v0``: packed parameters, episode drawing, steps and info.

:class:`FormationEnvModel` is the formation family's
:class:`~seff_gym.envs.shell.EnvModel` over the compiled outer step
(:mod:`seff_gym.envs.formation.kernel`): :class:`~seff_gym.envs.formation.env.FormationEnv`
and :class:`~seff_gym.envs.formation.vector.FormationVectorEnv` are the shells over it. It
knows no Gymnasium.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from seff_gym.envs.formation import kernel as K
from seff_gym.envs.formation.config import (
    OBS_BOUND,
    OBS_DIM,
    OBS_INDEX,
    POS_SCALE,
    FormationConfig,
    FormationTask,
    check_task,
    resolve_controller,
)
from seff_gym.envs.formation.inner_loop import AttitudeInnerLoop, initial_area
from seff_gym.envs.shell import OptionCheck

__all__ = [
    "INFO_DOC",
    "RESET_OPTIONS",
    "FormationEnvModel",
    "FormationEpisode",
    "FormationRows",
    "begin_state",
    "check_relative_state",
    "check_target",
    "draw_episode",
]


INFO_DOC: dict[str, str] = {
    "S_eff": "[m^2] the follower's effective surface area after the step",
    "S_cmd": "[m^2] the area commanded (the action mapped onto the command range)",
    "S_mean": "[m^2] mean S_eff over the step",
    "acceleration": "[m/s^2] along-track differential-drag acceleration",
    "density": "[kg/m^3] nominal density times the episode's density factor",
    "density_factor": "[-] the density's (Ornstein-Uhlenbeck) factor on the nominal",
    "position_error": "[m] |r - r*|, distance to the target slot",
    "drift_rate": "[m/s] -3 (y' + 2 n x), the secular along-track drift",
    "altitude_loss_leader": "[m] the leader's altitude lost since the start",
    "altitude_loss_follower": "[m] the follower's altitude lost since the start",
    "t": "[s] time since the episode's start",
    "lost": "[-] the follower left lost_distance (terminates)",
    "nonfinite": "[-] the state was not finite (terminates)",
    "saturated": "[-] the command was clipped into [-1, 1] (0 or 1)",
    "inner_saturated": "[-] torque components clipped by the attitude inner loop "
    "(inner_loop='attitude' only)",
}
"""Every ``info`` key of ``DragFormation-v0``: unit and meaning (the env cards print it)."""


def check_relative_state(name: str, value: Any) -> NDArray[np.float64]:
    """A finite relative state ``[x, y, z, x', y', z']`` (m, m/s), else ``ValueError``."""
    try:
        x0 = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        x0 = np.zeros(0)
    if x0.shape != (6,) or not np.all(np.isfinite(x0)):
        raise ValueError(
            f"{name} must be a finite 6-vector [x, y, z, x', y', z'] (m, m/s), got {value!r}"
        )
    return x0


def check_target(name: str, value: Any) -> float:
    """A finite along-track target offset [m], else ``ValueError``."""
    try:
        y = float(value)
    except (TypeError, ValueError):
        y = math.nan
    if not math.isfinite(y):
        raise ValueError(f"{name} must be a finite number (m), got {value!r}")
    return y


RESET_OPTIONS: dict[str, OptionCheck] = {
    "task": check_task,
    "initial_state": check_relative_state,
    "target": check_target,
}
"""Accepted ``reset(options=...)`` keys and their validators."""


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


_FLAGS = [K.O_REWARD, K.O_TERM, K.O_TRUNC, K.O_SATURATED]
"""Outputs a start zeroes: the reward, the end flags and the clipping flag."""

_INFO_INDEX = tuple((key, K.O_INFO + j) for j, key in enumerate(K.INFO_KEYS))
"""``(info key, output index)`` of the float64 info values."""

_COUNTS = (np.int64(0), np.int64(1))
"""``info['saturated']`` of a step (one action component: 0 or 1 clipped)."""


def _start_outputs(out: NDArray[np.float64], log_scale: float, area: float) -> None:
    """Outputs of an episode's start, before it is observed."""
    out[:] = 0.0
    out[K.O_FACTOR] = np.exp(log_scale)
    out[K.O_AREA_MEAN] = area


class FormationEpisode:
    """One environment's buffers: kernel state, outputs, observation, the OU noises of the
    episode, its task, the ``(t, x, y, S_eff, S_cmd)`` history, the attitude inner loop
    (``inner_loop='attitude'``)."""

    def __init__(self, config: FormationConfig, inner: AttitudeInnerLoop | None) -> None:
        self.state = np.zeros(K.STATE_SIZE)
        self.obs = np.zeros(OBS_DIM, np.float32)
        self.out = np.zeros(K.OUT_SIZE)
        self.hist = np.zeros((config.max_episode_steps + 1, 5))
        self.noise = np.zeros(config.max_episode_steps + 1)
        self.task: FormationTask = config.task
        self.inner = inner


class FormationRows:
    """Buffers of ``n`` sub-environments (``'ideal'`` inner loop): states, OU noises,
    observations (float64, as the batched kernel writes them) and outputs."""

    def __init__(self, config: FormationConfig, n: int) -> None:
        self.states = np.zeros((n, K.STATE_SIZE))
        self.noise = np.zeros((n, config.max_episode_steps + 1))
        self.obs = np.zeros((n, OBS_DIM))
        self.out = np.zeros((n, K.OUT_SIZE))


class FormationEnvModel:
    """Packed parameters and steps of one :class:`FormationConfig`
    (the :class:`~seff_gym.envs.shell.EnvModel` of ``DragFormation-v0``).

    Parameters
    ----------
    config : FormationConfig
    """

    action_dim: int = 1
    """One action: the normalised area command."""

    reset_options = RESET_OPTIONS
    """Accepted reset options and their validators."""

    info_doc = INFO_DOC
    """Unit and meaning of every ``info`` key."""

    def __init__(self, config: FormationConfig) -> None:
        self.config = config
        self.params = K.pack_parameters(config)
        self.area0 = initial_area(config.inner)
        self.area_range: tuple[float, float] = config.area_range
        self.command_range: tuple[float, float] = config.command_range
        self.nominal_density = config.nominal_density
        self.mean_motion = config.mean_motion
        high = np.full(OBS_DIM, OBS_BOUND, np.float32)
        high[6:8] = 1.0
        high[8] = config.lost_distance / POS_SCALE
        self.obs_low, self.obs_high = -high, high

    @staticmethod
    def observation_labels() -> list[str]:
        """The feature of each observation entry, in order (:data:`OBS_INDEX`'s names)."""
        labels = [""] * OBS_DIM
        for name, where in OBS_INDEX.items():
            if isinstance(where, slice):
                for j, i in enumerate(range(where.start, where.stop)):
                    labels[i] = f"{name}[{j}]"
            else:
                labels[where] = name
        return labels

    @classmethod
    def from_config(cls, config: FormationConfig | None = None) -> FormationEnvModel:
        """The model of ``config`` (default ``FormationConfig()``)."""
        return cls(FormationConfig() if config is None else config)

    def cap_episode_steps(self, steps: int) -> None:
        """Truncate episodes after at most ``steps`` outer steps."""
        self.params[K.P_MAXSTEPS] = min(self.params[K.P_MAXSTEPS], int(steps))

    def command_area(self, action: float) -> float:
        """Area [m^2] of a normalised command."""
        lo, hi = self.command_range
        return 0.5 * (lo + hi) + float(action) * 0.5 * (hi - lo)

    # ------------------------------------------------------------------ one environment
    def new_episode(self) -> FormationEpisode:
        """One environment's buffers at the mid-range start (nothing drawn)."""
        cfg = self.config
        inner = None
        if cfg.inner_loop == "attitude":
            controller = resolve_controller(cfg.inner_controller, cfg.inner)
            inner = AttitudeInnerLoop(cfg.inner, controller, cfg.rise_time)
        episode = FormationEpisode(cfg, inner)
        self._start(episode, *draw_episode(None, cfg, {}))
        return episode

    def start_episode(
        self, episode: FormationEpisode, rng: np.random.Generator, options: dict[str, Any]
    ) -> None:
        """Draw an episode (:func:`draw_episode`) and observe its start."""
        self._start(episode, *draw_episode(rng, self.config, options))

    def _start(
        self,
        e: FormationEpisode,
        target: float,
        x0: NDArray[np.float64],
        log_scale: float,
        noise: NDArray[np.float64],
        task: FormationTask,
    ) -> None:
        area = e.inner.reset() if e.inner is not None else self.area0
        begin_state(e.state, x0, target, log_scale, area, self.command_range)
        e.noise, e.task = noise, task
        _start_outputs(e.out, log_scale, area)
        K.observe(e.state, self.params, e.obs, e.out)
        e.hist[0] = 0.0, x0[0], x0[1], area, area

    def step_episode(self, episode: FormationEpisode, action: NDArray[Any]) -> bool:
        """One outer control period (False, nothing changed, for a non-finite action);
        a command outside [-1, 1] is clipped and counted (``info['saturated']``)."""
        e = episode
        cmd = float(action[0])
        if e.inner is None:
            return K.ideal_step(e.state, cmd, self.params, e.noise, e.obs, e.out, e.hist)
        if not math.isfinite(cmd):
            return False
        s = e.state
        k = int(s[K.S_K])
        noise = e.noise[min(k, e.noise.shape[0] - 1)]
        cmd = K.clip_command(cmd, e.out)
        s_end, s_mean, _ = e.inner.advance(self.command_area(cmd), self.config.control_period)
        K.orbit_step(s, cmd, s_end, s_mean, self.params, noise, e.obs, e.out)
        row = min(k + 1, e.hist.shape[0] - 1)
        e.hist[row] = s[K.S_T], s[K.S_X], s[K.S_X + 1], s[K.S_AREA], self.command_area(cmd)
        return True

    @staticmethod
    def episode_observation(episode: FormationEpisode) -> NDArray[np.float32]:
        """A copy of the observation."""
        return episode.obs.copy()

    @staticmethod
    def episode_outcome(episode: FormationEpisode) -> tuple[float, bool, bool]:
        """``(reward, terminated, truncated)`` of the last step."""
        o = episode.out
        return float(o[K.O_REWARD]), bool(o[K.O_TERM] > 0.0), bool(o[K.O_TRUNC] > 0.0)

    @staticmethod
    def episode_info(episode: FormationEpisode) -> dict[str, Any]:
        """``info`` of the last step or start: numpy scalars (float64, bool, int64); the
        float64 values are the kernel's (``kernel.INFO_KEYS``)."""
        e = episode
        out = e.out
        info: dict[str, Any] = {key: out[k] for key, k in _INFO_INDEX}  # np.float64
        info["lost"] = out[K.O_LOST] > 0.0  # np.bool_
        info["nonfinite"] = out[K.O_NONFINITE] > 0.0
        info["saturated"] = _COUNTS[1] if out[K.O_SATURATED] > 0.0 else _COUNTS[0]
        if e.inner is not None:
            info["inner_saturated"] = np.int64(e.inner.saturated)
        return info

    # ------------------------------------------------------------------ n environments
    def new_rows(self, n: int) -> FormationRows:
        """Buffers of ``n`` sub-environments (``ValueError`` unless ``inner_loop='ideal'``)."""
        if self.config.inner_loop != "ideal":
            raise ValueError("inner_loop: the vector env supports 'ideal' only")
        return FormationRows(self.config, n)

    def draw_row(
        self, rows: FormationRows, i: int, rng: np.random.Generator, options: dict[str, Any]
    ) -> None:
        """Row ``i``'s next episode, drawn as :meth:`start_episode` draws (not observed)."""
        target, x0, log_scale, noise, _ = draw_episode(rng, self.config, options)
        begin_state(rows.states[i], x0, target, log_scale, self.area0, self.command_range)
        rows.noise[i] = noise
        _start_outputs(rows.out[i], log_scale, self.area0)

    def run_rows(
        self,
        rows: FormationRows,
        actions: NDArray[np.float64],
        reset_mask: NDArray[np.bool_],
        step_others: bool,
    ) -> None:
        """Observe the rows of ``reset_mask`` as starts; with ``step_others`` step the
        others (commands clipped to [-1, 1] and counted) in one compiled call."""
        starting = reset_mask.any()
        for i in np.flatnonzero(reset_mask) if starting else ():
            K.observe(rows.states[i], self.params, rows.obs[i], rows.out[i])
        if step_others:
            K.ideal_batch(
                rows.states,
                np.ascontiguousarray(actions[:, 0]),
                ~reset_mask,
                self.params,
                rows.noise,
                rows.obs,
                rows.out,
            )
        if starting:
            rows.out[np.ix_(reset_mask, _FLAGS)] = 0.0

    @staticmethod
    def rows_observation(rows: FormationRows) -> NDArray[np.float32]:
        """The observations as a new float32 array."""
        return rows.obs.astype(np.float32)

    @staticmethod
    def rows_outcome(
        rows: FormationRows,
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]:
        """``(rewards, terminated, truncated)`` of the last run (starts: 0, False, False)."""
        o = rows.out
        return o[:, K.O_REWARD].copy(), o[:, K.O_TERM] > 0.0, o[:, K.O_TRUNC] > 0.0

    @staticmethod
    def rows_info(rows: FormationRows) -> dict[str, Any]:
        """:meth:`episode_info` of every row: arrays with a leading ``n``."""
        out = rows.out
        info = {key: out[:, K.O_INFO + j].copy() for j, key in enumerate(K.INFO_KEYS)}
        info["lost"] = out[:, K.O_LOST] > 0.0
        info["nonfinite"] = out[:, K.O_NONFINITE] > 0.0
        info["saturated"] = (out[:, K.O_SATURATED] > 0.0).astype(np.int64)
        return info
