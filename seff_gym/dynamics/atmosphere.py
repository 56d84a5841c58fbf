"""Atmospheric mass density: an embedded exponential table and NRLMSIS (optional).

**Exponential model** (default, no extra dependency). Vallado, *Fundamentals of
Astrodynamics and Applications* (4th ed., 2013), Table 8-4: for ``h0_k <= h < h0_{k+1}``

    rho(h) = rho0_k exp(-(h - h0_k) / H_k)

with the tabulated base altitudes ``h0_k`` (0-1000 km), base densities ``rho0_k`` and
scale heights ``H_k`` (:data:`EXPONENTIAL_TABLE`). Below 0 km the first band and above
1000 km the last band are extrapolated. The bands were fitted one by one, so the model
jumps slightly at the nodes (at most a few per cent at and above 100 km; the test suite
bounds it). :func:`exponential_density` is a numba scalar (``inline="always"``) callable
from other kernels; :func:`exponential_density_array` is its numpy version.

**NRLMSIS 2.1** (optional ``[atmosphere]`` extra: ``pip install seff-gym[atmosphere]``)
through the ``pymsis`` package, with the solar flux F10.7 (previous day), its 81-day
average F10.7a and the daily geomagnetic index Ap as inputs (:func:`msis_density`).
``pymsis`` is imported only when called.

:class:`AtmosphereConfig` selects a model and its inputs (frozen, validated) and evaluates
the density at an altitude. All altitudes are in metres and densities in kg/m^3.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from seff_gym.dynamics.earth import MIN_ALTITUDE_M
from seff_gym.validation import finite as _finite

__all__ = [
    "EXPONENTIAL_TABLE",
    "ATMOSPHERE_MODELS",
    "AtmosphereConfig",
    "exponential_density",
    "exponential_density_array",
    "msis_density",
]

# Vallado (2013), Table 8-4: base altitude [km], base density [kg/m^3], scale height [km].
_TABLE_KM = np.array(
    [
        (0.0, 1.225, 7.249),
        (25.0, 3.899e-2, 6.349),
        (30.0, 1.774e-2, 6.682),
        (40.0, 3.972e-3, 7.554),
        (50.0, 1.057e-3, 8.382),
        (60.0, 3.206e-4, 7.714),
        (70.0, 8.770e-5, 6.549),
        (80.0, 1.905e-5, 5.799),
        (90.0, 3.396e-6, 5.382),
        (100.0, 5.297e-7, 5.877),
        (110.0, 9.661e-8, 7.263),
        (120.0, 2.438e-8, 9.473),
        (130.0, 8.484e-9, 12.636),
        (140.0, 3.845e-9, 16.149),
        (150.0, 2.070e-9, 22.523),
        (180.0, 5.464e-10, 29.740),
        (200.0, 2.789e-10, 37.105),
        (250.0, 7.248e-11, 45.546),
        (300.0, 2.418e-11, 53.628),
        (350.0, 9.518e-12, 53.298),
        (400.0, 3.725e-12, 58.515),
        (450.0, 1.585e-12, 60.828),
        (500.0, 6.967e-13, 63.822),
        (600.0, 1.454e-13, 71.835),
        (700.0, 3.614e-14, 88.667),
        (800.0, 1.170e-14, 124.64),
        (900.0, 5.245e-15, 181.05),
        (1000.0, 3.019e-15, 268.00),
    ]
)

EXPONENTIAL_TABLE: NDArray[np.float64] = np.column_stack(
    [_TABLE_KM[:, 0] * 1e3, _TABLE_KM[:, 1], _TABLE_KM[:, 2] * 1e3]
)
"""Vallado (2013) Table 8-4 in SI, one row per band: base altitude [m], base density
[kg/m^3], scale height [m]. Read-only."""
EXPONENTIAL_TABLE.flags.writeable = False

_H0 = np.ascontiguousarray(EXPONENTIAL_TABLE[:, 0])
_RHO0 = np.ascontiguousarray(EXPONENTIAL_TABLE[:, 1])
_SCALE = np.ascontiguousarray(EXPONENTIAL_TABLE[:, 2])

ATMOSPHERE_MODELS: tuple[str, ...] = ("exponential", "msis")
"""Accepted values of :attr:`AtmosphereConfig.model`."""


@nb.njit(cache=True, inline="always")
def exponential_density(altitude_m: float) -> float:  # pragma: no cover (compiled)
    """Vallado's exponential density [kg/m^3] at ``altitude_m`` [m] (scalar, numba).

    Band ``k`` is the last one with ``h0_k <= altitude_m`` (the first band below 0 m).
    """
    k = 0
    for i in range(1, _H0.shape[0]):
        if altitude_m >= _H0[i]:
            k = i
        else:
            break
    return _RHO0[k] * math.exp(-(altitude_m - _H0[k]) / _SCALE[k])


def exponential_density_array(altitude_m: ArrayLike) -> float | NDArray[np.float64]:
    """Vectorised :func:`exponential_density`: float for a scalar, else an array."""
    h = np.asarray(altitude_m, dtype=np.float64)
    if not np.all(np.isfinite(h)):
        raise ValueError(f"altitude_m must be finite, got {altitude_m!r}")
    k = np.clip(np.searchsorted(_H0, h, side="right") - 1, 0, _H0.shape[0] - 1)
    rho = _RHO0[k] * np.exp(-(h - _H0[k]) / _SCALE[k])
    return float(rho) if rho.ndim == 0 else rho


def _import_pymsis() -> Any:
    try:
        import pymsis
    except ImportError as exc:  # pragma: no cover (depends on the environment)
        raise ImportError(
            "the 'msis' atmosphere needs the optional pymsis package: "
            "pip install 'seff-gym[atmosphere]'"
        ) from exc
    return pymsis


def msis_density(
    altitude_m: ArrayLike,
    f107: float = 150.0,
    f107a: float = 150.0,
    ap: float = 4.0,
    *,
    epoch: str = "2020-03-20T12:00",
    latitude_deg: float = 0.0,
    longitude_deg: float = 0.0,
) -> float | NDArray[np.float64]:
    """NRLMSIS 2.1 total mass density [kg/m^3] through ``pymsis`` (optional extra).

    Parameters
    ----------
    altitude_m : float or array_like
        Geodetic altitude(s) [m].
    f107, f107a : float
        Solar radio flux F10.7 of the previous day and its 81-day centred average [sfu].
    ap : float
        Daily geomagnetic index Ap (used for all seven Ap inputs of MSIS).
    epoch : str
        UTC date-time (ISO 8601) of the evaluation (local time and season matter).
    latitude_deg, longitude_deg : float
        Geodetic latitude and longitude [deg].
    """
    pymsis = _import_pymsis()
    h = np.atleast_1d(np.asarray(altitude_m, dtype=np.float64))
    n = h.shape[0]
    out = pymsis.calculate(
        np.full(n, np.datetime64(epoch)),
        np.full(n, float(longitude_deg)),
        np.full(n, float(latitude_deg)),
        h / 1e3,
        np.full(n, float(f107)),
        np.full(n, float(f107a)),
        np.full((n, 7), float(ap)),
    )
    rho = np.asarray(out[..., pymsis.Variable.MASS_DENSITY], dtype=np.float64).reshape(n)
    return float(rho[0]) if np.ndim(altitude_m) == 0 else rho


@dataclass(frozen=True)
class AtmosphereConfig:
    """Which density model and with which inputs (frozen, validated).

    Parameters
    ----------
    model : {"exponential", "msis"}
        Vallado's exponential table (default) or NRLMSIS 2.1 (needs ``pymsis``).
    f107, f107a : float
        Solar flux F10.7 and its 81-day average [sfu], in (0, 1000] (msis only). Default 150,
        moderate solar activity.
    ap : float
        Daily Ap, in [0, 400] (msis only). Default 4, quiet.
    density_scale : float
        Factor applied to the model density, in (0, 1000]; real density is uncertain by about a
        factor of 2.
    epoch : str
        UTC date-time of the msis evaluation (ISO 8601).
    latitude_deg, longitude_deg : float
        Where msis is evaluated [deg], latitude in [-90, 90].
    """

    model: str = "exponential"
    f107: float = 150.0
    f107a: float = 150.0
    ap: float = 4.0
    density_scale: float = 1.0
    epoch: str = "2020-03-20T12:00"
    latitude_deg: float = 0.0
    longitude_deg: float = 0.0

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if self.model not in ATMOSPHERE_MODELS:
            raise ValueError(f"model must be one of {ATMOSPHERE_MODELS}, got {self.model!r}")
        for name, high in (("f107", 1000.0), ("f107a", 1000.0), ("density_scale", 1000.0)):
            v = _finite(name, getattr(self, name))
            if not 0 < v <= high:
                raise ValueError(f"{name} must be in (0, {high:g}], got {v!r}")
            set_(self, name, v)
        ap = _finite("ap", self.ap)
        if not 0 <= ap <= 400:
            raise ValueError(f"ap must be in [0, 400] (the range of the Ap index), got {ap!r}")
        set_(self, "ap", ap)
        lat = _finite("latitude_deg", self.latitude_deg)
        if not -90.0 <= lat <= 90.0:
            raise ValueError(f"latitude_deg must be in [-90, 90], got {lat!r}")
        set_(self, "latitude_deg", lat)
        set_(self, "longitude_deg", _finite("longitude_deg", self.longitude_deg))
        try:
            np.datetime64(self.epoch)
        except (TypeError, ValueError):
            raise ValueError(f"epoch must be an ISO 8601 date-time, got {self.epoch!r}") from None

    def density(self, altitude_m: ArrayLike) -> float | NDArray[np.float64]:
        """Density [kg/m^3] at ``altitude_m`` [m] (>= 100 km), times ``density_scale``."""
        h = np.asarray(altitude_m, dtype=np.float64)
        if not np.all(np.isfinite(h)) or np.any(h < MIN_ALTITUDE_M):
            raise ValueError(
                f"altitude must be finite and >= {MIN_ALTITUDE_M:.0f} m, got {altitude_m!r}"
            )
        if self.model == "exponential":
            rho = exponential_density_array(h)
        else:
            rho = msis_density(
                h,
                self.f107,
                self.f107a,
                self.ap,
                epoch=self.epoch,
                latitude_deg=self.latitude_deg,
                longitude_deg=self.longitude_deg,
            )
        return rho * self.density_scale
