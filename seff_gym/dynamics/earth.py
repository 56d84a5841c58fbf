"""Earth's constants, their one home (SI units).

The orbit of the flight tier (:mod:`seff_gym.dynamics.orbit`), the relative motion of the
formation (:mod:`seff_gym.dynamics.relative_orbit`) and the atmosphere
(:mod:`seff_gym.dynamics.atmosphere`) read them from here.
"""

from __future__ import annotations

from typing import Any

from seff_gym.validation import finite

__all__ = ["MU_EARTH", "R_EARTH", "J2_EARTH", "MIN_ALTITUDE_M", "MAX_ALTITUDE_M", "check_altitude"]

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


def check_altitude(name: str, value: Any) -> float:
    """``value`` as a finite altitude [m] in [:data:`MIN_ALTITUDE_M`, :data:`MAX_ALTITUDE_M`],
    or ValueError naming ``name``."""
    alt = finite(name, value)
    if not MIN_ALTITUDE_M <= alt <= MAX_ALTITUDE_M:
        raise ValueError(
            f"{name} must be in [{MIN_ALTITUDE_M:.0f}, {MAX_ALTITUDE_M:.0f}] m, got {value!r}"
        )
    return alt
