"""Aerodynamic drag and solar radiation pressure from the exact silhouette (flight tier).

Free-molecular drag on a projected-area model (the paper's premise: drag scales with the
effective surface area ``S_eff`` seen along the flow). With ``v^b`` the unit direction of
the satellite's velocity relative to the atmosphere in body axes, ``V`` its speed and
``rho`` the density, the force is

    F = -1/2 rho C_D S_eff V^2 v^b            (= -1/2 rho C_D S_eff |v| v)

opposite to the motion. Modelling the dynamic pressure as uniform over the silhouette,
the pressure field's resultant acts through the silhouette's centroid ``c`` (the centre of
pressure, body axes, on the plane through the body origin normal to ``v^b``; any point on
the flow line ``c + s v^b`` gives the same torque since ``F || v^b``). The torque about the
centre of mass ``r_cm`` is

    tau_aero = (c - r_cm) x F

which vanishes when the centre of mass lies on the flow line through the centroid.
``r_cm`` is the satellite's centre of mass plus a configurable offset
(:class:`AerodynamicsConfig`).

The atmosphere co-rotation and the thermal/specular details of the gas-surface
interaction are folded into ``C_D`` (default 2.2, the customary free-molecular value for
compact satellites).

**Solar radiation pressure** comes from the same engine along the Sun line. With ``k^b``
the unit direction to the Sun in body axes, ``A_lit = S_eff(k^b)`` the lit silhouette (the
area of the union of the faces' projections along the Sun line: a face shadowed by
another part receives no light, so self-shadowing is exact), ``c_s`` its centroid and
``P`` the solar pressure (the solar irradiance over the speed of light, 4.54e-6 N/m^2 at 1 AU),

    F_srp = -P C_R A_lit k^b,        tau_srp = (c_s - r_cm) x F_srp,

with the radiation-pressure coefficient ``C_R = 1 + reflectivity`` (1 for a black body,
2 for a mirror seen face-on), and both zero in the Earth's shadow. What it omits: the
direction of the reflected light (a specular or diffuse facet also pushes along its own
normal; here all of the force is along the Sun line, exact for absorbed light and for a
reflecting plate face-on), thermal re-emission, Earth albedo and infrared, the penumbra
and the variation of ``P`` with the distance to the Sun.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from seff_gym.validation import at_most, finite_array, non_negative, positive

__all__ = [
    "DEFAULT_DRAG_COEFFICIENT",
    "MAX_DRAG_COEFFICIENT",
    "MAX_CENTER_OF_MASS_OFFSET",
    "SOLAR_PRESSURE_1AU",
    "AerodynamicsConfig",
    "SolarPressureConfig",
    "aerodynamic_force_torque",
    "aerodynamic_wrench",
    "force_and_torque",
    "solar_pressure_force_torque",
    "solar_pressure_wrench",
]

DEFAULT_DRAG_COEFFICIENT: float = 2.2
"""Drag coefficient ``C_D`` (the customary free-molecular value for compact satellites)."""

_JIT = {"cache": True, "fastmath": False, "error_model": "numpy"}


MAX_DRAG_COEFFICIENT: float = 10.0
"""Upper bound of ``C_D``: free-molecular drag coefficients of LEO bodies are 2-4 (a flat
plate at normal incidence with full accommodation reaches about 3.5)."""

SOLAR_PRESSURE_1AU: float = 1361.0 / 299_792_458.0
"""Solar radiation pressure at 1 AU [N/m^2]: the total solar irradiance (1361 W/m^2) over
the speed of light, 4.54e-6 N/m^2."""

MAX_CENTER_OF_MASS_OFFSET: float = 10.0
"""Upper bound of each centre-of-mass offset component [m] (larger than any satellite the
engine's coordinate range admits would need)."""


@dataclass(frozen=True)
class AerodynamicsConfig:
    """Drag model parameters (validated, immutable).

    Parameters
    ----------
    drag_coefficient : float
        ``C_D`` > 0 (default 2.2).
    center_of_mass_offset : 3-vector
        Added to the satellite's centre of mass [m], body axes (default 0).
    """

    drag_coefficient: float = DEFAULT_DRAG_COEFFICIENT
    center_of_mass_offset: Any = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        cd = positive("drag_coefficient", self.drag_coefficient)
        at_most("drag_coefficient", cd, MAX_DRAG_COEFFICIENT)
        object.__setattr__(self, "drag_coefficient", cd)
        off = finite_array("center_of_mass_offset", self.center_of_mass_offset, (3,))
        peak = float(np.max(np.abs(off)))
        at_most("center_of_mass_offset", peak, MAX_CENTER_OF_MASS_OFFSET, " m")
        object.__setattr__(self, "center_of_mass_offset", tuple(off.tolist()))


@nb.njit(inline="always", **_JIT)
def force_and_torque(k, u0, u1, u2, c0, c1, c2, m0, m1, m2):
    """A pressure resultant along a line: the force ``F = k u`` [N] and its torque
    ``(c - m) x F`` [N m] about ``m``, for the line of action through ``c`` (six scalars;
    any point of the line gives the same torque since ``F || u``). Drag and solar pressure
    are both of this form."""
    f0 = k * u0
    f1 = k * u1
    f2 = k * u2
    d0 = c0 - m0
    d1 = c1 - m1
    d2 = c2 - m2
    return f0, f1, f2, d1 * f2 - d2 * f1, d2 * f0 - d0 * f2, d0 * f1 - d1 * f0


@nb.njit(inline="always", **_JIT)
def aerodynamic_force_torque(
    rho, drag_coefficient, s_eff, speed, v0, v1, v2, c0, c1, c2, m0, m1, m2
):
    """Drag force ``F`` [N] and torque ``(c - r_cm) x F`` [N m] in body axes (six scalars).

    ``rho`` [kg/m^3], ``s_eff`` [m^2], ``speed`` [m/s], ``v`` the unit velocity direction,
    ``c`` the silhouette centroid and ``m`` the centre of mass [m], all in body axes.
    """
    k = -0.5 * rho * drag_coefficient * s_eff * speed * speed
    return force_and_torque(k, v0, v1, v2, c0, c1, c2, m0, m1, m2)


def aerodynamic_wrench(
    rho: float,
    drag_coefficient: float,
    s_eff: float,
    speed: float,
    v_body: ArrayLike,
    centroid: ArrayLike,
    center_of_mass: ArrayLike,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Plain-Python form of :func:`aerodynamic_force_torque`: ``(F, tau)`` as (3,) arrays.

    ``v_body`` is normalised here; the other vectors are taken as given.
    """
    v = np.asarray(v_body, float)
    v = v / np.linalg.norm(v)
    c = np.asarray(centroid, float)
    m = np.asarray(center_of_mass, float)
    out = aerodynamic_force_torque(
        float(rho), float(drag_coefficient), float(s_eff), float(speed), *v, *c, *m
    )
    return np.array(out[:3]), np.array(out[3:])


@dataclass(frozen=True)
class SolarPressureConfig:
    """Solar radiation pressure parameters (validated, immutable; module docstring).

    Parameters
    ----------
    reflectivity : float
        Fraction of the light reflected, in [0, 1]: ``C_R = 1 + reflectivity`` (default
        0.3, a typical CubeSat of solar cells and anodised aluminium).
    pressure : float
        Solar pressure ``P`` [N/m^2] > 0 (default :data:`SOLAR_PRESSURE_1AU`).
    """

    reflectivity: float = 0.3
    pressure: float = SOLAR_PRESSURE_1AU

    def __post_init__(self) -> None:
        r = float(non_negative("reflectivity", self.reflectivity))
        at_most("reflectivity", r, 1.0)
        object.__setattr__(self, "reflectivity", r)
        p = positive("pressure", self.pressure)
        at_most("pressure", p, 1.0, " N/m^2")
        object.__setattr__(self, "pressure", p)

    @property
    def coefficient(self) -> float:
        """``P C_R`` [N/m^2]: the force per unit of lit area."""
        return self.pressure * (1.0 + self.reflectivity)


@nb.njit(inline="always", **_JIT)
def solar_pressure_force_torque(p_cr, a_lit, k0, k1, k2, c0, c1, c2, m0, m1, m2):
    """Radiation-pressure force ``-P C_R A_lit k`` [N] and torque ``(c - r_cm) x F`` [N m]
    in body axes (six scalars): ``p_cr`` = P C_R [N/m^2], ``a_lit`` [m^2], ``k`` the unit
    Sun direction, ``c`` the lit silhouette's centroid, ``m`` the centre of mass [m]."""
    return force_and_torque(-p_cr * a_lit, k0, k1, k2, c0, c1, c2, m0, m1, m2)


def solar_pressure_wrench(
    config: SolarPressureConfig,
    a_lit: float,
    sun_body: ArrayLike,
    centroid: ArrayLike,
    center_of_mass: ArrayLike,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Plain-Python form of :func:`solar_pressure_force_torque`: ``(F, tau)`` as (3,)
    arrays; ``sun_body`` is normalised here."""
    k = np.asarray(sun_body, float)
    k = k / np.linalg.norm(k)
    c = np.asarray(centroid, float)
    m = np.asarray(center_of_mass, float)
    out = solar_pressure_force_torque(config.coefficient, float(a_lit), *k, *c, *m)
    return np.array(out[:3]), np.array(out[3:])
