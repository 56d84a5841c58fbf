"""The achievable range ``[S_min, S_max]`` of a satellite's effective area.

S_eff(u) over all flow directions u has a minimum and a maximum that bound every
reference a satellite can track.  They are found by evaluating S_eff on a dense
Fibonacci lattice of a hemisphere (S(u) = S(-u): the silhouette seen from -u is the
mirror image of the one seen from u), the body axes and the polygon normals, and
refining the best candidates by a shrinking pattern search on the sphere.

**Cost.** One S_eff evaluation costs about n^2 for n polygons that overlap in view
(random plates: 0.15 ms at 100, 13.5 ms at 1,000 on one core), so the full search of a
small satellite (every one of up to :data:`FULL_SEARCH_POLYGONS` polygons: the paper's
CubeSat has 8) would take hours at 1,000. Beyond that size :func:`search_plan` shrinks
the lattice as ``(FULL_SEARCH_POLYGONS / n)^2`` down to :data:`MIN_LATTICE`, tries the
normals of the :data:`MAX_NORMALS` largest polygons only, refines fewer candidates (a
compass of 4 directions instead of 8) to :data:`COARSE_STEP`, and spreads the
evaluations over the CPU's cores (threads running the compiled engine without the GIL;
no OpenMP pool). The plan depends on n only, so the
result is the same on every machine and thread count. A found extremum is always the
S_eff of an actual direction: the range a coarser search returns lies inside the true
one, so every reference drawn in it stays achievable.

Up to :data:`FULL_SEARCH_POLYGONS` the evaluations run on the calling thread (the area
engine's serial kernel) on purpose: the single environment must not start numba's
(OpenMP) thread pool, which makes fork()-based ``AsyncVectorEnv`` workers abort.
:attr:`Satellite.area_range <seff_gym.engine.geometry.Satellite.area_range>` caches the result
per satellite.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numba import njit
from numpy.typing import NDArray

from seff_gym.engine.area import (
    NEED_AREA,
    RESULT_SEFF,
    RESULT_SIZE,
    eval_one,
    eval_one_scan,
    may_use_grid,
    packed,
)
from seff_gym.engine.mesh_area import mesh_area_of_each

if TYPE_CHECKING:  # the geometry imports this module, never the other way round
    from seff_gym.engine.geometry import Satellite

__all__ = [
    "COARSE_STEP",
    "DEFAULT_N_DIRECTIONS",
    "FULL_SEARCH_POLYGONS",
    "MAX_NORMALS",
    "MIN_LATTICE",
    "SearchPlan",
    "achievable_area_range",
    "fibonacci_hemisphere",
    "fibonacci_sphere",
    "search_area_range",
    "search_plan",
]

#: Lattice directions of the default search (enough for the paper's CubeSat to 1e-9 m^2).
DEFAULT_N_DIRECTIONS = 20000
#: Best lattice directions refined by the pattern search, for each of S_min and S_max.
_N_REFINED = 6
#: Up to this many polygons, the full search (the paper's CubeSat has 8).
FULL_SEARCH_POLYGONS = 64
#: Fewest lattice directions of a large satellite's search.
MIN_LATTICE = 512
#: Polygon normals (face-on views) tried by a large satellite's search: the largest ones.
MAX_NORMALS = 64
#: Final pattern-search step [rad] of a large satellite's search (the full one: 1e-9): an
#: extremum on a kink is then within about S * 1e-6 of the true one.
COARSE_STEP = 1e-6


@dataclass(frozen=True)
class SearchPlan:
    """How thoroughly :func:`search_area_range` searches (a function of the size only)."""

    lattice: int  # Fibonacci-lattice directions of the hemisphere
    normals: int | None  # polygon normals tried (None: all of them)
    refined: int  # lattice candidates refined, for each of S_min and S_max
    final_step: float  # pattern search stops below this step [rad]
    first_step: float  # its first step [rad]: half the lattice spacing, at least 0.02
    threaded: bool  # evaluations spread over the cores
    pattern: int = 8  # directions tried around the current point at each step


def search_plan(n_polygons: int, n_directions: int = DEFAULT_N_DIRECTIONS) -> SearchPlan:
    """The search of a satellite of ``n_polygons`` polygons (see the module docstring):
    the full one up to :data:`FULL_SEARCH_POLYGONS`, then a lattice shrinking as
    ``(FULL_SEARCH_POLYGONS / n)^2`` (one evaluation costs about n^2)."""
    if n_polygons <= FULL_SEARCH_POLYGONS:
        return SearchPlan(n_directions, None, _N_REFINED, 1e-9, 0.02, False)
    scale = (FULL_SEARCH_POLYGONS / n_polygons) ** 2
    lattice = max(MIN_LATTICE, min(n_directions, int(round(n_directions * scale))))
    spacing = math.sqrt(2.0 * math.pi / lattice)  # hemisphere area / directions
    refined = max(2, int(round(_N_REFINED * math.sqrt(scale))))
    first = max(0.02, spacing / 2)
    return SearchPlan(lattice, MAX_NORMALS, refined, COARSE_STEP, first, True, pattern=4)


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
    """The search behind :func:`achievable_area_range`, uncached (:func:`search_plan`)."""
    plan = search_plan(len(sat.polygons), n_directions)
    dirs = [fibonacci_hemisphere(plan.lattice), np.eye(3)]
    normals, areas = [], []
    for poly in sat.polygons:
        n = np.cross(poly[1] - poly[0], poly[2] - poly[0])
        if np.linalg.norm(n) > 0:
            normals.append(n / np.linalg.norm(n))
            areas.append(float(np.linalg.norm(n)))
    if normals and plan.normals is not None and len(normals) > plan.normals:
        largest = np.argsort(-np.array(areas), kind="stable")[: plan.normals]
        normals = [normals[i] for i in sorted(largest)]
    if normals:
        dirs.append(np.array(normals))
    u = np.concatenate(dirs)
    s = _areas(sat, u, plan.threaded)
    result = []
    for sign in (-1.0, 1.0):
        order = np.argsort(sign * s)[::-1][: plan.refined]
        vals = [_refine(sat, u[i].copy(), sign, plan)[0] for i in order]
        result.append(min(vals) if sign < 0 else max(vals))
    return float(result[0]), float(result[1])


def _fibonacci(k: NDArray[np.float64], z: NDArray[np.float64]) -> NDArray[np.float64]:
    """Unit vectors at heights ``z``, turned by the golden angle from point to point."""
    r = np.sqrt(1.0 - z * z)
    phi = k * math.pi * (3.0 - math.sqrt(5.0))
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def fibonacci_hemisphere(n: int) -> NDArray[np.float64]:
    """``n`` Fibonacci-lattice unit vectors of the hemisphere ``z > 0`` (S(u) = S(-u): a
    hemisphere suffices for the range)."""
    k = np.arange(n) + 0.5
    return _fibonacci(k, k / n)


def fibonacci_sphere(n: int) -> NDArray[np.float64]:
    """``n`` Fibonacci-lattice unit vectors over the whole sphere."""
    k = np.arange(n) + 0.5
    return _fibonacci(k, 1.0 - 2.0 * k / n)


@njit(cache=True, error_model="numpy", nogil=True)
def _area_of_each(vf, fgeo, igeo, tol, fwork, iwork, out):  # pragma: no cover (compiled)
    """S_eff of each direction ``vf[3 i : 3 i + 3]`` into ``out[i]`` (NaN if bad), through
    :func:`~seff_gym.engine.area.eval_one` with the argument types of the ideal step's call
    (``NEED_AREA``, a literal to numba): the compiled engine an ideal environment steps
    with, so that building one (which needs its satellite's range) compiles no other.
    Runs without the GIL, so that threads with scratch of their own run it in parallel."""
    no_rate = vf[:0]
    for i in range(out.shape[0]):
        ok = eval_one(vf[3 * i : 3 * i + 3], no_rate, NEED_AREA, fgeo, igeo, tol, fwork, iwork)
        out[i] = fwork[fwork.shape[0] - RESULT_SEFF] if ok else np.nan


@njit(cache=True, error_model="numpy", nogil=True)
def _area_of_each_scan(vf, fgeo, igeo, tol, fwork, iwork, out):  # pragma: no cover (compiled)
    """:func:`_area_of_each` through :func:`~seff_gym.engine.area.eval_one_scan`, the
    engine that the environments of a satellite with few regions step with."""
    no_rate = vf[:0]
    for i in range(out.shape[0]):
        ok = eval_one_scan(vf[3 * i : 3 * i + 3], no_rate, NEED_AREA, fgeo, igeo, tol, fwork, iwork)
        out[i] = fwork[fwork.shape[0] - RESULT_SEFF] if ok else np.nan


def _threads() -> int:
    """Cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def _areas(
    sat: Satellite, dirs: NDArray[np.float64], threaded: bool = False
) -> NDArray[np.float64]:
    """S_eff of each row of ``dirs`` (unit vectors): on the calling thread, or (threaded)
    in one chunk per core, each with its own scratch. Every direction's value is the same
    either way (each is computed alone). A satellite whose :attr:`~seff_gym.engine.geometry.
    Satellite.engine` is ``"mesh"`` is evaluated by the mesh engine."""
    if sat.engine == "mesh":
        k = sat.mesh.kernel_arrays
        fgeo, igeo, fwork, iwork = k.fbuf, k.ibuf, np.zeros(RESULT_SIZE), k.scratch

        def each(vf, fwork, iwork, out):
            mesh_area_of_each(vf, fgeo, igeo, fwork, iwork, out)

    else:
        fgeo, igeo, tol, fwork, iwork = packed(sat)
        area_of_each = _area_of_each if may_use_grid(igeo) else _area_of_each_scan

        def each(vf, fwork, iwork, out):
            area_of_each(vf, fgeo, igeo, tol, fwork, iwork, out)

    out = np.empty(dirs.shape[0])
    vf = np.ascontiguousarray(dirs, dtype=np.float64).reshape(-1)
    n_threads = min(_threads(), dirs.shape[0]) if threaded else 1
    if n_threads <= 1:
        each(vf, fwork, iwork, out)
        return out
    bounds = np.linspace(0, dirs.shape[0], n_threads + 1).astype(int)

    def chunk(k: int) -> None:
        a, b = bounds[k], bounds[k + 1]
        each(vf[3 * a : 3 * b], fwork.copy(), iwork.copy(), out[a:b])

    with ThreadPoolExecutor(n_threads) as pool:
        list(pool.map(chunk, range(n_threads)))  # re-raises a chunk's exception
    return out


def _refine(
    sat: Satellite, u: NDArray[np.float64], sign: float, plan: SearchPlan | None = None
) -> tuple[float, np.ndarray]:
    """Pattern search on the sphere for an extremum of ``sign * S`` starting at ``u``."""
    plan = plan or search_plan(0)
    best = sign * float(_areas(sat, u[None, :])[0])
    step = plan.first_step
    angles = np.linspace(0.0, 2.0 * math.pi, plan.pattern, endpoint=False)
    while step > plan.final_step:
        a = np.cross(u, [1.0, 0.0, 0.0] if abs(u[0]) < 0.9 else [0.0, 1.0, 0.0])
        a /= np.linalg.norm(a)
        b = np.cross(u, a)
        cand = u + step * (np.cos(angles)[:, None] * a + np.sin(angles)[:, None] * b)
        cand /= np.linalg.norm(cand, axis=1, keepdims=True)
        vals = sign * _areas(sat, cand, plan.threaded)
        i = int(np.argmax(vals))
        if vals[i] > best:
            best, u = float(vals[i]), cand[i]
        else:
            step *= 0.5
    return sign * best, u
