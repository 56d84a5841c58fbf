"""Circular low Earth orbit: flow direction, Earth shadow and gravity-gradient torque.

Frames. In the flight tier the environment's inertial frame {i} is Earth-centred inertial.
A circular orbit of radius ``r = R_E + altitude``, inclination ``i`` and right ascension of
the ascending node ``Omega`` lies in the plane spanned by::

    P = [cos Omega, sin Omega, 0]                        (towards the ascending node)
    Q = [-cos i sin Omega, cos i cos Omega, sin i]       (90 deg ahead in the plane)

and the satellite's argument of latitude is ``u(t) = u0 + n t`` with the orbital rate
``n = sqrt(mu / r^3)``. Its radial and velocity directions are::

    r_hat(t) = cos u P + sin u Q,      v_hat(t) = -sin u P + cos u Q

and the orbit normal is ``h_hat = P x Q = r_hat x v_hat``. ``v_hat`` is the flow
direction ``v^i`` of the ideal tier, now turning at the orbital rate (the atmosphere's
co-rotation, ~7 % of the speed and a 3-4 deg yaw at 51.6 deg, is neglected). The default
orbit (400 km, ``i`` = 51.6 deg as for ISS-deployed CubeSats, ``Omega`` = 180 deg, ``u0`` =
90 deg) starts with ``v^i(0) = [1, 0, 0]``, the ideal tier's constant flow direction.

Eclipse: a cylindrical Earth shadow of radius ``R_E`` along the anti-Sun direction ``-k``
(``k`` fixed in {i} over an episode): the satellite is in shadow when
``r_hat . k < 0`` and ``|r_hat - (r_hat . k) k| < R_E / r``. With the beta angle
``beta = asin(k . h_hat)``, an orbit with ``|beta| < beta* = asin(R_E / r)`` is shadowed over
the arc ``|u - u_anti| < u_s`` about the anti-Sun point, ``cos u_s = sqrt(1 - (R_E/r)^2) /
cos beta`` (:meth:`OrbitConfig.shadow_half_angle`).

Earth's ``mu`` and ``R_E`` are :data:`seff_gym.dynamics.earth.MU_EARTH` and ``R_EARTH``; the
lowest altitude is :data:`seff_gym.dynamics.earth.MIN_ALTITUDE_M` (100 km).

Gravity gradient (Schaub and Junkins; Markley and Crassidis): for a body of inertia ``I``
about its centre of mass, with ``r_hat^b`` the body components of the radial direction,
``tau_gg = 3 n^2 r_hat^b x (I r_hat^b)`` (:func:`gravity_gradient_torque`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from seff_gym.dynamics.earth import MU_EARTH, R_EARTH, check_altitude
from seff_gym.validation import finite

__all__ = [
    "OrbitConfig",
    "orbit_directions",
    "in_shadow",
    "gravity_gradient_torque",
]

_JIT = {"cache": True, "fastmath": False, "error_model": "numpy"}


@dataclass(frozen=True)
class OrbitConfig:
    """A circular orbit (validated, immutable). Angles in radians, lengths in metres.

    Parameters
    ----------
    altitude : float
        Height above :data:`R_EARTH` [m], in [:data:`MIN_ALTITUDE_M`, :data:`MAX_ALTITUDE_M`]
        (default 400 km).
    inclination : float
        Inclination ``i`` [rad] in [0, pi] (default 51.6 deg).
    raan : float
        Right ascension of the ascending node ``Omega`` [rad] (default pi).
    initial_argument_of_latitude : float
        ``u0`` [rad], the satellite's angle from the ascending node at ``t = 0``
        (default pi/2).
    """

    altitude: float = 400e3
    inclination: float = math.radians(51.6)
    raan: float = math.pi
    initial_argument_of_latitude: float = 0.5 * math.pi

    def __post_init__(self) -> None:
        object.__setattr__(self, "altitude", check_altitude("altitude", self.altitude))
        inc = finite("inclination", self.inclination)
        if not 0.0 <= inc <= math.pi:
            raise ValueError(f"inclination must be in [0, pi] rad, got {self.inclination!r}")
        object.__setattr__(self, "inclination", inc)
        for name in ("raan", "initial_argument_of_latitude"):
            object.__setattr__(self, name, finite(name, getattr(self, name)))

    # ------------------------------------------------------------------ derived values
    @property
    def radius(self) -> float:
        """Orbit radius ``r = R_E + altitude`` [m]."""
        return R_EARTH + self.altitude

    @property
    def mean_motion(self) -> float:
        """Orbital rate ``n = sqrt(mu / r^3)`` [rad/s]."""
        return math.sqrt(MU_EARTH / self.radius**3)

    @property
    def period(self) -> float:
        """Orbital period ``2 pi / n`` [s]."""
        return 2.0 * math.pi / self.mean_motion

    @property
    def speed(self) -> float:
        """Orbital speed ``sqrt(mu / r) = n r`` [m/s] (the flow speed of the drag model)."""
        return math.sqrt(MU_EARTH / self.radius)

    def plane_basis(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(P, Q)``: unit vectors to the ascending node and 90 deg ahead of it."""
        co, so = math.cos(self.raan), math.sin(self.raan)
        ci, si = math.cos(self.inclination), math.sin(self.inclination)
        return np.array([co, so, 0.0]), np.array([-ci * so, ci * co, si])

    @property
    def normal(self) -> NDArray[np.float64]:
        """Orbit normal ``h_hat = P x Q``."""
        p, q = self.plane_basis()
        return np.cross(p, q)

    def directions(self, t: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(r_hat, v_hat)`` in {i} at time(s) ``t`` [s]; shape (..., 3) each."""
        u = self.initial_argument_of_latitude + self.mean_motion * np.asarray(t, float)
        p, q = self.plane_basis()
        c, s = np.cos(u)[..., None], np.sin(u)[..., None]
        return c * p + s * q, -s * p + c * q

    def beta_angle(self, sun_inertial: ArrayLike) -> float:
        """Beta angle ``asin(k . h_hat)`` [rad] of the Sun direction ``k``."""
        k = np.asarray(sun_inertial, float)
        return math.asin(float(np.clip(self.normal @ (k / np.linalg.norm(k)), -1.0, 1.0)))

    def shadow_half_angle(self, sun_inertial: ArrayLike) -> float:
        """Half the shadowed arc ``u_s`` [rad] of the cylindrical model (0 if never shadowed)."""
        cb = math.cos(self.beta_angle(sun_inertial))
        c = math.sqrt(1.0 - (R_EARTH / self.radius) ** 2) / cb if cb > 0 else 2.0
        return math.acos(c) if c < 1.0 else 0.0


# --------------------------------------------------------------------------- kernels
@nb.njit(inline="always", **_JIT)
def orbit_directions(t, u0, n, p0, p1, p2, q0, q1, q2):
    """``(r_hat, v_hat)`` in {i} at time ``t``, as six scalars (see the module docstring)."""
    u = u0 + n * t
    c = math.cos(u)
    s = math.sin(u)
    return (
        c * p0 + s * q0,
        c * p1 + s * q1,
        c * p2 + s * q2,
        -s * p0 + c * q0,
        -s * p1 + c * q1,
        -s * p2 + c * q2,
    )


@nb.njit(inline="always", **_JIT)
def in_shadow(r0, r1, r2, k0, k1, k2, radius_ratio):
    """Cylindrical Earth shadow for unit ``r_hat`` and ``k``; ``radius_ratio = R_E / r``."""
    rk = r0 * k0 + r1 * k1 + r2 * k2
    if rk >= 0.0:
        return False
    d0 = r0 - rk * k0
    d1 = r1 - rk * k1
    d2 = r2 - rk * k2
    return d0 * d0 + d1 * d1 + d2 * d2 < radius_ratio * radius_ratio


@nb.njit(inline="always", **_JIT)
def gravity_gradient_torque(r0, r1, r2, inertia, n):
    """``3 n^2 r x (I r)`` [N m] for the unit radial direction ``r`` in body axes.

    ``inertia`` is the row-major (9,) inertia [kg m^2] about the centre of mass and ``n``
    the orbital rate [rad/s].
    """
    i0 = inertia[0] * r0 + inertia[1] * r1 + inertia[2] * r2
    i1 = inertia[3] * r0 + inertia[4] * r1 + inertia[5] * r2
    i2 = inertia[6] * r0 + inertia[7] * r1 + inertia[8] * r2
    k = 3.0 * n * n
    return k * (r1 * i2 - r2 * i1), k * (r2 * i0 - r0 * i2), k * (r0 * i1 - r1 * i0)
