"""The differential-drag formation environment ``seff_gym/DragFormation-v0``.

The outer loop of the project: a follower CubeSat (the paper's, by default) keeps or
changes its along-track position relative to a leader on the same circular orbit by
commanding its drag area ``S_eff`` within its achievable range; the relative motion is
:mod:`seff_gym.dynamics.relative_orbit` (HCW, or Schweighart-Sedwick), the density
:mod:`seff_gym.dynamics.atmosphere`. The inner loop that realises the command is selectable:
``'ideal'`` (lag + slew-rate limit, compiled, fast: for learning) or ``'attitude'`` (the full
attitude simulation under an inner controller: for evaluation). :class:`FormationEnv` is the
shell :class:`~seff_gym.envs.shell.ModelEnv` over
:class:`~seff_gym.envs.formation.model.FormationEnvModel`.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from seff_gym.envs.formation import kernel as K
from seff_gym.envs.formation.config import FormationConfig, FormationTask
from seff_gym.envs.formation.model import FormationEnvModel
from seff_gym.envs.shell import ModelEnv, make_config

__all__ = ["FormationEnv", "make_formation_config"]


def make_formation_config(
    config: FormationConfig | None, overrides: dict[str, Any]
) -> FormationConfig:
    """``config`` (default ``FormationConfig()``) with keyword ``overrides`` of its fields,
    as ``FormationEnv(config, **overrides)`` builds it; an unknown keyword raises
    ``TypeError``."""
    return make_config(FormationConfig, config, overrides, "FormationEnv")


class FormationEnv(ModelEnv):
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
    [125.4, 583.0] cm^2). Outside [-1, 1] it is clipped (``info['saturated']`` counts
    it); NaN or inf raises ``ValueError``.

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
    ``altitude_loss_follower`` [m]; ``lost``; ``nonfinite``; ``t`` [s]; ``saturated``
    (the command was clipped: 0 or 1); in ``'attitude'`` mode ``inner_saturated`` (torque
    components the inner controller had clipped so far in the episode). Numpy scalars
    (float64, bool, int64), the same keys at reset and at every step.

    Parameters
    ----------
    config : FormationConfig, optional
    render_mode : {None, 'rgb_array'}
    max_episode_steps : int, optional
        Extra truncation cap.
    **overrides
        :class:`FormationConfig` fields; an unknown name raises ``TypeError``
        (``"FormationEnv got an unexpected keyword argument 'frameskip'"``).
    """

    config_class = FormationConfig
    model_class = FormationEnvModel
    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(
        self,
        config: FormationConfig | None = None,
        render_mode: str | None = None,
        *,
        max_episode_steps: int | None = None,
        **overrides: Any,
    ) -> None:
        super().__init__(config, render_mode, max_episode_steps=max_episode_steps, **overrides)
        self.area_range: tuple[float, float] = self.model.area_range
        self.command_range: tuple[float, float] = self.model.command_range

    @property
    def task(self) -> FormationTask:
        """The current episode's task."""
        return self.episode.task

    @property
    def state(self) -> NDArray[np.float64]:
        """Copy of the relative state ``[x, y, z, x', y', z']`` (m, m/s)."""
        return self.episode.state[K.S_X : K.S_X + 6].copy()

    @property
    def target(self) -> float:
        """The episode's target along-track offset ``y*`` [m]."""
        return float(self.episode.state[K.S_TARGET])

    def command_area(self, action: float) -> float:
        """Area [m^2] of a normalised command."""
        return self.model.command_area(action)

    def history(self) -> NDArray[np.float64]:
        """Rows ``(t, x, y, S_eff, S_cmd)`` of the episode so far."""
        hist = self.episode.hist
        k = min(int(self.episode.state[K.S_K]), hist.shape[0] - 1)
        return hist[: k + 1].copy()

    def render(self) -> NDArray[np.uint8] | None:
        """An RGB frame of the trajectory and the area command (``'rgb_array'``)."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; use render_mode='rgb_array'")
            return None
        from seff_gym.envs.formation.rendering import render_frame

        return render_frame(self.history(), self.target, self.command_range)
