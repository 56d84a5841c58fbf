"""Exact S_eff of a triangle mesh, its silhouette centroid and G = dS/dw, compiled.

S_eff(u) is the area of the union of the projections of all faces onto the plane normal
to u. For each direction (no rasterising or sampling, no tolerance):

1. **Facing.** ``side[f] = +1`` if ``n_f . u >= 0`` else ``-1``. With the plane basis
   (e1, e2) such that (e1, e2, u) is right-handed, face f projects counter-clockwise
   exactly when ``n_f . u > 0``: "front-facing" means facing the viewer at +u, looking
   along -u (S(u) = S(-u), so the choice of sign does not matter).
2. **Chain.** Every face is taken as double-sided: the projected face, oriented
   counter-clockwise, covers its interior once, so the covering number w(p) (how many
   projected faces cover p) is the winding number of the 1-cycle
   ``C = sum_f side[f] * boundary(f)``, and the silhouette is ``{w > 0}``. Edge e carries
   the weight ``k = side[f1] + sign2 * side[f2]`` in C (``k = w_left - w_right``, see
   :data:`EDGE_FACE2_SIGN`); the edges of weight 0 drop out. What is
   left is, for a closed body, its *contour edges* (between a face turned towards u and
   one turned away, weight +-2: a closed surface covers its silhouette twice, which is why
   treating it as double-sided is exact), and for an open sheet also its boundary edges
   (+-1) and folds (+-2). For a smooth closed mesh of N faces that is O(sqrt N) edges.
3. **{w > 0}.** The chain edges are projected and oriented left to right (the weight's
   sign follows). Their proper crossings are found by a sweep over x (each edge is tested
   against the edges whose x-range holds its left end), and vertical lines through every
   chain vertex and crossing cut the plane into slabs in which no two chain edges cross.
   In a slab, the edges spanning it are sorted by height at the slab's middle; w is 0
   below them all and grows by k across each; an edge with w > 0 on exactly one side is a
   piece of the silhouette's boundary.
4. **Green's theorem** on the pieces gives the area, the first moments (centroid) and G.

Robustness (the paper's CubeSat: panels flush with the hull, coincident and collinear
edges): nothing is decided with a tolerance. A vertex is projected once, so edges that
share a vertex, or vertices with identical coordinates, meet at bitwise-identical points
and their x-ranges share the same slab boundaries; the chain is a cycle on those
points, so w returns to 0 above the last edge of every slab. Coincident edges tie in the
sort: the gap between them has zero width, and pieces along them run in opposite
directions and cancel, whichever order the tie takes. A crossing test that rounding gets
wrong involves a point within rounding distance of a line, and misplacing it changes the
area by about rounding times the mesh's size squared. A vertical edge spans no slab and
adds nothing to the area, but G needs it: the plane basis is turned about u by a fixed odd
angle (axis-aligned CAD edges would otherwise project exactly vertical), and turned again
in the rare case that a chain edge is still exactly vertical. An almost edge-on face whose computed ``n . u`` has the wrong sign covers a
sliver of near-zero area with the wrong sign, likewise harmless.

G (S' = G w for body rate w, v^i fixed) holds the face-visibility mode (the chain and the
boundary pieces) fixed and moves the pieces with the body: a piece [s0, s1] of the edge
A->B (silhouette on its left) adds ``alpha A x m + beta B x m`` (3-D vertices), with
``m = dy e1 - dx e2`` for the projected direction d = B - A, alpha = (s1 - s0) - (s1^2 -
s0^2)/2 and beta = (s1^2 - s0^2)/2, as in :mod:`seff_gym.engine.area`; the cut points
slide along the boundary and add nothing at first order. On a switching surface (a face
edge-on, coincident edges) G is a one-sided derivative. G' is not implemented for meshes.

The kernels read the arrays of :func:`pack_mesh` (cached as
``MeshGeometry.kernel_arrays``); the public functions take a
:class:`~seff_gym.engine.mesh.MeshGeometry`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numba import njit, prange

if TYPE_CHECKING:  # the mesh module imports this one, never the other way round
    from seff_gym.engine.mesh import MeshGeometry

__all__ = [
    "CHAIN_LEFT",
    "CHAIN_RIGHT",
    "CHAIN_WEIGHT",
    "CHAIN_X0",
    "CHAIN_X1",
    "CHAIN_Y0",
    "CHAIN_Y1",
    "EDGE_A",
    "EDGE_B",
    "EDGE_FACE1",
    "EDGE_FACE2",
    "EDGE_FACE2_SIGN",
    "EDGE_SIZE",
    "RESULT_AREA",
    "RESULT_CENTROID",
    "RESULT_G",
    "RESULT_SIZE",
    "MeshArrays",
    "mesh_area_jacobian",
    "mesh_area_rows",
    "mesh_effective_area",
    "mesh_silhouette_centroid",
    "pack_mesh",
]

# The edge table (built by seff_gym.engine.mesh): one int32 row per undirected edge.
#: first and second vertex of the edge
EDGE_A, EDGE_B = 0, 1
#: the face that runs along the edge from EDGE_A to EDGE_B
EDGE_FACE1 = 2
#: the other face, or -1 (a boundary edge)
EDGE_FACE2 = 3
#: -1 if the other face runs from EDGE_B to EDGE_A (consistent winding), +1 if it runs the
#: same way as EDGE_FACE1 (only in open, double-sided sheets), 0 for a boundary edge
EDGE_FACE2_SIGN = 4
EDGE_SIZE = 5

#: A projected chain edge, float record (chain_f): its left end (x0, y0) and right end
#: (x1, y1), x0 < x1.
CHAIN_X0, CHAIN_Y0, CHAIN_X1, CHAIN_Y1 = 0, 1, 2, 3
_CHAIN_FSIZE = 4
#: ... and int record (chain_i): its weight k = w above - w below, and the vertex ids of
#: its left and right ends.
CHAIN_WEIGHT, CHAIN_LEFT, CHAIN_RIGHT = 0, 1, 2
_CHAIN_ISIZE = 3

#: A result row (one direction): S_eff, the silhouette centroid (3, body axes), G (3).
RESULT_AREA, RESULT_CENTROID, RESULT_G, RESULT_SIZE = 0, 1, 4, 7

#: Direction norms outside this range are computed after scaling by the largest component.
_NORM_MIN, _NORM_MAX = 1e-150, 1e150
#: The plane basis is turned by _TURN_OFFSET + k _TURN_ANGLE [rad] about u, k = 0, 1, ... up
#: to _MAX_TURNS - 1, until no chain edge projects exactly vertical (such an edge spans no
#: slab: harmless for the area, but G needs it).
_TURN_OFFSET, _TURN_ANGLE, _MAX_TURNS = 0.5235987755982988 + 0.0123456789, 2.399963229728653, 4
#: Batches of at least this many directions run in parallel (numba threads).
_PARALLEL_MIN = 64


class MeshArrays(NamedTuple):
    """The kernels' view of a mesh (:func:`pack_mesh`) and its scratch for calls from Python."""

    #: (V, 3) vertices [m], centred on the bounding box's centre
    vertices: np.ndarray
    #: (F, 3) unit face normals
    normals: np.ndarray
    #: (E, 5) int32 edge table (:data:`EDGE_A`, ... columns)
    edges: np.ndarray
    #: (3,) the centre subtracted from the vertices
    centre: np.ndarray
    #: scratch: (F,) int8 side of each face, (E,) int32 chain edges, (E,) int8 their weights
    side: np.ndarray
    picked: np.ndarray
    weight: np.ndarray


def pack_mesh(vertices: np.ndarray, normals: np.ndarray, edges: np.ndarray) -> MeshArrays:
    """The kernels' arrays for a mesh (vertices [m], unit normals, edge table)."""
    v = np.asarray(vertices, dtype=np.float64)
    centre = 0.5 * (v.min(axis=0) + v.max(axis=0))
    e = np.ascontiguousarray(edges, dtype=np.int32)
    return MeshArrays(
        np.ascontiguousarray(v - centre),
        np.ascontiguousarray(normals, dtype=np.float64),
        e,
        centre,
        np.zeros(normals.shape[0], np.int8),
        np.zeros(e.shape[0], np.int32),
        np.zeros(e.shape[0], np.int8),
    )


# --------------------------------------------------------------------------- small helpers
@njit(cache=True, inline="always")
def _cross3(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True, inline="always")
def _plane_basis(ux, uy, uz, turn):
    """(e1, e2) as 6 floats, with (e1, e2, u) orthonormal and right-handed.

    The basis is turned about u by ``turn`` times :data:`_TURN_ANGLE` plus a fixed offset,
    so that the edges of axis-aligned meshes (CAD) are not projected exactly vertical.
    """
    ax, ay, az = abs(ux), abs(uy), abs(uz)
    if ax <= ay and ax <= az:
        f1x, f1y, f1z = 0.0, uz, -uy
    elif ay <= az:
        f1x, f1y, f1z = -uz, 0.0, ux
    else:
        f1x, f1y, f1z = uy, -ux, 0.0
    n1 = np.sqrt(f1x * f1x + f1y * f1y + f1z * f1z)
    f1x, f1y, f1z = f1x / n1, f1y / n1, f1z / n1
    f2x, f2y, f2z = _cross3(ux, uy, uz, f1x, f1y, f1z)
    angle = _TURN_OFFSET + turn * _TURN_ANGLE
    c, s = np.cos(angle), np.sin(angle)
    e1x, e1y, e1z = c * f1x + s * f2x, c * f1y + s * f2y, c * f1z + s * f2z
    e2x, e2y, e2z = _cross3(ux, uy, uz, e1x, e1y, e1z)
    return e1x, e1y, e1z, e2x, e2y, e2z


@njit(cache=True, inline="always")
def _project(vertices, g, basis):
    """Plane coordinates (x, y) of vertex g."""
    e1x, e1y, e1z, e2x, e2y, e2z = basis
    px, py, pz = vertices[g, 0], vertices[g, 1], vertices[g, 2]
    return e1x * px + e1y * py + e1z * pz, e2x * px + e2y * py + e2z * pz


@njit(cache=True, inline="always")
def _orient(ax, ay, bx, by, cx, cy):
    """Twice the signed area of the triangle a, b, c (> 0: c left of a->b)."""
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


@njit(cache=True, inline="always")
def _opposite(s, t):
    """True when s and t are non-zero with opposite signs."""
    return (s > 0.0 and t < 0.0) or (s < 0.0 and t > 0.0)


@njit(cache=True, inline="always")
def _height(chain_f, e, x):
    """Height of chain edge e at abscissa x, and its parameter s there (0 at the left end)."""
    x0, y0 = chain_f[e, CHAIN_X0], chain_f[e, CHAIN_Y0]
    s = (x - x0) / (chain_f[e, CHAIN_X1] - x0)
    return y0 + s * (chain_f[e, CHAIN_Y1] - y0), s


@njit(cache=True, inline="always")
def _unit(vx, vy, vz):
    """(ux, uy, uz, ok): v / |v|, scaling first when |v|^2 would under- or overflow."""
    vn = np.sqrt(vx * vx + vy * vy + vz * vz)
    if not (vn > _NORM_MIN and vn < _NORM_MAX):
        big = max(abs(vx), abs(vy), abs(vz))
        if np.isfinite(vx) and np.isfinite(vy) and np.isfinite(vz) and big > 0.0:
            vx, vy, vz = vx / big, vy / big, vz / big
            vn = np.sqrt(vx * vx + vy * vy + vz * vz)
    if not (vn > 0.0 and vn < np.inf):
        return 0.0, 0.0, 0.0, False
    return vx / vn, vy / vn, vz / vn, True


# --------------------------------------------------------------------------- the steps
@njit(cache=True, inline="always")
def _facing(normals, ux, uy, uz, side):
    """side[f] = +1 if face f's normal has n . u >= 0, else -1 (step 1)."""
    for f in range(normals.shape[0]):
        d = normals[f, 0] * ux + normals[f, 1] * uy + normals[f, 2] * uz
        side[f] = 1 if d >= 0.0 else -1


@njit(cache=True, inline="always")
def _pick_chain(edges, side, picked, weight):
    """The edges of non-zero weight in the cycle (step 2) into picked, weight; their number."""
    n = 0
    for e in range(edges.shape[0]):
        k = side[edges[e, EDGE_FACE1]]
        f2 = edges[e, EDGE_FACE2]
        if f2 >= 0:
            k += edges[e, EDGE_FACE2_SIGN] * side[f2]
        if k != 0:
            picked[n] = e
            weight[n] = k
            n += 1
    return n


@njit(cache=True, inline="always")
def _project_chain(vertices, edges, picked, weight, n, basis, chain_f, chain_i):
    """Project the n chain edges, left end first; (their number, vertical ones left out).

    An edge seen end-on (both ends at the same point) is dropped: it bounds nothing.
    """
    m = 0
    n_vertical = 0
    for q in range(n):
        e = picked[q]
        a, b = edges[e, EDGE_A], edges[e, EDGE_B]
        xa, ya = _project(vertices, a, basis)
        xb, yb = _project(vertices, b, basis)
        k = np.int64(weight[q])
        if xa == xb:
            if ya != yb:
                n_vertical += 1
            continue
        if xa > xb:  # run it left to right: its left side becomes its right
            xa, ya, xb, yb, a, b, k = xb, yb, xa, ya, b, a, -k
        chain_f[m, CHAIN_X0], chain_f[m, CHAIN_Y0] = xa, ya
        chain_f[m, CHAIN_X1], chain_f[m, CHAIN_Y1] = xb, yb
        # left of a rightward edge is above it: k = w above - w below
        chain_i[m, CHAIN_WEIGHT], chain_i[m, CHAIN_LEFT], chain_i[m, CHAIN_RIGHT] = k, a, b
        m += 1
    return m, n_vertical


@njit(cache=True, inline="always")
def _crossing_x(chain_f, i, j):
    """Abscissa where chain edges i and j cross properly (each one's ends strictly on
    either side of the other's line), or NaN."""
    ax, ay = chain_f[i, CHAIN_X0], chain_f[i, CHAIN_Y0]
    bx, by = chain_f[i, CHAIN_X1], chain_f[i, CHAIN_Y1]
    cx, cy = chain_f[j, CHAIN_X0], chain_f[j, CHAIN_Y0]
    dx, dy = chain_f[j, CHAIN_X1], chain_f[j, CHAIN_Y1]
    if max(ay, by) < min(cy, dy) or max(cy, dy) < min(ay, by):
        return np.nan
    if not _opposite(_orient(ax, ay, bx, by, cx, cy), _orient(ax, ay, bx, by, dx, dy)):
        return np.nan
    o_a, o_b = _orient(cx, cy, dx, dy, ax, ay), _orient(cx, cy, dx, dy, bx, by)
    if not _opposite(o_a, o_b):
        return np.nan
    x = ax + o_a / (o_a - o_b) * (bx - ax)
    return min(max(x, max(ax, cx)), min(bx, dx))


@njit(cache=True)
def _slab_walls(chain_f, m, order):
    """Sorted abscissae of every chain vertex and proper crossing (with repeats).

    Sweep over the edges by left end (``order``): each edge is tested against the edges
    whose x-range holds its left end, so every pair with overlapping x-ranges is tested
    once.
    """
    walls = np.empty(2 * m + 16)
    n_w = 0
    for e in range(m):
        walls[n_w] = chain_f[e, CHAIN_X0]
        walls[n_w + 1] = chain_f[e, CHAIN_X1]
        n_w += 2
    active = np.empty(m, np.int64)
    n_act = 0
    for p in range(m):
        j = order[p]
        x = chain_f[j, CHAIN_X0]
        q = 0
        while q < n_act:  # retire the edges that end at or before x
            if chain_f[active[q], CHAIN_X1] <= x:
                n_act -= 1
                active[q] = active[n_act]
            else:
                q += 1
        for q in range(n_act):
            xc = _crossing_x(chain_f, active[q], j)
            if xc == xc:  # not NaN
                if n_w == walls.shape[0]:
                    grown = np.empty(2 * walls.shape[0])
                    grown[:n_w] = walls
                    walls = grown
                walls[n_w] = xc
                n_w += 1
        active[n_act] = j
        n_act += 1
    return np.sort(walls[:n_w])


@njit(cache=True, inline="always")
def _sort_by_height(active, height, n_act):
    """Insertion sort of active[:n_act] by height (almost sorted from the last slab)."""
    for q in range(1, n_act):
        e, h = active[q], height[q]
        r = q - 1
        while r >= 0 and height[r] > h:
            active[r + 1], height[r + 1] = active[r], height[r]
            r -= 1
        active[r + 1], height[r + 1] = e, h


@njit(cache=True, inline="always")
def _piece_jacobian(vertices, a, b, dx, dy, s0, s1, basis):
    """G of the piece [s0, s1] of edge a->b (plane direction (dx, dy)), silhouette on its
    left: ``alpha A x m + beta B x m`` (see the module docstring)."""
    e1x, e1y, e1z, e2x, e2y, e2z = basis
    alpha = (s1 - s0) - 0.5 * (s1 * s1 - s0 * s0)
    beta = 0.5 * (s1 * s1 - s0 * s0)
    mx, my, mz = dy * e1x - dx * e2x, dy * e1y - dx * e2y, dy * e1z - dx * e2z
    c1x, c1y, c1z = _cross3(vertices[a, 0], vertices[a, 1], vertices[a, 2], mx, my, mz)
    c2x, c2y, c2z = _cross3(vertices[b, 0], vertices[b, 1], vertices[b, 2], mx, my, mz)
    return alpha * c1x + beta * c2x, alpha * c1y + beta * c2y, alpha * c1z + beta * c2z


@njit(cache=True)
def _silhouette(vertices, chain_f, chain_i, m, basis):
    """(area, first moments x and y in the plane, G (3)) of {w > 0} of the m chain edges
    (steps 3 and 4)."""
    order = np.argsort(chain_f[:m, CHAIN_X0])
    walls = _slab_walls(chain_f, m, order)
    active = np.empty(m, np.int64)
    height = np.empty(m)
    n_act = 0
    nxt = 0  # next edge (in order) to enter the sweep
    area = moment_x = moment_y = 0.0
    gx = gy = gz = 0.0
    xa = walls[0] if walls.shape[0] > 0 else 0.0
    for s in range(1, walls.shape[0]):
        xb = walls[s]
        if xb <= xa:
            continue  # a repeated wall
        # the slab [xa, xb]: retire the edges that end at xa, admit those that start there
        kept = 0
        for q in range(n_act):
            if chain_f[active[q], CHAIN_X1] > xa:
                active[kept] = active[q]
                kept += 1
        n_act = kept
        while nxt < m and chain_f[order[nxt], CHAIN_X0] <= xa:
            active[n_act] = order[nxt]
            n_act += 1
            nxt += 1
        xm = 0.5 * (xa + xb)
        for q in range(n_act):
            height[q], _ = _height(chain_f, active[q], xm)
        _sort_by_height(active, height, n_act)
        w = 0  # covering number below the current edge
        for q in range(n_act):
            e = active[q]
            inside_below = w > 0
            w += chain_i[e, CHAIN_WEIGHT]
            if inside_below == (w > 0):
                continue
            # a boundary piece: sigma = +1 with the silhouette below it (its top), -1 above
            sigma = 1.0 if inside_below else -1.0
            ya, s0 = _height(chain_f, e, xa)
            yb, s1 = _height(chain_f, e, xb)
            width = xb - xa
            area += sigma * width * (ya + yb) * 0.5  # -integral of y dx, counter-clockwise
            moment_x += sigma * width * (xa * (2.0 * ya + yb) + xb * (ya + 2.0 * yb))
            moment_y += sigma * width * (ya * ya + ya * yb + yb * yb)
            dx = chain_f[e, CHAIN_X1] - chain_f[e, CHAIN_X0]
            dy = chain_f[e, CHAIN_Y1] - chain_f[e, CHAIN_Y0]
            pg = _piece_jacobian(
                vertices, chain_i[e, CHAIN_LEFT], chain_i[e, CHAIN_RIGHT], dx, dy, s0, s1, basis
            )
            # run left to right, the silhouette is on the piece's left when it is above
            gx -= sigma * pg[0]
            gy -= sigma * pg[1]
            gz -= sigma * pg[2]
        xa = xb
    return area, moment_x / 6.0, moment_y / 6.0, gx, gy, gz


@njit(cache=True, inline="always")
def _centroid_in_body(moment_x, moment_y, area, basis, centre, ux, uy, uz):
    """The silhouette's centroid in body axes, on the plane through the origin normal to u.

    The plane coordinates are those of the centred vertices; the centre's own projection,
    ``c - (c . u) u``, is added back (and is the answer when the area is zero).
    """
    e1x, e1y, e1z, e2x, e2y, e2z = basis
    px = py = 0.0
    if area > 0.0:
        px, py = moment_x / area, moment_y / area
    cu = centre[0] * ux + centre[1] * uy + centre[2] * uz
    return (
        px * e1x + py * e2x + centre[0] - cu * ux,
        px * e1y + py * e2y + centre[1] - cu * uy,
        px * e1z + py * e2z + centre[2] - cu * uz,
    )


@njit(cache=True)
def _direction(vertices, normals, edges, centre, side, picked, weight, vx, vy, vz, out):
    """One direction v (any non-zero length) into the result row ``out`` (RESULT_* columns);
    False (row of NaN) when v is zero or not finite."""
    ux, uy, uz, ok = _unit(vx, vy, vz)
    if not ok:
        for k in range(RESULT_SIZE):
            out[k] = np.nan
        return False
    _facing(normals, ux, uy, uz, side)
    n = _pick_chain(edges, side, picked, weight)
    chain_f = np.empty((n, _CHAIN_FSIZE))
    chain_i = np.empty((n, _CHAIN_ISIZE), np.int64)
    for turn in range(_MAX_TURNS):  # a basis in which no chain edge is vertical
        basis = _plane_basis(ux, uy, uz, turn)
        m, n_vertical = _project_chain(vertices, edges, picked, weight, n, basis, chain_f, chain_i)
        if n_vertical == 0:
            break
    area, moment_x, moment_y, gx, gy, gz = _silhouette(vertices, chain_f, chain_i, m, basis)
    cx, cy, cz = _centroid_in_body(moment_x, moment_y, area, basis, centre, ux, uy, uz)
    out[RESULT_AREA] = area
    out[RESULT_CENTROID], out[RESULT_CENTROID + 1], out[RESULT_CENTROID + 2] = cx, cy, cz
    out[RESULT_G], out[RESULT_G + 1], out[RESULT_G + 2] = gx, gy, gz
    return True


@njit(cache=True)
def _rows_serial(vertices, normals, edges, centre, side, picked, weight, vf, out):
    """Rows of the (N, 3) directions vf into out (N, RESULT_SIZE); the first bad row or -1."""
    bad = -1
    for r in range(vf.shape[0]):
        ok = _direction(
            vertices,
            normals,
            edges,
            centre,
            side,
            picked,
            weight,
            vf[r, 0],
            vf[r, 1],
            vf[r, 2],
            out[r],
        )
        if not ok and bad < 0:
            bad = r
    return bad


@njit(cache=True, parallel=True)
def _rows_parallel(vertices, normals, edges, centre, vf, out):
    """:func:`_rows_serial` in parallel chunks, each with its own scratch."""
    n = vf.shape[0]
    n_chunks = min(n, 64)
    bad = np.full(n_chunks, -1, np.int64)
    for ch in prange(n_chunks):
        side = np.empty(normals.shape[0], np.int8)
        picked = np.empty(edges.shape[0], np.int32)
        weight = np.empty(edges.shape[0], np.int8)
        lo, hi = (ch * n) // n_chunks, ((ch + 1) * n) // n_chunks
        bad[ch] = _rows_serial(
            vertices, normals, edges, centre, side, picked, weight, vf[lo:hi], out[lo:hi]
        )
        if bad[ch] >= 0:
            bad[ch] += lo
    for ch in range(n_chunks):
        if bad[ch] >= 0:
            return bad[ch]
    return -1


# --------------------------------------------------------------------------- public API
_F64 = np.dtype(np.float64)


def mesh_area_rows(geom: MeshGeometry, v_body: Any) -> np.ndarray:
    """Raw results, (RESULT_SIZE,) for a direction (3,) or (N, RESULT_SIZE) for (N, 3):
    S_eff at RESULT_AREA, the centroid from RESULT_CENTROID, G from RESULT_G.

    Only the direction of ``v_body`` matters; zero, NaN or inf raises ValueError.
    """
    k = geom.kernel_arrays
    v = np.asarray(v_body, dtype=np.float64)
    if v.shape == (3,):
        out = np.empty((1, RESULT_SIZE))
        bad = _rows_serial(
            k.vertices,
            k.normals,
            k.edges,
            k.centre,
            k.side,
            k.picked,
            k.weight,
            v.reshape(1, 3),
            out,
        )
        if bad >= 0:
            raise ValueError(f"v_body must be finite and non-zero, got {v}")
        return out[0]
    if v.ndim != 2 or v.shape[1] != 3:
        raise ValueError(f"v_body must have shape (3,) or (N, 3), got {v.shape}")
    v = np.ascontiguousarray(v)
    out = np.empty((v.shape[0], RESULT_SIZE))
    if v.shape[0] == 0:
        return out
    if v.shape[0] < _PARALLEL_MIN:  # waking the thread pool costs more than it saves
        bad = _rows_serial(
            k.vertices, k.normals, k.edges, k.centre, k.side, k.picked, k.weight, v, out
        )
    else:
        bad = _rows_parallel(k.vertices, k.normals, k.edges, k.centre, v, out)
    if bad >= 0:
        raise ValueError(f"v_body[{bad}] must be finite and non-zero, got {v[bad]}")
    return out


def mesh_effective_area(geom: MeshGeometry, v_body: Any) -> float | np.ndarray:
    """S_eff [m^2] of the mesh seen along ``v_body`` (body axes), shape (3,) or (N, 3).

    Exact: the area of the union of the projections of all faces (module docstring).
    """
    out = mesh_area_rows(geom, v_body)
    return float(out[RESULT_AREA]) if out.ndim == 1 else out[:, RESULT_AREA].copy()


def mesh_silhouette_centroid(geom: MeshGeometry, v_body: Any) -> np.ndarray:
    """Centroid [m] of the silhouette seen along ``v_body``, in body axes: (3,) or (N, 3).

    On the plane through the body origin normal to ``v_body`` (as
    :func:`seff_gym.engine.area.silhouette_centroid`).
    """
    out = mesh_area_rows(geom, v_body)
    cols = slice(RESULT_CENTROID, RESULT_CENTROID + 3)
    return out[cols].copy() if out.ndim == 1 else out[:, cols].copy()


def mesh_area_jacobian(geom: MeshGeometry, v_body: Any) -> np.ndarray:
    """G [m^2/rad] with S' = G w for body rate w and inertially fixed v: (3,) or (N, 3).

    Exact within a face-visibility mode; G . v_body = 0 (rotation about the flow leaves
    the area unchanged).
    """
    out = mesh_area_rows(geom, v_body)
    cols = slice(RESULT_G, RESULT_G + 3)
    return out[cols].copy() if out.ndim == 1 else out[:, cols].copy()
