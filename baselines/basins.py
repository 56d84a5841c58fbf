"""Basin floors and ceilings of ``S_eff`` over flow directions (a cube-map lookup table).

``S_eff(v)`` has local minima besides the global one (paper CubeSat: the global minimum
100 cm^2 with the end face on the flow, ``v^b = +-z_b``; a local one of 153 cm^2 with the
side face on it, ``v^b = +-y_b``). A controller that only descends the area's gradient,
or a sampling planner with a horizon of a second or two, can settle in the wrong basin
and then cannot reach a low reference. This table stores, for every direction, the area
at the bottom of its basin of steepest descent (*floor*) and at the top of its basin of
steepest ascent (*ceiling*), so that a planner can prefer directions from which the whole
range stays reachable by a monotone rotation (:class:`baselines.mppi.MPPI`).

Directions are cells of a cube map: face ``f`` (axis ``f // 2``, sign ``+`` for even
``f``), ``n x n`` cells over the face's square ``[-1, 1]^2`` of the two other coordinates
divided by the major one. The descent is discrete: every cell points to the lowest (or
highest) of its neighbours within ``1.6`` cell widths, pointers are followed to a fixed
point.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from seff_gym.engine.geometry import Satellite

__all__ = ["BasinMap", "basin_map", "cell_index", "cell_indices"]

_OTHER = ((1, 2), (0, 2), (0, 1))


@njit(cache=True, inline="always")
def cell_index(x: float, y: float, z: float, n: int) -> int:
    """Cube-map cell of the direction ``(x, y, z)`` (not necessarily unit; module
    docstring): face ``2 axis + (major < 0)`` of the major axis (ties to the lower axis),
    then the cell of the two other coordinates over the major one's magnitude."""
    ax, ay, az = abs(x), abs(y), abs(z)
    if ax >= ay and ax >= az:
        axis, major, c1, c2 = 0, x, y, z
    elif ay >= az:
        axis, major, c1, c2 = 1, y, x, z
    else:
        axis, major, c1, c2 = 2, z, x, y
    am = abs(major)
    i = min(max(int((c1 / am + 1.0) * 0.5 * n), 0), n - 1)
    j = min(max(int((c2 / am + 1.0) * 0.5 * n), 0), n - 1)
    face = 2 * axis + (1 if major < 0.0 else 0)
    return (face * n + i) * n + j


@njit(cache=True)
def _cells(v: NDArray[np.float64], n: int) -> NDArray[np.int64]:
    out = np.empty(v.shape[0], np.int64)
    for r in range(v.shape[0]):
        out[r] = cell_index(v[r, 0], v[r, 1], v[r, 2], n)
    return out


def cell_indices(v: NDArray[np.float64], n: int) -> NDArray[np.int64]:
    """Cube-map cells (:func:`cell_index`) of directions ``v`` (N, 3) or (3,)."""
    return _cells(np.ascontiguousarray(np.atleast_2d(v), dtype=np.float64), int(n))


def _centres(n: int) -> NDArray[np.float64]:
    c = (np.arange(n) + 0.5) / n * 2.0 - 1.0
    x, y = np.meshgrid(c, c, indexing="ij")
    out = np.empty((6, n, n, 3))
    for face in range(6):
        axis, sign = face // 2, (1.0 if face % 2 == 0 else -1.0)
        o1, o2 = _OTHER[axis]
        out[face, :, :, axis] = sign
        out[face, :, :, o1] = x
        out[face, :, :, o2] = y
    v = out.reshape(-1, 3)
    return v / np.linalg.norm(v, axis=1, keepdims=True)


class BasinMap:
    """Floor and ceiling of ``S_eff`` per cube-map cell (module docstring).

    Attributes
    ----------
    n : int
        Cells per face edge.
    floor, ceiling : ndarray, shape (6 n^2,)
        Area [m^2] at the bottom / top of each cell's basin.
    """

    def __init__(self, satellite: Satellite, n: int = 24) -> None:
        if isinstance(n, bool) or int(n) != n or n < 2:
            raise ValueError(f"n must be an integer >= 2, got {n!r}")
        self.n = int(n)
        v = _centres(self.n)
        s = np.asarray(satellite.effective_area(v), dtype=np.float64)
        cos_lim = math.cos(1.6 * 2.0 / self.n)  # a face cell spans at most 2/n rad
        lo = np.arange(v.shape[0])
        hi = np.arange(v.shape[0])
        for start in range(0, v.shape[0], 512):
            block = v[start : start + 512] @ v.T
            near = block > cos_lim
            s_near = np.where(near, s[None, :], np.inf)
            lo[start : start + 512] = np.argmin(s_near, axis=1)
            s_near = np.where(near, s[None, :], -np.inf)
            hi[start : start + 512] = np.argmax(s_near, axis=1)
        self.floor = s[_fixed_points(lo)]
        self.ceiling = s[_fixed_points(hi)]
        self.directions = v
        self.areas = s

    def lookup(self, v: NDArray[np.float64]) -> tuple[float, float]:
        """``(floor, ceiling)`` [m^2] of direction ``v`` (3,)."""
        c = int(cell_indices(v, self.n)[0])
        return float(self.floor[c]), float(self.ceiling[c])


def _fixed_points(nxt: NDArray[np.int64]) -> NDArray[np.int64]:
    """Follow ``i -> nxt[i]`` to its fixed point for every ``i`` (nxt[i] is the best
    neighbour, itself included, so the chain is monotone and ends)."""
    cur = nxt.copy()
    for _ in range(nxt.size):
        step = nxt[cur]
        if np.array_equal(step, cur):
            break
        cur = step
    return cur


def basin_map(satellite: Satellite, n: int = 24) -> BasinMap:
    """:class:`BasinMap` of ``satellite``, cached on the satellite per ``n``."""
    cache = satellite.__dict__.setdefault("_basin_maps", {})
    if int(n) not in cache:
        cache[int(n)] = BasinMap(satellite, n)
    return cache[int(n)]
