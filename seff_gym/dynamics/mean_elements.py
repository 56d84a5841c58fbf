"""Mean-element motion of circular orbits under drag: the phasing model of a constellation.

A fleet released together spreads around its orbit by differential drag: each satellite's
drag area sets how fast its orbit decays, and a lower orbit runs faster. Over hours to
months only the mean semi-major axis ``a`` and argument of latitude ``u`` matter (the
orbit stays circular to first order in drag; the attitude loop is far faster). For a
satellite of ballistic coefficient ``B = C_D S / m`` [m^2/kg]:

    da/dt = -rho(a - R_E) B sqrt(mu a)          (drag work on a circular orbit)
    du/dt = n(a) = sqrt(mu / a^3)

with the density of :mod:`seff_gym.dynamics.atmosphere` at the altitude ``a - R_E``
(the exponential model times a scale factor per satellite; a :class:`DensityProfile`,
which carries NRLMSIS's profile under each day's solar activity, gives that factor at
each satellite's altitude and day, :func:`profile_factor`). Differentiating ``n``, the
mean motion grows at ``dn/dt = 3/2 rho B mu / a^2``: the phase of satellite i relative to
j obeys the double integrator

    theta_ij'' = k (B_i - B_j),   k = 3/2 rho mu / a^2                         (1)

so that with ``B`` in ``[B_lo, B_hi]`` the relative phase acceleration is at most
``alpha = k (B_hi - B_lo)`` (:func:`phase_acceleration_bound`), and the minimum time to
bring a phase error and its rate to zero is the double integrator's bang-bang time
(:func:`min_time_double_integrator`). With a constant density the motion has a closed
form (:func:`constant_density_solution`): ``sqrt(a)`` falls linearly in time.

The compiled step (:func:`propagate_mean_elements`, or its threaded twin for large batches)
integrates every satellite with RK4 on a fixed step; all functions take SI units and
radians.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np
from numpy.typing import NDArray

from seff_gym.dynamics.atmosphere import exponential_density
from seff_gym.dynamics.earth import MU_EARTH, R_EARTH

__all__ = [
    "FLAT_PROFILE",
    "DensityProfile",
    "constant_density_solution",
    "even_slots",
    "mean_element_rates",
    "min_time_double_integrator",
    "min_time_double_integrator_array",
    "phase_acceleration_bound",
    "phase_gain",
    "profile_factor",
    "propagate_mean_elements",
    "propagate_mean_elements_parallel",
    "rk4_mean_elements",
    "wrap_angle",
]

_JIT = {"cache": True, "fastmath": False, "error_model": "numpy"}


@nb.njit(inline="always", **_JIT)
def mean_element_rates(a, b, density_scale):  # pragma: no cover (compiled)
    """``(da/dt, du/dt)`` of a circular orbit of semi-major axis ``a`` [m] and ballistic
    coefficient ``b`` [m^2/kg] in the exponential atmosphere times ``density_scale``."""
    rho = density_scale * exponential_density(a - R_EARTH)
    return -rho * b * math.sqrt(MU_EARTH * a), math.sqrt(MU_EARTH / (a * a * a))


@nb.njit(inline="always", **_JIT)
def rk4_mean_elements(a, u, b, density_scale, dt, steps):  # pragma: no cover (compiled)
    """``(a, u)`` of one satellite after ``steps`` RK4 steps of ``dt`` [s], ``b`` and
    ``density_scale`` held: the one integration both drivers below share."""
    for _ in range(steps):
        k1a, k1u = mean_element_rates(a, b, density_scale)
        k2a, k2u = mean_element_rates(a + 0.5 * dt * k1a, b, density_scale)
        k3a, k3u = mean_element_rates(a + 0.5 * dt * k2a, b, density_scale)
        k4a, k4u = mean_element_rates(a + dt * k3a, b, density_scale)
        a += dt * (k1a + 2.0 * k2a + 2.0 * k3a + k4a) / 6.0
        u += dt * (k1u + 2.0 * k2u + 2.0 * k3u + k4u) / 6.0
    return a, u


@nb.njit(**_JIT)
def propagate_mean_elements(a, u, b, density_scale, dt, steps):  # pragma: no cover
    """Advance every satellite ``i`` (``a[i]`` [m], ``u[i]`` [rad], in place) by ``steps``
    RK4 steps of ``dt`` [s] with its ballistic coefficient ``b[i]`` and density scale
    ``density_scale[i]`` held."""
    for i in range(a.shape[0]):
        a[i], u[i] = rk4_mean_elements(a[i], u[i], b[i], density_scale[i], dt, steps)


@nb.njit(cache=True, fastmath=False, error_model="numpy", parallel=True)
def propagate_mean_elements_parallel(a, u, b, density_scale, dt, steps):  # pragma: no cover
    """:func:`propagate_mean_elements` over the satellites in parallel (numba's threads):
    each satellite's arithmetic is the same, so are its bits."""
    for i in nb.prange(a.shape[0]):
        a[i], u[i] = rk4_mean_elements(a[i], u[i], b[i], density_scale[i], dt, steps)


class DensityProfile(NamedTuple):
    """A density factor on the exponential model per day and altitude: row ``d`` of
    ``log_ratio`` holds ``log(rho_d(h) / rho_exp(h))`` at the altitudes ``h0 + j dh`` [m]
    (one column: the same factor at every altitude)."""

    h0: float
    dh: float
    log_ratio: NDArray[np.float64]


FLAT_PROFILE: DensityProfile = DensityProfile(0.0, 1.0, np.zeros((1, 1)))
"""The exponential model itself: one day, one node, factor 1."""
FLAT_PROFILE.log_ratio.flags.writeable = False


def profile_factor(
    profile: DensityProfile, day: NDArray[np.int64] | int, altitude_m: NDArray[np.float64] | float
) -> NDArray[np.float64]:
    """The profile's factor on the exponential model for each ``(day, altitude)`` pair
    (arrays broadcast): ``exp`` of row ``day``'s ``log_ratio`` interpolated linearly in
    altitude, held beyond the end nodes (one node: that factor everywhere)."""
    h0, dh, table = profile
    day = np.asarray(day, dtype=np.int64)
    h = np.asarray(altitude_m, dtype=np.float64)
    day, h = np.broadcast_arrays(day, h)
    g = table.shape[1]
    if g == 1:
        return np.exp(table[day, 0])
    x = np.clip((h - h0) / dh, 0.0, g - 1.0)
    j = np.minimum(x.astype(np.int64), g - 2)
    w = x - j
    return np.exp(table[day, j] + w * (table[day, j + 1] - table[day, j]))


def constant_density_solution(
    a0: float, u0: float, b: float, rho: float, t: NDArray[np.float64] | float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(a(t), u(t))`` at a constant density ``rho``: with ``s = sqrt(a)``,
    ``ds/dt = -c`` for ``c = rho b sqrt(mu) / 2``, so ``s = s0 - c t`` and
    ``u = u0 + sqrt(mu) (1/s^2 - 1/s0^2) / (2 c)`` (``u0 + n0 t`` when ``c = 0``)."""
    t = np.asarray(t, dtype=np.float64)
    s0 = math.sqrt(a0)
    c = 0.5 * rho * b * math.sqrt(MU_EARTH)
    s = s0 - c * t
    if c == 0.0:
        return np.full_like(t, a0), u0 + math.sqrt(MU_EARTH / a0**3) * t
    return s * s, u0 + math.sqrt(MU_EARTH) * (1.0 / (s * s) - 1.0 / (s0 * s0)) / (2.0 * c)


def phase_gain(a: float, rho: float) -> float:
    """``k = 3/2 rho mu / a^2`` [1/s^2 per m^2/kg] of eq. (1): the rate of change of the
    mean motion per unit of ballistic coefficient."""
    return 1.5 * rho * MU_EARTH / (a * a)


def phase_acceleration_bound(a: float, rho: float, b_lo: float, b_hi: float) -> float:
    """``alpha = k (b_hi - b_lo)`` [rad/s^2]: the largest relative phase acceleration of
    two satellites whose ballistic coefficients lie in ``[b_lo, b_hi]``."""
    return phase_gain(a, rho) * (b_hi - b_lo)


def min_time_double_integrator(x: float, v: float, alpha: float) -> float:
    """Minimum time [s] to bring ``x'' = w``, ``|w| <= alpha``, from ``(x, v)`` to rest at
    the origin: one switch of a bang-bang control,
    ``T = s v / alpha + 2 sqrt(v^2 / 2 + s alpha x) / alpha`` with
    ``s = sign(x + v |v| / (2 alpha))`` (either sign on the switching curve). Rest to
    rest: ``2 sqrt(|x| / alpha)``."""
    if not alpha > 0.0:
        raise ValueError(f"alpha must be > 0, got {alpha!r}")
    s = math.copysign(1.0, x + v * abs(v) / (2.0 * alpha))
    return s * v / alpha + 2.0 * math.sqrt(max(0.5 * v * v + s * alpha * x, 0.0)) / alpha


def min_time_double_integrator_array(
    x: NDArray[np.float64], v: NDArray[np.float64], alpha: NDArray[np.float64] | float
) -> NDArray[np.float64]:
    """:func:`min_time_double_integrator` element by element (arrays broadcast; every
    ``alpha`` must be > 0), with the same operations in the same order."""
    x, v = np.asarray(x, dtype=np.float64), np.asarray(v, dtype=np.float64)
    alpha = np.asarray(alpha, dtype=np.float64)
    if not np.all(alpha > 0.0):
        raise ValueError(f"alpha must be > 0, got {alpha!r}")
    s = np.copysign(1.0, x + v * np.abs(v) / (2.0 * alpha))
    return s * v / alpha + 2.0 * np.sqrt(np.maximum(0.5 * v * v + s * alpha * x, 0.0)) / alpha


def even_slots(n: int, offset: float = 0.0) -> NDArray[np.float64]:
    """``n`` evenly spaced phases ``offset + 2 pi k / n`` [rad]."""
    return offset + 2.0 * math.pi * np.arange(n) / n


def wrap_angle(x: NDArray[np.float64] | float) -> NDArray[np.float64]:
    """``x`` wrapped to ``[-pi, pi)``."""
    return (np.asarray(x, dtype=np.float64) + math.pi) % (2.0 * math.pi) - math.pi
