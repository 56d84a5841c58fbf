"""Configuration of ``DragConstellation-v0``: plain, frozen, validated data.

Defaults: 12 satellites of the paper's CubeSat (3 kg, S_eff 100-608 cm^2, C_D 2.2) released
together at 510 km (Planet's Flock 2p altitude), 2 km apart along the track; decisions
every hour; slots evenly spaced around the orbit; at most 180 days.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from functools import cached_property
from typing import Any

import numpy as np

from seff_gym.dynamics.earth import MAX_ALTITUDE_M, MIN_ALTITUDE_M, R_EARTH, check_altitude
from seff_gym.engine.geometry import Satellite
from seff_gym.envs.attitude.config import MAX_EPISODE_STEPS, EnvConfig
from seff_gym.validation import finite, finite_array, integer, non_negative, positive, valid

__all__ = [
    "DAY",
    "MAX_ACTION_LEVELS",
    "MAX_SATELLITES",
    "OBS_PER_SATELLITE",
    "OBS_BOUND",
    "ConstellationConfig",
]

DAY: float = 86400.0
"""Seconds in a day."""

MAX_SATELLITES: int = 256
"""Most satellites in one constellation (Planet's simulations phased 100)."""

MAX_ACTION_LEVELS: int = 256
"""Most levels of a discrete command (``action_levels``)."""

OBS_PER_SATELLITE: int = 8
"""Features per satellite (see :class:`~seff_gym.envs.constellation.env.ConstellationEnv`)."""

OBS_BOUND: float = 10.0
"""Box bound of the scaled features (values beyond are clipped)."""


def _check_activity(value: Any) -> dict[str, tuple[float, ...]]:
    """``solar_activity`` as equal-length tuples of daily values (ValueError naming it)."""
    if not isinstance(value, dict) or not {"f107", "ap"} <= set(value):
        raise ValueError(
            f"solar_activity must be None or a dict with 'f107' and 'ap' series, got {value!r}"
        )
    unknown = set(value) - {"f107", "f107a", "ap"}
    if unknown:
        raise ValueError(f"solar_activity: unknown keys {sorted(unknown)} (f107, f107a, ap)")
    out = {}
    for key, series in value.items():
        arr = finite_array(f"solar_activity['{key}']", series)
        if arr.ndim != 1 or arr.size < 1 or arr.size > 100_000:
            raise ValueError(f"solar_activity['{key}'] must be a list of daily values")
        low, high = (0.0, 400.0) if key == "ap" else (1e-9, 1000.0)
        if np.any(arr < low) or np.any(arr > high):
            raise ValueError(f"solar_activity['{key}'] values must be in [{low:g}, {high:g}]")
        out[key] = tuple(arr.tolist())
    if len({len(v) for v in out.values()}) != 1:
        raise ValueError("solar_activity: the series must have one value per day each")
    return out


@dataclass(frozen=True)
class ConstellationConfig:
    """Everything that defines a constellation phasing episode (SI units, radians).

    Parameters
    ----------
    n_satellites : int
        Fleet size, 2 to :data:`MAX_SATELLITES` (default 12).
    satellite : None, str, Satellite, or a sequence of ``n_satellites`` of these
        Every satellite's geometry and mass (the attitude envs' ``satellite``: None is
        the paper's CubeSat, a gallery name, a geometry file), or one per satellite in
        release order (a heterogeneous fleet); each one's achievable S_eff range is its
        drag-area command range.
    mass : float, None, or a sequence of ``n_satellites`` floats
        Mass [kg] of every satellite, or of each; None: the satellites' own.
    drag_coefficient : float
        ``C_D`` (default 2.2).
    altitude_m : float
        Release altitude [m] (default 510 km).
    density_scale : float
        Factor on the exponential density (default 1).
    release_spacing_m : float
        Along-track distance between consecutive satellites at release [m].
    release_altitude_step_m : float
        Satellite k is released this much higher than satellite k - 1 [m] (the deployer's
        sequence: each later one drifts back from the one before, so the fleet spreads
        without crossing).
    release_altitude_sigma_m : float
        1-sigma scatter of the release semi-major axes [m] on top of the step.
    decision_period : float
        Time between commands [s] (default 1 h).
    integration_step : float
        RK4 step of the mean elements [s]; must divide ``decision_period``.
    episode_seconds : float
        Truncation [s] (default 180 days).
    slot_tolerance : float
        Capture: every phase error below this [rad] (default 0.5 deg) ...
    drift_tolerance : float
        ... and every relative mean motion below this [rad/s] ...
    hold_seconds : float
        ... for this long [s] (default 2 days) ends the episode (success).
    min_separation_m : float
        Two satellites closer than this along the track end the episode (collision risk).
    reentry_altitude_m : float
        A satellite below this altitude ends the episode.
    battery_wh, panel_power_w, load_w : float
        Battery capacity [Wh], panel power at normal incidence [W], constant load [W].
    initial_charge : float
        State of charge at release, in (0, 1].
    recover_charge : float
        A satellite whose battery ran empty points its panels for power (the area of
        the best projection) until its charge is back above this.
    target_phases : None or n_satellites angles
        The slots [rad], satellite k (in release order) to ``target_phases[k]``, relative
        to the fleet's mean phase (their mean is removed); None: evenly spaced.
    solar_activity : None or dict
        None: the exponential density (the light default). A dict of daily series
        ``{"f107": [...], "ap": [...]}`` (sfu; the Ap index), optionally ``"f107a"`` (the
        81-day mean; default: the series' running mean): each day's density is NRLMSIS
        2.1's under that day's activity (the ``[atmosphere]`` extra) at every altitude
        from the re-entry altitude to 20 km above the release, as a factor on the
        exponential model sampled every 5 km (log-linear between the nodes); the last
        day holds beyond the series.
    action_levels : None or int
        None: continuous commands, ``Box(-1, 1)`` per satellite (the default). An integer
        ``L`` in 2 .. :data:`MAX_ACTION_LEVELS`: discrete commands,
        ``MultiDiscrete([L] * n_satellites)``, level ``i`` commanding ``2 i / (L - 1) - 1``
        of the range: 2 is the high/low drag of Planet's and Foster et al.'s bang-bang (0
        low, 1 high), 3 adds the mid area.
    """

    n_satellites: int = field(default=12, metadata=valid(2, MAX_SATELLITES, integer=True))
    satellite: Any = None
    mass: Any = field(
        default=None,
        metadata=valid(0, low_open=True, unit="kg", note="or None, or one per satellite"),
    )
    drag_coefficient: float = field(default=2.2, metadata=valid(0, low_open=True))
    altitude_m: float = field(
        default=510e3,
        metadata=valid(MIN_ALTITUDE_M, MAX_ALTITUDE_M, unit="m", note="above reentry_altitude_m"),
    )
    density_scale: float = field(default=1.0, metadata=valid(0, low_open=True))
    release_spacing_m: float = field(
        default=2e3,
        metadata=valid(0, low_open=True, unit="m", note="the fleet must not wrap around the orbit"),
    )
    release_altitude_step_m: float = field(default=2.0, metadata=valid(0, unit="m"))
    release_altitude_sigma_m: float = field(default=0.5, metadata=valid(0, unit="m"))
    decision_period: float = field(default=3600.0, metadata=valid(0, low_open=True, unit="s"))
    integration_step: float = field(
        default=600.0, metadata=valid(0, low_open=True, unit="s", note="divides decision_period")
    )
    episode_seconds: float = field(
        default=180 * DAY,
        metadata=valid(0, low_open=True, unit="s", note=f"at most {MAX_EPISODE_STEPS} decisions"),
    )
    slot_tolerance: float = field(
        default=math.radians(0.5), metadata=valid(0, low_open=True, unit="rad")
    )
    drift_tolerance: float = field(default=1e-8, metadata=valid(0, low_open=True, unit="rad/s"))
    hold_seconds: float = field(default=2 * DAY, metadata=valid(0, low_open=True, unit="s"))
    min_separation_m: float = field(default=500.0, metadata=valid(0, unit="m"))
    reentry_altitude_m: float = field(
        default=200e3,
        metadata=valid(MIN_ALTITUDE_M, unit="m", note="below altitude_m"),
    )
    battery_wh: float = field(default=20.0, metadata=valid(0, low_open=True, unit="Wh"))
    panel_power_w: float = field(default=16.0, metadata=valid(0, low_open=True, unit="W"))
    load_w: float = field(default=3.0, metadata=valid(0, unit="W"))
    initial_charge: float = field(default=0.8, metadata=valid(0, low_open=True, high=1.0))
    recover_charge: float = field(default=0.3, metadata=valid(0, low_open=True, high=1.0))
    target_phases: Any = None
    solar_activity: Any = None
    action_levels: int | None = field(
        default=None, metadata=valid(2, MAX_ACTION_LEVELS, integer=True, note="or None")
    )

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "n_satellites", integer("n_satellites", self.n_satellites, 2, MAX_SATELLITES))
        if isinstance(self.satellite, (list, tuple)):
            if len(self.satellite) != self.n_satellites:
                raise ValueError(
                    f"satellite: a fleet of {self.n_satellites} needs one geometry per "
                    f"satellite, got {len(self.satellite)}"
                )
            for k, s in enumerate(self.satellite):
                if s is not None and not isinstance(s, (str, Satellite)):
                    raise ValueError(
                        f"satellite[{k}] must be None, a name, a path or a Satellite, got {s!r}"
                    )
            set_(self, "satellite", tuple(self.satellite))
        elif self.satellite is not None and not isinstance(self.satellite, (str, Satellite)):
            raise ValueError(
                f"satellite must be None, a name, a path, a Satellite or a sequence of them, "
                f"got {self.satellite!r}"
            )
        if isinstance(self.mass, (list, tuple, np.ndarray)):
            masses = finite_array("mass", self.mass, (self.n_satellites,))
            set_(self, "mass", tuple(positive(f"mass[{k}]", m) for k, m in enumerate(masses)))
        elif self.mass is not None:
            set_(self, "mass", positive("mass", self.mass))
        for name in (
            "drag_coefficient",
            "density_scale",
            "release_spacing_m",
            "decision_period",
            "integration_step",
            "episode_seconds",
            "slot_tolerance",
            "drift_tolerance",
            "hold_seconds",
            "battery_wh",
            "panel_power_w",
        ):
            set_(self, name, positive(name, getattr(self, name)))
        for name in (
            "release_altitude_step_m",
            "release_altitude_sigma_m",
            "min_separation_m",
            "load_w",
        ):
            set_(self, name, non_negative(name, getattr(self, name)))
        alt = check_altitude("altitude_m", self.altitude_m)
        set_(self, "altitude_m", alt)
        reentry = finite("reentry_altitude_m", self.reentry_altitude_m)
        if not MIN_ALTITUDE_M <= reentry < alt:
            raise ValueError(
                f"reentry_altitude_m must be in [{MIN_ALTITUDE_M:.0f}, altitude_m), got {reentry!r}"
            )
        set_(self, "reentry_altitude_m", reentry)
        for name in ("initial_charge", "recover_charge"):
            v = finite(name, getattr(self, name))
            if not 0.0 < v <= 1.0:
                raise ValueError(f"{name} must be in (0, 1], got {v!r}")
            set_(self, name, v)
        if self.solar_activity is not None:
            set_(self, "solar_activity", _check_activity(self.solar_activity))
        if self.action_levels is not None:
            levels = integer("action_levels", self.action_levels, 2, MAX_ACTION_LEVELS)
            set_(self, "action_levels", levels)
        if self.target_phases is not None:
            phases = finite_array("target_phases", self.target_phases, (self.n_satellites,))
            set_(self, "target_phases", tuple(phases.tolist()))
        ratio = self.decision_period / self.integration_step
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError(
                f"integration_step must divide decision_period ({self.decision_period} s), "
                f"got {self.integration_step!r}"
            )
        if self.max_episode_steps > MAX_EPISODE_STEPS:
            raise ValueError(
                f"episode_seconds={self.episode_seconds!r} is {self.max_episode_steps} decisions; "
                f"at most {MAX_EPISODE_STEPS}"
            )
        spread = self.release_spacing_m * (self.n_satellites - 1)
        if spread >= 2 * math.pi * (R_EARTH + alt):
            raise ValueError("release_spacing_m: the fleet would wrap around the orbit")

    @property
    def substeps(self) -> int:
        """RK4 steps per decision."""
        return int(round(self.decision_period / self.integration_step))

    @property
    def max_episode_steps(self) -> int:
        """Decisions per episode."""
        return int(math.ceil(self.episode_seconds / self.decision_period - 1e-9))

    @property
    def hold_steps(self) -> int:
        """Decisions a capture must hold to end the episode."""
        return max(1, int(math.ceil(self.hold_seconds / self.decision_period - 1e-9)))

    @property
    def heterogeneous(self) -> bool:
        """True when the satellites are given one by one (``satellite`` or ``mass`` a
        sequence)."""
        return isinstance(self.satellite, tuple) or isinstance(self.mass, tuple)

    @cached_property
    def satellite_model(self) -> Satellite:
        """The satellite of a uniform fleet (loaded as the attitude envs load it);
        :attr:`satellite_models` has one per satellite."""
        if isinstance(self.satellite, tuple):
            raise ValueError("satellite_model: this fleet has one per satellite (satellite_models)")
        return EnvConfig(satellite=self.satellite).satellite_model

    @cached_property
    def satellite_models(self) -> tuple[Satellite, ...]:
        """Each satellite's geometry, in release order; satellites given the same entry
        share one loaded :class:`Satellite`."""
        if not isinstance(self.satellite, tuple):
            return (self.satellite_model,) * self.n_satellites
        loaded: dict[Any, Satellite] = {}
        keys = [id(s) if isinstance(s, Satellite) else s for s in self.satellite]
        for key, spec in zip(keys, self.satellite, strict=True):
            if key not in loaded:
                loaded[key] = EnvConfig(satellite=spec).satellite_model
        return tuple(loaded[k] for k in keys)

    @property
    def satellite_mass(self) -> float:
        """``mass``, or the satellite's, of a uniform fleet (ValueError if neither is
        known); :attr:`satellite_masses` has one per satellite."""
        if self.heterogeneous:
            raise ValueError("satellite_mass: this fleet has one per satellite (satellite_masses)")
        if self.mass is not None:
            return self.mass
        m = float(self.satellite_model.mass)
        if not m > 0:
            raise ValueError("mass is required: the satellite has no mass")
        return m

    @property
    def satellite_masses(self) -> np.ndarray:
        """Each satellite's mass [kg] (``mass``, or the satellite's), ``(n_satellites,)``."""
        if not self.heterogeneous:
            return np.full(self.n_satellites, self.satellite_mass)
        if isinstance(self.mass, tuple):
            return np.array(self.mass, float)
        if self.mass is not None:
            return np.full(self.n_satellites, float(self.mass))
        masses = np.array([float(s.mass) for s in self.satellite_models])
        missing = np.flatnonzero(~(masses > 0))
        if missing.size:
            raise ValueError(
                f"mass is required: satellites {missing.tolist()} have no mass of their own"
            )
        return masses

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names accepted as keyword overrides (``gym.make(id, n_satellites=...)``)."""
        return tuple(f.name for f in fields(cls) if f.init)
