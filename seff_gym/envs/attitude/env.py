"""The S_eff tracking environments (``seff_gym/SeffTracking-v0``, ``SeffSunTracking-v0``).

One parametrised :class:`SeffEnv` serves both ids; :class:`~seff_gym.envs.attitude.config.EnvConfig`
selects the variant. The physics of a step runs in one compiled kernel
(:mod:`seff_gym.envs.attitude.kernel`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from seff_gym.engine.geometry import Satellite
from seff_gym.envs.attitude.config import EnvConfig
from seff_gym.envs.attitude.episode import check_reset_options
from seff_gym.envs.attitude.layout import OUTPUTS, STATE
from seff_gym.envs.attitude.model import Model
from seff_gym.envs.attitude.references import Reference

__all__ = ["SeffEnv", "make_config"]


def make_config(
    config: EnvConfig | None, overrides: dict[str, Any], owner: str = "SeffEnv"
) -> EnvConfig:
    """``config`` (default ``EnvConfig()``) with keyword ``overrides`` of its fields.

    An unknown keyword raises ``TypeError`` (``"SeffEnv got an unexpected keyword argument
    'frameskip'"``), as Python does and as wrappers such as TorchRL's ``GymEnv`` expect;
    a bad value raises ``ValueError`` naming the field.
    """
    config = EnvConfig() if config is None else config
    if not isinstance(config, EnvConfig):
        raise ValueError(f"config must be an EnvConfig or None, got {config!r}")
    if overrides:
        unknown = sorted(set(overrides) - set(EnvConfig.field_names()))
        if unknown:
            raise TypeError(
                f"{owner} got an unexpected keyword argument {unknown[0]!r} "
                f"(EnvConfig fields: {', '.join(EnvConfig.field_names())})"
            )
        config = dataclasses.replace(config, **overrides)
    return config


class SeffEnv(gym.Env[NDArray[np.float32], NDArray[np.float32]]):
    """Steer a CubeSat's attitude so that its drag area ``S_eff`` tracks a reference.

    The satellite (default: the paper's 3U-like CubeSat with two panels, docs/physics.md) flies
    through a flow of constant inertial direction ``v^i``; its attitude follows
    ``I w' - S(I w) w = tau``, ``q' = T(q) w`` (RK4, ``dt`` = 0.01 s, ``control_substeps``
    steps per action with the torque held). The agent commands body torques. In
    ``SeffSunTracking-v0`` it must also turn the solar panels (normal ``n^b``) towards the
    Sun ``k^i`` within the freedom left by the area (rotation about the flow).

    **Observation** ``Box(float32, (12,))`` (``(9,)`` with ``include_reference=False``),
    finite bounds, layout fixed (``seff_gym.envs.attitude.config.OBS_INDEX``/``OBS_SCALES``):

    =====  ================================  ===========================================
    index  feature                           scaling
    =====  ================================  ===========================================
    0:4    q = [eta, eps1, eps2, eps3]       unit quaternion, sign chosen so eta >= 0
    4:7    w, body rate in {b}               / W_SCALE (0.1 rad/s)
    7      e_e = S_d - S_eff                 / AREA_SCALE (1e-2 m^2 = 100 cm^2)
    8      e_s = 1 - k_perp . n_perp         none, in [0, 2] (also in the tracking env)
    9      S_d                               / AREA_SCALE
    10     S_d'                              / AREA_RATE_SCALE (1e-2 m^2/s)
    11     S_d''                             / AREA_ACC_SCALE (5e-3 m^2/s^2)
    =====  ================================  ===========================================

    Features are clipped into the Box (``w`` beyond ``max_rate`` only happens on the
    terminal step).

    **Action** ``Box(float32, [-1, 1]^3)``: body torque ``tau = a * torque_limit`` (default
    5 mN m per axis). Out-of-range components are clipped (``info['saturated']`` counts
    them); NaN or inf raises ``ValueError``.

    **Reward** in [0, 1] (:class:`~seff_gym.envs.attitude.config.RewardConfig`):
    ``(1 - w_e) [w_t / (1 + (e_e / sigma_e)^2) + w_s (1 - e_s / 2)] + w_e (1 - |a|^2 / 3)``,
    ``sigma_e`` = 25 cm^2, ``(w_t, w_s)`` = (1, 0) tracking or (0.7, 0.3) Sun, effort share
    ``w_e`` = 0.01.

    **Episode**: starts from the paper's state (or a random one), ends by truncation after
    ``episode_seconds`` (40 s = 400 steps at the default 0.1 s control period), or by
    termination when ``|w| > max_rate`` (``info['tumbled'] = True``).

    **info**: ``S_eff``, ``S_d``, ``e_e`` [m^2]; ``e_s``; ``sun_projection`` (``n^b . k^b``);
    ``torque`` (applied, after clipping, (3,) N m); ``mode`` (face-visibility mode id,
    :func:`seff_gym.engine.area.visibility_mode`); ``saturated`` (clipped components, 0-3);
    ``tumbled``; ``t`` [s].

    **Flight tier** (``SeffTrackingFlight-v0``, ``SeffSunTrackingFlight-v0``,
    ``EnvConfig.flight``, docs/flight_plant.md): reaction wheels, orbit and eclipse, drag
    and gravity-gradient torques, sensor noise and per-episode randomisation. The
    observation is built from the measurements and appends the eclipse flag and the wheel
    momenta over their capacity; ``info`` adds the wheel momenta, density, eclipse flag,
    disturbance torques and the true state, and at reset ``info['plant']``.

    **Reset options**: ``{'initial_state': 'paper' | 'random' | (q, w),
    'reference': 'paper' | 'random' | 'mixed' | 'steps' | Reference}`` override the config
    for that episode; other keys or values raise ``ValueError``.

    Parameters
    ----------
    config : EnvConfig, optional
        Configuration (default ``EnvConfig()``: tracking, paper case 1).
    render_mode : {None, 'rgb_array', 'human'}
        Rendering (:mod:`seff_gym.envs.attitude.rendering`).
    **overrides
        Fields of :class:`EnvConfig` to replace, e.g. ``gym.make(id, torque_limit=1e-3)``.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}

    def __init__(
        self, config: EnvConfig | None = None, render_mode: str | None = None, **overrides: Any
    ) -> None:
        self.config = make_config(config, overrides)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be None or one of {self.metadata['render_modes']}, "
                f"got {render_mode!r}"
            )
        self.render_mode = render_mode
        cfg = self.config
        self.metadata = {**self.metadata, "render_fps": max(1, round(1.0 / cfg.control_period))}
        self.model = Model.from_config(cfg)
        self.satellite: Satellite = self.model.satellite
        self.area_range: tuple[float, float] = self.model.area_range
        self.observation_space = spaces.Box(
            self.model.obs_low.astype(np.float32),
            self.model.obs_high.astype(np.float32),
            dtype=np.float32,
        )
        self.action_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)

        self._state = np.zeros(self.model.state_size)
        self._obs = np.zeros(cfg.obs_dim, np.float32)
        self._out = np.zeros(OUTPUTS.size)
        self.plant: dict[str, Any] | None = None  # the flight tier's plant of this episode
        self._scratch = self.model.scratch()
        self._hist = np.zeros((3, cfg.max_episode_steps + 1))
        self._renderer: Any = None
        # a valid state before the first reset: the paper's start, no randomness drawn
        self._begin(
            *self.model.draw_episode(None, {"initial_state": "paper", "reference": "paper"})
        )

    # ------------------------------------------------------------------ properties
    @property
    def reference(self) -> Reference:
        """The current episode's reference ``S_d(t)``."""
        if self._reference is None:
            self._reference = self._build_reference()
        return self._reference

    @property
    def state(self) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
        """Copies of the true state ``(q, w, t)`` (q as integrated, not sign-canonicalised)."""
        s = self._state
        return s[STATE.q : STATE.q + 4].copy(), s[STATE.w : STATE.w + 3].copy(), float(s[STATE.t])

    # ------------------------------------------------------------------ gymnasium API
    def _begin(
        self,
        q0: NDArray[np.float64],
        w0: NDArray[np.float64],
        packed_ref: NDArray[np.float64],
        build_ref: Callable[[], Reference],
        plant: dict[str, Any] | None = None,
    ) -> None:
        self._ref = packed_ref
        self._build_reference = build_ref
        self._reference: Reference | None = None
        self.plant = plant if plant is not None else self.model.draw_plant(None)
        self.model.write_start(self._state, q0, w0, self.plant)
        self.model.observe_reset(self._state, self._ref, self._scratch, self._obs, self._out)
        self._hist[:, 0] = self._out[OUTPUTS.t], self._out[OUTPUTS.S_eff], self._out[OUTPUTS.S_d]

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Start an episode; ``options`` may override ``initial_state`` and ``reference``."""
        super().reset(seed=seed)
        opts = check_reset_options(options)
        episode = self.model.draw_episode(self.np_random, opts)
        self._begin(*episode, self.model.draw_plant(self.np_random))
        if self.render_mode == "human":
            self.render()
        info = self._info()
        if self.plant is not None:
            info["plant"] = self.plant
        return self._obs.copy(), info

    def _info(self) -> dict[str, Any]:
        info = self.model.info(self._out)
        info.update(self.model.flight_info(self._out))
        return info

    def step(
        self, action: NDArray[np.float32]
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """Apply ``torque_limit * clip(action)`` for one control period.

        A state that is no longer finite ends the episode (``terminated``) with
        ``info['non_finite'] = True`` and a zero observation; it is never stepped again.
        """
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (3,):
            if a.size != 3:
                raise ValueError(f"action must have shape (3,), got {a.shape}")
            a = a.reshape(3)
        if not self.model.step_single(
            self._state, a, self._ref, self._scratch, self._obs, self._out, self._hist
        ):
            raise ValueError(f"action must be finite, got {action!r}")
        out = self._out
        info = self._info()
        if self.render_mode == "human":
            self.render()
        return (
            self._obs.copy(),
            float(out[OUTPUTS.reward]),
            bool(out[OUTPUTS.tumbled] > 0.0),
            bool(out[OUTPUTS.truncated] > 0.0),
            info,
        )

    def render(self) -> NDArray[np.uint8] | None:
        """An RGB frame (``'rgb_array'``) or a window update (``'human'``)."""
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render_mode; use gym.make(id, render_mode='rgb_array')"
            )
            return None
        from seff_gym.envs.attitude.rendering import (
            Renderer,  # lazy: matplotlib only when rendering
        )

        if self._renderer is None:
            self._renderer = Renderer()
        k = min(int(self._state[STATE.step]), self._hist.shape[1] - 1)
        h = self._hist[:, : k + 1]
        frame = self._renderer.render(
            self.satellite,
            self._state[STATE.q : STATE.q + 4].copy(),
            self._flow_direction(),
            np.asarray(self.config.sun_inertial),
            h[0].copy(),
            h[1].copy(),
            h[2].copy(),
            panel_normal=np.asarray(self.config.panel_normal_body()),
            title=self._title(),
        )
        if self.render_mode == "human":
            self._renderer.show(frame)
            return None
        return frame

    def _flow_direction(self) -> NDArray[np.float64]:
        """``v^i`` now: the orbit's in the flight tier, else the constant one."""
        flight = self.config.flight
        if flight is not None and flight.orbit is not None:
            return flight.orbit.directions(float(self._state[STATE.t]))[1]
        return np.asarray(self.config.velocity_inertial)

    def _title(self) -> str:
        """The id, and in the flight tier the wheel momenta and the eclipse flag."""
        name = "SeffSunTracking" if self.config.sun_pointing else "SeffTracking"
        if self.config.flight is None:
            return f"{name}-v0"
        info = self.model.flight_info(self._out)
        h = ", ".join(f"{1e3 * x:+.1f}" for x in info["wheel_momentum"])
        shade = "  ECLIPSE" if info["eclipse"] else ""
        return f"{name}Flight-v0  h = [{h}] mN m s{shade}"

    def close(self) -> None:
        """Release the renderer (if any)."""
        if self._renderer is not None and hasattr(self._renderer, "close"):
            self._renderer.close()
        self._renderer = None

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None  # windows and figures do not pickle
        return state
