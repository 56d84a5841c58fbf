"""The achievable range ``[S_min, S_max]`` of a satellite's effective area.

S_eff(u) over all flow directions u has a minimum and a maximum that bound every
reference a satellite can track.  They are found by evaluating S_eff on a dense
Fibonacci lattice of a hemisphere (S(u) = S(-u): the silhouette seen from -u is the
mirror image of the one seen from u), the body axes and every polygon normal, and
refining the best candidates by a shrinking pattern search on the sphere.

The evaluations run on the calling thread (the area engine's serial kernel) on
purpose: the single environment must not start numba's (OpenMP) thread pool, which
makes fork()-based ``AsyncVectorEnv`` workers abort.
:attr:`Satellite.area_range <seff_gym.engine.geometry.Satellite.area_range>` caches the result
per satellite.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit
from numpy.typing import NDArray

from seff_gym.engine.area import NEED_AREA, RESULT_SEFF, eval_one, packed

if TYPE_CHECKING:  # the geometry imports this module, never the other way round
    from seff_gym.engine.geometry import Satellite

__all__ = ["DEFAULT_N_DIRECTIONS", "achievable_area_range", "search_area_range"]

#: Lattice directions of the default search (enough for the paper's CubeSat to 1e-9 m^2).
DEFAULT_N_DIRECTIONS = 20000
#: Best lattice directions refined by the pattern search, for each of S_min and S_max.
_N_REFINED = 6


def achievable_area_range(
    sat: Satellite, n_directions: int = DEFAULT_N_DIRECTIONS
) -> tuple[float, float]:
    """``(S_min, S_max)`` [m^2] of a satellite over all flow directions.

    Evaluates S_eff on ``n_directions`` Fibonacci-lattice directions of a hemisphere plus
    the body axes and every polygon normal, then refines the best candidates by a
    shrinking pattern search on the sphere.  With the default ``n_directions`` the result
    is the satellite's cached :attr:`~seff_gym.engine.geometry.Satellite.area_range`.  Paper
    CubeSat: (1.000e-2, 6.0833e-2) m^2, i.e. 100 and 608.33 cm^2.
    """
    if isinstance(n_directions, bool) or int(n_directions) != n_directions or n_directions < 1:
        raise ValueError(f"n_directions must be a positive integer, got {n_directions!r}")
    if n_directions == DEFAULT_N_DIRECTIONS:
        return sat.area_range
    return search_area_range(sat, int(n_directions))


def search_area_range(sat: Satellite, n_directions: int) -> tuple[float, float]:
    """The search behind :func:`achievable_area_range`, uncached."""
    dirs = [fibonacci_hemisphere(n_directions), np.eye(3)]
    normals = []
    for poly in sat.polygons:
        n = np.cross(poly[1] - poly[0], poly[2] - poly[0])
        if np.linalg.norm(n) > 0:
            normals.append(n / np.linalg.norm(n))
    if normals:
        dirs.append(np.array(normals))
    u = np.concatenate(dirs)
    s = _areas(sat, u)
    result = []
    for sign in (-1.0, 1.0):
        order = np.argsort(sign * s)[::-1][:_N_REFINED]
        vals = [_refine(sat, u[i].copy(), sign)[0] for i in order]
        result.append(min(vals) if sign < 0 else max(vals))
    return float(result[0]), float(result[1])


def fibonacci_hemisphere(n: int) -> NDArray[np.float64]:
    k = np.arange(n) + 0.5
    z = k / n  # z in (0, 1): S(u) = S(-u), a hemisphere suffices
    r = np.sqrt(1.0 - z * z)
    phi = k * math.pi * (3.0 - math.sqrt(5.0))
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


@njit(cache=True, error_model="numpy")
def _area_of_each(vf, fgeo, igeo, tol, fwork, iwork, out):  # pragma: no cover (compiled)
    """S_eff of each direction ``vf[3 i : 3 i + 3]`` into ``out[i]`` (NaN if bad), through
    :func:`~seff_gym.engine.area.eval_one` with the argument types of the ideal step's call
    (``NEED_AREA``, a literal to numba): the compiled engine an ideal environment steps
    with, so that building one (which needs its satellite's range) compiles no other."""
    no_rate = vf[:0]
    for i in range(out.shape[0]):
        ok = eval_one(vf[3 * i : 3 * i + 3], no_rate, NEED_AREA, fgeo, igeo, tol, fwork, iwork)
        out[i] = fwork[fwork.shape[0] - RESULT_SEFF] if ok else np.nan


def _areas(sat: Satellite, dirs: NDArray[np.float64]) -> NDArray[np.float64]:
    """S_eff of each row of ``dirs`` (unit vectors), on the calling thread."""
    fgeo, igeo, tol, fwork, iwork = packed(sat)
    out = np.empty(dirs.shape[0])
    vf = np.ascontiguousarray(dirs, dtype=np.float64).reshape(-1)
    _area_of_each(vf, fgeo, igeo, tol, fwork, iwork, out)
    return out


def _refine(sat: Satellite, u: NDArray[np.float64], sign: float) -> tuple[float, np.ndarray]:
    """Pattern search on the sphere for an extremum of ``sign * S`` starting at ``u``."""
    best = sign * float(_areas(sat, u[None, :])[0])
    step = 0.02
    angles = np.linspace(0.0, 2.0 * math.pi, 8, endpoint=False)
    while step > 1e-9:
        a = np.cross(u, [1.0, 0.0, 0.0] if abs(u[0]) < 0.9 else [0.0, 1.0, 0.0])
        a /= np.linalg.norm(a)
        b = np.cross(u, a)
        cand = u + step * (np.cos(angles)[:, None] * a + np.sin(angles)[:, None] * b)
        cand /= np.linalg.norm(cand, axis=1, keepdims=True)
        vals = sign * _areas(sat, cand)
        i = int(np.argmax(vals))
        if vals[i] > best:
            best, u = float(vals[i]), cand[i]
        else:
            step *= 0.5
    return sign * best, u
