"""The paper's backstepping laws as pure functions of the state (paper Section 4, docs/physics.md).

Everything here is SI (m^2, m^2/rad, N m, rad/s; docs/physics.md "Conventions") and model-based: the
functions read the true attitude ``q``, body rate ``w``, the reference ``S_d, S_d', S_d''``
and the satellite model. Notation (paper Sections 2-4; ``S(a) b = a x b``):

* dynamics ``I w' - S(I w) w = tau``, i.e. ``I w' = (I w) x w + tau``
  (:mod:`seff_gym.dynamics.attitude`; checked in ``tests/baselines/test_backstepping.py``);
* ``e_e = S_d - S_eff``, ``e_e' = S_d' - G w`` (paper eq. ch:ctrl:eq:seffdot), ``G`` the
  row vector with ``S_eff' = G w`` and ``G'`` its rate along ``v^b' = v^b x w``;
* ``a = S_d' + k_e e_e`` and ``a' = S_d'' + k_e e_e'``;
* ``z1 = w - xi`` with ``xi`` the stabilising function (virtual rate).

Damped pseudo-inverse
---------------------
``G^+ = G^T / |G|^2`` is unbounded where ``G = 0`` (the ``S_eff`` maximum, and some
kinks where one-sided derivatives vanish). We use the damped (Tikhonov) inverse
``G^+ = G^T / (|G|^2 + eps^2)`` with ``eps = pinv_eps`` (default
:data:`DEFAULT_PINV_EPS` = 1e-3 m^2/rad = 10 cm^2/rad; typical ``|G|`` on the paper's
CubeSat is 100-300 cm^2/rad) and its exact rate
``(G^+)' = G'^T / g - 2 (G G'^T) G^T / g^2``, ``g = |G|^2 + eps^2``. Then
``|G^+| <= 1 / (2 eps)`` so ``|xi| <= |a| / (2 eps)`` (at most about 4 rad/s for the
paper's references) and ``G G^+ = rho = |G|^2 / g`` instead of 1: ``e_e' = -k_e e_e``
holds up to a relative error ``1 - rho`` (below 2e-3 once ``|G| > 20 cm^2/rad``).

Tracking law (paper Proposition, Section 4.2; docs/physics.md corrections)
------------------------------------------------------------------
``V1 = 1/2 e_e^2``; with ``w = xi + z1``:
``V1' = e_e (S_d' - G xi) - e_e G z1``. Choose ``xi = G^+ a``; then
``G xi = a`` (for ``rho = 1``) and ``V1' = -k_e e_e^2 - e_e G z1``.
``V2 = V1 + 1/2 z1^T I z1`` (the paper prints ``V1 + z1^T I z1``; the factor 1/2 is
needed for the printed law to cancel). ``I z1' = I w' - I xi' = (I w) x w + tau - I xi'``,
so ``V2' = -k_e e_e^2 - e_e G z1 + z1^T ((I w) x w + tau - I xi')``. With

    tau = I xi' - S(I w) w - K_z z1 + G^T e_e

(the paper prints ``- S(I w)`` without the trailing ``w``) the bracket is
``-K_z z1 + G^T e_e``: its ``z1^T G^T e_e`` cancels the cross term ``-e_e G z1`` and
``V2' = -k_e e_e^2 - z1^T K_z z1``. The derivative of ``xi`` along the motion is
``xi' = G^+ a' + (G^+)' a`` (paper's xi'). With the damping the exact identity is
``V2' = -rho k_e e_e^2 + (1 - rho) e_e S_d' - z1^T K_z z1``.

Tracking + Sun law (paper Theorem, Section 4.3; docs/physics.md corrections)
--------------------------------------------------------------------
``e_s = 1 - k_perp . n_perp`` (:mod:`seff_gym.engine.sun`). The paper takes ``e_s' = H w`` with
``H = (k_perp x n_perp)^T`` parallel to ``v^b``, hence ``G H^T = 0`` and ``H G^+ = 0``
(its Corollary). Take ``V1 = 1/2 k_s e_s^2 + 1/2 k_e e_e^2`` (the paper's). Then
``V1' = k_s e_s H w + k_e e_e (S_d' - G w)``. With

    xi = -k_s e_s H^T + G^+ a

(the paper prints ``+H^T k_s e_s``, which *raises* ``e_s`` since ``e_s' = +H w``):
``k_s e_s H xi = -k_s^2 e_s^2 |H|^2`` (``H G^+ = 0``) and
``k_e e_e (S_d' - G xi) = -k_e^2 e_e^2`` (``G H^T = 0``, ``G G^+ = 1``), leaving the cross
term ``(k_s e_s H - k_e e_e G) z1``. ``V2 = V1 + 1/2 z1^T I z1`` and

    tau = I xi' - S(I w) w - K_z z1 + (k_e e_e G - k_s e_s H)^T

cancel it: ``V2' = -k_s^2 |H|^2 e_s^2 - k_e^2 e_e^2 - z1^T K_z z1`` (the paper prints
``+ k_s e_s H``). ``xi' = -k_s (e_s' H^T + e_s H'^T) + G^+ a' + (G^+)' a`` with the exact
``e_s' = J w`` and ``H'`` from :func:`seff_gym.engine.sun.sun_jacobian_rate`.

Note that the ``e_e`` feedback in this law is weighted by ``k_e`` (= 1e-6 in the paper),
so unlike the tracking law it has practically no ``G^T e_e`` term: tracking in case 2
rests on the feed-forward ``G^+ S_d'`` alone.

**The gap in the paper's law** (``sun_jacobian="paper"``): ``e_s' = H w`` only holds for
``w`` parallel to ``v^b``. In general ``e_s' = J w`` with ``J = H + c n_perp^T``
(:func:`seff_gym.engine.sun.sun_error_full_jacobian`); ``J H^T = |H|^2`` still, but
``J G^+ != 0``. With ``w = xi``: ``e_s' = -k_s e_s |H|^2 + J G^+ a``, so the area
feed-forward can drive ``e_s`` up, and the true
``V2' = -k_s^2 |H|^2 e_s^2 - k_e^2 e_e^2 - z1^T K_z z1 + k_s e_s (J - H)(G^+ a + z1)``.

**Exact variant** (``sun_jacobian="exact"``): use ``J`` and keep the Sun motion out of
``G``'s range. With ``N = I - G^+ G`` (symmetric positive definite; the projector onto
``G``'s null space for ``eps -> 0``), ``u = N J^T``, ``m = J u >= 0`` and
``p = J G^+ a``:

    xi = G^+ a - beta u,   beta = k_s e_s + p m / (m^2 + delta^2),

with ``delta = null_eps`` (default :data:`DEFAULT_NULL_EPS`). Then
``J xi = -k_s e_s m + p delta^2 / (m^2 + delta^2)``: for ``m >> delta`` the feed-forward's
effect on ``e_s`` is cancelled and ``e_s' = -k_s e_s m <= 0`` when ``w = xi``; near
``m = 0`` (``J`` along ``G``: no rotation turns the panels without changing ``S_eff``) the
cancellation fades out instead of demanding unbounded rates. ``G u = (1 - rho) G J^T``
is small, so tracking is not disturbed. ``V1`` as above with ``J`` for ``H`` gives the
torque ``tau = I xi' - S(I w) w - K_z z1 + (k_e e_e G - k_s e_s J)^T`` and
``V2' = k_s e_s J xi + k_e e_e (S_d' - G xi) - z1^T K_z z1``; ``xi'`` is the exact
derivative of the expression above (using ``J'``, ``G'`` and ``(G^+)'``).

Derivatives of ``S_eff``
------------------------
``derivatives="exact"`` (default) takes ``S, G, G'`` from the exact engine
(:meth:`seff_gym.Satellite.area_derivatives`); ``"finite_difference"`` uses the paper's
route (:func:`seff_gym.dynamics.finite_difference.fd_area_derivatives`, gradient and Hessian in
``q``, step ``fd_step``). ``H, H', J, J'`` are exact in both cases (:mod:`seff_gym.engine.sun`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal, NamedTuple

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from seff_gym.dynamics.attitude import body_vector
from seff_gym.dynamics.finite_difference import DEFAULT_STEP, fd_area_derivatives
from seff_gym.engine.geometry import Satellite
from seff_gym.engine.sun import (
    sun_error_and_jacobian,
    sun_error_full_jacobian,
    sun_full_jacobian_rate,
    sun_jacobian_rate,
)
from seff_gym.paper import PAPER_CASES

__all__ = [
    "DEFAULT_PINV_EPS",
    "DEFAULT_NULL_EPS",
    "Derivatives",
    "SunJacobian",
    "TrackingGains",
    "SunTrackingGains",
    "LawTerms",
    "area_terms",
    "damped_pinv",
    "damped_pinv_kernel",
    "torque_kernel",
    "tracking_terms",
    "sun_tracking_terms",
    "unit_directions",
]

Derivatives = Literal["exact", "finite_difference"]
SunJacobian = Literal["paper", "exact"]

DEFAULT_PINV_EPS: float = 1e-3
"""Damping ``eps`` of ``G^+ = G^T / (|G|^2 + eps^2)`` [m^2/rad] (10 cm^2/rad)."""

DEFAULT_NULL_EPS: float = 1e-2
"""Fade-out scale ``delta`` of the exact Sun variant's cancellation, in units of
``m = J N J^T`` [1/rad^2] (typical ``m`` is 0.1-5)."""


def _gain_matrix(k: float | ArrayLike, name: str) -> NDArray[np.float64]:
    """Scalar, diagonal (3,) or full (3, 3) gain -> (3, 3) symmetric positive definite."""
    arr = np.asarray(k, dtype=np.float64)
    if arr.ndim == 0:
        mat = float(arr) * np.eye(3)
    elif arr.shape == (3,):
        mat = np.diag(arr)
    elif arr.shape == (3, 3):
        mat = arr.copy()
    else:
        raise ValueError(f"{name} must be a scalar, (3,) or (3, 3), got shape {arr.shape}")
    if not np.all(np.isfinite(mat)) or not np.allclose(mat, mat.T):
        raise ValueError(f"{name} must be finite and symmetric")
    if np.min(np.linalg.eigvalsh(mat)) <= 0:
        raise ValueError(f"{name} must be positive definite")
    return mat


def check_positive_gain(x: float, name: str, strict: bool = True) -> float:
    x = float(x)
    if not np.isfinite(x) or x < 0 or (strict and x == 0):
        raise ValueError(f"{name} must be {'> 0' if strict else '>= 0'}, got {x!r}")
    return x


class _LawGains:
    """Validation and ``K_z`` shared by the gain dataclasses (fields ``k_e``, ``k_z``, ...).

    ``_nonnegative`` names the scalar gains checked ``>= 0``, in order; ``k_z`` is then
    checked symmetric positive definite.
    """

    _nonnegative: ClassVar[tuple[str, ...]] = ("k_e",)
    k_z: float | tuple[float, ...]

    def __post_init__(self) -> None:
        for name in self._nonnegative:
            check_positive_gain(getattr(self, name), name, strict=False)
        _gain_matrix(self.k_z, "k_z")

    @property
    def k_z_matrix(self) -> NDArray[np.float64]:
        """``K_z`` as a (3, 3) array."""
        return _gain_matrix(self.k_z, "k_z")


@dataclass(frozen=True)
class TrackingGains(_LawGains):
    """Gains of the tracking law; defaults are the paper's case 1 (Section 5).

    Attributes
    ----------
    k_e : float
        Area-error gain [1/s] (paper: 1e-6).
    k_z : float or array_like
        ``K_z`` [N m s]: scalar (times I3), diagonal (3,) or (3, 3) (paper: 0.05 I3).
    """

    k_e: float = PAPER_CASES[1].k_e
    k_z: float | tuple[float, ...] = PAPER_CASES[1].k_z


@dataclass(frozen=True)
class SunTrackingGains(_LawGains):
    """Gains of the tracking + Sun law; defaults are the paper's case 2 (Section 5).

    Attributes
    ----------
    k_e : float
        Area-error gain [1/s] (paper: 1e-6).
    k_s : float
        Sun-error gain [1/s] (paper: 0.1).
    k_z : float or array_like
        ``K_z`` [N m s] (paper: 0.03 I3).
    """

    _nonnegative: ClassVar[tuple[str, ...]] = ("k_e", "k_s")

    k_e: float = PAPER_CASES[2].k_e
    k_s: float = PAPER_CASES[2].k_s  # type: ignore[assignment]
    k_z: float | tuple[float, ...] = PAPER_CASES[2].k_z


@dataclass(frozen=True)
class LawTerms:
    """Everything one evaluation of a law computes (SI units).

    Attributes
    ----------
    tau : (3,) commanded torque [N m] (before any actuator limit).
    xi, xi_dot : (3,) stabilising function [rad/s] and its time derivative [rad/s^2].
    z1 : (3,) ``w - xi`` [rad/s].
    s_eff : ``S_eff`` [m^2].
    e_e, e_e_dot : area error [m^2] and its rate ``S_d' - G w`` [m^2/s].
    g, g_dot : (3,) ``G`` [m^2/rad] and ``G'`` [m^2/(rad s)].
    e_s, e_s_dot : Sun error and its exact rate ``J w`` (0 for the tracking law).
    sun_jac : (3,) the Jacobian the law uses (``H`` or ``J``; zeros for tracking).
    v1, v2 : the Lyapunov functions ``V1`` and ``V2 = V1 + 1/2 z1^T I z1``.
    """

    tau: NDArray[np.float64]
    xi: NDArray[np.float64]
    xi_dot: NDArray[np.float64]
    z1: NDArray[np.float64]
    s_eff: float
    e_e: float
    e_e_dot: float
    g: NDArray[np.float64]
    g_dot: NDArray[np.float64]
    e_s: float
    e_s_dot: float
    sun_jac: NDArray[np.float64]
    v1: float
    v2: float


def area_terms(
    satellite: Satellite,
    q: NDArray[np.float64],
    w: NDArray[np.float64],
    v_inertial: NDArray[np.float64],
    derivatives: Derivatives = "exact",
    fd_step: float = DEFAULT_STEP,
) -> tuple[float, NDArray[np.float64], NDArray[np.float64]]:
    """``(S_eff, G, G')`` at attitude ``q`` and rate ``w`` by the chosen route.

    Parameters
    ----------
    satellite : Satellite
        Geometry.
    q, w : ndarray
        Unit quaternion (4,) and body rate (3,) [rad/s].
    v_inertial : ndarray, shape (3,)
        Flow direction in {i}.
    derivatives : {"exact", "finite_difference"}
        Exact engine or the paper's finite-difference route in ``q``.
    fd_step : float
        Quaternion step of the finite-difference route.

    Returns
    -------
    tuple
        ``S_eff`` [m^2], ``G`` (3,) [m^2/rad], ``G'`` (3,) [m^2/(rad s)].
    """
    if derivatives == "exact":
        s, g, gd = satellite.area_derivatives(body_vector(q, v_inertial), w)
    elif derivatives == "finite_difference":
        s, g, gd = fd_area_derivatives(satellite, q, w, v_inertial, fd_step)
    else:
        raise ValueError(f"derivatives must be 'exact' or 'finite_difference', got {derivatives!r}")
    return float(s), np.asarray(g, dtype=np.float64), np.asarray(gd, dtype=np.float64)


def damped_pinv(
    g: NDArray[np.float64], g_dot: NDArray[np.float64], eps: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """Damped pseudo-inverse of the row ``G``, its exact time derivative and ``G G^+``.

    ``G^+ = G^T / (|G|^2 + eps^2)``,
    ``(G^+)' = G'^T / g - 2 (G . G') G^T / g^2`` with ``g = |G|^2 + eps^2``.

    Parameters
    ----------
    g, g_dot : ndarray, shape (3,)
        ``G`` and ``G'``.
    eps : float
        Damping (> 0) in the units of ``G``.

    Returns
    -------
    tuple
        ``G^+`` (3,), ``(G^+)'`` (3,) and ``rho = G G^+ = |G|^2 / g`` in [0, 1).
    """
    gp, gpd, rho = damped_pinv_kernel(
        np.asarray(g, dtype=np.float64), np.asarray(g_dot, dtype=np.float64), float(eps)
    )
    return gp, gpd, float(rho)


@njit(cache=True, error_model="numpy")
def damped_pinv_kernel(g, g_dot, eps):
    """:func:`damped_pinv` compiled, its one implementation: the paper's laws call it
    through :func:`damped_pinv`, the compiled smooth law
    (:func:`baselines.smooth_kernel.smooth_terms`) directly."""
    gg = g[0] * g[0] + g[1] * g[1] + g[2] * g[2]
    den = gg + eps * eps
    gp = g / den
    gpd = (
        g_dot / den
        - (2.0 * (g[0] * g_dot[0] + g[1] * g_dot[1] + g[2] * g_dot[2]) / (den * den)) * g
    )
    return gp, gpd, gg / den


@njit(cache=True, error_model="numpy")
def torque_kernel(inertia, w, xi, xi_dot, k_z, feedback):
    """The backstepping torque, compiled, its one implementation: :func:`law_terms` (the
    paper's laws) and the compiled smooth law (:func:`baselines.smooth_kernel.smooth_terms`)
    call it.

    ``z1 = w - xi``, ``tau = I xi' - S(I w) w - K_z z1 + feedback`` (paper Proposition
    and Theorem, with the trailing ``w`` of docs/physics.md) and ``1/2 z1^T I z1``, the
    term that ``V2`` adds to ``V1``. Returns ``(tau, z1, 1/2 z1^T I z1)``.
    """
    z1 = w - xi
    i_w = np.empty(3)
    i_xi_dot = np.empty(3)
    k_z1 = np.empty(3)
    i_z1 = np.empty(3)
    for r in range(3):
        i_w[r] = inertia[r, 0] * w[0] + inertia[r, 1] * w[1] + inertia[r, 2] * w[2]
        i_xi_dot[r] = (
            inertia[r, 0] * xi_dot[0] + inertia[r, 1] * xi_dot[1] + inertia[r, 2] * xi_dot[2]
        )
        k_z1[r] = k_z[r, 0] * z1[0] + k_z[r, 1] * z1[1] + k_z[r, 2] * z1[2]
        i_z1[r] = inertia[r, 0] * z1[0] + inertia[r, 1] * z1[1] + inertia[r, 2] * z1[2]
    tau = np.empty(3)
    for r in range(3):
        a, b = (r + 1) % 3, (r + 2) % 3
        gyro = i_w[a] * w[b] - i_w[b] * w[a]  # component r of S(I w) w = (I w) x w
        tau[r] = i_xi_dot[r] - gyro - k_z1[r] + feedback[r]
    return tau, z1, 0.5 * (z1[0] * i_z1[0] + z1[1] * i_z1[1] + z1[2] * i_z1[2])


def check_state(q: ArrayLike, w: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    qq = np.asarray(q, dtype=np.float64).reshape(4)
    ww = np.asarray(w, dtype=np.float64).reshape(3)
    n = float(np.sqrt(qq @ qq))
    if not (np.all(np.isfinite(qq)) and np.all(np.isfinite(ww)) and n > 0):
        raise ValueError("q and w must be finite and q non-zero")
    return qq / n, ww


def unit_vector(x: ArrayLike) -> NDArray[np.float64]:
    """``x / |x|`` as float64."""
    arr = np.asarray(x, dtype=np.float64)
    return arr / np.linalg.norm(arr)


def unit_directions(
    satellite: Satellite,
    v_inertial: ArrayLike,
    k_inertial: ArrayLike,
    n_body: ArrayLike | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Flow ``v^i``, Sun ``k^i`` (in {i}) and panel normal ``n^b`` (in {b}) as unit vectors.

    ``n_body=None`` takes ``satellite.panel_normal``.
    """
    nb = satellite.panel_normal if n_body is None else np.asarray(n_body, dtype=np.float64)
    return unit_vector(v_inertial), unit_vector(k_inertial), nb / np.linalg.norm(nb)


class AreaPart(NamedTuple):
    """The ``S_eff`` part common to both laws (module docstring, SI units).

    ``e_e = S_d - S_eff``, ``e_e' = S_d' - G w``, ``a = S_d' + k_e e_e``,
    ``a' = S_d'' + k_e e_e'`` and the damped ``G^+``, ``(G^+)'``.
    """

    s: float
    g: NDArray[np.float64]
    g_dot: NDArray[np.float64]
    e_e: float
    e_e_dot: float
    a: float
    a_dot: float
    gp: NDArray[np.float64]
    gp_dot: NDArray[np.float64]


def _area_part(
    satellite: Satellite,
    q: NDArray[np.float64],
    w: NDArray[np.float64],
    v_inertial: NDArray[np.float64],
    s_d: float,
    s_d_dot: float,
    s_d_ddot: float,
    k_e: float,
    derivatives: Derivatives,
    pinv_eps: float,
    fd_step: float,
) -> AreaPart:
    """Area error, its rate, ``a``, ``a'`` and ``G^+``, ``(G^+)'`` at state ``(q, w)``."""
    s, g, gd = area_terms(satellite, q, w, v_inertial, derivatives, fd_step)
    e_e = s_d - s
    e_e_dot = s_d_dot - float(g @ w)
    a = s_d_dot + k_e * e_e
    a_dot = s_d_ddot + k_e * e_e_dot
    gp, gpd, _ = damped_pinv(g, gd, check_positive_gain(pinv_eps, "pinv_eps"))
    return AreaPart(s, g, gd, e_e, e_e_dot, a, a_dot, gp, gpd)


def law_terms(
    inertia: NDArray[np.float64],
    w: NDArray[np.float64],
    xi: NDArray[np.float64],
    xi_dot: NDArray[np.float64],
    k_z: NDArray[np.float64],
    feedback: NDArray[np.float64],
    area: AreaPart,
    e_s: float,
    e_s_dot: float,
    sun_jac: NDArray[np.float64],
    v1: float,
) -> LawTerms:
    """``z1 = w - xi``, ``tau = I xi' - S(I w) w - K_z z1 + feedback``, ``V2 = V1 + 1/2 z1^T I z1``
    (:func:`torque_kernel`).

    ``feedback`` is the law's Lyapunov cross-term (``G^T e_e`` for tracking).
    """
    tau, z1, kinetic = torque_kernel(
        np.ascontiguousarray(inertia, dtype=np.float64),
        np.ascontiguousarray(w, dtype=np.float64),
        np.ascontiguousarray(xi, dtype=np.float64),
        np.ascontiguousarray(xi_dot, dtype=np.float64),
        np.ascontiguousarray(k_z, dtype=np.float64),
        np.ascontiguousarray(feedback, dtype=np.float64),
    )
    return LawTerms(
        tau=tau,
        xi=xi,
        xi_dot=xi_dot,
        z1=z1,
        s_eff=area.s,
        e_e=area.e_e,
        e_e_dot=area.e_e_dot,
        g=area.g,
        g_dot=area.g_dot,
        e_s=e_s,
        e_s_dot=e_s_dot,
        sun_jac=sun_jac,
        v1=v1,
        v2=v1 + float(kinetic),
    )


def tracking_terms(
    q: ArrayLike,
    w: ArrayLike,
    s_d: float,
    s_d_dot: float,
    s_d_ddot: float,
    satellite: Satellite,
    v_inertial: ArrayLike = (1.0, 0.0, 0.0),
    gains: TrackingGains | None = None,
    *,
    derivatives: Derivatives = "exact",
    pinv_eps: float = DEFAULT_PINV_EPS,
    fd_step: float = DEFAULT_STEP,
) -> LawTerms:
    """The tracking law (paper Proposition, Sec. 4.2, with docs/physics.md's corrections).

    ``xi = G^+ (S_d' + k_e e_e)``, ``z1 = w - xi``,
    ``xi' = G^+ (S_d'' + k_e e_e') + (G^+)' (S_d' + k_e e_e)``,
    ``tau = I xi' - S(I w) w - K_z z1 + G^T e_e``; ``V2 = 1/2 e_e^2 + 1/2 z1^T I z1``.
    See the module docstring for the derivation of the signs.

    Parameters
    ----------
    q, w : array_like
        Quaternion (4,) (normalised here) and body rate (3,) [rad/s].
    s_d, s_d_dot, s_d_ddot : float
        Reference and its first two derivatives [m^2, m^2/s, m^2/s^2].
    satellite : Satellite
        Geometry and inertia.
    v_inertial : array_like, shape (3,)
        Flow direction in {i} (normalised here).
    gains : TrackingGains, optional
        Defaults to the paper's case 1.
    derivatives, pinv_eps, fd_step
        Derivative route, damping of ``G^+`` [m^2/rad] and finite-difference step.

    Returns
    -------
    LawTerms
        Torque and intermediate terms.
    """
    gains = TrackingGains() if gains is None else gains
    qq, ww = check_state(q, w)
    vi = unit_vector(v_inertial)
    inertia = satellite.require_inertia()
    ar = _area_part(
        satellite, qq, ww, vi, s_d, s_d_dot, s_d_ddot, gains.k_e, derivatives, pinv_eps, fd_step
    )
    xi = ar.gp * ar.a
    xi_dot = ar.gp * ar.a_dot + ar.gp_dot * ar.a
    return law_terms(
        inertia,
        ww,
        xi,
        xi_dot,
        gains.k_z_matrix,
        ar.g * ar.e_e,
        ar,
        e_s=0.0,
        e_s_dot=0.0,
        sun_jac=np.zeros(3),
        v1=0.5 * ar.e_e * ar.e_e,
    )


def sun_tracking_terms(
    q: ArrayLike,
    w: ArrayLike,
    s_d: float,
    s_d_dot: float,
    s_d_ddot: float,
    satellite: Satellite,
    v_inertial: ArrayLike = (1.0, 0.0, 0.0),
    k_inertial: ArrayLike = (0.0, 1.0, 1.0),
    n_body: ArrayLike | None = None,
    gains: SunTrackingGains | None = None,
    *,
    sun_jacobian: SunJacobian = "paper",
    derivatives: Derivatives = "exact",
    pinv_eps: float = DEFAULT_PINV_EPS,
    null_eps: float = DEFAULT_NULL_EPS,
    fd_step: float = DEFAULT_STEP,
    cross_term: bool = True,
) -> LawTerms:
    """The tracking + Sun-pointing law (paper Theorem, Sec. 4.3, docs/physics.md's corrections).

    ``sun_jacobian="paper"``: ``xi = -k_s e_s H^T + G^+ a``,
    ``tau = I xi' - S(I w) w - K_z z1 + (k_e e_e G - k_s e_s H)^T``.
    ``sun_jacobian="exact"``: ``xi = G^+ a - beta N J^T`` and ``J`` for ``H`` in the torque.
    ``V2 = 1/2 k_s e_s^2 + 1/2 k_e e_e^2 + 1/2 z1^T I z1``. Derivation in the module
    docstring.

    Parameters
    ----------
    q, w : array_like
        Quaternion (4,) and body rate (3,) [rad/s].
    s_d, s_d_dot, s_d_ddot : float
        Reference and its derivatives [m^2, m^2/s, m^2/s^2].
    satellite : Satellite
        Geometry and inertia.
    v_inertial, k_inertial : array_like, shape (3,)
        Flow and Sun directions in {i} (normalised here).
    n_body : array_like, shape (3,), optional
        Panel normal in {b}; default ``satellite.panel_normal`` (+x_b for the paper's).
    gains : SunTrackingGains, optional
        Defaults to the paper's case 2.
    sun_jacobian : {"paper", "exact"}
        Which Sun Jacobian the law is built on.
    derivatives, pinv_eps, null_eps, fd_step
        Derivative route, damping of ``G^+``, fade-out scale of the exact variant and
        finite-difference step.

    Returns
    -------
    LawTerms
        Torque and intermediate terms.
    """
    gains = SunTrackingGains() if gains is None else gains
    qq, ww = check_state(q, w)
    vi, ki, nb = unit_directions(satellite, v_inertial, k_inertial, n_body)
    inertia = satellite.require_inertia()
    k_e, k_s = gains.k_e, gains.k_s
    ar = _area_part(
        satellite, qq, ww, vi, s_d, s_d_dot, s_d_ddot, k_e, derivatives, pinv_eps, fd_step
    )
    g, gd, e_e, a, a_dot, gp, gpd = ar.g, ar.g_dot, ar.e_e, ar.a, ar.a_dot, ar.gp, ar.gp_dot
    v_b = body_vector(qq, vi)
    k_b = body_vector(qq, ki)
    e_s, jac = sun_error_full_jacobian(v_b, k_b, nb)
    e_s_dot = float(jac @ ww)
    if sun_jacobian == "paper":
        _, sj = sun_error_and_jacobian(v_b, k_b, nb)
        sj_dot = sun_jacobian_rate(v_b, k_b, nb, ww)
        xi = -k_s * e_s * sj + gp * a
        xi_dot = -k_s * (e_s_dot * sj + e_s * sj_dot) + gp * a_dot + gpd * a
    elif sun_jacobian == "exact":
        sj = jac
        sj_dot = sun_full_jacobian_rate(v_b, k_b, nb, ww)
        d2 = check_positive_gain(null_eps, "null_eps") ** 2
        nmat = np.eye(3) - np.outer(gp, g)
        nmat_dot = -(np.outer(gpd, g) + np.outer(gp, gd))
        u = nmat @ sj
        u_dot = nmat_dot @ sj + nmat @ sj_dot
        m = float(sj @ u)
        m_dot = float(sj_dot @ u + sj @ u_dot)
        p = float(sj @ gp) * a
        p_dot = float(sj_dot @ gp + sj @ gpd) * a + float(sj @ gp) * a_dot
        den = m * m + d2
        beta = k_s * e_s + p * m / den
        beta_dot = (
            k_s * e_s_dot + (p_dot * m + p * m_dot) / den - 2.0 * p * m * m * m_dot / (den * den)
        )
        xi = gp * a - beta * u
        xi_dot = gpd * a + gp * a_dot - beta_dot * u - beta * u_dot
    else:
        raise ValueError(f"sun_jacobian must be 'paper' or 'exact', got {sun_jacobian!r}")
    return law_terms(
        inertia,
        ww,
        xi,
        xi_dot,
        gains.k_z_matrix,
        float(cross_term) * ((k_e * e_e) * g - (k_s * e_s) * sj),
        ar,
        e_s=float(e_s),
        e_s_dot=e_s_dot,
        sun_jac=np.asarray(sj, dtype=np.float64),
        v1=0.5 * k_s * e_s * e_s + 0.5 * k_e * e_e * e_e,
    )
