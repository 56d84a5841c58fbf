"""Configuration of the differential-drag formation environment (``DragFormation-v0``).

:class:`FormationTask` describes a task (where episodes start, where the follower must go,
whether the density is uncertain); :data:`TASKS` holds the two shipped ones.
:class:`FormationConfig` holds everything else. Both are frozen and validate in
``__post_init__``, raising ``ValueError`` naming the field.

Observation layout (float32; :data:`OBS_INDEX`, SI = feature * :data:`OBS_SCALES`):

=====  ==========================================  =======================
index  feature                                     scale
=====  ==========================================  =======================
0      x, radial                                   :data:`POS_SCALE` 1 km
1      y - y*, along-track error to the target     :data:`POS_SCALE`
2      z, cross-track                              :data:`POS_SCALE`
3:6    x', y', z'                                  :data:`VEL_SCALE` 1 m/s
6      S_eff, normalised to [-1, 1] (clipped)      (S_hi - S_lo) / 2
7      previous command, normalised                (S_hi - S_lo) / 2
8      y*, the target along-track offset           :data:`POS_SCALE`
=====  ==========================================  =======================

``[S_lo, S_hi]`` is the command range (:attr:`FormationConfig.command_range`), centred on
``(S_lo + S_hi) / 2``.
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from seff_gym.dynamics.atmosphere import AtmosphereConfig
from seff_gym.dynamics.earth import MAX_ALTITUDE_M, MIN_ALTITUDE_M, check_altitude
from seff_gym.dynamics.relative_orbit import circular_speed, mean_motion, ss_c
from seff_gym.engine.geometry import Satellite
from seff_gym.envs.attitude.config import MAX_EPISODE_STEPS, EnvConfig, achievable_area_range
from seff_gym.validation import finite as _finite
from seff_gym.validation import positive as _positive
from seff_gym.validation import valid

__all__ = [
    "POS_SCALE",
    "VEL_SCALE",
    "OBS_INDEX",
    "OBS_DIM",
    "OBS_BOUND",
    "INNER_LOOPS",
    "DYNAMICS",
    "IDEAL_LAG_S",
    "IDEAL_SLEW_RATE",
    "FormationTask",
    "TASKS",
    "FormationConfig",
    "resolve_controller",
]

POS_SCALE: float = 1000.0
"""Position scale of the observation [m]."""

VEL_SCALE: float = 1.0
"""Velocity scale of the observation [m/s] (1 km of in-plane motion is about 1.1 m/s)."""

OBS_INDEX: dict[str, int | slice] = {
    "position": slice(0, 3),
    "velocity": slice(3, 6),
    "area": 6,
    "previous_command": 7,
    "target": 8,
}
"""Where each feature sits in the observation (the position is relative to the target)."""

OBS_DIM: int = 9
OBS_BOUND: float = 100.0
"""Box bound of the scaled position and velocity features (clipped beyond)."""

INNER_LOOPS: tuple[str, ...] = ("ideal", "attitude")
DYNAMICS: tuple[str, ...] = ("hcw", "ss")

IDEAL_LAG_S: float = 5.0
"""Time constant [s] of the ``'ideal'`` inner loop, measured by
:func:`~seff_gym.envs.formation.inner_loop.measure_inner_loop` on the ``'attitude'`` loop under the
paper's backstepping tracking law (``baselines.BacksteppingTracking``, paper CubeSat, 10 s
command smoothstep): 5.02 s from the integral of the error after a 10 %-of-range step.
Almost all of it is the smoothstep's own ``rise_time / 2``: the law tracks it closely."""

IDEAL_SLEW_RATE: float = 6.3e-3
"""Slew-rate limit [m^2/s] of the ``'ideal'`` inner loop, measured like :data:`IDEAL_LAG_S`:
6.30e-3 m^2/s, the mean rate between the 10 % and 90 % crossings of a step from 10 % to
90 % of the range."""


def _range(name: str, value: Any, lower: float = 0.0) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a (min, max) pair, got {value!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lower <= lo <= hi):
        raise ValueError(f"{name} must be finite with {lower} <= min <= max, got {value!r}")
    return lo, hi


@dataclass(frozen=True)
class FormationTask:
    """Where an episode starts and where the follower must go (along-track, LVLH).

    Parameters
    ----------
    name : str
        Label.
    target_range : (float, float)
        Magnitude range [m] of the target along-track offset ``y*`` (sign random).
    start_range : (float, float)
        Magnitude range [m] of the initial along-track error ``y0 - y*`` (sign random).
    radial_std : float
        Std of the initial radial offset [m].
    drift_std : float
        Std of the initial drift-condition error ``y' + 2 n x`` [m/s] (the along-track
        drift rate is ``-3`` times it).
    density_uncertainty : bool
        Whether the true density differs from the nominal one by an unknown per-episode
        scale and a slow Ornstein-Uhlenbeck factor (:class:`FormationConfig`).
    """

    name: str
    target_range: tuple[float, float] = (0.0, 0.0)
    start_range: tuple[float, float] = (2000.0, 8000.0)
    radial_std: float = 10.0
    drift_std: float = 1e-3
    density_uncertainty: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"name must be a non-empty string, got {self.name!r}")
        object.__setattr__(self, "target_range", _range("target_range", self.target_range))
        object.__setattr__(self, "start_range", _range("start_range", self.start_range))
        for name in ("radial_std", "drift_std"):
            v = _finite(name, getattr(self, name))
            if v < 0:
                raise ValueError(f"{name} must be >= 0, got {v!r}")
            object.__setattr__(self, name, v)
        if not isinstance(self.density_uncertainty, (bool, np.bool_)):
            raise ValueError(
                f"density_uncertainty must be a bool, got {self.density_uncertainty!r}"
            )
        object.__setattr__(self, "density_uncertainty", bool(self.density_uncertainty))


TASKS: dict[str, FormationTask] = {
    "rendezvous": FormationTask("rendezvous", (0.0, 0.0), (2000.0, 8000.0)),
    "station_keeping": FormationTask(
        "station_keeping", (500.0, 2000.0), (0.0, 100.0), density_uncertainty=True
    ),
    "mixed": FormationTask("mixed", (0.0, 2000.0), (0.0, 8000.0), density_uncertainty=True),
}
"""The shipped tasks: along-track rendezvous from 2-8 km to the leader, and
station-keeping at a 0.5-2 km offset (started within 100 m of it) under density
uncertainty; ``mixed`` (for training) spans both: a 0-2 km target, a 0-8 km start error,
density uncertainty."""


def check_task(name: str, value: Any) -> FormationTask:
    if isinstance(value, FormationTask):
        return value
    if isinstance(value, str) and value in TASKS:
        return TASKS[value]
    raise ValueError(f"{name} must be one of {tuple(TASKS)} or a FormationTask, got {value!r}")


def resolve_controller(spec: Any, inner: EnvConfig) -> Any:
    """An inner controller object from ``spec``.

    ``spec`` is an object with ``predict(obs)``, a class, or a ``"module:attribute"`` string
    naming one (imported here, lazily: ``seff_gym`` itself never imports ``baselines``).
    Classes are built with ``cls.from_config(inner)`` when they have it, else ``cls()``.
    """
    if isinstance(spec, str):
        module, _, attr = spec.partition(":")
        if not module or not attr:
            raise ValueError(f"inner_controller must look like 'module:attribute', got {spec!r}")
        try:
            spec = getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError) as exc:
            raise ValueError(f"inner_controller: cannot import {spec!r}: {exc}") from exc
    if isinstance(spec, type):
        spec = spec.from_config(inner) if hasattr(spec, "from_config") else spec()
    if not callable(getattr(spec, "predict", None)):
        raise ValueError(f"inner_controller must have a predict(obs) method, got {spec!r}")
    return spec


_POSITIVE_FIELDS: tuple[str, ...] = (
    "drag_coefficient",
    "leader_mass",
    "control_period",
    "episode_seconds",
    "lag_time_constant",
    "slew_rate",
    "rise_time",
    "density_tau",
    "position_scale",
    "lost_distance",
)
"""The :class:`FormationConfig` fields that must be finite and > 0, in checking order."""


@dataclass(frozen=True)
class FormationConfig:
    """Everything that defines a :class:`~seff_gym.envs.formation.env.FormationEnv`.

    Parameters
    ----------
    altitude_m : float
        Altitude of the leader's circular orbit [m] (>= 100 km; default 400 km).
    inclination_deg : float
        Inclination [deg] (only the Schweighart-Sedwick model uses it).
    dynamics : {"hcw", "ss"}
        Hill-Clohessy-Wiltshire or Schweighart-Sedwick (J2) relative dynamics.
    atmosphere : AtmosphereConfig or dict
        Density model (default: Vallado's exponential table).
    drag_coefficient : float
        C_D of both satellites (2.2).
    inner : EnvConfig or None
        The follower's attitude model (satellite, torque limit, RK4 step and inner control
        period); default ``EnvConfig()``: the paper's CubeSat.
    follower_mass : float or None
        [kg]; None: the satellite's mass (3 kg for the paper's CubeSat).
    leader_mass : float
        [kg] (3 kg).
    leader_area : float or None
        The leader's constant drag area [m^2]; None: the middle of the follower's
        achievable range, so the follower can drift either way at equal authority.
    control_period : float
        Outer control period [s] (60 s: 1/92 of an orbit, several inner-loop settling
        times).
    episode_seconds : float
        Episode length [s] (2 days: a 8 km rendezvous takes about one, see docs).
    task : str or FormationTask
        ``'rendezvous'`` or ``'station_keeping'`` (:data:`TASKS`), or a task.
    inner_loop : {"ideal", "attitude"}
        ``'ideal'``: S_eff follows the command through a first-order lag with a slew-rate
        limit; ``'attitude'``: the full attitude simulation under ``inner_controller``.
    inner_controller : object, class, str or None
        Required for ``'attitude'``: an object with SB3-style ``predict(obs)`` on the
        tracking env's observation, or a ``"module:attribute"`` name such as
        ``"baselines:BacksteppingTracking"`` (:func:`resolve_controller`).
    lag_time_constant, slew_rate : float
        The ideal inner loop [s], [m^2/s] (defaults measured, :data:`IDEAL_LAG_S`).
    rise_time : float
        Duration [s] of the quintic smoothstep that shapes each new command into the
        attitude loop's reference (``'attitude'`` mode).
    density_sigma, density_tau : float
        Stationary std of the log-density Ornstein-Uhlenbeck factor and its correlation
        time [s], in tasks with density uncertainty (0.2, 3 h).
    density_scale_range : (float, float)
        Range of the unknown per-episode density scale (log-uniform), same tasks.
    position_scale : float
        Width ``L`` [m] of the reward's tracking kernel.
    command_weight : float
        Share of the reward for not changing the command, in [0, 1).
    lost_distance : float
        The episode terminates when the follower is farther than this from the target [m].
    command_margin : float
        Fraction of ``S_max - S_min`` kept free at both ends of the command range (0.05,
        as the tracking env's ``reference_margin``): at the range's ends the area's
        gradient ``G`` vanishes and the attitude law cannot converge onto them.
    """

    altitude_m: float = field(
        default=400e3, metadata=valid(MIN_ALTITUDE_M, MAX_ALTITUDE_M, unit="m")
    )
    inclination_deg: float = field(default=51.6, metadata=valid(unit="deg"))
    dynamics: str = "hcw"
    atmosphere: AtmosphereConfig = field(default_factory=AtmosphereConfig)
    drag_coefficient: float = field(default=2.2, metadata=valid(0, low_open=True))
    inner: EnvConfig | None = None
    follower_mass: float | None = field(
        default=None, metadata=valid(0, low_open=True, unit="kg", note="or None")
    )
    leader_mass: float = field(default=3.0, metadata=valid(0, low_open=True, unit="kg"))
    leader_area: float | None = field(
        default=None, metadata=valid(0, low_open=True, unit="m^2", note="or None")
    )
    control_period: float = field(default=60.0, metadata=valid(0, low_open=True, unit="s"))
    episode_seconds: float = field(
        default=2 * 86400.0,
        metadata=valid(0, low_open=True, unit="s", note=f"1 to {MAX_EPISODE_STEPS} periods"),
    )
    task: Any = "rendezvous"
    inner_loop: str = "ideal"
    inner_controller: Any = field(default=None, compare=False)
    lag_time_constant: float = field(
        default=IDEAL_LAG_S, metadata=valid(0, low_open=True, unit="s")
    )
    slew_rate: float = field(
        default=IDEAL_SLEW_RATE, metadata=valid(0, low_open=True, unit="m^2/s")
    )
    rise_time: float = field(
        default=10.0,
        metadata=valid(0, low_open=True, unit="s", note="<= control_period with 'attitude'"),
    )
    density_sigma: float = field(default=0.2, metadata=valid(0))
    density_tau: float = field(default=3 * 3600.0, metadata=valid(0, low_open=True, unit="s"))
    density_scale_range: tuple[float, float] = (0.7, 1.4)
    position_scale: float = field(default=100.0, metadata=valid(0, low_open=True, unit="m"))
    command_weight: float = field(default=0.05, metadata=valid(0, 1, high_open=True))
    lost_distance: float = field(default=50e3, metadata=valid(0, low_open=True, unit="m"))
    command_margin: float = field(default=0.05, metadata=valid(0, 0.5, high_open=True))

    def __post_init__(self) -> None:
        self._check_orbit()
        self._check_modes()
        self._check_models()
        self._check_physical()
        self._check_density_uncertainty()
        self._check_reward()
        self._check_task_and_timing()
        self._check_attitude_loop()
        self._check_follower_mass()

    # ------------------------------------------------------------------ validation
    # One validator per field group, called in this order by ``__post_init__``: the later
    # groups read the fields the earlier ones have checked (the attitude loop reads
    # ``inner`` and ``control_period``). Each stores the normalised values.

    def _set(self, name: str, value: Any) -> None:
        object.__setattr__(self, name, value)

    def _check_orbit(self) -> None:
        """``altitude_m`` (within :data:`MIN_ALTITUDE_M`, :data:`MAX_ALTITUDE_M`) and
        ``inclination_deg``."""
        self._set("altitude_m", check_altitude("altitude_m", self.altitude_m))
        self._set("inclination_deg", _finite("inclination_deg", self.inclination_deg))

    def _check_modes(self) -> None:
        """``dynamics`` and ``inner_loop``: one of their names."""
        if self.dynamics not in DYNAMICS:
            raise ValueError(f"dynamics must be one of {DYNAMICS}, got {self.dynamics!r}")
        if self.inner_loop not in INNER_LOOPS:
            raise ValueError(f"inner_loop must be one of {INNER_LOOPS}, got {self.inner_loop!r}")

    def _check_models(self) -> None:
        """``atmosphere`` (from a dict) and ``inner`` (None: ``EnvConfig()``)."""
        atm = self.atmosphere
        if isinstance(atm, dict):
            try:
                atm = AtmosphereConfig(**atm)
            except TypeError as exc:
                raise ValueError(f"atmosphere: {exc}") from None
        if not isinstance(atm, AtmosphereConfig):
            raise ValueError(f"atmosphere must be an AtmosphereConfig or dict, got {atm!r}")
        self._set("atmosphere", atm)
        inner = EnvConfig() if self.inner is None else self.inner
        if not isinstance(inner, EnvConfig):
            raise ValueError(f"inner must be an EnvConfig or None, got {inner!r}")
        self._set("inner", inner)

    def _check_physical(self) -> None:
        """The fields that must be > 0: masses, areas, times, scales (the optional ones when
        given)."""
        for name in _POSITIVE_FIELDS:
            self._set(name, _positive(name, getattr(self, name)))
        for name in ("follower_mass", "leader_area"):
            if getattr(self, name) is not None:
                self._set(name, _positive(name, getattr(self, name)))

    def _check_density_uncertainty(self) -> None:
        """``density_sigma`` >= 0 and ``density_scale_range`` > 0."""
        sigma = _finite("density_sigma", self.density_sigma)
        if sigma < 0:
            raise ValueError(f"density_sigma must be >= 0, got {sigma!r}")
        self._set("density_sigma", sigma)
        lo, hi = _range("density_scale_range", self.density_scale_range)
        if lo <= 0:
            raise ValueError(f"density_scale_range must be > 0, got {self.density_scale_range!r}")
        self._set("density_scale_range", (lo, hi))

    def _check_reward(self) -> None:
        """``command_weight`` in [0, 1) and ``command_margin`` in [0, 0.5)."""
        w = _finite("command_weight", self.command_weight)
        if not 0.0 <= w < 1.0:
            raise ValueError(f"command_weight must be in [0, 1), got {w!r}")
        self._set("command_weight", w)
        margin = _finite("command_margin", self.command_margin)
        if not 0.0 <= margin < 0.5:
            raise ValueError(f"command_margin must be in [0, 0.5), got {margin!r}")
        self._set("command_margin", margin)

    def _check_task_and_timing(self) -> None:
        """``task`` (a name or a FormationTask) and an episode of one to
        :data:`~seff_gym.envs.attitude.config.MAX_EPISODE_STEPS` steps."""
        self._set("task", check_task("task", self.task))
        if self.control_period > self.episode_seconds:
            raise ValueError("episode_seconds must be at least one control period")
        if self.max_episode_steps > MAX_EPISODE_STEPS:
            raise ValueError(
                f"episode_seconds={self.episode_seconds!r} at a control period of "
                f"{self.control_period} s is {self.max_episode_steps} steps per episode; "
                f"at most {MAX_EPISODE_STEPS}"
            )

    def _check_attitude_loop(self) -> None:
        """In ``'attitude'`` mode: an inner controller, a control period that is a multiple
        of the inner one, and a command smoothstep no longer than it."""
        if self.inner_loop != "attitude":
            return
        if self.inner_controller is None:
            raise ValueError(
                "inner_controller is required with inner_loop='attitude' (seff_gym does "
                "not import baselines): pass e.g. 'baselines:BacksteppingTracking'"
            )
        inner_period = self.inner.control_period
        ratio = self.control_period / inner_period
        if abs(ratio - round(ratio)) > 1e-9:
            raise ValueError(
                f"control_period must be a multiple of the inner control period "
                f"{inner_period} s in 'attitude' mode, got {self.control_period!r}"
            )
        if self.rise_time > self.control_period:
            raise ValueError("rise_time must not exceed control_period")

    def _check_follower_mass(self) -> None:
        """``follower_mass`` may be None only when the satellite has a mass."""
        if self.follower_mass is None and not self.build_satellite().mass > 0:
            raise ValueError("follower_mass is required: the satellite has no mass")

    # ------------------------------------------------------------------ derived values
    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names accepted as keyword overrides (``gym.make(id, altitude_m=...)``)."""
        return tuple(f.name for f in fields(cls) if f.init)

    def build_satellite(self) -> Satellite:
        """The follower (the inner EnvConfig's satellite)."""
        return self.inner.build_satellite()

    @property
    def area_range(self) -> tuple[float, float]:
        """The follower's achievable ``(S_min, S_max)`` [m^2]."""
        return achievable_area_range(self.build_satellite())

    @property
    def command_range(self) -> tuple[float, float]:
        """Areas [m^2] that the actions -1 and +1 command: the achievable range less
        ``command_margin`` at both ends."""
        s_min, s_max = self.area_range
        m = self.command_margin * (s_max - s_min)
        return s_min + m, s_max - m

    @property
    def follower_mass_kg(self) -> float:
        """``follower_mass`` or the satellite's mass [kg]."""
        return float(self.follower_mass or self.build_satellite().mass)

    @property
    def leader_area_m2(self) -> float:
        """``leader_area`` or the middle of the follower's range [m^2]."""
        if self.leader_area is not None:
            return self.leader_area
        s_min, s_max = self.area_range
        return 0.5 * (s_min + s_max)

    @property
    def mean_motion(self) -> float:
        """Mean motion of the reference orbit [rad/s]."""
        return mean_motion(self.altitude_m)

    @property
    def orbital_speed(self) -> float:
        """Circular orbital speed [m/s]."""
        return circular_speed(self.altitude_m)

    @property
    def ss_c(self) -> float:
        """Schweighart-Sedwick ``c`` (1 for HCW)."""
        if self.dynamics == "hcw":
            return 1.0
        return ss_c(self.altitude_m, math.radians(self.inclination_deg))

    @property
    def nominal_density(self) -> float:
        """Model density at the orbit's altitude [kg/m^3] (what a controller assumes)."""
        return float(self.atmosphere.density(self.altitude_m))

    @property
    def max_episode_steps(self) -> int:
        """Outer steps per episode."""
        return int(math.ceil(self.episode_seconds / self.control_period - 1e-9))

    def drag_authority(self) -> tuple[float, float]:
        """Relative along-track acceleration [m/s^2] at both ends of the command range."""
        k = 0.5 * self.nominal_density * self.orbital_speed**2 * self.drag_coefficient
        s_l = self.leader_area_m2 / self.leader_mass
        return tuple(-k * (s / self.follower_mass_kg - s_l) for s in self.command_range)

    def time_scales(self) -> dict[str, float]:
        """The anchors of the task (SI unless the key says otherwise).

        ``orbital_period_min``; ``orbital_speed``; ``nominal_density``; ``authority``, the
        relative along-track acceleration at either end of the command range (symmetric
        with the default leader area); ``min_time_2km_h`` and ``min_time_8km_h``, the
        bang-bang minimum time of the mean along-track double integrator
        ``ybar'' = -3 u`` over 2 and 8 km (``2 sqrt(d / (3 U))``, oscillation ignored);
        ``decay_leader_m_per_day``, the leader's altitude loss rate.
        """
        from seff_gym.dynamics.relative_orbit import decay_rate

        lo, hi = self.drag_authority()
        u = min(abs(lo), abs(hi))
        decay = decay_rate(
            self.nominal_density,
            self.altitude_m,
            self.drag_coefficient,
            self.leader_area_m2,
            self.leader_mass,
        )
        return {
            "orbital_period_min": 2.0 * math.pi / self.mean_motion / 60.0,
            "orbital_speed": self.orbital_speed,
            "nominal_density": self.nominal_density,
            "authority": u,
            "min_time_2km_h": 2.0 * math.sqrt(2000.0 / (3.0 * u)) / 3600.0,
            "min_time_8km_h": 2.0 * math.sqrt(8000.0 / (3.0 * u)) / 3600.0,
            "decay_leader_m_per_day": -decay * 86400.0,
        }
