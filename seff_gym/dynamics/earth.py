"""Earth's constants, their one home (SI units).

The orbit of the flight tier (:mod:`seff_gym.dynamics.orbit`), the relative motion of the
formation (:mod:`seff_gym.dynamics.relative_orbit`) and the atmosphere
(:mod:`seff_gym.dynamics.atmosphere`) read them from here.
"""

from __future__ import annotations

__all__ = ["MU_EARTH", "R_EARTH", "J2_EARTH", "MIN_ALTITUDE_M", "MAX_ALTITUDE_M"]

MU_EARTH: float = 3.986004418e14
"""Earth's gravitational parameter [m^3/s^2] (WGS 84 / IERS)."""

R_EARTH: float = 6378.1363e3
"""Earth's equatorial radius [m] (EGM 2008 / Vallado)."""

J2_EARTH: float = 1.0826267e-3
"""Earth's second zonal harmonic (EGM 2008)."""

MIN_ALTITUDE_M: float = 100e3
"""Lowest altitude the orbital and atmosphere models accept [m] (they are meaningless below
about 100 km, the Karman line)."""

MAX_ALTITUDE_M: float = 1e8
"""Highest altitude they accept [m] (100,000 km, well beyond geostationary orbit; a
circular two-body orbit is still meaningful there, and ``r^3`` stays far from overflow)."""
