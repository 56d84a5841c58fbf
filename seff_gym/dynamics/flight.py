"""Equations of motion of the flight tier: rigid body + reaction wheels + external torques.

State ``x = [q (4), w (3), h (N)]``: the attitude quaternion (body to inertial, scalar
first), the body rate [rad/s] and the wheels' spin-axis momenta [N m s]
(:mod:`seff_gym.dynamics.wheels`). Over one control period the motor torques ``u`` and the
aerodynamic torque ``tau_aero`` are held (zero-order hold: the flight software commands
the wheels once per period, and the drag torque is evaluated with the ``S_eff`` and
silhouette centroid that the step computes at the start of the period anyway); friction
and the gravity-gradient torque are evaluated at every RK4 stage::

    q'   = T(q) w
    h'   = u + f(h, w)                                   (wheels.wheel_momentum_rates)
    I w' = (I w + A h) x w - A h' + tau_aero + tau_gg(q, t)

with ``tau_gg = 3 n^2 r^b x (I r^b)`` (:func:`seff_gym.dynamics.orbit.gravity_gradient_torque`)
and ``r^b = R(q)^T r_hat^i(t)`` from the orbit.
The kinematics are the ideal tier's (:func:`seff_gym.dynamics.attitude.quaternion_rate`,
paper eq. ``eq:Attitude_kin``); with no wheel momentum, no friction and no external torque
the dynamics reduce to the ideal tier's ``I w' - S(I w) w = tau`` (eq.
``eq:attitude_dyn_simplest``).

:func:`flight_rk4` integrates the extended state ``[q, w, h]`` with its own classic RK4 (the
ideal tier's :func:`seff_gym.dynamics.attitude.rk4_hold` integrates ``[q, w]`` on scalars
and cannot carry the wheel momenta, whose number is the configuration's, nor the
gravity-gradient torque, which changes from stage to stage with the orbit); the stages are
the same (``k1`` at ``t``, ``k2``, ``k3`` at ``t + h/2``, ``k4`` at ``t + h``, weights
1, 2, 2, 1 over 6) and ``q`` is renormalised after every step, as there.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numba as nb
import numpy as np

from seff_gym.dynamics.atmosphere import AtmosphereConfig
from seff_gym.dynamics.attitude import quaternion_rate, rotate_to_body
from seff_gym.dynamics.disturbances import AerodynamicsConfig, SolarPressureConfig
from seff_gym.dynamics.orbit import OrbitConfig, gravity_gradient_torque
from seff_gym.dynamics.randomization import RandomizationConfig
from seff_gym.dynamics.sensors import MAX_COUNTER_SEED, SensorConfig
from seff_gym.dynamics.wheels import ReactionWheelConfig, wheel_momentum_body, wheel_momentum_rates

__all__ = [
    "FLIGHT_STATE_BASE",
    "ORBIT_PACK",
    "WHEEL_PACK",
    "FlightConfig",
    "draw_plant",
    "flight_derivative",
    "flight_rk4",
]

FLIGHT_STATE_BASE: int = 7
"""Length of ``[q, w]``; the wheel momenta follow."""

ORBIT_PACK: tuple[str, ...] = ("u0", "n", "p0", "p1", "p2", "q0", "q1", "q2")
"""Order of the packed orbit vector: argument of latitude at t = 0, rate, P, Q."""

WHEEL_PACK: tuple[str, ...] = ("wheel_inertia", "viscous_friction", "coulomb_friction")
"""Order of the packed wheel-friction vector."""

_JIT = {"cache": True, "fastmath": False, "error_model": "numpy"}

_COMPONENTS: dict[str, type] = {
    "wheels": ReactionWheelConfig,
    "orbit": OrbitConfig,
    "aerodynamics": AerodynamicsConfig,
    "sensors": SensorConfig,
    "randomization": RandomizationConfig,
    "atmosphere": AtmosphereConfig,
    "solar_pressure": SolarPressureConfig,
}


def _component(name: str, value: Any) -> Any:
    """None, an instance of the field's class, or a dict of its keyword arguments."""
    cls = _COMPONENTS[name]
    if value is None or isinstance(value, cls):
        return value
    if isinstance(value, dict):
        try:
            return cls(**value)
        except TypeError as exc:
            raise ValueError(f"{name}: {exc}") from None
    raise ValueError(f"{name} must be None, a dict or a {cls.__name__}, got {value!r}")


@dataclass(frozen=True)
class FlightConfig:
    """The flight tier's components (each None or False = off; all on by default).

    Parameters
    ----------
    wheels : ReactionWheelConfig or None
        Reaction wheels (None: the ideal tier's torque box).
    orbit : OrbitConfig or None
        Circular orbit: the flow direction turns at the orbital rate (None: fixed v^i).
    aerodynamics : AerodynamicsConfig or None
        Drag torque through the silhouette centroid (needs ``orbit``).
    gravity_gradient : bool
        Gravity-gradient torque (needs ``orbit``).
    eclipse : bool
        Cylindrical Earth shadow masks the Sun term and ``e_s`` (needs ``orbit``).
    sensors : SensorConfig or None
        Star tracker and gyro noise on the observation (None: the true state).
    randomization : RandomizationConfig or None
        Per-episode randomisation of the plant (None: the nominal plant).
    atmosphere : AtmosphereConfig or None
        The density model (:mod:`seff_gym.dynamics.atmosphere`), evaluated at the orbit's altitude;
        needed by ``aerodynamics``.
    solar_pressure : SolarPressureConfig or None
        Solar radiation pressure on the lit silhouette along the Sun line, through its
        centroid, zero in eclipse (:mod:`seff_gym.dynamics.disturbances`; default None:
        off, as in the versions before it).
    """

    wheels: Any = field(default_factory=ReactionWheelConfig)
    orbit: Any = field(default_factory=OrbitConfig)
    aerodynamics: Any = field(default_factory=AerodynamicsConfig)
    gravity_gradient: bool = True
    eclipse: bool = True
    sensors: Any = field(default_factory=SensorConfig)
    randomization: Any = field(default_factory=RandomizationConfig)
    atmosphere: Any = field(default_factory=AtmosphereConfig)
    solar_pressure: Any = None

    def __post_init__(self) -> None:
        for name in _COMPONENTS:
            object.__setattr__(self, name, _component(name, getattr(self, name)))
        for name in ("gravity_gradient", "eclipse"):
            v = getattr(self, name)
            if not isinstance(v, (bool, np.bool_)):
                raise ValueError(f"{name} must be a bool, got {v!r}")
            object.__setattr__(self, name, bool(v))
            if v and self.orbit is None:
                raise ValueError(f"{name} needs an orbit (orbit is None)")
        if self.aerodynamics is not None and self.orbit is None:
            raise ValueError("aerodynamics needs an orbit (orbit is None)")
        if self.aerodynamics is not None and self.atmosphere is None:
            raise ValueError("aerodynamics needs an atmosphere (atmosphere is None)")

    @cached_property
    def nominal_density(self) -> float:
        """The density at the orbit's altitude before randomisation [kg/m^3] (0 without
        drag); evaluated once (NRLMSIS is a library call)."""
        if self.aerodynamics is None:
            return 0.0
        return float(self.atmosphere.density(self.orbit.altitude))


def draw_plant(
    flight: FlightConfig,
    inertia: np.ndarray,
    center_of_mass: np.ndarray,
    rng: np.random.Generator | None,
) -> dict[str, Any]:
    """One episode's plant: the nominal one randomised by ``flight.randomization``.

    ``inertia`` and ``center_of_mass`` are the satellite's nominal ones. Without ``rng``
    (or without randomisation) the nominal plant. Returns plain values: ``inertia``
    (3, 3), ``center_of_mass`` (3,), ``drag_coefficient``, ``density`` [kg/m^3],
    ``wheel_max_torque``, ``wheel_max_momentum``, ``noise_scale``, the initial
    ``gyro_bias`` (3,), the episode's ``noise_seed`` and, when drawn, the
    ``randomization`` values themselves.
    """
    aero = flight.aerodynamics
    com = np.asarray(center_of_mass, float).copy()
    cd = 0.0
    density = 0.0
    if aero is not None:
        com += np.asarray(aero.center_of_mass_offset)
        cd = aero.drag_coefficient
        density = flight.nominal_density
    wheels = flight.wheels
    plant: dict[str, Any] = {
        "inertia": np.array(inertia, float),
        "center_of_mass": com,
        "drag_coefficient": cd,
        "density": density,
        "wheel_max_torque": 0.0 if wheels is None else wheels.max_torque,
        "wheel_max_momentum": 0.0 if wheels is None else wheels.max_momentum,
        "noise_scale": 1.0,
        "gyro_bias": np.zeros(3),
        "noise_seed": 0.0,
    }
    if rng is None:
        return plant
    if flight.randomization is not None:
        drawn = flight.randomization.draw(rng, inertia)
        plant["randomization"] = drawn
        plant["inertia"] = drawn["inertia"]
        plant["center_of_mass"] = com + drawn["center_of_mass_offset"]
        if aero is not None:
            plant["drag_coefficient"] = drawn["drag_coefficient"]
            plant["density"] = density * drawn["density_scale"]
        plant["wheel_max_torque"] *= drawn["wheel_torque_scale"]
        plant["wheel_max_momentum"] *= drawn["wheel_momentum_scale"]
        plant["noise_scale"] = drawn["sensor_noise_scale"]
    if flight.sensors is not None:
        bias = flight.sensors.gyro_initial_bias * plant["noise_scale"]
        plant["gyro_bias"] = bias * rng.standard_normal(3)
        plant["noise_seed"] = float(rng.integers(0, MAX_COUNTER_SEED))
    return plant


@nb.njit(inline="always", **_JIT)
def flight_derivative(x, u, r0, r1, r2, inertia, inertia_inv, axes, wheel, tau_aero, n, gg, dx):
    """Fill ``dx`` with ``x'`` (see the module docstring).

    ``r`` is the radial direction in {i} at the stage's time, ``n`` the orbital rate;
    ``inertia``, ``inertia_inv``: flat (9,); ``axes`` (3, >= N) with the N momenta in
    ``x``; ``wheel`` packed as :data:`WHEEL_PACK`; ``tau_aero`` (3,) held; ``gg``:
    include the gravity gradient.
    """
    q0, q1, q2, q3 = x[0], x[1], x[2], x[3]
    w0, w1, w2 = x[4], x[5], x[6]
    h = x[FLIGHT_STATE_BASE:]
    t0, t1, t2 = wheel_momentum_rates(
        u, h, w0, w1, w2, axes, wheel[0], wheel[1], wheel[2], dx[FLIGHT_STATE_BASE:]
    )
    if gg:
        b0, b1, b2 = rotate_to_body(q0, q1, q2, q3, r0, r1, r2)
        g0, g1, g2 = gravity_gradient_torque(b0, b1, b2, inertia, n)
        t0 += g0
        t1 += g1
        t2 += g2
    hb0, hb1, hb2 = wheel_momentum_body(h, axes)
    m0 = inertia[0] * w0 + inertia[1] * w1 + inertia[2] * w2 + hb0
    m1 = inertia[3] * w0 + inertia[4] * w1 + inertia[5] * w2 + hb1
    m2 = inertia[6] * w0 + inertia[7] * w1 + inertia[8] * w2 + hb2
    e0 = m1 * w2 - m2 * w1 + t0 + tau_aero[0]
    e1 = m2 * w0 - m0 * w2 + t1 + tau_aero[1]
    e2 = m0 * w1 - m1 * w0 + t2 + tau_aero[2]
    dx[0], dx[1], dx[2], dx[3] = quaternion_rate(q0, q1, q2, q3, w0, w1, w2)
    dx[4] = inertia_inv[0] * e0 + inertia_inv[1] * e1 + inertia_inv[2] * e2
    dx[5] = inertia_inv[3] * e0 + inertia_inv[4] * e1 + inertia_inv[5] * e2
    dx[6] = inertia_inv[6] * e0 + inertia_inv[7] * e1 + inertia_inv[8] * e2


@nb.njit(inline="always", **_JIT)
def flight_rk4(x, u, t, h, n_steps, inertia, inertia_inv, axes, wheel, tau_aero, orbit, gg, work):
    """``n_steps`` classic RK4 steps of length ``h`` from time ``t``, in place on the
    extended state ``x = [q, w, h]`` (the flight tier's own integrator, see the module
    docstring), ``q`` renormalised after every step.

    ``orbit`` is packed as :data:`ORBIT_PACK`; the radial direction at each stage's time
    is ``cos u P + sin u Q``, ``u = u0 + n t``, turned by exact rotations of ``n h / 2``
    from stage to stage (one sine and cosine per call). ``work`` is a caller-owned
    (5, len(x)) scratch array.
    """
    m = x.shape[0]
    k1, k2, k3, k4, xt = work[0], work[1], work[2], work[3], work[4]
    hh = 0.5 * h
    n = orbit[1]
    p0, p1, p2, qq0, qq1, qq2 = orbit[2], orbit[3], orbit[4], orbit[5], orbit[6], orbit[7]
    lat = orbit[0] + n * t  # argument of latitude at the start
    c, s = np.cos(lat), np.sin(lat)
    ch, sh = np.cos(n * hh), np.sin(n * hh)  # half-step rotation
    for _ in range(n_steps):
        cm, sm = c * ch - s * sh, s * ch + c * sh  # mid-step
        ce, se = cm * ch - sm * sh, sm * ch + cm * sh  # end of the step
        flight_derivative(
            x,
            u,
            c * p0 + s * qq0,
            c * p1 + s * qq1,
            c * p2 + s * qq2,
            inertia,
            inertia_inv,
            axes,
            wheel,
            tau_aero,
            n,
            gg,
            k1,
        )
        for i in range(m):
            xt[i] = x[i] + hh * k1[i]
        rm0, rm1, rm2 = cm * p0 + sm * qq0, cm * p1 + sm * qq1, cm * p2 + sm * qq2
        flight_derivative(
            xt, u, rm0, rm1, rm2, inertia, inertia_inv, axes, wheel, tau_aero, n, gg, k2
        )
        for i in range(m):
            xt[i] = x[i] + hh * k2[i]
        flight_derivative(
            xt, u, rm0, rm1, rm2, inertia, inertia_inv, axes, wheel, tau_aero, n, gg, k3
        )
        for i in range(m):
            xt[i] = x[i] + h * k3[i]
        flight_derivative(
            xt,
            u,
            ce * p0 + se * qq0,
            ce * p1 + se * qq1,
            ce * p2 + se * qq2,
            inertia,
            inertia_inv,
            axes,
            wheel,
            tau_aero,
            n,
            gg,
            k4,
        )
        for i in range(m):
            x[i] += (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        qn = np.sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3])
        for i in range(4):
            x[i] /= qn
        c, s = ce, se
