"""``seff_gym/DragConstellation-v0``: phase a fleet into its slots by differential drag.

:class:`ConstellationEnv` is the centralised Gymnasium view (one observation of the whole
fleet, one action per satellite); :class:`ConstellationVectorEnv` steps many fleets at
once; the PettingZoo ``ParallelEnv`` of :mod:`seff_gym.multiagent.constellation_v0` gives
each satellite its own agent. All three step one model
(:class:`~seff_gym.envs.constellation.model.ConstellationModel`).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from seff_gym.dynamics.mean_elements import wrap_angle
from seff_gym.envs.constellation.config import DAY, ConstellationConfig
from seff_gym.envs.constellation.model import ConstellationModel
from seff_gym.envs.shell import ModelEnv, ModelVectorEnv

__all__ = ["ConstellationEnv", "ConstellationVectorEnv"]


class ConstellationEnv(ModelEnv):
    """Reach evenly spaced (or given) along-track slots as fast as possible, then hold them.

    **Dynamics** (:mod:`seff_gym.dynamics.mean_elements`): each satellite's mean
    semi-major axis and argument of latitude under drag, ``da/dt = -rho B sqrt(mu a)``,
    ``u' = n(a)``, with ``B = C_D S / m`` from its commanded area; RK4 every
    ``integration_step`` (600 s) over a decision period of 1 h. Battery: see the model.

    **Observation** ``Box(float32, (8 N,))``, 8 features per satellite in release order:
    phase error to its slot / pi; relative mean motion / ``drift_scale``; state of charge;
    the gap to the satellite ahead and behind, relative to the even spacing; the mean
    motion of those two neighbours relative to its own / ``drift_scale``; elapsed share of
    the episode. Clipped to +-10.

    **Action** ``Box(float32, [-1, 1], (N,))``: satellite k's area
    ``S_lo + (a_k + 1)(S_hi - S_lo) / 2`` (-1: least drag, +1: most); clipped and counted
    in ``info['saturated']``; NaN raises ``ValueError``.

    **Reward** per decision, in [0, 1]: ``(1 - mean |phase error| / pi)(1 - n_safe / 2N)``,
    and at a capture the rest of the episode at 1 per decision (ending by capture never
    loses reward; ending by a collision or a re-entry does).

    **Episode**: terminated on capture (every phase error below ``slot_tolerance`` and every
    relative mean motion below ``drift_tolerance`` for ``hold_seconds``: ``info['captured']``),
    on two satellites closer than ``min_separation_m`` (``info['collision']``) or one below
    ``reentry_altitude_m`` (``info['reentry']``); truncated after ``episode_seconds`` (180 days).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}
    config_class = ConstellationConfig
    model_class = ConstellationModel

    def render(self) -> NDArray[np.uint8] | None:
        """An RGB frame of the fleet on its ring, its phase errors and batteries
        (``'rgb_array'``; :mod:`seff_gym.envs.constellation.rendering`)."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; use render_mode='rgb_array'")
            return None
        from seff_gym.envs.constellation.rendering import render_frame

        rows = self.episode
        rel = wrap_angle(rows.u[0] - rows.u[0].mean())
        t_days = rows.step[0] * self.config.decision_period / DAY
        return render_frame(
            rel, rows.offsets[0], rows.phase_error[0], rows.charge[0], rows.safe[0], t_days
        )


class ConstellationVectorEnv(ModelVectorEnv):
    """``num_envs`` constellations stepped together (one batched model; each sub-env is the
    single env seeded ``seed + i``, in each of Gymnasium's autoreset modes)."""

    config_class = ConstellationConfig
    model_class = ConstellationModel
