"""Reaction wheels: configuration and the compiled actuator model of the flight tier.

Model (Schaub and Junkins, *Analytical Mechanics of Space Systems*, reaction-wheel
equations of motion, with balanced wheels). Wheel ``i`` spins about the body-fixed unit
axis ``a_i`` (column ``i`` of the 3xN axis matrix ``A``); its state is its spin-axis
angular momentum ``h_i = J_s (Omega_i + a_i . w)`` [N m s], with ``Omega_i`` its speed
relative to the body and ``J_s`` its spin inertia. With ``I`` the spacecraft inertia
*without* the wheels' spin-axis inertia (for CubeSat wheels ``J_s ~ 1e-5 kg m^2``, three
orders below the bus, so the paper's inertia serves as ``I``), the total angular momentum
is ``H = I w + A h`` and::

    h_i'  = u_i + f_i                                     (motor torque + friction)
    I w'  = (I w + A h) x w + tau + tau_ext,   tau = -A h'  (reaction on the body)

from ``d/dt (R H) = R tau_ext``. With ``tau_ext = 0`` the inertial momentum ``R(q) H`` is
constant and the kinetic energy ``T = 1/2 w^T I w + sum h_i^2 / (2 J_s)`` changes only by
the wheels' work, ``T' = sum (u_i + f_i) Omega_i`` (``tests/dynamics/test_wheels.py`` checks both).

Friction on wheel ``i``: ``f_i = -c_v Omega_i - c_c sign(Omega_i)`` (viscous and Coulomb).

Command path (:func:`wheel_command`, once per control period, as flight software would): a
commanded body torque ``tau_c`` is mapped to motor torques ``u = -A^+ tau_c`` (the
pseudo-inverse ``A^+ = A^T (A A^T)^-1``, minimum-norm; exact for three orthogonal wheels),
each ``u_i`` is clipped to ``+-max_torque`` (counted as *clipped*), then limited so that
the wheel cannot pass its momentum capacity over the period, ``|h_i + u_i T| <=
max_momentum`` (counted as *saturated*; a wheel at capacity cannot accelerate further in
that direction but may always decelerate). Friction only decelerates, so the capacity holds
exactly on ``h``. (It bounds the spin-axis momentum ``h_i``; the relative momentum ``J_s
Omega_i`` differs by ``J_s a_i . w``, below 0.3 % of the default capacity up to 2 rad/s.)

The kernels are ``numba.njit(inline="always")`` primitives on scalars and small arrays
that write into caller-owned buffers (no allocation in a step).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numba as nb
import numpy as np
from numpy.typing import NDArray

from seff_gym.validation import finite, finite_array, positive

__all__ = [
    "DEFAULT_WHEEL_INERTIA",
    "DEFAULT_WHEEL_MAX_TORQUE",
    "DEFAULT_WHEEL_MAX_MOMENTUM",
    "DEFAULT_WHEEL_VISCOUS_FRICTION",
    "DEFAULT_WHEEL_COULOMB_FRICTION",
    "WHEEL_LIMITS",
    "ISOTROPIC_PYRAMID_ELEVATION",
    "ReactionWheelConfig",
    "wheel_command",
    "wheel_momentum_rates",
    "wheel_momentum_body",
    "wheel_energy",
]

DEFAULT_WHEEL_MAX_MOMENTUM: float = 10e-3
"""Momentum capacity per wheel [N m s] (10 mN m s): the small-CubeSat wheel class that
fits a 3U bus (commercial 3U wheels advertise a few to about 20 mN m s)."""

DEFAULT_WHEEL_MAX_TORQUE: float = 1e-3
"""Torque limit per wheel [N m] (1 mN m), the same hardware class (typically 0.2-5 mN m)."""

DEFAULT_WHEEL_INERTIA: float = 1.5e-5
"""Spin-axis inertia per wheel [kg m^2]: capacity / inertia = 667 rad/s (6,400 rpm), a
typical top speed of such wheels."""

DEFAULT_WHEEL_VISCOUS_FRICTION: float = 1.5e-8
"""Viscous friction coefficient [N m s/rad]: 1 % of the torque limit at top speed
(illustrative order of magnitude, not a datasheet figure)."""

DEFAULT_WHEEL_COULOMB_FRICTION: float = 1e-5
"""Coulomb friction [N m]: 1 % of the torque limit (illustrative order of magnitude)."""

ISOTROPIC_PYRAMID_ELEVATION: float = math.atan(1.0 / math.sqrt(2.0))
"""Elevation [rad] (35.26 deg) of a 4-wheel pyramid with ``A A^T = (4/3) I`` (isotropic)."""

_JIT = {"cache": True, "fastmath": False, "error_model": "numpy"}


WHEEL_LIMITS: dict[str, tuple[float, float]] = {
    "wheel_inertia": (1e-9, 1.0),
    "max_torque": (1e-9, 1.0),
    "max_momentum": (1e-9, 100.0),
    "viscous_friction": (0.0, 1.0),
    "coulomb_friction": (0.0, 1.0),
}
"""Accepted range of each wheel field (SI): from below the smallest CubeSat wheel to above
the wheels of a small satellite (``J_s`` 1e-6 to 1e-2 kg m^2, motor 0.2 mN m to 0.2 N m).
Outside it one RK4 step of the wheel equation overflows or underflows."""


@dataclass(frozen=True)
class ReactionWheelConfig:
    """A reaction-wheel assembly (validated, immutable).

    Parameters
    ----------
    axes : (3, N) array_like or None
        Spin axes in body axes, one column per wheel (normalised); None: three wheels on
        the body axes (``A = I``). Must have rank 3 (full three-axis control).
    wheel_inertia : float
        Spin-axis inertia ``J_s`` of each wheel [kg m^2].
    max_torque : float
        Motor torque limit per wheel [N m].
    max_momentum : float
        Momentum capacity per wheel [N m s] (saturation).
    viscous_friction : float
        ``c_v`` [N m s/rad], >= 0.
    coulomb_friction : float
        ``c_c`` [N m], >= 0.
    """

    axes: Any = None
    wheel_inertia: float = DEFAULT_WHEEL_INERTIA
    max_torque: float = DEFAULT_WHEEL_MAX_TORQUE
    max_momentum: float = DEFAULT_WHEEL_MAX_MOMENTUM
    viscous_friction: float = DEFAULT_WHEEL_VISCOUS_FRICTION
    coulomb_friction: float = DEFAULT_WHEEL_COULOMB_FRICTION

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        a = np.eye(3) if self.axes is None else finite_array("axes", self.axes)
        if a.ndim != 2 or a.shape[0] != 3:
            raise ValueError(f"axes must be a (3, N) matrix, got shape {a.shape}")
        if a.shape[1] == 0:
            raise ValueError("axes: need at least one wheel (N >= 1), got zero")
        norms = np.linalg.norm(a, axis=0)
        if np.any(norms < 1e-12):
            raise ValueError("axes: every spin axis must be a non-zero vector")
        a = a / norms
        if a.shape[1] < 3 or np.linalg.matrix_rank(a, tol=1e-9) < 3:
            raise ValueError(
                f"axes must span 3 dimensions (rank 3) for three-axis control, got rank "
                f"{np.linalg.matrix_rank(a, tol=1e-9)}"
            )
        set_(self, "axes", tuple(tuple(float(x) for x in row) for row in a))
        for name, (low, high) in WHEEL_LIMITS.items():
            v = finite(name, getattr(self, name))
            if not low <= v <= high:
                raise ValueError(f"{name} must be in [{low:g}, {high:g}], got {v!r}")
            set_(self, name, v)

    @classmethod
    def pyramid(cls, elevation: float = ISOTROPIC_PYRAMID_ELEVATION, **kwargs: Any):
        """Four wheels in a pyramid about body z: ``a_i = [cos e cos az_i, cos e sin az_i,
        sin e]`` with ``az_i = 45, 135, 225, 315 deg``; ``elevation`` ``e`` in (0, pi/2)."""
        e = float(elevation)
        if not 0.0 < e < 0.5 * math.pi:
            raise ValueError(f"elevation must be in (0, pi/2) rad, got {elevation!r}")
        az = np.deg2rad([45.0, 135.0, 225.0, 315.0])
        axes = np.vstack(
            [math.cos(e) * np.cos(az), math.cos(e) * np.sin(az), np.full(4, math.sin(e))]
        )
        return cls(axes=axes, **kwargs)

    @property
    def n_wheels(self) -> int:
        """Number of wheels ``N``."""
        return len(self.axes[0])

    @property
    def axis_matrix(self) -> NDArray[np.float64]:
        """``A`` (3, N): unit spin axes as columns."""
        return np.array(self.axes, dtype=np.float64)

    @property
    def command_matrix(self) -> NDArray[np.float64]:
        """``A^+ = A^T (A A^T)^-1`` (N, 3): minimum-norm wheel torques of a body torque."""
        a = self.axis_matrix
        return a.T @ np.linalg.inv(a @ a.T)

    @property
    def top_speed(self) -> float:
        """Wheel speed at capacity [rad/s]: ``max_momentum / wheel_inertia``."""
        return self.max_momentum / self.wheel_inertia

    def scaled(self, torque_scale: float = 1.0, momentum_scale: float = 1.0):
        """A copy with the torque limit and momentum capacity scaled (randomisation)."""
        return replace(
            self,
            axes=self.axis_matrix,
            max_torque=self.max_torque * positive("torque_scale", torque_scale),
            max_momentum=self.max_momentum * positive("momentum_scale", momentum_scale),
        )


# --------------------------------------------------------------------------- kernels
@nb.njit(inline="always", **_JIT)
def wheel_command(tau0, tau1, tau2, command_matrix, h, max_torque, max_momentum, period, u):
    """Motor torques ``u`` (N,) for the body torque command ``tau_c`` over one period.

    ``u = -A^+ tau_c`` (the body feels ``-A u``), clipped to ``+-max_torque`` and then to
    the room left before the capacity, ``(+-max_momentum - h_i) / period`` (never forcing
    a deceleration). Returns ``(n_clipped, n_saturated)``.
    """
    n_clipped = 0
    n_saturated = 0
    for i in range(u.shape[0]):
        ui = -(
            command_matrix[i, 0] * tau0 + command_matrix[i, 1] * tau1 + command_matrix[i, 2] * tau2
        )
        if ui > max_torque:
            ui = max_torque
            n_clipped += 1
        elif ui < -max_torque:
            ui = -max_torque
            n_clipped += 1
        room_up = max((max_momentum - h[i]) / period, 0.0)
        room_down = min((-max_momentum - h[i]) / period, 0.0)
        if ui > room_up:
            ui = room_up
            n_saturated += 1
        elif ui < room_down:
            ui = room_down
            n_saturated += 1
        u[i] = ui
    return n_clipped, n_saturated


@nb.njit(inline="always", **_JIT)
def wheel_momentum_rates(u, h, w0, w1, w2, axes, wheel_inertia, viscous, coulomb, h_dot):
    """Fill ``h_dot`` (N,) with ``u_i + f_i`` and return the body reaction torque ``-A h'``.

    ``Omega_i = h_i / J_s - a_i . w``; ``f_i = -c_v Omega_i - c_c sign(Omega_i)``.
    Returns the three body components of ``tau = -A h'`` [N m].
    """
    t0 = 0.0
    t1 = 0.0
    t2 = 0.0
    for i in range(h.shape[0]):
        a0 = axes[0, i]
        a1 = axes[1, i]
        a2 = axes[2, i]
        omega = h[i] / wheel_inertia - (a0 * w0 + a1 * w1 + a2 * w2)
        f = -viscous * omega
        if omega > 0.0:
            f -= coulomb
        elif omega < 0.0:
            f += coulomb
        hd = u[i] + f
        h_dot[i] = hd
        t0 -= a0 * hd
        t1 -= a1 * hd
        t2 -= a2 * hd
    return t0, t1, t2


@nb.njit(inline="always", **_JIT)
def wheel_momentum_body(h, axes):
    """Body components of the wheels' momentum ``A h`` [N m s]."""
    h0 = 0.0
    h1 = 0.0
    h2 = 0.0
    for i in range(h.shape[0]):
        h0 += axes[0, i] * h[i]
        h1 += axes[1, i] * h[i]
        h2 += axes[2, i] * h[i]
    return h0, h1, h2


@nb.njit(inline="always", **_JIT)
def wheel_energy(h, wheel_inertia):
    """Kinetic energy stored in the wheels' spin ``sum h_i^2 / (2 J_s)`` [J]."""
    e = 0.0
    for i in range(h.shape[0]):
        e += h[i] * h[i]
    return 0.5 * e / wheel_inertia
