"""The model of ``DragConstellation-v0``: fleets of mean-element satellites, batched.

:class:`ConstellationModel` is the constellation family's
:class:`~seff_gym.envs.shell.EnvModel`: the Gymnasium shells (one centralised env and its
native vector env) and the PettingZoo ``ParallelEnv`` (:mod:`seff_gym.multiagent`) all step
it. A batch of ``E`` fleets of ``N`` satellites lives in ``(E, N)`` arrays
(:class:`FleetRows`; one env is a batch of one); every satellite's mean elements advance
in one compiled call (:func:`seff_gym.dynamics.mean_elements.propagate_mean_elements`).

Per decision and satellite: the command ``a`` in [-1, 1] sets the area
``S = S_lo + (a + 1) (S_hi - S_lo) / 2`` over the achievable range (a satellite in safe
mode flies its best-power area instead), ``B = C_D S / m``; the battery gains
``(P_panel p(S) f_sun - P_load) T`` with ``p(S)`` the best panel projection at that area
(:func:`seff_gym.engine.power.power_curve`) and ``f_sun = 1 - asin(R_E / a) / pi`` the
sunlit share of the orbit with the Sun in its plane (the longest eclipse). Simplifications:
the Sun stays square to the flow, the attitude loop realises each area at once, power is
orbit-averaged, the density is the exponential model (times ``density_scale``; under a
``solar_activity`` series, times NRLMSIS's factor of the day at each satellite's altitude,
taken at one place and hour and held over a decision like the command:
:func:`density_profile`), orbits
stay circular, no J2 (the fleet shares one inclination, so J2 moves every satellite alike
to first order).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from seff_gym.dynamics.atmosphere import exponential_density_array
from seff_gym.dynamics.earth import MIN_ALTITUDE_M, MU_EARTH, R_EARTH
from seff_gym.dynamics.mean_elements import (
    FLAT_PROFILE,
    DensityProfile,
    even_slots,
    phase_acceleration_bound,
    phase_gain,
    profile_factor,
    propagate_mean_elements,
    propagate_mean_elements_parallel,
    wrap_angle,
)
from seff_gym.engine.power import power_curve
from seff_gym.envs.constellation.config import OBS_BOUND, OBS_PER_SATELLITE, ConstellationConfig
from seff_gym.envs.shell import OptionCheck

__all__ = [
    "INFO_DOC",
    "INFO_KEYS",
    "OBSERVATION_FEATURES",
    "PARALLEL_MIN_SATELLITES",
    "ConstellationModel",
    "FleetRows",
    "PROFILE_ABOVE_M",
    "PROFILE_STEP_M",
    "density_profile",
]

PARALLEL_MIN_SATELLITES: int = 1024
"""From this many satellites in one step (all fleets together) the mean elements advance
on numba's threads (bit-identical: each satellite's arithmetic is unchanged). A single
env of a smaller fleet never starts the thread pool (fork()-based workers stay safe)."""

INFO_KEYS: tuple[str, ...] = (
    "t",
    "t_days",
    "mean_phase_error",
    "max_phase_error",
    "max_drift_error",
    "min_separation_m",
    "min_charge",
    "min_altitude_m",
    "n_safe",
    "held_days",
    "captured",
    "collision",
    "reentry",
    "saturated",
)
"""The scalar info keys (per fleet); ``phase_error`` [rad], ``drift_error`` [rad/s],
``area`` [m^2], ``charge`` and ``safe`` are per satellite."""


INFO_DOC: dict[str, str] = {
    "t": "[s] time since release",
    "t_days": "[d] time since release",
    "mean_phase_error": "[rad] mean over the fleet of |phase - slot|",
    "max_phase_error": "[rad] largest |phase - slot| in the fleet",
    "max_drift_error": "[rad/s] largest phase drift relative to the fleet's mean",
    "min_separation_m": "[m] closest along-track distance between two satellites",
    "min_charge": "[-] lowest battery state of charge in the fleet (0-1)",
    "min_altitude_m": "[m] lowest altitude in the fleet",
    "n_safe": "[-] satellites in safe mode (battery depleted, flying at the power area)",
    "held_days": "[d] time every satellite has held its slot without a break",
    "captured": "[-] every slot held for hold_seconds (terminates)",
    "collision": "[-] two satellites closer than min_separation_m (terminates)",
    "reentry": "[-] a satellite fell below reentry_altitude_m (terminates)",
    "saturated": "[-] action components clipped into [-1, 1]",
    "phase_error": "[rad] (n_satellites,) each satellite's phase minus its slot, wrapped",
    "drift_error": "[rad/s] (n_satellites,) each phase drift relative to the fleet's mean",
    "area": "[m^2] (n_satellites,) each satellite's drag area over the step",
    "charge": "[-] (n_satellites,) each battery's state of charge (0-1)",
    "safe": "[-] (n_satellites,) each satellite is in safe mode",
}
"""Every ``info`` key of ``DragConstellation-v0``: unit and meaning (the env cards print
it)."""

OBSERVATION_FEATURES: tuple[str, ...] = (
    "phase_error / pi",
    "drift_error / drift_scale",
    "charge",
    "gap_ahead, relative to the slot spacing",
    "gap_behind, relative to the slot spacing",
    "drift of the one ahead minus own / drift_scale",
    "own drift minus the one behind / drift_scale",
    "episode progress, step / max steps",
)
"""The :data:`~seff_gym.envs.constellation.config.OBS_PER_SATELLITE` features of each
satellite, in order (satellite ``i`` at ``obs[8 i : 8 i + 8]``)."""


PROFILE_STEP_M: float = 5e3
"""Altitude spacing [m] of the NRLMSIS profile's nodes (:func:`density_profile`)."""

PROFILE_ABOVE_M: float = 20e3
"""The profile's top node lies this far above the release altitude [m]."""


def _f107a(activity: dict[str, Any]) -> NDArray[np.float64]:
    """The series' 81-day mean F10.7 (given, or the running mean of the series so far)."""
    f107 = np.array(activity["f107"])
    if "f107a" in activity:
        return np.array(activity["f107a"])
    csum = np.cumsum(f107)
    days = np.arange(1, f107.size + 1)
    start = np.maximum(days - 81, 0)
    return (csum - np.concatenate([[0.0], csum])[start]) / (days - start)


def density_profile(config: ConstellationConfig) -> tuple[DensityProfile, NDArray[np.float64]]:
    """``(profile, daily_scale)``: NRLMSIS 2.1 under each day's solar activity as a factor
    on the exponential model, per day and altitude, and that factor at the release
    altitude per day. Without ``solar_activity``: the flat profile and ``[1.0]``.

    The nodes run every :data:`PROFILE_STEP_M` from the re-entry altitude (or NRLMSIS's
    floor) to :data:`PROFILE_ABOVE_M` above the release altitude, which is a node; between
    nodes the log of the factor is linear (:func:`~seff_gym.dynamics.mean_elements.profile_factor`).
    """
    activity = config.solar_activity
    if activity is None:
        return FLAT_PROFILE, np.ones(1)
    from seff_gym.dynamics.atmosphere import AtmosphereConfig

    h_rel = config.altitude_m
    bottom = max(config.reentry_altitude_m, MIN_ALTITUDE_M)
    below = math.ceil((h_rel - bottom) / PROFILE_STEP_M - 1e-9)
    above = math.ceil(PROFILE_ABOVE_M / PROFILE_STEP_M)
    nodes = h_rel + PROFILE_STEP_M * np.arange(-below, above + 1)
    nodes[0] = max(nodes[0], MIN_ALTITUDE_M)
    nodes[below] = h_rel
    base = exponential_density_array(nodes)
    ratio = np.array(
        [
            AtmosphereConfig("msis", f107=f, f107a=fa, ap=ap).density(nodes) / base
            for f, fa, ap in zip(activity["f107"], _f107a(activity), activity["ap"], strict=True)
        ]
    )
    h0 = h_rel - PROFILE_STEP_M * below
    return DensityProfile(h0, PROFILE_STEP_M, np.log(ratio)), ratio[:, below].copy()


class FleetRows:
    """Buffers of ``e`` fleets of ``n`` satellites."""

    def __init__(self, e: int, n: int, obs_dim: int) -> None:
        self.a = np.zeros((e, n))
        self.u = np.zeros((e, n))
        self.charge = np.zeros((e, n))
        self.safe = np.zeros((e, n), bool)
        self.area = np.zeros((e, n))
        self.offsets = np.zeros((e, n))
        self.step = np.zeros(e, np.int64)
        self.held = np.zeros(e, np.int64)
        self.saturated = np.zeros(e, np.int64)
        self.obs = np.zeros((e, obs_dim), np.float32)
        self.reward = np.zeros(e)
        self.terminated = np.zeros(e, bool)
        self.truncated = np.zeros(e, bool)
        self.captured = np.zeros(e, bool)
        self.collision = np.zeros(e, bool)
        self.reentry = np.zeros(e, bool)
        self.phase_error = np.zeros((e, n))
        self.drift_error = np.zeros((e, n))
        self.min_separation = np.zeros(e)


class ConstellationModel:
    """The constellation family's model (see the module docstring)."""

    reset_options: dict[str, OptionCheck] = {}
    info_doc = INFO_DOC

    def observation_labels(self) -> list[str]:
        """The feature of each observation entry, in order (:data:`OBSERVATION_FEATURES`
        per satellite)."""
        return [f"sat {i}: {name}" for i in range(self.n) for name in OBSERVATION_FEATURES]

    def __init__(self, config: ConstellationConfig) -> None:
        self.config = config
        n = config.n_satellites
        # the distinct geometries of the fleet (one for a uniform fleet), and each
        # satellite's: its area range, mass, power curve and best-power area
        unique: list[Any] = []
        group = np.empty(n, np.int64)
        for k, sat in enumerate(config.satellite_models):
            same = [g for g, u in enumerate(unique) if u is sat]
            group[k] = same[0] if same else len(unique)
            if not same:
                unique.append(sat)
        ranges = np.array([s.area_range for s in unique])
        self.area_lo, self.area_hi = ranges[group, 0], ranges[group, 1]
        """Each satellite's achievable S_eff range [m^2], ``(n,)`` each."""
        self.area_range = (float(self.area_lo.min()), float(self.area_hi.max()))
        """The fleet's overall range (every satellite's in a uniform fleet)."""
        self.mass = config.satellite_masses
        curves = [power_curve(s) for s in unique]
        self.power_curves = [(curves[g], np.flatnonzero(group == g)) for g in range(len(unique))]
        """``((areas, projection), satellites)`` per distinct geometry."""
        self.areas, self.projection = curves[0]
        """The first geometry's power curve (every satellite's in a uniform fleet)."""
        self.power_area = np.array([a[int(np.argmax(p))] for a, p in curves])[group]
        """Each satellite's area of best panel projection [m^2], ``(n,)``."""
        self.n = n
        self.action_dim = n
        self.action_levels = config.action_levels
        """Levels of a discrete command (None: continuous; the shells map them)."""
        self.obs_dim = n * OBS_PER_SATELLITE
        self.obs_low = np.full(self.obs_dim, -OBS_BOUND, np.float32)
        self.obs_high = np.full(self.obs_dim, OBS_BOUND, np.float32)
        self.max_steps = config.max_episode_steps
        a0 = R_EARTH + config.altitude_m
        rho = config.density_scale * float(exponential_density_array(config.altitude_m))
        b_lo = config.drag_coefficient * self.area_lo / self.mass
        b_hi = config.drag_coefficient * self.area_hi / self.mass
        self.b_range = (float(b_lo.min()), float(b_hi.max()))
        self.alpha = phase_acceleration_bound(a0, rho, *self.b_range)
        """Largest relative phase acceleration of two satellites at release [rad/s^2]."""
        self.authority = phase_gain(a0, rho) * (b_hi - b_lo)
        """Each satellite's own span of phase acceleration at release [rad/s^2], ``(n,)``
        (:attr:`alpha` for every satellite of a uniform fleet)."""
        self.drift_scale = math.sqrt(0.5 * self.alpha * math.pi)
        """Feature scale of drift rates [rad/s]: the peak drift of a half-orbit move."""
        self.profile, self.daily_scale = density_profile(config)
        """The density factor on the exponential model per day and altitude
        (:func:`density_profile`), and each day's at the release altitude (one 1.0 without a
        ``solar_activity`` series)."""
        self.alpha_max = self.alpha * float(np.max(self.daily_scale))
        """The largest pair bound of the episode [rad/s^2]: :attr:`alpha` on the day of the
        densest atmosphere (:attr:`alpha` without ``solar_activity``)."""
        slots = even_slots(n) if config.target_phases is None else np.array(config.target_phases)
        self.offsets = slots - slots.mean()
        """Each slot's phase about the fleet's mean phase [rad], in release order reversed
        (the first satellite released leads)."""

    @classmethod
    def from_config(cls, config: ConstellationConfig | None = None) -> ConstellationModel:
        return cls(ConstellationConfig() if config is None else config)

    def cap_episode_steps(self, steps: int) -> None:
        self.max_steps = min(self.max_steps, int(steps))

    def day_of(self, step: Any) -> Any:
        """The index into :attr:`daily_scale` of decision ``step`` (the last day holds)."""
        day = np.asarray(step) * self.config.decision_period // 86400
        return np.minimum(day, self.daily_scale.size - 1).astype(np.int64)

    def day_factor(self, step: int) -> float:
        """The density factor of decision ``step``'s day (1.0 without ``solar_activity``)."""
        return float(self.daily_scale[self.day_of(step)])

    def authority_on(self, step: Any) -> NDArray[np.float64]:
        """:attr:`authority` at decision ``step`` (times that day's density factor):
        ``(n,)`` for one step, ``(E, n)`` for an array of ``E`` fleets' steps."""
        if np.ndim(step) == 0:
            return self.authority * self.day_factor(step)
        return self.authority * self.daily_scale[self.day_of(step)][:, None]

    def alpha_on(self, step: int) -> float:
        """The pair bound [rad/s^2] at decision ``step``: :attr:`alpha` times that day's
        density factor (the authority follows the atmosphere; :attr:`alpha` itself
        without ``solar_activity``)."""
        return self.alpha * self.day_factor(step)

    # ------------------------------------------------------------------ batches
    def new_rows(self, e: int) -> FleetRows:
        rows = FleetRows(e, self.n, self.obs_dim)
        for i in range(e):
            self._release(rows, i, None)
        self._observe(rows, np.ones(e, bool))
        return rows

    def draw_row(self, rows: FleetRows, i: int, rng: np.random.Generator, options: dict) -> None:
        self._release(rows, i, rng)

    def _release(self, rows: FleetRows, i: int, rng: np.random.Generator | None) -> None:
        """Satellite k released ``release_spacing_m`` behind satellite k - 1 and
        ``release_altitude_step_m`` above it, scattered by the deployer (none without
        ``rng``)."""
        cfg, n = self.config, self.n
        a0 = R_EARTH + cfg.altitude_m
        scatter = np.zeros(n) if rng is None else rng.normal(0.0, cfg.release_altitude_sigma_m, n)
        rows.a[i] = a0 + cfg.release_altitude_step_m * np.arange(n) + scatter
        rows.u[i] = -(np.arange(n) - 0.5 * (n - 1)) * cfg.release_spacing_m / a0
        rows.charge[i] = cfg.initial_charge
        rows.safe[i] = False
        rows.area[i] = 0.5 * (self.area_lo + self.area_hi)
        rows.offsets[i] = self.offsets[::-1]  # satellite 0 leads: the largest slot phase
        rows.step[i] = 0
        rows.held[i] = 0
        rows.saturated[i] = 0

    def run_rows(
        self,
        rows: FleetRows,
        actions: NDArray[np.float64],
        reset_mask: NDArray[np.bool_],
        step_others: bool,
    ) -> None:
        if step_others:
            self._step(rows, actions, ~reset_mask)
        self._observe(rows, reset_mask)

    def _step(self, rows: FleetRows, actions: NDArray[np.float64], active: NDArray[np.bool_]):
        cfg = self.config
        if not active.any():
            return
        idx = np.flatnonzero(active)
        act = np.asarray(actions, float)[idx]
        clipped = np.clip(act, -1.0, 1.0)
        rows.saturated[idx] = np.sum(clipped != act, axis=1)
        lo, hi = self.area_lo, self.area_hi
        area = lo + 0.5 * (clipped + 1.0) * (hi - lo)
        area = np.where(rows.safe[idx], self.power_area, area)
        rows.area[idx] = area
        b = cfg.drag_coefficient * area / self.mass
        a, u = rows.a[idx].ravel(), rows.u[idx].ravel()
        day = self.day_of(rows.step[idx])
        if self.profile is FLAT_PROFILE:
            scale = np.repeat(cfg.density_scale * self.daily_scale[day], self.n)
        else:  # the day's factor at each satellite's altitude
            factor = profile_factor(self.profile, np.repeat(day, self.n), a - R_EARTH)
            scale = cfg.density_scale * factor
        big = a.size >= PARALLEL_MIN_SATELLITES
        propagate = propagate_mean_elements_parallel if big else propagate_mean_elements
        propagate(a, u, b.ravel(), scale, cfg.integration_step, cfg.substeps)
        rows.a[idx], rows.u[idx] = a.reshape(len(idx), -1), u.reshape(len(idx), -1)
        sunlit = 1.0 - np.arcsin(np.minimum(R_EARTH / rows.a[idx], 1.0)) / math.pi
        projection = np.empty_like(area)
        for (areas, proj), sats in self.power_curves:
            projection[:, sats] = np.interp(area[:, sats], areas, proj)
        power = cfg.panel_power_w * projection * sunlit
        energy = (power - cfg.load_w) * cfg.decision_period / 3600.0  # Wh
        charge = np.clip(rows.charge[idx] + energy / cfg.battery_wh, 0.0, 1.0)
        safe = rows.safe[idx]
        safe = np.where(charge <= 0.0, True, np.where(charge >= cfg.recover_charge, False, safe))
        rows.charge[idx], rows.safe[idx] = charge, safe
        rows.step[idx] += 1
        self._outcome(rows, idx)

    def _outcome(self, rows: FleetRows, idx: NDArray[np.int64]) -> None:
        cfg = self.config
        self._errors(rows, idx)
        err = np.abs(rows.phase_error[idx])
        ok = (err.max(axis=1) < cfg.slot_tolerance) & (
            np.abs(rows.drift_error[idx]).max(axis=1) < cfg.drift_tolerance
        )
        rows.held[idx] = np.where(ok, rows.held[idx] + 1, 0)
        rows.captured[idx] = rows.held[idx] >= cfg.hold_steps
        rows.collision[idx] = rows.min_separation[idx] < cfg.min_separation_m
        rows.reentry[idx] = (rows.a[idx].min(axis=1) - R_EARTH) < cfg.reentry_altitude_m
        finite = np.isfinite(rows.a[idx]).all(axis=1) & np.isfinite(rows.u[idx]).all(axis=1)
        rows.terminated[idx] = (
            rows.captured[idx] | rows.collision[idx] | rows.reentry[idx] | ~finite
        )
        rows.truncated[idx] = ~rows.terminated[idx] & (rows.step[idx] >= self.max_steps)
        track = 1.0 - err.mean(axis=1) / math.pi
        power_ok = 1.0 - 0.5 * rows.safe[idx].mean(axis=1)
        reward = np.where(finite, track * power_ok, 0.0)
        # a capture ends the episode: it earns the rest of the episode at full reward
        # (of the configured length: a max_episode_steps cap changes only the truncation)
        steps = self.config.max_episode_steps
        bonus = np.where(rows.captured[idx], np.maximum(steps - rows.step[idx], 0), 0)
        rows.reward[idx] = reward + bonus

    def _errors(self, rows: FleetRows, idx: NDArray[np.int64]) -> None:
        """Phase errors against the slots (about the fleet's mean phase), relative mean
        motions, and the smallest along-track gap."""
        u = rows.u[idx]
        rel = u - u.mean(axis=1, keepdims=True)
        rows.phase_error[idx] = wrap_angle(rel - rows.offsets[idx])
        motion = np.sqrt(MU_EARTH / rows.a[idx] ** 3)
        rows.drift_error[idx] = motion - motion.mean(axis=1, keepdims=True)
        ordered = np.sort(wrap_angle(rel), axis=1)
        gaps = np.diff(ordered, axis=1, append=ordered[:, :1] + 2.0 * math.pi)
        rows.min_separation[idx] = gaps.min(axis=1) * rows.a[idx].mean(axis=1)

    def _observe(self, rows: FleetRows, starting: NDArray[np.bool_]) -> None:
        idx_start = np.flatnonzero(starting)
        if idx_start.size:
            self._errors(rows, idx_start)
            rows.reward[idx_start] = 0.0
            for flag in (rows.terminated, rows.truncated, rows.captured, rows.collision):
                flag[idx_start] = False
            rows.reentry[idx_start] = False
        e, n = rows.a.shape
        feats = np.zeros((e, n, OBS_PER_SATELLITE))
        spacing = 2.0 * math.pi / n
        rel = wrap_angle(rows.u - rows.u.mean(axis=1, keepdims=True))
        order = np.argsort(-rel, axis=1)  # leader first
        rank = np.argsort(order, axis=1)
        ahead = np.take_along_axis(order, (rank - 1) % n, axis=1)
        behind = np.take_along_axis(order, (rank + 1) % n, axis=1)
        u_ahead = np.take_along_axis(rel, ahead, axis=1)
        u_behind = np.take_along_axis(rel, behind, axis=1)
        motion = rows.drift_error
        feats[..., 0] = rows.phase_error / math.pi
        feats[..., 1] = motion / self.drift_scale
        feats[..., 2] = rows.charge
        feats[..., 3] = (wrap_angle(u_ahead - rel) % (2 * math.pi) - spacing) / spacing
        feats[..., 4] = (wrap_angle(rel - u_behind) % (2 * math.pi) - spacing) / spacing
        feats[..., 5] = (np.take_along_axis(motion, ahead, axis=1) - motion) / self.drift_scale
        feats[..., 6] = (motion - np.take_along_axis(motion, behind, axis=1)) / self.drift_scale
        feats[..., 7] = (rows.step / self.config.max_episode_steps)[:, None]
        feats = np.nan_to_num(feats, nan=0.0, posinf=OBS_BOUND, neginf=-OBS_BOUND)
        rows.obs[:] = np.clip(feats, -OBS_BOUND, OBS_BOUND).reshape(e, -1)

    # ------------------------------------------------------------------ outputs
    @staticmethod
    def rows_observation(rows: FleetRows) -> NDArray[np.float32]:
        return rows.obs.copy()

    @staticmethod
    def rows_outcome(rows: FleetRows):
        return rows.reward.copy(), rows.terminated.copy(), rows.truncated.copy()

    def rows_info(self, rows: FleetRows) -> dict[str, Any]:
        err = np.abs(rows.phase_error)
        info: dict[str, Any] = {
            "t": rows.step * self.config.decision_period,
            "t_days": rows.step * self.config.decision_period / 86400.0,
            "mean_phase_error": err.mean(axis=1),
            "max_phase_error": err.max(axis=1),
            "max_drift_error": np.abs(rows.drift_error).max(axis=1),
            "min_separation_m": rows.min_separation.copy(),
            "min_charge": rows.charge.min(axis=1),
            "min_altitude_m": rows.a.min(axis=1) - R_EARTH,
            "n_safe": rows.safe.sum(axis=1).astype(np.int64),
            "held_days": rows.held * self.config.decision_period / 86400.0,
            "captured": rows.captured.copy(),
            "collision": rows.collision.copy(),
            "reentry": rows.reentry.copy(),
            "saturated": rows.saturated.copy(),
            "phase_error": rows.phase_error.copy(),
            "drift_error": rows.drift_error.copy(),
            "area": rows.area.copy(),
            "charge": rows.charge.copy(),
            "safe": rows.safe.copy(),
        }
        return info

    # ------------------------------------------------------------------ one env
    def new_episode(self) -> FleetRows:
        return self.new_rows(1)

    def start_episode(self, episode: FleetRows, rng: np.random.Generator, options: dict) -> None:
        self._release(episode, 0, rng)
        self._observe(episode, np.ones(1, bool))

    def step_episode(self, episode: FleetRows, action: NDArray[Any]) -> bool:
        a = np.asarray(action, float).reshape(1, self.n)
        if not np.isfinite(a).all():
            return False
        self._step(episode, a, np.ones(1, bool))
        self._observe(episode, np.zeros(1, bool))
        return True

    @staticmethod
    def episode_observation(episode: FleetRows) -> NDArray[np.float32]:
        return episode.obs[0].copy()

    @staticmethod
    def episode_outcome(episode: FleetRows) -> tuple[float, bool, bool]:
        return float(episode.reward[0]), bool(episode.terminated[0]), bool(episode.truncated[0])

    def episode_info(self, episode: FleetRows) -> dict[str, Any]:
        """The single env's info: numpy scalars, and ``(n_satellites,)`` arrays."""
        return {k: v[0] for k, v in self.rows_info(episode).items()}
