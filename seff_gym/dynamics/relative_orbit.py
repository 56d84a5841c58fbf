"""Linear relative orbital motion about a circular reference orbit, driven by differential drag.

Frame: local-vertical-local-horizontal (LVLH, Hill) of the leader (or virtual leader) on a
circular orbit of radius ``r`` and mean motion ``n = sqrt(mu / r^3)``: ``x`` radial
(outwards), ``y`` along-track (along the orbital velocity), ``z`` cross-track (along the
orbit normal). State ``X = [x, y, z, x', y', z']`` (m, m/s).

**Hill-Clohessy-Wiltshire** (HCW):

    x'' - 2 n y' - 3 n^2 x = a_x
    y'' + 2 n x'           = a_y
    z'' + n^2 z            = a_z

with the closed-form state-transition matrix :func:`hcw_stm` and, from rest, the closed-form
response to a constant along-track acceleration ``a`` (:func:`hcw_along_track_response`):

    x(t) = 2 a / n^2 (n t - sin n t),    y(t) = a / n^2 (4 (1 - cos n t) - 3/2 n^2 t^2).

A follower that decelerates (``a < 0``) sinks (``x < 0``) and, on the lower, faster orbit,
*gains* along-track (``y -> +`` with ``-3/2 a t^2``): the "drag paradox" that differential
drag exploits.

**Schweighart-Sedwick** (J2, linearised; Schweighart & Sedwick, "High-fidelity linearized J2
model for satellite formation flight", J. Guid. Control Dyn. 25(6), 2002), in-plane:

    x'' - 2 (n c) y' - (5 c^2 - 2) n^2 x = a_x,    y'' + 2 (n c) x' = a_y,

``c = sqrt(1 + s)``, ``s = 3 J2 R_e^2 / (8 r^2) (1 + 3 cos 2i)``. For a coplanar pair (no
differential inclination or node, the case of a drag formation) the cross-track motion is
the free oscillator ``z'' + (n c)^2 z = a_z`` used here (the SS forcing term vanishes;
the cross-track frequency correction of a non-coplanar pair is left out). ``J2 -> 0``
gives ``c -> 1``: HCW.

**Discretisation.** :func:`discretize` gives the exact zero-order-hold pair
``X_{k+1} = A_d X_k + B_d u_k`` (matrix exponential of the augmented ``[[A, B], [0, 0]] T``
by scaling and squaring of a Taylor series), computed once per model and period;
:func:`zoh_step` applies it inside compiled kernels. Nothing integrates the continuous
system numerically here (the tests hold an RK4 oracle of it).

**Differential drag** (:func:`differential_drag_acceleration`). Drag decelerates each
satellite along its velocity, which is ``+y`` to first order (the relative velocity is
m/s against 7.7 km/s): ``a_i = -1/2 rho v^2 C_D S_i / m_i`` along ``+y``. The follower's
acceleration relative to the leader is the difference

    a_y = a_f - a_l = -1/2 rho v^2 C_D (S_f / m_f - S_l / m_l),

negative when the follower's ballistic coefficient ``C_D S_f / m_f`` exceeds the leader's:
more follower area decelerates the follower relative to the leader (it then sinks and drifts
ahead, see above). ``v = sqrt(mu / r)`` is the
circular orbital speed (the atmosphere's co-rotation, about 6 % at 51.6 deg, is neglected).

The density uncertainty is a multiplicative log-normal factor ``exp(xi)``, ``xi`` an
Ornstein-Uhlenbeck process (:func:`ou_step`, exact discretisation) that the controller
does not see.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from seff_gym.dynamics.earth import J2_EARTH, MU_EARTH, R_EARTH

__all__ = [
    "STATE_SIZE",
    "mean_motion",
    "circular_speed",
    "ss_c",
    "continuous_matrices",
    "discretize",
    "hcw_stm",
    "hcw_along_track_response",
    "zoh_step",
    "differential_drag_acceleration",
    "decay_rate",
    "ou_step",
]

STATE_SIZE: int = 6
"""``[x, y, z, x', y', z']``."""


def mean_motion(altitude_m: float) -> float:
    """Mean motion ``n = sqrt(mu / r^3)`` [rad/s] of a circular orbit at ``altitude_m``."""
    r = R_EARTH + float(altitude_m)
    return math.sqrt(MU_EARTH / r**3)


def circular_speed(altitude_m: float) -> float:
    """Circular orbital speed ``v = sqrt(mu / r)`` [m/s]."""
    return math.sqrt(MU_EARTH / (R_EARTH + float(altitude_m)))


def ss_c(altitude_m: float, inclination_rad: float, j2: float = J2_EARTH) -> float:
    """Schweighart-Sedwick ``c = sqrt(1 + s)``, ``s = 3 J2 R_e^2 / (8 r^2) (1 + 3 cos 2i)``."""
    r = R_EARTH + float(altitude_m)
    s = 3.0 * j2 * R_EARTH**2 / (8.0 * r * r) * (1.0 + 3.0 * math.cos(2.0 * inclination_rad))
    return math.sqrt(1.0 + s)


def continuous_matrices(n: float, c: float = 1.0) -> tuple[NDArray[np.float64], NDArray]:
    """``(A, B)`` of ``X' = A X + B a`` (6x6, 6x3): SS with ``c``, HCW with ``c = 1``."""
    a = np.zeros((6, 6))
    a[0:3, 3:6] = np.eye(3)
    a[3, 0] = (5.0 * c * c - 2.0) * n * n
    a[3, 4] = 2.0 * n * c
    a[4, 3] = -2.0 * n * c
    a[5, 2] = -((n * c) ** 2)
    b = np.zeros((6, 3))
    b[3:6, :] = np.eye(3)
    return a, b


def _expm(m: NDArray[np.float64]) -> NDArray[np.float64]:
    """Matrix exponential by scaling and squaring of a 20-term Taylor series."""
    norm = float(np.max(np.sum(np.abs(m), axis=1)))
    k = max(0, int(math.ceil(math.log2(norm))) + 1) if norm > 0.5 else 0
    ms = m / 2.0**k
    out = np.eye(m.shape[0])
    term = np.eye(m.shape[0])
    for j in range(1, 21):
        term = term @ ms / j
        out = out + term
    for _ in range(k):
        out = out @ out
    return out


def discretize(
    n: float, period: float, c: float = 1.0
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Exact zero-order-hold ``(A_d, B_d)`` over ``period`` [s] (6x6, 6x3, C-contiguous)."""
    a, b = continuous_matrices(n, c)
    aug = np.zeros((9, 9))
    aug[:6, :6] = a
    aug[:6, 6:] = b
    e = _expm(aug * float(period))
    return np.ascontiguousarray(e[:6, :6]), np.ascontiguousarray(e[:6, 6:])


def hcw_stm(n: float, t: float) -> NDArray[np.float64]:
    """Closed-form HCW state-transition matrix ``Phi(t)`` (6x6), ``X(t) = Phi(t) X(0)``."""
    s, c = math.sin(n * t), math.cos(n * t)
    nt = n * t
    return np.array(
        [
            [4 - 3 * c, 0, 0, s / n, 2 * (1 - c) / n, 0],
            [6 * (s - nt), 1, 0, -2 * (1 - c) / n, (4 * s - 3 * nt) / n, 0],
            [0, 0, c, 0, 0, s / n],
            [3 * n * s, 0, 0, c, 2 * s, 0],
            [-6 * n * (1 - c), 0, 0, -2 * s, 4 * c - 3, 0],
            [0, 0, -n * s, 0, 0, c],
        ]
    )


def hcw_along_track_response(n: float, a: float, t: ArrayLike) -> NDArray[np.float64]:
    """Closed-form HCW state at ``t`` from rest under a constant along-track ``a`` [m/s^2].

    Returns ``(..., 6)``: ``x = 2a/n^2 (nt - sin nt)``, ``y = a/n^2 (4(1 - cos nt) - 3/2 n^2
    t^2)``, ``x' = 2a/n (1 - cos nt)``, ``y' = a (4 sin(nt)/n - 3t)``, ``z = z' = 0``.
    """
    t = np.asarray(t, dtype=np.float64)
    s, c = np.sin(n * t), np.cos(n * t)
    out = np.zeros((*t.shape, 6))
    out[..., 0] = 2 * a / n**2 * (n * t - s)
    out[..., 1] = a / n**2 * (4 * (1 - c) - 1.5 * (n * t) ** 2)
    out[..., 3] = 2 * a / n * (1 - c)
    out[..., 4] = a * (4 * s / n - 3 * t)
    return out


@nb.njit(cache=True, inline="always")
def zoh_step(ad, bd, x, u, out):  # pragma: no cover (compiled)
    """``out = A_d x + B_d u`` (6x6, 6x3; ``out`` must not alias ``x``)."""
    for i in range(6):
        acc = 0.0
        for j in range(6):
            acc += ad[i, j] * x[j]
        for j in range(3):
            acc += bd[i, j] * u[j]
        out[i] = acc


@nb.njit(cache=True, inline="always")
def differential_drag_acceleration(rho, v, cd, s_f, m_f, s_l, m_l):  # pragma: no cover
    """Along-track relative acceleration [m/s^2]: ``-1/2 rho v^2 C_D (S_f/m_f - S_l/m_l)``."""
    return -0.5 * rho * v * v * cd * (s_f / m_f - s_l / m_l)


def decay_rate(rho: float, altitude_m: float, cd: float, area: float, mass: float) -> float:
    """Altitude loss rate [m/s] of a circular orbit: ``da/dt = -(C_D S / m) rho sqrt(mu a)``.

    From the energy ``E = -mu m / (2a)``: ``dE/dt = F . v = -1/2 rho C_D S v^3`` and
    ``v^2 = mu / a`` give ``da/dt = 2 a^2 / (mu m) dE/dt = -rho C_D S / m sqrt(mu a)``.
    """
    a = R_EARTH + float(altitude_m)
    return -rho * cd * area / mass * math.sqrt(MU_EARTH * a)


@nb.njit(cache=True, inline="always")
def ou_step(xi, dt, tau, sigma, noise):  # pragma: no cover (compiled)
    """Exact Ornstein-Uhlenbeck step: stationary std ``sigma``, correlation time ``tau``.

    ``xi' = xi e^{-dt/tau} + sigma sqrt(1 - e^{-2 dt/tau}) noise`` with ``noise ~ N(0, 1)``.
    """
    e = math.exp(-dt / tau)
    return xi * e + sigma * math.sqrt(1.0 - e * e) * noise
