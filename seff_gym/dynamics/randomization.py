"""Per-episode domain randomisation of the flight tier's plant parameters.

One :class:`RandomizationConfig` holds every range; :meth:`RandomizationConfig.draw` takes
the environment's seeded generator (``np_random``) and returns the drawn values, which
the environment reports in ``info``. Every value is drawn independently:

=========================  ======================  ===========  ==========================
value                      default range           law          why this range
=========================  ======================  ===========  ==========================
``inertia_scale`` (3)      [0.9, 1.1] per axis     uniform      +-10 % mass-property
                                                                 knowledge of a CubeSat
``inertia_product`` (3)    +-0.02 of               uniform      small misalignment of the
                           ``sqrt(I_ii I_jj)``                  principal axes
``center_of_mass_offset``  +-5 mm per axis         uniform      CoM knowledge; the CubeSat
                                                                 standard allows up to 2 cm
``drag_coefficient``       [2.0, 2.6]              uniform      free-molecular C_D of
                                                                 compact satellites
``density_scale``          [0.5, 2.0]              log-uniform  real density is uncertain
                                                                 by a factor of about 2
``wheel_torque_scale``     [0.8, 1.2]              uniform      wheel-to-wheel spread,
``wheel_momentum_scale``   [0.8, 1.2]              uniform      ageing, supply voltage
``sensor_noise_scale``     [0.5, 2.0]              log-uniform  unit-to-unit noise spread
=========================  ======================  ===========  ==========================

The inertia is ``I'_ii = s_i I_ii``, ``I'_ij = sqrt(s_i s_j) I_ij + f_ij sqrt(I'_ii
I'_jj)`` (``i != j``, ``f`` the drawn product fractions for xy, xz, yz). A draw is kept
only if ``I'`` is a physical inertia (symmetric positive definite, principal moments
satisfying the triangle inequality); otherwise the inertia part is redrawn (at most
:data:`MAX_INERTIA_TRIES` times, then ValueError): the result is always inside the ranges
and always physical.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from seff_gym.dynamics.disturbances import MAX_CENTER_OF_MASS_OFFSET, MAX_DRAG_COEFFICIENT
from seff_gym.engine.geometry import check_inertia
from seff_gym.validation import at_most, interval, non_negative

__all__ = ["MAX_INERTIA_TRIES", "MAX_SCALE_FACTOR", "LOG_UNIFORM", "RandomizationConfig"]

MAX_INERTIA_TRIES: int = 100
"""Redraws of the inertia before a range is declared unable to keep it physical."""

MAX_SCALE_FACTOR: float = 100.0
"""Upper bound of every randomised scale factor (inertia, density, wheel torque and
momentum, sensor noise): two orders of magnitude cover any uncertainty of these models,
and beyond them the plant leaves the float range."""

LOG_UNIFORM: frozenset[str] = frozenset({"density_scale", "sensor_noise_scale"})
"""Ranges drawn log-uniformly (factors); the others are uniform."""

_SCALES = (
    "inertia_scale",
    "drag_coefficient",
    "density_scale",
    "wheel_torque_scale",
    "wheel_momentum_scale",
    "sensor_noise_scale",
)


@dataclass(frozen=True)
class RandomizationConfig:
    """Ranges of the per-episode randomisation (see the module table). A range
    ``(x, x)`` fixes the value; :meth:`off` gives the nominal plant every episode.

    Parameters
    ----------
    inertia_scale, drag_coefficient, density_scale, wheel_torque_scale,
    wheel_momentum_scale, sensor_noise_scale : (low, high)
        Ranges of positive values.
    inertia_product : float
        Bound ``f_max`` in [0, 0.5) of the product-of-inertia fractions.
    center_of_mass_offset : float
        Bound [m] of each component of the centre-of-mass offset.
    """

    inertia_scale: tuple[float, float] = (0.9, 1.1)
    inertia_product: float = 0.02
    center_of_mass_offset: float = 5e-3
    drag_coefficient: tuple[float, float] = (2.0, 2.6)
    density_scale: tuple[float, float] = (0.5, 2.0)
    wheel_torque_scale: tuple[float, float] = (0.8, 1.2)
    wheel_momentum_scale: tuple[float, float] = (0.8, 1.2)
    sensor_noise_scale: tuple[float, float] = (0.5, 2.0)

    def __post_init__(self) -> None:
        for name in _SCALES:
            lo, hi = interval(name, getattr(self, name), lower=0.0)
            if lo <= 0.0:
                raise ValueError(f"{name}: low must be > 0, got {getattr(self, name)!r}")
            bound = MAX_DRAG_COEFFICIENT if name == "drag_coefficient" else MAX_SCALE_FACTOR
            at_most(f"{name}: high", hi, bound)
            object.__setattr__(self, name, (lo, hi))
        f = non_negative("inertia_product", self.inertia_product)
        if f >= 0.5:
            raise ValueError(f"inertia_product must be below 0.5, got {f!r}")
        object.__setattr__(self, "inertia_product", f)
        offset = non_negative("center_of_mass_offset", self.center_of_mass_offset)
        at_most("center_of_mass_offset", offset, MAX_CENTER_OF_MASS_OFFSET, " m")
        object.__setattr__(self, "center_of_mass_offset", offset)

    @classmethod
    def off(cls, drag_coefficient: float = 2.2) -> RandomizationConfig:
        """Every range collapsed on the nominal value (``drag_coefficient`` kept as given)."""
        one = (1.0, 1.0)
        return cls(
            inertia_scale=one,
            inertia_product=0.0,
            center_of_mass_offset=0.0,
            drag_coefficient=(drag_coefficient, drag_coefficient),
            density_scale=one,
            wheel_torque_scale=one,
            wheel_momentum_scale=one,
            sensor_noise_scale=one,
        )

    def ranges(self) -> dict[str, tuple[float, float]]:
        """Each drawn value's range (vectors: per component)."""
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        out["inertia_product"] = (-self.inertia_product, self.inertia_product)
        out["center_of_mass_offset"] = (-self.center_of_mass_offset, self.center_of_mass_offset)
        return out

    def _sample(self, rng: np.random.Generator, name: str, size: int | None = None) -> Any:
        lo, hi = self.ranges()[name]
        if name in LOG_UNIFORM:
            x = np.exp(rng.uniform(math.log(lo), math.log(hi), size))
        else:
            x = rng.uniform(lo, hi, size)
        return np.clip(x, lo, hi)  # exp/log round-off must not leave the range

    def draw(self, rng: np.random.Generator, inertia: ArrayLike | None = None) -> dict[str, Any]:
        """One episode's values (keys as the fields; vectors as (3,) arrays).

        With the nominal ``inertia`` (3, 3) the result also holds the drawn ``'inertia'``,
        redrawing ``inertia_scale`` and ``inertia_product`` until it is physical.
        """
        out: dict[str, Any] = {}
        nominal = None if inertia is None else check_inertia(inertia)
        for _ in range(MAX_INERTIA_TRIES):
            out["inertia_scale"] = self._sample(rng, "inertia_scale", 3)
            out["inertia_product"] = self._sample(rng, "inertia_product", 3)
            if nominal is None:
                break
            candidate = _perturbed_inertia(nominal, out["inertia_scale"], out["inertia_product"])
            try:
                out["inertia"] = check_inertia(candidate)
                break
            except ValueError:
                continue
        else:
            raise ValueError(
                "inertia_scale/inertia_product: ranges too wide to keep this inertia "
                f"physical in {MAX_INERTIA_TRIES} draws"
            )
        out["center_of_mass_offset"] = self._sample(rng, "center_of_mass_offset", 3)
        for name in _SCALES[1:]:
            out[name] = float(self._sample(rng, name))
        return out


def _perturbed_inertia(nominal: np.ndarray, scale: np.ndarray, product: np.ndarray) -> np.ndarray:
    """``I'`` of the module docstring; ``product`` holds the xy, xz, yz fractions."""
    s = np.sqrt(scale)
    out = nominal * np.outer(s, s)
    for (i, j), f in zip(((0, 1), (0, 2), (1, 2)), product, strict=True):
        out[i, j] = out[j, i] = out[i, j] + f * math.sqrt(out[i, i] * out[j, j])
    return out
