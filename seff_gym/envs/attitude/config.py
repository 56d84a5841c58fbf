"""Configuration of the S_eff environments: plain, frozen, validated data.

:class:`EnvConfig` holds everything that defines an environment (satellite, directions,
actuator limit, integration, episode, reference, initial state, observation and reward);
:class:`RewardConfig` holds the reward weights. Both validate in ``__post_init__`` and raise
``ValueError`` naming the offending field. Defaults follow the paper (docs/physics.md, "The paper's
simulations"): ``h = 0.01`` s RK4, 40 s episodes, ``v^i = [1, 0, 0]``,
``k^i = [0, 1, 1]/sqrt 2``, ``q0 = [0.96, 0.14, 0.20, 0.14]`` normalised, ``w0 = 0``.

The observation layout is fixed (the backstepping baselines decode it); its index map and
scale constants live here so that other modules can import them:

======  ==========================  ==========================================
index   content                     scale
======  ==========================  ==========================================
0:4     q = [eta, eps] (eta >= 0)   1
4:7     w (body rate)               :data:`W_SCALE` = 0.1 rad/s
7       e_e = S_d - S_eff           :data:`AREA_SCALE` = 1e-2 m^2 (100 cm^2)
8       e_s (Sun error, 0..2)       1 (also present in the tracking env)
9       S_d                         :data:`AREA_SCALE`
10      S_d'                        :data:`AREA_RATE_SCALE` = 1e-2 m^2/s
11      S_d''                       :data:`AREA_ACC_SCALE` = 5e-3 m^2/s^2
======  ==========================  ==========================================

Indices 9-11 are present only with ``include_reference=True`` (the default).
:func:`decode_observation` undoes the scaling.

:func:`~seff_gym.engine.area_range.achievable_area_range` (re-exported here) gives a satellite's
``[S_min, S_max]``; for the paper's CubeSat it is [100, 608.33] cm^2 (docs/physics.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from seff_gym.dynamics.flight import FlightConfig
from seff_gym.engine.area_range import achievable_area_range
from seff_gym.engine.geometry import Satellite, paper_cubesat
from seff_gym.envs.attitude.layout import MAX_WHEELS, OBSERVATION, widths
from seff_gym.envs.attitude.references import (
    Reference,
    SmoothStepReference,
    SumOfSinusoidsReference,
)
from seff_gym.gallery import GALLERY, gallery_file
from seff_gym.paper import DURATION_S, PAPER_Q0, STEP_S, SUN_INERTIAL, VELOCITY_INERTIAL
from seff_gym.validation import finite as _finite
from seff_gym.validation import integer, unit_vector, valid
from seff_gym.validation import positive as _positive

__all__ = [
    "DEFAULT_TORQUE_LIMIT",
    "DEFAULT_MAX_RATE",
    "W_SCALE",
    "AREA_SCALE",
    "AREA_RATE_SCALE",
    "AREA_ACC_SCALE",
    "REFERENCE_DERIVATIVE_BOUND",
    "OBS_INDEX",
    "OBS_SCALES",
    "PAPER_Q0",
    "MAX_TORQUE_LIMIT",
    "MAX_EPISODE_STEPS",
    "MAX_REFERENCE_TERMS",
    "REFERENCE_MODES",
    "INITIAL_STATE_MODES",
    "RewardConfig",
    "EnvConfig",
    "achievable_area_range",
    "check_initial_state",
    "check_reference",
    "decode_observation",
]

DEFAULT_TORQUE_LIMIT: float = 5e-3
"""Per-axis torque limit [N m]. Reaction wheels sold for 3U CubeSats deliver roughly
1-10 mN m; 5 mN m is a representative 3U-class figure. With the paper's inertia it allows
angular accelerations of 0.2-0.56 rad/s^2, ample for its 20 s reference (the paper's own
laws, case 1 and 2, ask for well under 1 mN m once the initial transient is over)."""

DEFAULT_MAX_RATE: float = 2.0
"""Tumble bound on ``|w|`` [rad/s] (about 115 deg/s). The paper's Sun-pointing law itself
peaks at about 1.2 rad/s near t = 20 s, where the reference reaches the S_eff maximum and
``G`` vanishes (docs/physics.md), and recovers; the bound leaves it room while still ending
episodes that spin up without control (5 mN m takes 3.6 s or more to reach it)."""

W_SCALE: float = 0.1
"""Body-rate scale of the observation [rad/s]: ``obs[4:7] = w / W_SCALE``."""

AREA_SCALE: float = 1e-2
"""Area scale of the observation [m^2] (100 cm^2): ``obs[7] = e_e / AREA_SCALE``,
``obs[9] = S_d / AREA_SCALE``."""

AREA_RATE_SCALE: float = 1e-2
"""Scale of ``S_d'`` in the observation [m^2/s] (the paper's case 1 peaks at 7.9e-3)."""

AREA_ACC_SCALE: float = 5e-3
"""Scale of ``S_d''`` in the observation [m^2/s^2] (the paper's case 1 peaks at 2.5e-3)."""

REFERENCE_DERIVATIVE_BOUND: float = 10.0
"""Box bound of the scaled ``S_d'`` and ``S_d''`` features (values beyond are clipped)."""

OBS_SCALES: dict[str, float] = {
    "q": 1.0,
    "w": W_SCALE,
    "e_e": AREA_SCALE,
    "e_s": 1.0,
    "S_d": AREA_SCALE,
    "S_d_dot": AREA_RATE_SCALE,
    "S_d_ddot": AREA_ACC_SCALE,
}
"""SI value = observation feature * scale."""

OBS_INDEX: dict[str, slice | int] = {
    name: (slice(OBSERVATION[i], OBSERVATION[i] + width) if width > 1 else OBSERVATION[i])
    for i, (name, width) in enumerate(widths(OBSERVATION).items())
    if name in OBS_SCALES
}
"""Where each feature sits in the observation vector (from ``layout.OBSERVATION``). The
flight tier's features (eclipse flag, wheel momenta / capacity) follow these, at
positions that depend on ``include_reference`` and the number of wheels."""

MAX_TORQUE_LIMIT: float = 1.0
"""Upper bound of ``torque_limit`` [N m]: two orders of magnitude above any CubeSat
actuator; beyond it one RK4 step overflows the paper CubeSat's state."""

MAX_EPISODE_STEPS: int = 1_000_000
"""Upper bound of the control steps per episode (the renderer's trace is allocated for an
episode; 1e6 steps is 28 hours at the default 0.1 s period)."""

MAX_REFERENCE_TERMS: int = 1000
"""Upper bound of ``reference_components`` and ``reference_steps``: every term is
evaluated at every control step, so the bound keeps a step within microseconds (1000
sinusoids cost about 10 us; ``10**7`` took 202 s an episode)."""

REFERENCE_MODES: tuple[str, ...] = ("paper", "random", "mixed", "steps")
"""Accepted string values of ``reference`` (see :class:`EnvConfig`)."""

INITIAL_STATE_MODES: tuple[str, ...] = ("paper", "random")
"""Accepted string values of ``initial_state`` (see :class:`EnvConfig`)."""


@dataclass(frozen=True)
class RewardConfig:
    r"""Weights of the per-step reward.

    $$r = (1 - w_e)\left[\frac{w_t}{1 + (e_e / \sigma_e)^2}
    + w_s \left(1 - \frac{e_s}{2}\right)\right] + w_e \left(1 - \frac{|a|^2}{3}\right)$$

    with $w_t, w_s, w_e$ = ``track_weight``, ``sun_weight``, ``effort_weight``

    with ``a`` the clipped action in [-1, 1]^3 (so ``|a|^2 / 3`` is in [0, 1]). Every term
    is in [0, 1], ``track_weight + sun_weight = 1`` and ``effort_weight < 1``, so
    ``0 <= r <= 1`` whatever the reference or satellite: returns are comparable across
    references (at most the number of steps, 400 by default), and since the reward is never
    negative, ending an episode early by tumbling (``info['tumbled']``) can only lose
    reward. The effort term is a small share (default 1 %) of the reward kept for not
    using torque; it discourages needless saturation and chattering.

    The tracking term is a Cauchy (Lorentzian) kernel: 1 at ``e_e = 0``, 1/2 at
    ``|e_e| = sigma_e``, with heavy tails that keep a gradient towards the reference from
    anywhere in the satellite's range (0.06 at 4 sigma_e, 0.015 at 8 sigma_e).

    Parameters
    ----------
    track_weight : float
        Weight of the tracking term (>= 0).
    sun_weight : float
        Weight of the Sun-pointing term (>= 0; must be 0 unless ``sun_pointing``).
    effort_weight : float
        Share of the reward for low effort, in [0, 1), default 0.01.
    sigma_e : float
        Tracking-error width [m^2], default 25e-4 (25 cm^2, 5 % of the paper's range).
    """

    track_weight: float = field(default=1.0, metadata=valid(0, note="track + sun = 1"))
    sun_weight: float = field(default=0.0, metadata=valid(0, note="track + sun = 1"))
    effort_weight: float = field(default=0.01, metadata=valid(0, 1, high_open=True))
    sigma_e: float = field(default=25e-4, metadata=valid(0, low_open=True, unit="m^2"))

    def __post_init__(self) -> None:
        for name in ("track_weight", "sun_weight", "effort_weight"):
            v = _finite(name, getattr(self, name))
            if v < 0:
                raise ValueError(f"{name} must be >= 0, got {v!r}")
            object.__setattr__(self, name, v)
        if self.effort_weight >= 1.0:
            raise ValueError(f"effort_weight must be < 1, got {self.effort_weight!r}")
        object.__setattr__(self, "sigma_e", _positive("sigma_e", self.sigma_e))
        total = self.track_weight + self.sun_weight
        if abs(total - 1.0) > 1e-9:
            raise ValueError(
                f"track_weight + sun_weight must be 1 (the reward is bounded in [0, 1]), "
                f"got {self.track_weight} + {self.sun_weight} = {total}"
            )

    @classmethod
    def tracking(cls) -> RewardConfig:
        """Default of ``SeffTracking-v0``: tracking only."""
        return cls(track_weight=1.0, sun_weight=0.0)

    @classmethod
    def sun_tracking(cls) -> RewardConfig:
        """Default of ``SeffSunTracking-v0``: 0.7 tracking, 0.3 Sun pointing."""
        return cls(track_weight=0.7, sun_weight=0.3)


def check_initial_state(name: str, value: Any) -> Any:
    """Validate an ``initial_state`` value; explicit states become ((4,), (3,)) tuples."""
    if isinstance(value, str):
        if value not in INITIAL_STATE_MODES:
            raise ValueError(f"{name} must be one of {INITIAL_STATE_MODES}, got {value!r}")
        return value
    if isinstance(value, dict):
        unknown = set(value) - {"q", "w"}
        if unknown or "q" not in value:
            raise ValueError(f"{name} as a dict needs key 'q' (and optional 'w'), got {value!r}")
        q, w = value["q"], value.get("w", (0.0, 0.0, 0.0))
    elif isinstance(value, (tuple, list)) and len(value) == 2:
        q, w = value
    else:
        raise ValueError(
            f"{name} must be one of {INITIAL_STATE_MODES}, a (q, w) pair or a dict "
            f"{{'q': ..., 'w': ...}}, got {value!r}"
        )
    try:
        wa = np.asarray(w, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: w must be numeric, got {value!r}") from None
    qa = unit_vector(f"{name}: q", q, 4)
    if wa.shape != (3,) or not np.all(np.isfinite(wa)):
        raise ValueError(f"{name}: w must be a finite 3-vector [rad/s], got {w!r}")
    return (tuple(qa.tolist()), tuple(wa.tolist()))


def check_reference(name: str, value: Any) -> Any:
    if isinstance(value, str):
        if value not in REFERENCE_MODES:
            raise ValueError(f"{name} must be one of {REFERENCE_MODES}, got {value!r}")
        return value
    if isinstance(value, (SumOfSinusoidsReference, SmoothStepReference)):
        return value
    if isinstance(value, Reference):
        raise ValueError(
            f"{name}: only sinusoid-based references and SmoothStepReference run inside the "
            f"compiled step, got {type(value).__name__}"
        )
    raise ValueError(f"{name} must be one of {REFERENCE_MODES} or a Reference, got {value!r}")


_EPISODE = {"distribution": True}
"""Field metadata: the field shapes the distribution of episodes (references, initial
states, length), not the plant or the task; policies may be compared across it."""

_TRAINING_SIGNAL = {"training_signal": True}
"""Field metadata: the field shapes only the reward, the training signal; the plant, the
observation, the episode's end and every scored figure are the same whatever its value, so
policies may be compared across it."""


def _check_flight(name: str, value: Any, velocity_inertial: tuple[float, ...]) -> Any:
    """None or a FlightConfig (from a dict) that the environments support."""
    if value is None:
        return None
    if isinstance(value, dict):
        try:
            value = FlightConfig(**value)
        except TypeError as exc:
            raise ValueError(f"{name}: {exc}") from None
    if not isinstance(value, FlightConfig):
        raise ValueError(f"{name} must be None, a dict or a FlightConfig, got {value!r}")
    if value.wheels is not None and value.wheels.n_wheels > MAX_WHEELS:
        raise ValueError(
            f"{name}.wheels: at most {MAX_WHEELS} wheels are supported, got {value.wheels.n_wheels}"
        )
    if value.orbit is not None:
        v0 = value.orbit.directions(0.0)[1]
        if not np.allclose(v0, velocity_inertial, atol=1e-9):
            raise ValueError(
                f"velocity_inertial must be the orbit's flow direction at t = 0, "
                f"{np.round(v0, 12).tolist()}, got {list(velocity_inertial)}"
            )
    return value


@dataclass(frozen=True)
class EnvConfig:
    """Everything that defines a :class:`~seff_gym.envs.attitude.env.SeffEnv`.

    Parameters
    ----------
    sun_pointing : bool
        False: ``SeffTracking-v0`` (track S_d). True: ``SeffSunTracking-v0`` (track S_d and
        point the panels at the Sun); changes the paper reference (case 2) and the reward.
    satellite : None, str, Path or Satellite
        None: the paper's CubeSat (:func:`~seff_gym.engine.geometry.paper_cubesat`); a path to a
        YAML/JSON satellite file (:meth:`Satellite.from_file`, which may name a CAD mesh
        with its mass properties); a gallery name (:data:`seff_gym.gallery.GALLERY`, e.g.
        ``"12u-dish"``); or a Satellite. It needs an inertia.
    panel_normal : 3-vector or None
        Solar-panel normal in body axes; None uses the satellite's (paper CubeSat: +x_b,
        the face pointing away from the hull, docs/physics.md).
    velocity_inertial, sun_inertial : 3-vector
        Flow direction ``v^i`` and Sun direction ``k^i`` (normalised), constant.
    torque_limit : float
        Per-axis torque [N m] that the action [-1, 1]^3 is scaled to
        (:data:`DEFAULT_TORQUE_LIMIT` = 5 mN m).
    dt : float
        RK4 step [s] (the paper's h = 0.01 s).
    control_substeps : int
        RK4 steps per action (zero-order hold): the control period is
        ``dt * control_substeps`` (default 10, i.e. 0.1 s for RL; 1 = the paper's 100 Hz).
    episode_seconds : float
        Episode length [s] (truncation), the paper's 40 s.
    reference : str or Reference
        ``'paper'``: the paper's sinusoid, case 1 ([100, 600] cm^2) for tracking and case 2
        ([200, 600] cm^2) with ``sun_pointing``; ``'random'``: a
        :class:`~seff_gym.envs.attitude.references.RandomSmoothReference` drawn from the episode's
        seed;
        ``'mixed'``: 'paper' with probability ``paper_reference_probability``, else
        'random'; ``'steps'``: random smoothed steps; or a sinusoid-based reference or
        :class:`~seff_gym.envs.attitude.references.SmoothStepReference` (checked against the range).
    paper_reference_probability : float
        Probability of the paper reference under ``'mixed'``.
    reference_margin : float
        Fraction of ``S_max - S_min`` kept free at both ends by random references.
    reference_components, reference_min_frequency, reference_max_frequency
        Number of sinusoids and their frequency band [Hz] of ``'random'`` references.
    reference_steps, reference_rise_time
        Number of transitions and their duration [s] of ``'steps'`` references.
    initial_state : str, (q, w) or dict
        ``'paper'``: q0 = [0.96, 0.14, 0.20, 0.14] normalised, w0 = 0; ``'random'``: a
        uniformly random attitude and rates uniform in ``[-initial_rate, initial_rate]``
        per axis; or an explicit ``(q, w)`` / ``{'q': q, 'w': w}``.
    initial_rate : float
        Bound of the random initial rates [rad/s].
    include_reference : bool
        Append ``S_d``, ``S_d'``, ``S_d''`` (scaled) to the observation (default True; the
        trained agents use it: without it the policy cannot anticipate the reference and the
        problem is not Markov).
    max_rate : float
        Tumble bound on ``|w|`` [rad/s] (:data:`DEFAULT_MAX_RATE` = 2 rad/s); exceeding it
        terminates the episode with ``info['tumbled'] = True``.
    reward : RewardConfig, dict or None
        Reward weights; None: :meth:`RewardConfig.tracking` or
        :meth:`RewardConfig.sun_tracking` according to ``sun_pointing``.
    flight : FlightConfig, dict or None
        The flight-grade plant (:class:`~seff_gym.dynamics.flight.FlightConfig`: reaction wheels,
        orbit, eclipse, drag and gravity-gradient torques, sensors, randomisation); None
        (default): the ideal tier. With wheels, ``torque_limit`` is the body torque of a
        full action, which the wheels then clip; with an orbit, ``velocity_inertial`` must
        be the orbit's flow direction at ``t = 0``.
    """

    sun_pointing: bool = False
    satellite: Satellite | str | Path | None = None
    panel_normal: tuple[float, float, float] | None = None
    velocity_inertial: tuple[float, float, float] = VELOCITY_INERTIAL
    sun_inertial: tuple[float, float, float] = SUN_INERTIAL
    torque_limit: float = field(
        default=DEFAULT_TORQUE_LIMIT, metadata=valid(0, MAX_TORQUE_LIMIT, low_open=True, unit="N m")
    )
    dt: float = field(default=STEP_S, metadata=valid(1e-5, 1.0, unit="s"))
    control_substeps: int = field(
        default=10,
        metadata=valid(1, 10_000, integer=True, note="dt * control_substeps <= episode_seconds"),
    )
    episode_seconds: float = field(
        default=DURATION_S,
        metadata=valid(
            0, low_open=True, unit="s", note=f"1 to {MAX_EPISODE_STEPS} control periods", **_EPISODE
        ),
    )
    reference: Any = field(default="paper", metadata=_EPISODE)
    paper_reference_probability: float = field(default=0.5, metadata=valid(0, 1, **_EPISODE))
    reference_margin: float = field(
        default=0.05, metadata=valid(0, 0.5, high_open=True, **_EPISODE)
    )
    reference_components: int = field(
        default=3, metadata=valid(1, MAX_REFERENCE_TERMS, integer=True, **_EPISODE)
    )
    reference_min_frequency: float = field(
        default=0.01,
        metadata=valid(0, unit="Hz", note="<= reference_max_frequency", **_EPISODE),
    )
    reference_max_frequency: float = field(
        default=0.1,
        metadata=valid(0, low_open=True, unit="Hz", note="<= 1/(2 dt)", **_EPISODE),
    )
    reference_steps: int = field(
        default=3, metadata=valid(1, MAX_REFERENCE_TERMS, integer=True, **_EPISODE)
    )
    reference_rise_time: float = field(
        default=4.0,
        metadata=valid(
            0,
            low_open=True,
            unit="s",
            note="< episode_seconds / (reference_steps + 1) with 'steps'",
            **_EPISODE,
        ),
    )
    initial_state: Any = field(default="paper", metadata=_EPISODE)
    initial_rate: float = field(
        default=0.02,
        metadata=valid(0, unit="rad/s", note="< max_rate / sqrt(3)", **_EPISODE),
    )
    include_reference: bool = True
    max_rate: float = field(
        default=DEFAULT_MAX_RATE, metadata=valid(0, 100, low_open=True, unit="rad/s")
    )
    reward: RewardConfig | None = field(default=None, metadata=_TRAINING_SIGNAL)
    flight: FlightConfig | None = None

    def __post_init__(self) -> None:
        self._check_flags()
        self._check_geometry()
        self._check_directions()
        self._check_timing()
        self._check_torque_and_rates()
        self._check_reference_fields()
        self._check_initial_state()
        self._check_reward()
        self._check_flight()

    # ------------------------------------------------------------------ validation
    # One validator per field group, called in this order by ``__post_init__``: a later
    # group may read the fields an earlier one has checked (the rates read ``max_rate``, the
    # flight plant ``velocity_inertial``). Each stores the normalised values.

    def _set(self, name: str, value: Any) -> None:
        object.__setattr__(self, name, value)

    def _check_flags(self) -> None:
        """``sun_pointing``, ``include_reference``: bools."""
        for name in ("sun_pointing", "include_reference"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise ValueError(f"{name} must be a bool, got {getattr(self, name)!r}")
            self._set(name, bool(getattr(self, name)))

    def _check_geometry(self) -> None:
        """``satellite`` (loaded lazily, :attr:`satellite_model`) and ``panel_normal``."""
        sat = self.satellite
        if sat is not None and not isinstance(sat, (Satellite, str, Path)):
            raise ValueError(f"satellite must be None, a path or a Satellite, got {sat!r}")
        if self.panel_normal is not None:
            normal = unit_vector("panel_normal", self.panel_normal)
            self._set("panel_normal", tuple(normal.tolist()))

    def _check_directions(self) -> None:
        """The flow and Sun directions, normalised."""
        for name in ("velocity_inertial", "sun_inertial"):
            self._set(name, tuple(unit_vector(name, getattr(self, name)).tolist()))

    def _check_timing(self) -> None:
        """``dt``, ``control_substeps`` and ``episode_seconds``: at least one control period
        and at most :data:`MAX_EPISODE_STEPS` of them."""
        self._set("dt", _positive("dt", self.dt))
        if not 1e-5 <= self.dt <= 1.0:
            raise ValueError(f"dt must be in [1e-5, 1] s, got {self.dt!r}")
        self._set("episode_seconds", _positive("episode_seconds", self.episode_seconds))
        self._set("control_substeps", integer("control_substeps", self.control_substeps, 1, 10_000))
        if self.control_period > self.episode_seconds:
            raise ValueError("episode_seconds must be at least one control period")
        if self.max_episode_steps > MAX_EPISODE_STEPS:
            raise ValueError(
                f"episode_seconds={self.episode_seconds!r} at a control period of "
                f"{self.control_period} s is {self.max_episode_steps} steps per episode; "
                f"at most {MAX_EPISODE_STEPS}"
            )

    def _check_torque_and_rates(self) -> None:
        """``torque_limit``, the tumble bound ``max_rate`` and ``initial_rate`` below it."""
        self._set("torque_limit", _positive("torque_limit", self.torque_limit))
        if self.torque_limit > MAX_TORQUE_LIMIT:
            raise ValueError(
                f"torque_limit must be <= {MAX_TORQUE_LIMIT} N m, got {self.torque_limit!r}"
            )
        self._set("max_rate", _positive("max_rate", self.max_rate))
        if self.max_rate > 100.0:
            raise ValueError(f"max_rate must be <= 100 rad/s, got {self.max_rate!r}")
        ir = _finite("initial_rate", self.initial_rate)
        if ir < 0:
            raise ValueError(f"initial_rate must be >= 0, got {ir!r}")
        self._set("initial_rate", ir)
        if ir >= self.max_rate / math.sqrt(3.0):
            raise ValueError(
                f"initial_rate must be below max_rate/sqrt(3) = {self.max_rate / math.sqrt(3):.4g}"
                f" rad/s so that random starts do not tumble, got {ir!r}"
            )

    def _check_reference_fields(self) -> None:
        """``reference`` and the ``paper_reference_probability``, ``reference_*`` fields that
        shape random references."""
        p = _finite("paper_reference_probability", self.paper_reference_probability)
        if not 0.0 <= p <= 1.0:
            raise ValueError(f"paper_reference_probability must be in [0, 1], got {p!r}")
        self._set("paper_reference_probability", p)
        m = _finite("reference_margin", self.reference_margin)
        if not 0.0 <= m < 0.5:
            raise ValueError(f"reference_margin must be in [0, 0.5), got {m!r}")
        self._set("reference_margin", m)
        for name in ("reference_components", "reference_steps"):
            self._set(name, integer(name, getattr(self, name), 1, MAX_REFERENCE_TERMS))
        fmax = _positive("reference_max_frequency", self.reference_max_frequency)
        nyquist = 0.5 / self.dt
        if fmax > nyquist:
            raise ValueError(
                f"reference_max_frequency must be <= 1/(2 dt) = {nyquist:g} Hz (the Nyquist "
                f"frequency of the integration step), got {self.reference_max_frequency!r}"
            )
        self._set("reference_max_frequency", fmax)
        fmin = _finite("reference_min_frequency", self.reference_min_frequency)
        if not 0.0 <= fmin <= fmax:
            raise ValueError(
                f"reference_min_frequency must be in [0, reference_max_frequency], got {fmin!r}"
            )
        self._set("reference_min_frequency", fmin)
        self._set("reference_rise_time", _positive("reference_rise_time", self.reference_rise_time))
        self._set("reference", check_reference("reference", self.reference))
        segment = self.episode_seconds / (self.reference_steps + 1)
        if self.reference == "steps" and segment <= self.reference_rise_time:
            raise ValueError(
                f"reference_rise_time must be shorter than episode_seconds / (reference_steps "
                f"+ 1) = {segment:.4g} s, got {self.reference_rise_time!r}"
            )

    def _check_initial_state(self) -> None:
        """``initial_state``: a mode, or an explicit state whose rate is below ``max_rate``."""
        self._set("initial_state", check_initial_state("initial_state", self.initial_state))
        if (
            not isinstance(self.initial_state, str)
            and np.linalg.norm(self.initial_state[1]) > self.max_rate
        ):
            raise ValueError("initial_state: |w| must not exceed max_rate")

    def _check_reward(self) -> None:
        """``reward``: None, a dict or a RewardConfig, with no Sun term unless ``sun_pointing``."""
        rew = self.reward
        if isinstance(rew, dict):
            try:
                rew = RewardConfig(**rew)
            except TypeError as exc:
                raise ValueError(f"reward: {exc}") from None
        if rew is not None and not isinstance(rew, RewardConfig):
            raise ValueError(f"reward must be None, a dict or a RewardConfig, got {rew!r}")
        if rew is not None and not self.sun_pointing and rew.sun_weight > 0:
            raise ValueError("reward.sun_weight must be 0 when sun_pointing is False")
        self._set("reward", rew)

    def _check_flight(self) -> None:
        """``flight``: None or a supported FlightConfig consistent with the flow direction."""
        self._set("flight", _check_flight("flight", self.flight, self.velocity_inertial))

    # ------------------------------------------------------------------ derived values
    @property
    def control_period(self) -> float:
        """Time between actions [s]: ``dt * control_substeps``."""
        return self.dt * self.control_substeps

    @property
    def max_episode_steps(self) -> int:
        """Actions per episode: ``ceil(episode_seconds / control_period)``."""
        return int(math.ceil(self.episode_seconds / self.control_period - 1e-9))

    @property
    def obs_dim(self) -> int:
        """Length of the observation: 12 with reference features, else 9; the flight tier
        adds the eclipse flag and one momentum per wheel."""
        n = 12 if self.include_reference else 9
        if self.flight is not None:
            wheels = self.flight.wheels
            n += 1 + (0 if wheels is None else wheels.n_wheels)
        return n

    @property
    def reward_config(self) -> RewardConfig:
        """``reward``, or the default of the variant selected by ``sun_pointing``."""
        if self.reward is not None:
            return self.reward
        return RewardConfig.sun_tracking() if self.sun_pointing else RewardConfig.tracking()

    @property
    def paper_case(self) -> int:
        """The paper's reference case of this variant: 2 with Sun pointing, else 1."""
        return 2 if self.sun_pointing else 1

    @cached_property
    def satellite_model(self) -> Satellite:
        """The satellite, loaded once per config and checked to have an inertia."""
        sat = self.satellite
        if sat is None:
            sat = paper_cubesat()
        elif not isinstance(sat, Satellite):
            try:
                if isinstance(sat, str) and sat in GALLERY:
                    sat = gallery_file(sat)
                elif not Path(sat).exists():
                    raise ValueError(
                        f"satellite: {str(sat)!r} is neither a file nor a gallery name "
                        f"(one of {list(GALLERY)})"
                    )
                sat = Satellite.from_file(sat)
            except (OSError, KeyError, TypeError) as exc:
                raise ValueError(f"satellite: cannot load {self.satellite!r}: {exc}") from exc
        sat.require_inertia()
        return sat

    def build_satellite(self) -> Satellite:
        """:attr:`satellite_model` (kept for callers of the earlier name)."""
        return self.satellite_model

    def panel_normal_body(self) -> tuple[float, float, float]:
        """``panel_normal`` or, when None, the satellite's."""
        if self.panel_normal is not None:
            return self.panel_normal
        return tuple(self.satellite_model.panel_normal.tolist())

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names accepted as keyword overrides (``gym.make(id, torque_limit=...)``)."""
        return tuple(f.name for f in fields(cls) if f.init)


def decode_observation(obs: ArrayLike) -> dict[str, Any]:
    """Undo the observation scaling: q, w [rad/s], e_e [m^2], e_s, and S_d [m^2],
    S_d' [m^2/s], S_d'' [m^2/s^2] when present. Works on (obs_dim,) or (N, obs_dim)."""
    o = np.asarray(obs, dtype=np.float64)
    out: dict[str, Any] = {}
    for key, idx in OBS_INDEX.items():
        if isinstance(idx, int) and idx >= o.shape[-1]:
            continue
        out[key] = o[..., idx] * OBS_SCALES[key]
    return out
