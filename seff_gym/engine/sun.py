"""Sun-pointing error in the invariant subspace of ``S_eff`` (paper Section 4.3, docs/physics.md).

Inputs are body-frame unit vectors: ``v^b`` (flow/velocity direction), ``k^b`` (towards the
Sun) and ``n^b`` (solar-panel normal, fixed in the body; default ``+x_b``, see
:data:`DEFAULT_PANEL_NORMAL` -- with the paper's geometry the panels lie in the plane of the
hull's +x face, docs/physics.md "The CubeSat"). With ``P = I - v v^T``::

    k_perp = (v x k) x v / |(v x k) x v| = P k / |P k|
    n_perp = (v x n) x v / |(v x n) x v| = P n / |P n|
    e_s    = 1 - k_perp . n_perp                      (in [0, 2])
    H      = (k_perp x n_perp)^T                      (paper eq. e_s_dot; parallel to v)

Motion: the body turns with rate ``w`` (in {b}) while ``v^i`` and ``k^i`` are constant, so
``v^b' = v^b x w``, ``k^b' = k^b x w`` and ``n^b' = 0``.

Sign and completeness of ``e_s' = H w`` (checked numerically in ``tests/engine/test_sun.py``):

* For a rotation about the flow (``w || v``, the freedom that leaves ``S_eff`` unchanged)
  ``e_s' = +H w`` exactly: the paper's sign of ``H`` in eq. (e_s_dot) is right, and with it
  the Sun term of the control law must enter with a minus sign (docs/physics.md "Control laws").
* For a general ``w`` the paper's derivation misses that ``n_perp`` moves in the body when
  ``v^b`` tilts relative to ``n^b``. The exact rate is ``e_s' = J w`` with::

      J = H + s (n . v) / |P n| n_perp^T,   s = k_perp . (v x n_perp) = -v . H^T

  (:func:`sun_error_full_jacobian`). ``J = H`` when ``n . v = 0`` or ``e_s in {0, 2}``; in
  general ``J`` is *not* parallel to ``v``, so ``G J^T != 0``. ``J v = H v`` and ``J n = 0``
  (``e_s`` is unchanged by rotations about the body-fixed panel normal). At the paper's
  initial attitude ``|J| ~ 2.1`` while ``|H| ~ 1.0``.

:func:`sun_jacobian_rate` and :func:`sun_full_jacobian_rate` give the exact time derivatives
``H'`` and ``J'`` along the motion (needed in ``xi'``).

Degenerate case: if ``k`` or ``n`` is (anti)parallel to ``v`` (``|P k|`` or ``|P n|`` below
:data:`DEGENERATE_TOL`) then ``k_perp``/``n_perp`` are undefined; all functions then return
``e_s = 1`` (the mean over all in-plane angles) and zero Jacobians and rates -- never NaN.
Near that set ``J`` and ``J'`` grow like ``1/|P n|``.

All functions are ``numba.njit(cache=True, fastmath=False)`` kernels taking ``float64``
arrays of shape (3,); inputs are normalised internally.
"""

from __future__ import annotations

import numba as nb
import numpy as np
from numpy.typing import NDArray

__all__ = [
    "DEFAULT_PANEL_NORMAL",
    "DEGENERATE_TOL",
    "sun_error",
    "sun_error_scalar",
    "sun_error_and_jacobian",
    "sun_error_full_jacobian",
    "sun_error_rate",
    "sun_jacobian_rate",
    "sun_full_jacobian_rate",
    "sun_projection",
]

DEFAULT_PANEL_NORMAL: NDArray[np.float64] = np.array([1.0, 0.0, 0.0])
"""Default solar-panel normal ``n^b = +x_b`` (the panels are flush with the +x hull face)."""

DEGENERATE_TOL: float = 1e-9
"""Below this ``|P k|`` or ``|P n|`` (sine of the angle to ``v``) the error is undefined."""

_JIT = {"cache": True, "fastmath": False}


@nb.njit(**_JIT)
def _cross(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    out = np.empty(3)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


@nb.njit(**_JIT)
def _dot(a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@nb.njit(**_JIT)
def _unit(a: NDArray[np.float64]) -> NDArray[np.float64]:
    return a / np.sqrt(_dot(a, a))


@nb.njit(**_JIT)
def _perp(v: NDArray[np.float64], x: NDArray[np.float64]) -> tuple[NDArray[np.float64], float]:
    """``P x`` and its norm, for unit ``v``."""
    p = x - _dot(x, v) * v
    return p, np.sqrt(_dot(p, p))


@nb.njit(inline="always", **_JIT)
def sun_error_scalar(v0, v1, v2, k0, k1, k2, n0, n1, n2):
    """``e_s = 1 - k_perp . n_perp`` on scalars (1 when undefined); the one implementation
    that the environments' compiled step and :func:`sun_error` share.

    ``k_perp = P k / |P k|``, ``n_perp = P n / |P n|`` with ``P = I - v v^T``; the same
    operations in the same order as :func:`sun_error_and_jacobian`, so both agree to the bit.
    """
    vn = np.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    v0, v1, v2 = v0 / vn, v1 / vn, v2 / vn
    kn = np.sqrt(k0 * k0 + k1 * k1 + k2 * k2)
    k0, k1, k2 = k0 / kn, k1 / kn, k2 / kn
    nn = np.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    n0, n1, n2 = n0 / nn, n1 / nn, n2 / nn
    kv = k0 * v0 + k1 * v1 + k2 * v2
    pk0, pk1, pk2 = k0 - kv * v0, k1 - kv * v1, k2 - kv * v2
    nv = n0 * v0 + n1 * v1 + n2 * v2
    pn0, pn1, pn2 = n0 - nv * v0, n1 - nv * v1, n2 - nv * v2
    pk_norm = np.sqrt(pk0 * pk0 + pk1 * pk1 + pk2 * pk2)
    pn_norm = np.sqrt(pn0 * pn0 + pn1 * pn1 + pn2 * pn2)
    if pk_norm < DEGENERATE_TOL or pn_norm < DEGENERATE_TOL:
        return 1.0
    pk0, pk1, pk2 = pk0 / pk_norm, pk1 / pk_norm, pk2 / pk_norm
    pn0, pn1, pn2 = pn0 / pn_norm, pn1 / pn_norm, pn2 / pn_norm
    return 1.0 - (pk0 * pn0 + pk1 * pn1 + pk2 * pn2)


@nb.njit(**_JIT)
def sun_error(
    v_b: NDArray[np.float64], k_b: NDArray[np.float64], n_b: NDArray[np.float64]
) -> float:
    """Sun-pointing error ``e_s = 1 - k_perp . n_perp`` in [0, 2] (1 if undefined).

    Parameters
    ----------
    v_b, k_b, n_b : ndarray, shape (3,)
        Flow direction, Sun direction and panel normal in {b}.

    Returns
    -------
    float
        ``e_s`` (:func:`sun_error_scalar`).
    """
    return sun_error_scalar(v_b[0], v_b[1], v_b[2], k_b[0], k_b[1], k_b[2], n_b[0], n_b[1], n_b[2])


@nb.njit(**_JIT)
def sun_error_and_jacobian(
    v_b: NDArray[np.float64], k_b: NDArray[np.float64], n_b: NDArray[np.float64]
) -> tuple[float, NDArray[np.float64]]:
    """Sun-pointing error and the paper's Jacobian ``H = (k_perp x n_perp)^T``.

    ``H`` is parallel to ``v^b`` (so ``G H^T = 0``) and is the exact rate of ``e_s`` for
    rotations about the flow: ``e_s' = +H w`` whenever ``w || v^b``. For the rate along an
    arbitrary ``w`` use :func:`sun_error_full_jacobian`.

    Parameters
    ----------
    v_b, k_b, n_b : ndarray, shape (3,)
        Flow direction, Sun direction and panel normal in {b} (normalised internally).

    Returns
    -------
    e_s : float
        ``1 - k_perp . n_perp`` in [0, 2]; 1 in the degenerate case.
    H : ndarray, shape (3,)
        ``k_perp x n_perp`` [1/rad]; zeros in the degenerate case.
    """
    v = _unit(v_b)
    a, na = _perp(v, _unit(k_b))
    b, nbn = _perp(v, _unit(n_b))
    if na < DEGENERATE_TOL or nbn < DEGENERATE_TOL:
        return 1.0, np.zeros(3)
    kp = a / na
    npp = b / nbn
    return 1.0 - _dot(kp, npp), _cross(kp, npp)


@nb.njit(**_JIT)
def sun_error_full_jacobian(
    v_b: NDArray[np.float64], k_b: NDArray[np.float64], n_b: NDArray[np.float64]
) -> tuple[float, NDArray[np.float64]]:
    """Sun-pointing error and its exact rate Jacobian ``J`` (``e_s' = J w`` for any ``w``).

    ``J = H + s (n . v) / |P n| n_perp^T`` with ``s = k_perp . (v x n_perp)``.

    Parameters
    ----------
    v_b, k_b, n_b : ndarray, shape (3,)
        Flow direction, Sun direction and panel normal in {b} (normalised internally).

    Returns
    -------
    e_s : float
        Sun-pointing error (1 in the degenerate case).
    J : ndarray, shape (3,)
        Exact Jacobian (zeros in the degenerate case).
    """
    v = _unit(v_b)
    n = _unit(n_b)
    a, na = _perp(v, _unit(k_b))
    b, nbn = _perp(v, n)
    if na < DEGENERATE_TOL or nbn < DEGENERATE_TOL:
        return 1.0, np.zeros(3)
    kp = a / na
    npp = b / nbn
    h = _cross(kp, npp)
    s = _dot(kp, _cross(v, npp))
    return 1.0 - _dot(kp, npp), h + (s * _dot(n, v) / nbn) * npp


@nb.njit(**_JIT)
def sun_error_rate(
    v_b: NDArray[np.float64],
    k_b: NDArray[np.float64],
    n_b: NDArray[np.float64],
    w: NDArray[np.float64],
) -> float:
    """Exact ``e_s'`` for body rate ``w`` (``J w``; 0 in the degenerate case).

    Parameters
    ----------
    v_b, k_b, n_b : ndarray, shape (3,)
        Flow direction, Sun direction and panel normal in {b}.
    w : ndarray, shape (3,)
        Body rate [rad/s].

    Returns
    -------
    float
        ``de_s/dt`` [1/s].
    """
    return _dot(sun_error_full_jacobian(v_b, k_b, n_b)[1], w)


@nb.njit(**_JIT)
def _rates(
    v_b: NDArray[np.float64],
    k_b: NDArray[np.float64],
    n_b: NDArray[np.float64],
    w: NDArray[np.float64],
) -> tuple[bool, NDArray[np.float64], NDArray[np.float64]]:
    """Return (degenerate, H', J') along ``v' = v x w``, ``k' = k x w``, ``n' = 0``."""
    v = _unit(v_b)
    n = _unit(n_b)
    a, na = _perp(v, _unit(k_b))
    b, nbn = _perp(v, n)
    if na < DEGENERATE_TOL or nbn < DEGENERATE_TOL:
        return True, np.zeros(3), np.zeros(3)
    kp = a / na
    npp = b / nbn
    vd = _cross(v, w)
    # k_perp is a rigid function of (v, k), which turn together: k_perp' = k_perp x w
    kpd = _cross(kp, w)
    nv = _dot(n, v)
    nvd = _dot(n, vd)
    bd = -nvd * v - nv * vd
    nbd = _dot(npp, bd)
    npd = (bd - nbd * npp) / nbn
    hd = _cross(kpd, npp) + _cross(kp, npd)
    vxn = _cross(v, npp)
    s = _dot(kp, vxn)
    sd = _dot(kpd, vxn) + _dot(kp, _cross(vd, npp) + _cross(v, npd))
    beta = nv / nbn
    betad = nvd / nbn - nv * nbd / (nbn * nbn)
    jd = hd + (sd * beta + s * betad) * npp + (s * beta) * npd
    return False, hd, jd


@nb.njit(**_JIT)
def sun_jacobian_rate(
    v_b: NDArray[np.float64],
    k_b: NDArray[np.float64],
    n_b: NDArray[np.float64],
    w: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Exact time derivative ``H'`` of the paper's ``H = k_perp x n_perp``.

    ``H' = k_perp' x n_perp + k_perp x n_perp'`` with ``k_perp' = k_perp x w`` and
    ``n_perp' = (I - n_perp n_perp^T) (P n)' / |P n|``,
    ``(P n)' = -(n . v') v - (n . v) v'``, ``v' = v x w``.

    Parameters
    ----------
    v_b, k_b, n_b : ndarray, shape (3,)
        Flow direction, Sun direction and panel normal in {b}.
    w : ndarray, shape (3,)
        Body rate [rad/s].

    Returns
    -------
    ndarray, shape (3,)
        ``dH/dt`` [1/s]; zeros in the degenerate case.
    """
    return _rates(v_b, k_b, n_b, w)[1]


@nb.njit(**_JIT)
def sun_full_jacobian_rate(
    v_b: NDArray[np.float64],
    k_b: NDArray[np.float64],
    n_b: NDArray[np.float64],
    w: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Exact time derivative ``J'`` of the full Jacobian of :func:`sun_error_full_jacobian`.

    Parameters
    ----------
    v_b, k_b, n_b : ndarray, shape (3,)
        Flow direction, Sun direction and panel normal in {b}.
    w : ndarray, shape (3,)
        Body rate [rad/s].

    Returns
    -------
    ndarray, shape (3,)
        ``dJ/dt`` [1/s]; zeros in the degenerate case.
    """
    return _rates(v_b, k_b, n_b, w)[2]


@nb.njit(**_JIT)
def sun_projection(n_b: NDArray[np.float64], k_b: NDArray[np.float64]) -> float:
    """Panels' Sun projection ``n^b . k^b`` (cosine of the Sun incidence angle).

    This is what the paper plots; 1 means the panels face the Sun, negative values mean
    the Sun is behind them.

    Parameters
    ----------
    n_b, k_b : ndarray, shape (3,)
        Panel normal and Sun direction in {b} (normalised internally).

    Returns
    -------
    float
        Value in [-1, 1].
    """
    return _dot(_unit(n_b), _unit(k_b))
