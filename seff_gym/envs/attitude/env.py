"""The S_eff tracking environments (``seff_gym/SeffTracking-v0``, ``SeffSunTracking-v0``).

One parametrised :class:`SeffEnv` serves both ids (and their flight tier);
:class:`~seff_gym.envs.attitude.config.EnvConfig` selects the variant. It is the shell
:class:`~seff_gym.envs.shell.ModelEnv` over :class:`~seff_gym.envs.attitude.model.Model`;
the physics of a step runs in one compiled kernel (:mod:`seff_gym.envs.attitude.kernel`).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from seff_gym.engine.geometry import Satellite
from seff_gym.envs.attitude.config import EnvConfig
from seff_gym.envs.attitude.layout import STATE
from seff_gym.envs.attitude.model import Model
from seff_gym.envs.attitude.references import Reference
from seff_gym.envs.shell import ModelEnv

__all__ = ["SeffEnv"]


class SeffEnv(ModelEnv):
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
    disturbance torques and the true state; the episode's plant (drawn randomisation
    included) is the attribute :attr:`plant`.

    **Reset options**: ``{'initial_state': 'paper' | 'random' | (q, w),
    'reference': 'paper' | 'random' | 'mixed' | 'steps' | Reference}`` override the config
    for that episode; other keys or values raise ``ValueError``.

    Parameters
    ----------
    config : EnvConfig, optional
        Configuration (default ``EnvConfig()``: tracking, paper case 1).
    render_mode : {None, 'rgb_array', 'human'}
        Rendering (:mod:`seff_gym.envs.attitude.rendering`).
    max_episode_steps : int, optional
        Extra truncation cap (``gym.make(id, max_episode_steps=k)`` adds a ``TimeLimit``
        instead).
    **overrides
        Fields of :class:`EnvConfig` to replace, e.g. ``gym.make(id, torque_limit=1e-3)``;
        an unknown name raises ``TypeError`` (``"SeffEnv got an unexpected keyword
        argument 'frameskip'"``).
    """

    config_class = EnvConfig
    model_class = Model
    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}

    def __init__(
        self,
        config: EnvConfig | None = None,
        render_mode: str | None = None,
        *,
        max_episode_steps: int | None = None,
        **overrides: Any,
    ) -> None:
        super().__init__(config, render_mode, max_episode_steps=max_episode_steps, **overrides)
        cfg = self.config
        self.metadata = {**self.metadata, "render_fps": max(1, round(1.0 / cfg.control_period))}
        self.satellite: Satellite = self.model.satellite
        self.area_range: tuple[float, float] = self.model.area_range
        self._renderer: Any = None

    # ------------------------------------------------------------------ properties
    @property
    def reference(self) -> Reference:
        """The current episode's reference ``S_d(t)``."""
        e = self.episode
        if e.reference is None:
            e.reference = e.build_reference()
        return e.reference

    @property
    def plant(self) -> dict[str, Any] | None:
        """The flight tier's plant of this episode (None in the ideal tier)."""
        return self.episode.plant

    @property
    def state(self) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
        """Copies of the true state ``(q, w, t)`` (q as integrated, not sign-canonicalised)."""
        s = self.episode.state
        return s[STATE.q : STATE.q + 4].copy(), s[STATE.w : STATE.w + 3].copy(), float(s[STATE.t])

    @property
    def _state(self) -> NDArray[np.float64]:
        """The state row itself (``episode.state``; read by baselines.reproduce)."""
        return self.episode.state

    @property
    def _ref(self) -> NDArray[np.float64]:
        """The packed reference of this episode (``episode.ref``)."""
        return self.episode.ref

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
        state = self.episode.state
        k = min(int(state[STATE.step]), self.episode.hist.shape[1] - 1)
        h = self.episode.hist[:, : k + 1]
        frame = self._renderer.render(
            self.satellite,
            state[STATE.q : STATE.q + 4].copy(),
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
            return flight.orbit.directions(float(self.episode.state[STATE.t]))[1]
        return np.asarray(self.config.velocity_inertial)

    def _title(self) -> str:
        """The id, and in the flight tier the wheel momenta and the eclipse flag."""
        name = "SeffSunTracking" if self.config.sun_pointing else "SeffTracking"
        if self.config.flight is None:
            return f"{name}-v0"
        info = self.model.flight_info(self.episode.out)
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
