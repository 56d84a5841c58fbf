"""Self-intersection of a triangle surface: do two of its faces cross each other?

Where it matters: the S_eff engines take the union of the faces' projections, which is the
silhouette whether or not the faces cross, so a self-intersecting mesh still has an exact
S_eff. The volume integrals behind mass properties from a density do not: where a closed
surface passes through itself, the regions it wraps twice (or with the opposite
orientation) are counted twice (or subtracted), and the mass, centre of mass and inertia
are wrong without any sign of it. :func:`first_self_intersection` is therefore run on each
closed component before its mass properties are computed from a density
(:func:`seff_gym.engine.mesh.satellite_mesh`).

Method. Broad phase: a uniform grid of cells about as large as the mean face's bounding
box; every face is listed in the cells its bounding box overlaps, and only faces that share
a cell are compared. Narrow phase: Moller's interval test (1997): the signed distances of
one triangle's vertices to the other's plane, and, when each straddles the other's plane,
the overlap of the two segments in which the triangles meet the planes' common line. A
crossing is a proper one: each face reaches both sides of the other's plane by more than
``1e-9`` times the mesh's size, and the segments overlap by more than that. Two faces that
share a vertex (neighbours on the surface) are not compared; faces that only touch (along
an edge, at a vertex, or coplanar, as parts placed face to face) do not cross. A part
wholly inside another crosses nothing and is not detected.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["RELATIVE_TOLERANCE", "first_self_intersection"]

#: Distances below this times the mesh's size count as touching, not crossing.
RELATIVE_TOLERANCE = 1e-9
#: Grid cells per face at most (the grid's resolution is capped so that it stays small).
_CELLS_PER_FACE = 8


@njit(cache=True, inline="always")
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True, inline="always")
def _plane(p0, p1, p2):
    """Unit normal of the triangle's plane (and False if the triangle is degenerate)."""
    e1 = p1 - p0
    e2 = p2 - p0
    n = np.empty(3)
    n[0] = e1[1] * e2[2] - e1[2] * e2[1]
    n[1] = e1[2] * e2[0] - e1[0] * e2[2]
    n[2] = e1[0] * e2[1] - e1[1] * e2[0]
    length = np.sqrt(_dot(n, n))
    if length == 0.0:
        return n, False
    return n / length, True


@njit(cache=True, inline="always")
def _interval(p, d, t):
    """The segment ``[lo, hi]`` (parameters on the common line) in which the triangle with
    vertices ``p`` (3, 3), signed distances ``d`` to the other plane and projections ``t``
    on the line meets the other plane."""
    lo, hi = np.inf, -np.inf
    for i in range(3):
        j = (i + 1) % 3
        if d[i] == 0.0:
            lo, hi = min(lo, t[i]), max(hi, t[i])
        if (d[i] < 0.0 < d[j]) or (d[j] < 0.0 < d[i]):
            s = t[i] + (t[j] - t[i]) * d[i] / (d[i] - d[j])
            lo, hi = min(lo, s), max(hi, s)
    return lo, hi


@njit(cache=True)
def _cross(a, b, tol):
    """True if triangles ``a`` and ``b`` (3, 3) cross by more than ``tol``."""
    na, ok_a = _plane(a[0], a[1], a[2])
    nb, ok_b = _plane(b[0], b[1], b[2])
    if not (ok_a and ok_b):
        return False
    db = np.empty(3)  # b's vertices above a's plane, and a's above b's
    da = np.empty(3)
    for i in range(3):
        db[i] = _dot(na, b[i] - a[0])
        da[i] = _dot(nb, a[i] - b[0])
        if abs(db[i]) <= tol:
            db[i] = 0.0
        if abs(da[i]) <= tol:
            da[i] = 0.0
    # a crossing needs each triangle to reach both sides of the other's plane: one wholly
    # on one side, or touching it (faces meeting along an edge or at a vertex), or
    # coplanar, does not cross
    if not (db.min() < 0.0 < db.max() and da.min() < 0.0 < da.max()):
        return False
    line = np.array(
        [
            na[1] * nb[2] - na[2] * nb[1],
            na[2] * nb[0] - na[0] * nb[2],
            na[0] * nb[1] - na[1] * nb[0],
        ]
    )
    ta = np.array([_dot(line, a[0]), _dot(line, a[1]), _dot(line, a[2])])
    tb = np.array([_dot(line, b[0]), _dot(line, b[1]), _dot(line, b[2])])
    lo_a, hi_a = _interval(a, da, ta)
    lo_b, hi_b = _interval(b, db, tb)
    scale = np.sqrt(_dot(line, line))
    return min(hi_a, hi_b) - max(lo_a, lo_b) > tol * scale


@njit(cache=True)
def _first_crossing(vertices, faces, tol):
    """The first pair (i, j) of faces that cross, or (-1, -1); see the module docstring."""
    nf = faces.shape[0]
    tri = np.empty((nf, 3, 3))
    lo = np.empty((nf, 3))
    hi = np.empty((nf, 3))
    for f in range(nf):
        for k in range(3):
            tri[f, k] = vertices[faces[f, k]]
        for c in range(3):
            lo[f, c] = min(tri[f, 0, c], tri[f, 1, c], tri[f, 2, c])
            hi[f, c] = max(tri[f, 0, c], tri[f, 1, c], tri[f, 2, c])
    box_lo = np.empty(3)
    box_hi = np.empty(3)
    mean_extent = 0.0
    for c in range(3):
        box_lo[c] = lo[:, c].min() - tol
        box_hi[c] = hi[:, c].max() + tol
        mean_extent += np.mean(hi[:, c] - lo[:, c]) / 3.0
    span = box_hi - box_lo
    cell = max(mean_extent, span.max() / max(1.0, (_CELLS_PER_FACE * nf) ** (1.0 / 3.0)))
    cell = max(cell, tol)
    dims = np.empty(3, np.int64)
    for c in range(3):
        dims[c] = max(1, int(span[c] / cell) + 1)
    # counting sort of (cell, face) entries
    count = np.zeros(dims[0] * dims[1] * dims[2] + 1, np.int64)
    for pass_ in range(2):
        if pass_ == 1:
            for i in range(1, count.shape[0]):
                count[i] += count[i - 1]
            entries = np.empty(count[-1], np.int64)
            fill = count.copy()
        for f in range(nf):
            i0 = int((lo[f, 0] - tol - box_lo[0]) / cell)
            j0 = int((lo[f, 1] - tol - box_lo[1]) / cell)
            k0 = int((lo[f, 2] - tol - box_lo[2]) / cell)
            i1 = min(dims[0] - 1, int((hi[f, 0] + tol - box_lo[0]) / cell))
            j1 = min(dims[1] - 1, int((hi[f, 1] + tol - box_lo[1]) / cell))
            k1 = min(dims[2] - 1, int((hi[f, 2] + tol - box_lo[2]) / cell))
            for i in range(max(i0, 0), i1 + 1):
                for j in range(max(j0, 0), j1 + 1):
                    for k in range(max(k0, 0), k1 + 1):
                        key = (i * dims[1] + j) * dims[2] + k
                        if pass_ == 0:
                            count[key + 1] += 1
                        else:
                            entries[fill[key]] = f
                            fill[key] += 1
    for key in range(count.shape[0] - 1):
        for x in range(count[key], count[key + 1]):
            f = entries[x]
            for y in range(x + 1, count[key + 1]):
                g = entries[y]
                shared = False
                for a in range(3):
                    for b in range(3):
                        if faces[f, a] == faces[g, b]:
                            shared = True
                if shared:
                    continue
                overlap = True
                for c in range(3):
                    if lo[f, c] > hi[g, c] + tol or lo[g, c] > hi[f, c] + tol:
                        overlap = False
                if overlap and _cross(tri[f], tri[g], tol):
                    return min(f, g), max(f, g)
    return -1, -1


def first_self_intersection(vertices: np.ndarray, faces: np.ndarray) -> tuple[int, int] | None:
    """The first pair of faces (indices into ``faces``) that cross each other, or None
    (module docstring); ``vertices`` (V, 3) [m], ``faces`` (F, 3) vertex ids."""
    v = np.ascontiguousarray(vertices, dtype=np.float64)
    f = np.ascontiguousarray(faces, dtype=np.int64)
    if f.shape[0] < 2:
        return None
    size = float(np.max(np.ptp(v[np.unique(f)], axis=0)))
    i, j = _first_crossing(v, f, RELATIVE_TOLERANCE * max(size, 1e-300))
    return None if i < 0 else (int(i), int(j))
