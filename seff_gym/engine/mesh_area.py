"""Exact S_eff of a triangle mesh, its silhouette centroid, G = dS/dw and G', compiled.

S_eff(u) is the area of the union of the projections of all faces onto the plane normal
to u. For each direction (no rasterising or sampling, no tolerance):

1. **Facing.** ``side[f] = +1`` if ``n_f . u >= 0`` else ``-1``. With the plane basis
   (e1, e2) such that (e1, e2, u) is right-handed, face f projects counter-clockwise
   exactly when ``n_f . u > 0``: "front-facing" means facing the viewer at +u, looking
   along -u (S(u) = S(-u), so the choice of sign does not matter). The faces are grouped
   into *patches* (neighbouring faces whose normals lie in a cone of half-angle at most
   :data:`PATCH_MAX_ANGLE`): a patch whose cone lies (with a margin far above rounding)
   on one side of the plane normal to u has all its faces on that side, so neither its
   faces nor the edges inside it are looked at. This culling gives the same ``side`` as
   testing every face; per direction, the work is one test per patch plus the faces of
   the patches that the contour runs through, O(N^(2/3)) in all for a smooth mesh of N
   faces rather than O(N).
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
4. **Green's theorem** on the pieces gives the area, the first moments (centroid), G
   and G'.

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
in the rare case that a chain edge is still exactly vertical. An almost edge-on face whose
computed ``n . u`` has the wrong sign covers a sliver of near-zero area with the wrong
sign, likewise harmless.

G (S' = G w for body rate w, v^i fixed) holds the face-visibility mode (the chain and the
boundary pieces) fixed and moves the pieces with the body: a piece [s0, s1] of the edge
A->B (silhouette on its left) adds ``alpha A x m + beta B x m`` (3-D vertices), with
``m = dy e1 - dx e2`` for the projected direction d = B - A, alpha = (s1 - s0) - (s1^2 -
s0^2)/2 and beta = (s1^2 - s0^2)/2, as in :mod:`seff_gym.engine.area`; the cut points
slide along the boundary and add nothing at first order. G' = dG/dt along v^b' = v^b x w
differentiates the same sum, the motion of the cut points included: only a cut where the
piece's own edge crosses another chain edge moves along it (quotient rule), as the walls
of the slabs that merely pass through a run of boundary add and take away the same rate
on either side. On a switching surface (a face edge-on, coincident edges, two chain edges
crossing at another chain vertex's abscissa) G and G' are one-sided derivatives of one of
the adjacent smooth pieces (which one is not specified).

The kernels read the two flat buffers of :func:`pack_mesh` (cached as
``MeshGeometry.kernel_arrays``: few arguments keep numba's call overhead low), cut into
named views by :func:`_views`; the public functions take a
:class:`~seff_gym.engine.mesh.MeshGeometry`.
"""

from __future__ import annotations

from collections import namedtuple
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numba import njit, prange

from seff_gym.engine.area import MODE_BITS, unit_vector
from seff_gym.engine.area import NEED_AREA as AREA_NEED_AREA
from seff_gym.engine.area import NEED_CENTROID as AREA_NEED_CENTROID
from seff_gym.engine.area import NEED_LEVEL as AREA_NEED_LEVEL
from seff_gym.engine.area import RESULT_CENTROID as AREA_CENTROID
from seff_gym.engine.area import RESULT_G as AREA_G
from seff_gym.engine.area import RESULT_GDOT as AREA_GDOT
from seff_gym.engine.area import RESULT_MODE as AREA_MODE
from seff_gym.engine.area import RESULT_SEFF as AREA_SEFF
from seff_gym.engine.area import RESULT_SIZE as AREA_RESULT_SIZE

if TYPE_CHECKING:  # the mesh module imports this one, never the other way round
    from seff_gym.engine.mesh import MeshGeometry

__all__ = [
    "CHAIN_INV_DX",
    "CHAIN_LEFT",
    "CHAIN_RIGHT",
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
    "PATCH_MAX_ANGLE",
    "NEED_AREA",
    "NEED_G",
    "NEED_GDOT",
    "RESULT_AREA",
    "RESULT_CENTROID",
    "RESULT_G",
    "RESULT_GDOT",
    "RESULT_SIZE",
    "MeshArrays",
    "mesh_area_derivatives",
    "mesh_area_jacobian",
    "mesh_area_jacobian_rate",
    "mesh_area_of_each",
    "mesh_area_rows",
    "mesh_effective_area",
    "mesh_eval_one",
    "mesh_rows",
    "mesh_visibility_mode",
    "mesh_silhouette_centroid",
    "pack_mesh",
    "patch_size_limit",
]

# The edge table of seff_gym.engine.mesh: one int32 row per undirected edge.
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

#: Largest half-angle [rad] of the normal cone of a patch.
PATCH_MAX_ANGLE = np.pi / 6
#: A patch is all on one side when |axis . u| exceeds sin(its half-angle) by this much:
#: far above the rounding of the dot products (about 1e-16), far below any real margin.
_CONE_MARGIN = 1e-10

#: A projected chain edge (float record of chain_f): its left end (x0, y0), right end
#: (x1, y1) with x0 < x1, 1 / (x1 - x0), and the 3-D (centred) points of its left and
#: right ends (3 floats each, for G). Its weight (w above - w below) is in the sweep's
#: workspace (:func:`_sweep_int_views`).
CHAIN_X0, CHAIN_Y0, CHAIN_X1, CHAIN_Y1, CHAIN_INV_DX, CHAIN_LEFT, CHAIN_RIGHT = 0, 1, 2, 3, 4, 5, 8
_CHAIN_SIZE = 11

#: A result row (one direction): S_eff, the silhouette centroid (3, body axes), G (3), G' (3).
RESULT_AREA, RESULT_CENTROID, RESULT_G, RESULT_GDOT, RESULT_SIZE = 0, 1, 4, 7, 10
#: What a call computes (``need``): the area and the centroid; and G; and G'.
NEED_AREA, NEED_G, NEED_GDOT = 0, 1, 2

#: The plane basis is turned by _TURN_OFFSET + k _TURN_ANGLE [rad] about u, k = 0, 1, ... up
#: to _MAX_TURNS - 1, until no chain edge projects exactly vertical (such an edge spans no
#: slab: harmless for the area, but G needs it).
_TURN_OFFSET, _TURN_ANGLE, _MAX_TURNS = 0.5235987755982988 + 0.0123456789, 2.399963229728653, 4
#: Batches of at least this many directions run in parallel (numba threads).
_PARALLEL_MIN = 64


# --------------------------------------------------------------------------- packing
# ibuf (int64) = [header (_HEADER_SIZE) | patch_face_start (P + 1) | patch_edge_start (P + 1)
#                 | pair_patches (2 Q) | pair_edge_start (Q + 1) | face_patch (F + 1)
#                 | edges (E, _EDGE_REC)]
# fbuf (float64) = [vertices (V, 3) centred | normals (F, 3) | cones (P, _CONE_SIZE) | centre]
# scratch (int64) = [side (F + 1) | status (P + 1) | picked (E) | weight (E)]
# Faces are numbered patch by patch, vertices in the order the faces first use them; edges
# come as [inside a patch, by patch | between two patches, by pair | the rest]. Face F and
# patch P are dummies (side 0) for boundary edges.
_H_VERTICES, _H_FACES, _H_PATCHES, _H_EDGES, _H_PAIRS, _H_LOOSE_START, _HEADER_SIZE = range(7)
#: an edge record in ibuf: vertices a, b, the face running a -> b, the other face (F: none),
#: the sign of the other face's run (:data:`EDGE_FACE2_SIGN`)
_E_A, _E_B, _E_FACE1, _E_FACE2, _E_SIGN2, _EDGE_REC = range(6)
#: a patch's normal cone in fbuf: unit axis (3) and threshold sin(half-angle) + margin
_CONE_AXIS, _CONE_THRESHOLD, _CONE_SIZE = 0, 3, 4

Mesh = namedtuple(
    "Mesh",
    "vertices normals cones centre patch_face_start patch_edge_start pair_patches "
    "pair_edge_start face_patch edges loose_start",
)
Mesh.__doc__ = """Views of the packed mesh (see the layout above :data:`_H_VERTICES`)."""
Scratch = namedtuple("Scratch", "side status picked weight")
Scratch.__doc__ = """Views of one evaluation's scratch: side (+1/-1 per face of a mixed
patch, 0 for the dummy face), status (+1/-1 for a patch all on one side, 0 mixed), the
chain's edges (picked) and their weights."""


class MeshArrays(NamedTuple):
    """A mesh packed for the kernels (:func:`pack_mesh`), and scratch for calls from Python."""

    fbuf: np.ndarray
    ibuf: np.ndarray
    scratch: np.ndarray
    #: patches (for the figures): their number and the largest one's faces
    n_patches: int
    patch_faces_max: int


def patch_size_limit(n_faces: int) -> int:
    """Most faces in a patch: about 2 N^(1/3), which balances the per-patch tests (N / size)
    against the faces of the patches on the contour (about sqrt(N size)); the optimum is
    flat (icospheres of 1e3 to 1e5 faces: within 20 % from 32 to 256 faces)."""
    return int(np.clip(2.0 * n_faces ** (1.0 / 3.0), 16, 1024))


@njit(cache=True)
def _grow_patches(normals, adj_start, adj, max_size, cos_max):
    """Patch id of each face: breadth-first growth from the lowest unassigned face over
    shared edges, taking a neighbour whose normal is within acos(cos_max) of the seed's,
    up to max_size faces."""
    n_faces = normals.shape[0]
    patch = np.full(n_faces, -1, np.int64)
    queue = np.empty(n_faces, np.int64)
    n_patches = 0
    for seed in range(n_faces):
        if patch[seed] >= 0:
            continue
        sx, sy, sz = normals[seed, 0], normals[seed, 1], normals[seed, 2]
        patch[seed] = n_patches
        queue[0] = seed
        head, tail = 0, 1
        while head < tail and tail < max_size:
            f = queue[head]
            head += 1
            for q in range(adj_start[f], adj_start[f + 1]):
                g = adj[q]
                if patch[g] >= 0 or tail >= max_size:
                    continue
                if normals[g, 0] * sx + normals[g, 1] * sy + normals[g, 2] * sz >= cos_max:
                    patch[g] = n_patches
                    queue[tail] = g
                    tail += 1
        n_patches += 1
    return patch, n_patches


def _cones(normals: np.ndarray, patch: np.ndarray, n_patches: int) -> np.ndarray:
    """(P, _CONE_SIZE): each patch's unit mean normal and sin(half-angle) + margin."""
    axis = np.zeros((n_patches, 3))
    np.add.at(axis, patch, normals)
    axis /= np.linalg.norm(axis, axis=1)[:, None]
    a = axis[patch]
    sin_f = np.linalg.norm(np.cross(a, normals), axis=1)
    cos_f = np.sum(a * normals, axis=1)
    sin_max = np.zeros(n_patches)
    np.maximum.at(sin_max, patch, np.where(cos_f > 0.0, sin_f, np.inf))
    cones = np.empty((n_patches, _CONE_SIZE))
    cones[:, _CONE_AXIS : _CONE_AXIS + 3] = axis
    cones[:, _CONE_THRESHOLD] = sin_max + _CONE_MARGIN  # inf: never all on one side
    return cones


def pack_mesh(
    vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray, edges: np.ndarray
) -> MeshArrays:
    """The kernels' buffers for a mesh: vertices [m], faces, unit normals, the edge table
    (:data:`EDGE_A`, ... columns); see the layout above :data:`_H_VERTICES`."""
    n_faces = faces.shape[0]
    e = np.asarray(edges, dtype=np.int64)
    # patches, grown over the face adjacency
    shared = e[:, EDGE_FACE2] >= 0
    f1, f2 = e[shared, EDGE_FACE1], e[shared, EDGE_FACE2]
    src, dst = np.concatenate([f1, f2]), np.concatenate([f2, f1])
    by_src = np.argsort(src, kind="stable")
    adj = dst[by_src]
    adj_start = np.searchsorted(src[by_src], np.arange(n_faces + 1))
    normals = np.ascontiguousarray(normals, dtype=np.float64)
    patch, n_patches = _grow_patches(
        normals, adj_start, adj, patch_size_limit(n_faces), np.cos(PATCH_MAX_ANGLE)
    )
    # faces patch by patch, vertices in first use
    face_order = np.argsort(patch, kind="stable")
    new_face = np.empty(n_faces, np.int64)
    new_face[face_order] = np.arange(n_faces)
    patch_sorted = patch[face_order]
    used, first = np.unique(faces[face_order].reshape(-1), return_index=True)
    vertex_order = used[np.argsort(first)]
    new_vertex = np.full(vertices.shape[0], -1, np.int64)
    new_vertex[vertex_order] = np.arange(vertex_order.size)
    v = np.asarray(vertices, dtype=np.float64)[vertex_order]
    centre = 0.5 * (v.min(axis=0) + v.max(axis=0))
    # the edge records, renumbered, grouped: inside a patch | between two | the rest
    a, b = new_vertex[e[:, EDGE_A]], new_vertex[e[:, EDGE_B]]
    g1 = new_face[e[:, EDGE_FACE1]]
    g2 = np.where(shared, new_face[np.maximum(e[:, EDGE_FACE2], 0)], n_faces)
    sign2 = e[:, EDGE_FACE2_SIGN]
    p1 = patch_sorted[g1]
    p2 = np.where(shared, patch_sorted[np.minimum(g2, n_faces - 1)], n_patches)
    swap = shared & (p1 > p2)  # between two patches: face1 in the lower one
    a, b = np.where(swap & (sign2 < 0), b, a), np.where(swap & (sign2 < 0), a, b)
    g1, g2 = np.where(swap, g2, g1), np.where(swap, g1, g2)
    p1, p2 = np.where(swap, p2, p1), np.where(swap, p1, p2)
    consistent = shared & (sign2 < 0)
    inside = consistent & (p1 == p2)
    between = consistent & (p1 != p2)
    group = np.where(inside, 0, np.where(between, 1, 2))
    key_patch = np.where(group == 2, 0, p1)
    key_pair = np.where(between, p2, 0)
    order = np.lexsort((key_pair, key_patch, group))
    a, b, g1, g2, sign2 = a[order], b[order], g1[order], g2[order], sign2[order]
    p1, p2, group = p1[order], p2[order], group[order]
    n_inside, n_between = int(np.sum(group == 0)), int(np.sum(group == 1))
    patch_edge_start = np.searchsorted(p1[:n_inside], np.arange(n_patches + 1))
    pair_rows = slice(n_inside, n_inside + n_between)
    pair_key = p1[pair_rows] * (n_patches + 1) + p2[pair_rows]
    heads = np.flatnonzero(np.r_[True, pair_key[1:] != pair_key[:-1]]) if n_between else []
    heads = np.asarray(heads, dtype=np.int64)
    pair_patches = np.stack([p1[pair_rows][heads], p2[pair_rows][heads]], axis=1).reshape(-1)
    pair_edge_start = np.r_[heads, n_between] + n_inside
    patch_face_start = np.searchsorted(patch_sorted, np.arange(n_patches + 1))
    face_patch = np.r_[patch_sorted, n_patches]
    records = np.stack([a, b, g1, g2, sign2], axis=1)
    header = np.zeros(_HEADER_SIZE, np.int64)
    header[_H_VERTICES], header[_H_FACES], header[_H_PATCHES] = v.shape[0], n_faces, n_patches
    header[_H_EDGES], header[_H_PAIRS] = e.shape[0], heads.size
    header[_H_LOOSE_START] = n_inside + n_between
    ibuf = np.concatenate(
        [
            header,
            patch_face_start,
            patch_edge_start,
            pair_patches,
            pair_edge_start,
            face_patch,
            records.reshape(-1),
        ]
    ).astype(np.int64)
    fbuf = np.concatenate(
        [
            (v - centre).reshape(-1),
            normals[face_order].reshape(-1),
            _cones(normals[face_order], patch_sorted, n_patches).reshape(-1),
            centre,
        ]
    )
    return MeshArrays(
        fbuf,
        ibuf,
        np.zeros(_scratch_size(ibuf), np.int64),
        int(n_patches),
        int(np.max(np.diff(patch_face_start))),
    )


@njit(cache=True, inline="always")
def _take(buf, start, n):
    """The view buf[start : start + n] and the offset after it."""
    return buf[start : start + n], start + n


@njit(cache=True, inline="always")
def _views(fbuf, ibuf):
    """The named views (:class:`Mesh`) of the packed buffers."""
    nv, nf, n_patches = ibuf[_H_VERTICES], ibuf[_H_FACES], ibuf[_H_PATCHES]
    n_edges, n_pairs = ibuf[_H_EDGES], ibuf[_H_PAIRS]
    at = _HEADER_SIZE
    patch_face_start, at = _take(ibuf, at, n_patches + 1)
    patch_edge_start, at = _take(ibuf, at, n_patches + 1)
    pair_patches, at = _take(ibuf, at, 2 * n_pairs)
    pair_edge_start, at = _take(ibuf, at, n_pairs + 1)
    face_patch, at = _take(ibuf, at, nf + 1)
    edges, at = _take(ibuf, at, _EDGE_REC * n_edges)
    vertices, at = _take(fbuf, 0, 3 * nv)
    normals, at = _take(fbuf, at, 3 * nf)
    cones, at = _take(fbuf, at, _CONE_SIZE * n_patches)
    centre, at = _take(fbuf, at, 3)
    return Mesh(
        vertices.reshape((nv, 3)),
        normals.reshape((nf, 3)),
        cones.reshape((n_patches, _CONE_SIZE)),
        centre,
        patch_face_start,
        patch_edge_start,
        pair_patches,
        pair_edge_start,
        face_patch,
        edges.reshape((n_edges, _EDGE_REC)),
        ibuf[_H_LOOSE_START],
    )


@njit(cache=True, inline="always")
def _scratch_views(ibuf, scratch):
    """The named views (:class:`Scratch`) of one evaluation's scratch, and its size."""
    nf, n_patches, n_edges = ibuf[_H_FACES], ibuf[_H_PATCHES], ibuf[_H_EDGES]
    side, at = _take(scratch, 0, nf + 1)
    status, at = _take(scratch, at, n_patches + 1)
    picked, at = _take(scratch, at, n_edges)
    weight, at = _take(scratch, at, n_edges)
    return Scratch(side, status, picked, weight), at


@njit(cache=True)
def _scratch_size(ibuf):
    """Scratch ints one evaluation needs for this packed mesh."""
    _, n = _scratch_views(ibuf, np.empty(0, np.int64))
    return n


# --------------------------------------------------------------------------- small helpers
@njit(cache=True, inline="always")
def _cross3(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True, inline="always")
def _plane_basis(ux, uy, uz, turn):
    """(e1, e2) as 6 floats, with (e1, e2, u) orthonormal and right-handed.

    The basis is turned about u by ``_TURN_OFFSET + turn * _TURN_ANGLE``, so that the
    edges of axis-aligned meshes (CAD) are not projected exactly vertical.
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
    s = (x - chain_f[e, CHAIN_X0]) * chain_f[e, CHAIN_INV_DX]
    y0 = chain_f[e, CHAIN_Y0]
    return y0 + s * (chain_f[e, CHAIN_Y1] - y0), s


# --------------------------------------------------------------------------- the steps
# The kernels below take plain arrays: numba reference-counts an array each time it is
# fetched from a named tuple, which inside a loop cost ten times the loop's own work here.
@njit(cache=True, inline="always")
def _facing(cones, normals, patch_face_start, status, side, ux, uy, uz):
    """Step 1: status of every patch (+1/-1: all its faces on that side, 0: mixed) and
    ``side`` of the faces of the mixed patches."""
    n_patches = cones.shape[0]
    for p in range(n_patches):
        d = (
            cones[p, _CONE_AXIS] * ux
            + cones[p, _CONE_AXIS + 1] * uy
            + cones[p, _CONE_AXIS + 2] * uz
        )
        threshold = cones[p, _CONE_THRESHOLD]
        if d > threshold:
            status[p] = 1
        elif d < -threshold:
            status[p] = -1
        else:
            status[p] = 0
            for f in range(patch_face_start[p], patch_face_start[p + 1]):
                dn = normals[f, 0] * ux + normals[f, 1] * uy + normals[f, 2] * uz
                side[f] = 1 if dn >= 0.0 else -1
    status[n_patches] = 0  # the dummy patch and face of boundary edges
    side[normals.shape[0]] = 0


@njit(cache=True, inline="always")
def _pick_chain(mesh, status, side, picked, weight):
    """Step 2: the edges of non-zero weight in the cycle, into picked / weight; returns
    their number."""
    edges, patch_edge_start = mesh.edges, mesh.patch_edge_start
    pair_patches, pair_edge_start, face_patch = (
        mesh.pair_patches,
        mesh.pair_edge_start,
        mesh.face_patch,
    )
    n = 0
    for p in range(status.shape[0] - 1):  # inside the mixed patches (consistent winding)
        if status[p] == 0:
            for e in range(patch_edge_start[p], patch_edge_start[p + 1]):
                k = side[edges[e, _E_FACE1]] - side[edges[e, _E_FACE2]]
                if k != 0:
                    picked[n], weight[n] = e, k
                    n += 1
    for g in range(pair_edge_start.shape[0] - 1):  # between two patches
        sp, sq = status[pair_patches[2 * g]], status[pair_patches[2 * g + 1]]
        if sp == sq and sp != 0:
            continue  # both patches wholly on the same side: every weight is 0
        for e in range(pair_edge_start[g], pair_edge_start[g + 1]):
            s1 = sp if sp != 0 else side[edges[e, _E_FACE1]]
            s2 = sq if sq != 0 else side[edges[e, _E_FACE2]]
            if s1 != s2:
                picked[n], weight[n] = e, s1 - s2
                n += 1
    for e in range(mesh.loose_start, edges.shape[0]):  # boundary and inconsistent edges
        f1, f2 = edges[e, _E_FACE1], edges[e, _E_FACE2]
        s1 = status[face_patch[f1]]
        s1 = s1 if s1 != 0 else side[f1]
        s2 = status[face_patch[f2]]
        s2 = s2 if s2 != 0 else side[f2]
        k = s1 + edges[e, _E_SIGN2] * s2
        if k != 0:
            picked[n], weight[n] = e, k
            n += 1
    return n


@njit(cache=True, inline="always")
def _project_chain(vertices, edges, picked, weight, n, basis, chain_f, chain_k):
    """Project the n chain edges, left end first; (their number, vertical ones left out).

    An edge seen end-on (both ends at the same point) is dropped: it bounds nothing.
    """
    e1x, e1y, e1z, e2x, e2y, e2z = basis
    m = 0
    n_vertical = 0
    for q in range(n):
        e = picked[q]
        a, b = edges[e, _E_A], edges[e, _E_B]
        xa = e1x * vertices[a, 0] + e1y * vertices[a, 1] + e1z * vertices[a, 2]
        ya = e2x * vertices[a, 0] + e2y * vertices[a, 1] + e2z * vertices[a, 2]
        xb = e1x * vertices[b, 0] + e1y * vertices[b, 1] + e1z * vertices[b, 2]
        yb = e2x * vertices[b, 0] + e2y * vertices[b, 1] + e2z * vertices[b, 2]
        k = weight[q]
        if xa == xb:
            if ya != yb:
                n_vertical += 1
            continue
        if xa > xb:  # run it left to right: its left side becomes its right
            xa, ya, xb, yb, a, b, k = xb, yb, xa, ya, b, a, -k
        chain_f[m, CHAIN_X0], chain_f[m, CHAIN_Y0] = xa, ya
        chain_f[m, CHAIN_X1], chain_f[m, CHAIN_Y1] = xb, yb
        chain_f[m, CHAIN_INV_DX] = 1.0 / (xb - xa)
        for c in range(3):
            chain_f[m, CHAIN_LEFT + c] = vertices[a, c]
            chain_f[m, CHAIN_RIGHT + c] = vertices[b, c]
        chain_k[m] = k  # left of a rightward edge is above it: k = w above - w below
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


#: A bucket of the sort of the chain's ends holding more than this many ends makes it sort
#: them all with numpy's sort instead (clustered abscissae).
_BUCKET_MAX = 64


@njit(cache=True, inline="always")
def _sweep_int_views(iwork, m):
    """(weight, end_code, tmp_code, bucket_start, active, ending, cut_pair), the int views
    of the sweep's workspace for m chain edges, and the ints they take."""
    weight, i = _take(iwork, 0, m)
    end_code, i = _take(iwork, i, 2 * m)
    tmp_code, i = _take(iwork, i, 2 * m)
    bucket_start, i = _take(iwork, i, 2 * m + 1)
    active, i = _take(iwork, i, m)
    ending, i = _take(iwork, i, m)
    cut_pair, i = _take(iwork, i, 2 * (m + 1))
    return (weight, end_code, tmp_code, bucket_start, active, ending, cut_pair), i


@njit(cache=True, inline="always")
def _sweep_float_views(fwork, m):
    """(end_x, tmp_x, h_a, h_b, cuts), the float views of the sweep's workspace, and the
    floats they take."""
    end_x, f = _take(fwork, 0, 2 * m)
    tmp_x, f = _take(fwork, f, 2 * m)
    h_a, f = _take(fwork, f, m)
    h_b, f = _take(fwork, f, m)
    cuts, f = _take(fwork, f, m + 1)
    return (end_x, tmp_x, h_a, h_b, cuts), f


@njit(cache=True, inline="always")
def _sweep_sizes(m):
    """(ints, floats) of the sweep's workspace for m chain edges."""
    _, n_int = _sweep_int_views(np.empty(0, np.int64), m)
    _, n_float = _sweep_float_views(np.empty(0), m)
    return n_int, n_float


@njit(cache=True)
def _sort_ends(chain_f, m, end_x, end_code, tmp_x, tmp_code, bucket_start):
    """The 2m ends of the chain edges sorted by abscissa into end_x, end_code: code e for
    the left end of edge e, m + e for its right end.

    A bucket sort (2m buckets over the x-range, then an insertion sort that moves each
    end within its bucket): O(m) for spread-out abscissae.
    """
    n = 2 * m
    lo, hi = np.inf, -np.inf
    for e in range(m):
        tmp_x[2 * e], tmp_code[2 * e] = chain_f[e, CHAIN_X0], e
        tmp_x[2 * e + 1], tmp_code[2 * e + 1] = chain_f[e, CHAIN_X1], m + e
        lo, hi = min(lo, chain_f[e, CHAIN_X0]), max(hi, chain_f[e, CHAIN_X1])
    if n == 0:
        return
    scale = (n - 1) / (hi - lo)
    for b in range(n + 1):
        bucket_start[b] = 0
    for i in range(n):
        bucket_start[min(int((tmp_x[i] - lo) * scale), n - 1) + 1] += 1
    fullest = 0
    for b in range(n):
        fullest = max(fullest, bucket_start[b + 1])
        bucket_start[b + 1] += bucket_start[b]
    if fullest > _BUCKET_MAX:
        order = np.argsort(tmp_x[:n])
        for i in range(n):
            end_x[i], end_code[i] = tmp_x[order[i]], tmp_code[order[i]]
        return
    for i in range(n):
        b = min(int((tmp_x[i] - lo) * scale), n - 1)
        end_x[bucket_start[b]], end_code[bucket_start[b]] = tmp_x[i], tmp_code[i]
        bucket_start[b] += 1
    for i in range(1, n):  # each end is at most its bucket's size from its place
        xi, ci = end_x[i], end_code[i]
        r = i - 1
        while r >= 0 and end_x[r] > xi:
            end_x[r + 1], end_code[r + 1] = end_x[r], end_code[r]
            r -= 1
        end_x[r + 1], end_code[r + 1] = xi, ci


@njit(cache=True, inline="always")
def _heights(chain_f, active, n_act, xa, xb, h_a, h_b):
    """Heights of the active edges at the walls xa and xb of a slab."""
    for q in range(n_act):
        h_a[q], _ = _height(chain_f, active[q], xa)
        h_b[q], _ = _height(chain_f, active[q], xb)


@njit(cache=True, inline="always")
def _sort_by_middle(active, n_act, h_a, h_b):
    """Insertion sort of the active edges by height at the slab's middle, (h_a + h_b) / 2
    (the order is almost that of the last slab). Robust where two edges cross at a wall,
    unlike the order at the wall itself, which rounding decides there."""
    for q in range(1, n_act):
        e, ha, hb = active[q], h_a[q], h_b[q]
        r = q - 1
        while r >= 0 and h_a[r] + h_b[r] > ha + hb:
            active[r + 1], h_a[r + 1], h_b[r + 1] = active[r], h_a[r], h_b[r]
            r -= 1
        active[r + 1], h_a[r + 1], h_b[r + 1] = e, ha, hb


@njit(cache=True, inline="always")
def _sort_at_left_wall(active, n_act, h_a, h_b):
    """Insertion sort of the active edges by (height at xa, height at xb)."""
    for q in range(1, n_act):
        e, ha, hb = active[q], h_a[q], h_b[q]
        r = q - 1
        while r >= 0 and (h_a[r] > ha or (h_a[r] == ha and h_b[r] > hb)):
            active[r + 1], h_a[r + 1], h_b[r + 1] = active[r], h_a[r], h_b[r]
            r -= 1
        active[r + 1], h_a[r + 1], h_b[r + 1] = e, ha, hb


@njit(cache=True, inline="always")
def _out_of_order(h_a, h_b, n_act):
    """Whether the heights at either wall are out of the middle's order: two active edges
    may cross inside the slab."""
    for q in range(n_act - 1):
        if h_a[q] > h_a[q + 1] or h_b[q] > h_b[q + 1]:
            return True
    return False


# --------------------------------------------------------------------------- G and G'
@njit(cache=True, inline="always")
def _end_velocity(chain_f, e, end, basis, w):
    """Plane velocity of an end (CHAIN_LEFT or CHAIN_RIGHT) of chain edge e under body
    rate w: the projection of w x p."""
    e1x, e1y, e1z, e2x, e2y, e2z = basis
    vx, vy, vz = _cross3(
        w[0], w[1], w[2], chain_f[e, end], chain_f[e, end + 1], chain_f[e, end + 2]
    )
    return e1x * vx + e1y * vy + e1z * vz, e2x * vx + e2y * vy + e2z * vz


@njit(cache=True, inline="always")
def _crossing_rate(chain_f, e, f, basis, w):
    """Rate of the parameter s on chain edge e (0 at its left end) of its crossing with
    chain edge f: s = cross(C - A, D - C) / cross(B - A, D - C), differentiated."""
    ax, ay = chain_f[e, CHAIN_X0], chain_f[e, CHAIN_Y0]
    dx, dy = chain_f[e, CHAIN_X1] - ax, chain_f[e, CHAIN_Y1] - ay
    cx, cy = chain_f[f, CHAIN_X0], chain_f[f, CHAIN_Y0]
    fx, fy = chain_f[f, CHAIN_X1] - cx, chain_f[f, CHAIN_Y1] - cy
    den = dx * fy - dy * fx
    if den == 0.0:
        return 0.0
    adx, ady = _end_velocity(chain_f, e, CHAIN_LEFT, basis, w)
    bdx, bdy = _end_velocity(chain_f, e, CHAIN_RIGHT, basis, w)
    cdx, cdy = _end_velocity(chain_f, f, CHAIN_LEFT, basis, w)
    ddx, ddy = _end_velocity(chain_f, f, CHAIN_RIGHT, basis, w)
    s = ((cx - ax) * fy - (cy - ay) * fx) / den
    fdx, fdy = ddx - cdx, ddy - cdy
    num_rate = ((cdx - adx) * fy - (cdy - ady) * fx) + ((cx - ax) * fdy - (cy - ay) * fdx)
    den_rate = ((bdx - adx) * fy - (bdy - ady) * fx) + (dx * fdy - dy * fdx)
    return (num_rate - s * den_rate) / den


@njit(cache=True, inline="always")
def _wall_rate(chain_f, e, pair, basis, w):
    """Rate of the parameter on edge e of a wall: that of its crossing with the other
    edge when the wall is a crossing of e (``pair``), else 0. (Walls that only pass
    through a run of boundary add and take away the same rate on either side.)"""
    if pair[0] == e:
        return _crossing_rate(chain_f, e, pair[1], basis, w)
    if pair[1] == e:
        return _crossing_rate(chain_f, e, pair[0], basis, w)
    return 0.0


@njit(cache=True, inline="always")
def _piece_derivatives(chain_f, e, s0, s1, r0, r1, basis, w, need, acc, sign):
    """G (and with NEED_GDOT, G') of the piece [s0, s1] of chain edge e run left to right
    with the silhouette on its left, times ``sign``, into acc; r0, r1: the rates of s0, s1.

    G: ``alpha A x m + beta B x m`` (module docstring). G': the same differentiated along
    v^b' = v^b x w, as in :func:`seff_gym.engine.area.area_jacobian_rate`: the rates of
    alpha and beta from r0, r1, and that of m = dy e1 - dx e2, the lift of the projected
    edge's rate plus m x w (the basis turns with v^b).
    """
    e1x, e1y, e1z, e2x, e2y, e2z = basis
    dx = chain_f[e, CHAIN_X1] - chain_f[e, CHAIN_X0]
    dy = chain_f[e, CHAIN_Y1] - chain_f[e, CHAIN_Y0]
    alpha = (s1 - s0) - 0.5 * (s1 * s1 - s0 * s0)
    beta = 0.5 * (s1 * s1 - s0 * s0)
    mx, my, mz = dy * e1x - dx * e2x, dy * e1y - dx * e2y, dy * e1z - dx * e2z
    a, b = CHAIN_LEFT, CHAIN_RIGHT
    ax, ay, az = chain_f[e, a], chain_f[e, a + 1], chain_f[e, a + 2]
    bx, by, bz = chain_f[e, b], chain_f[e, b + 1], chain_f[e, b + 2]
    c1x, c1y, c1z = _cross3(ax, ay, az, mx, my, mz)
    c2x, c2y, c2z = _cross3(bx, by, bz, mx, my, mz)
    acc[_ACC_G] += sign * (alpha * c1x + beta * c2x)
    acc[_ACC_G + 1] += sign * (alpha * c1y + beta * c2y)
    acc[_ACC_G + 2] += sign * (alpha * c1z + beta * c2z)
    if need < NEED_GDOT:
        return
    alpha_rate = (r1 - r0) - (s1 * r1 - s0 * r0)
    beta_rate = s1 * r1 - s0 * r0
    adx, ady = _end_velocity(chain_f, e, a, basis, w)
    bdx, bdy = _end_velocity(chain_f, e, b, basis, w)
    ddx, ddy = bdx - adx, bdy - ady
    mwx, mwy, mwz = _cross3(mx, my, mz, w[0], w[1], w[2])
    nx = ddy * e1x - ddx * e2x + mwx  # the rate of m
    ny = ddy * e1y - ddx * e2y + mwy
    nz = ddy * e1z - ddx * e2z + mwz
    d1x, d1y, d1z = _cross3(ax, ay, az, nx, ny, nz)
    d2x, d2y, d2z = _cross3(bx, by, bz, nx, ny, nz)
    acc[_ACC_GDOT] += sign * (alpha_rate * c1x + beta_rate * c2x + alpha * d1x + beta * d2x)
    acc[_ACC_GDOT + 1] += sign * (alpha_rate * c1y + beta_rate * c2y + alpha * d1y + beta * d2y)
    acc[_ACC_GDOT + 2] += sign * (alpha_rate * c1z + beta_rate * c2z + alpha * d1z + beta * d2z)


#: The sums of the sweep (acc): area, 6 times the first moments (x, y), G (3), G' (3).
_ACC_AREA, _ACC_MOMENT_X, _ACC_MOMENT_Y, _ACC_G, _ACC_GDOT, _ACC_SIZE = 0, 1, 2, 3, 6, 9
#: No crossing at a wall (the pair of chain edges that cross there).
_NO_PAIR = (-1, -1)


@njit(cache=True, inline="always")
def _walk(chain_f, weight, active, n_act, h_a, h_b, xa, xb, walls, basis, w, need, acc):
    """Steps 3 and 4 in a crossing-free slab [xa, xb], active sorted by height: the
    covering number is 0 below every edge and grows by each one's weight; an edge with
    w > 0 on exactly one side is a piece of the silhouette's boundary, added to ``acc``
    (Green's theorem; G with NEED_G, G' with NEED_GDOT). ``walls``: the crossing pairs at
    xa and xb (:data:`_NO_PAIR` if none)."""
    cover = 0  # covering number below the current edge
    width = xb - xa
    for q in range(n_act):
        e = active[q]
        inside_below = cover > 0
        cover += weight[e]
        if inside_below == (cover > 0):
            continue
        # sigma = +1 with the silhouette below the piece (its top), -1 above (its bottom)
        sigma = 1.0 if inside_below else -1.0
        ya, yb = h_a[q], h_b[q]
        acc[_ACC_AREA] += sigma * width * (ya + yb) * 0.5  # -integral of y dx
        acc[_ACC_MOMENT_X] += sigma * width * (xa * (2.0 * ya + yb) + xb * (ya + 2.0 * yb))
        acc[_ACC_MOMENT_Y] += sigma * width * (ya * ya + ya * yb + yb * yb)
        if need < NEED_G:
            continue
        inv = chain_f[e, CHAIN_INV_DX]
        s0 = (xa - chain_f[e, CHAIN_X0]) * inv
        s1 = (xb - chain_f[e, CHAIN_X0]) * inv
        r0 = r1 = 0.0
        if need >= NEED_GDOT:
            r0 = _wall_rate(chain_f, e, walls[0], basis, w)
            r1 = _wall_rate(chain_f, e, walls[1], basis, w)
        # the silhouette is on the piece's left (run left to right) when it is above
        _piece_derivatives(chain_f, e, s0, s1, r0, r1, basis, w, need, acc, -sigma)


@njit(cache=True)
def _split_slab(
    chain_f, weight, active, n_act, h_a, h_b, cuts, cut_pair, xa, xb, basis, w, need, acc
):
    """A slab in which active edges cross: cut it where they do and walk each piece.

    The crossing pairs are the pairs whose order at xb differs from that at xa: the swaps
    of an insertion sort by height at xb from the order at xa, O(n_act + crossings). (A
    pair that rounding puts out of order at a wall where it crosses gives a cut outside
    the slab, which is dropped; the pieces are sorted by their middles.)
    """
    _sort_at_left_wall(active, n_act, h_a, h_b)
    n_cuts = 0
    for q in range(1, n_act):
        e, ha, hb = active[q], h_a[q], h_b[q]
        r = q - 1
        while r >= 0 and h_b[r] > hb:
            xc = _crossing_x(chain_f, active[r], e)
            if xa < xc < xb:
                if n_cuts == cuts.shape[0] - 1:
                    grown, grown_pair = (
                        np.empty(2 * cuts.shape[0]),
                        np.empty(4 * cuts.shape[0], np.int64),
                    )
                    grown[:n_cuts] = cuts[:n_cuts]
                    grown_pair[: 2 * n_cuts] = cut_pair[: 2 * n_cuts]
                    cuts, cut_pair = grown, grown_pair
                cuts[n_cuts] = xc
                cut_pair[2 * n_cuts], cut_pair[2 * n_cuts + 1] = active[r], e
                n_cuts += 1
            active[r + 1], h_a[r + 1], h_b[r + 1] = active[r], h_a[r], h_b[r]
            r -= 1
        active[r + 1], h_a[r + 1], h_b[r + 1] = e, ha, hb
    for c in range(1, n_cuts):  # insertion sort: few cuts
        xc, pi, pj = cuts[c], cut_pair[2 * c], cut_pair[2 * c + 1]
        r = c - 1
        while r >= 0 and cuts[r] > xc:
            cuts[r + 1] = cuts[r]
            cut_pair[2 * r + 2], cut_pair[2 * r + 3] = cut_pair[2 * r], cut_pair[2 * r + 1]
            r -= 1
        cuts[r + 1] = xc
        cut_pair[2 * r + 2], cut_pair[2 * r + 3] = pi, pj
    x0, left = xa, _NO_PAIR
    for c in range(n_cuts + 1):
        x1, right = xb, _NO_PAIR
        if c < n_cuts:
            x1, right = cuts[c], (cut_pair[2 * c], cut_pair[2 * c + 1])
        if x1 > x0:
            _heights(chain_f, active, n_act, x0, x1, h_a, h_b)
            _sort_by_middle(active, n_act, h_a, h_b)
            _walk(
                chain_f, weight, active, n_act, h_a, h_b, x0, x1, (left, right), basis, w, need, acc
            )
            x0, left = x1, right


@njit(cache=True)
def _silhouette(chain_f, m, basis, w, need, iwork, fwork):
    """Steps 3 and 4: (area, centroid x and y in the plane, G (3), G' (3)) of {w > 0}
    for the m chain edges (weights in the workspace, :func:`_sweep_int_views`).

    A sweep over the edges' ends in x order. Between two consecutive abscissae, the active
    edges (those spanning the slab) are sorted by height at the slab's middle; if their
    order at either wall differs, two of them may cross inside, and the slab is cut at the
    crossings first (:func:`_split_slab`).
    """
    ints, _ = _sweep_int_views(iwork, m)
    weight, end_code, tmp_code, bucket_start, active, ending, cut_pair = ints
    floats, _ = _sweep_float_views(fwork, m)
    end_x, tmp_x, h_a, h_b, cuts = floats
    _sort_ends(chain_f, m, end_x, end_code, tmp_x, tmp_code, bucket_start)
    acc = np.zeros(_ACC_SIZE)
    for e in range(m):
        ending[e] = 0
    n_act = 0
    i = 0
    xa = 0.0
    while i < 2 * m:
        xb = end_x[i]
        if n_act > 0 and xb > xa:  # the slab [xa, xb]
            _heights(chain_f, active, n_act, xa, xb, h_a, h_b)
            _sort_by_middle(active, n_act, h_a, h_b)
            if _out_of_order(h_a, h_b, n_act):
                _split_slab(
                    chain_f,
                    weight,
                    active,
                    n_act,
                    h_a,
                    h_b,
                    cuts,
                    cut_pair,
                    xa,
                    xb,
                    basis,
                    w,
                    need,
                    acc,
                )
            else:
                _walk(
                    chain_f,
                    weight,
                    active,
                    n_act,
                    h_a,
                    h_b,
                    xa,
                    xb,
                    (_NO_PAIR, _NO_PAIR),
                    basis,
                    w,
                    need,
                    acc,
                )
        # the ends at xb: retire the edges ending there, admit those starting there
        j = i
        while j < 2 * m and end_x[j] == xb:
            if end_code[j] >= m:
                ending[end_code[j] - m] = 1
            j += 1
        kept = 0
        for q in range(n_act):
            if ending[active[q]] == 0:
                active[kept] = active[q]
                kept += 1
        n_act = kept
        for q in range(i, j):
            if end_code[q] < m:
                active[n_act] = end_code[q]
                n_act += 1
        i = j
        xa = xb
    px = py = 0.0  # the centroid in the plane
    if acc[_ACC_AREA] > 0.0:
        # clamped to the chain's bounding box: a silhouette of area near rounding (a sheet
        # seen edge-on) has moments near rounding too, and their ratio means nothing
        ylo, yhi = np.inf, -np.inf
        for e in range(m):
            ylo = min(ylo, chain_f[e, CHAIN_Y0], chain_f[e, CHAIN_Y1])
            yhi = max(yhi, chain_f[e, CHAIN_Y0], chain_f[e, CHAIN_Y1])
        px = min(max(acc[_ACC_MOMENT_X] / (6.0 * acc[_ACC_AREA]), end_x[0]), end_x[2 * m - 1])
        py = min(max(acc[_ACC_MOMENT_Y] / (6.0 * acc[_ACC_AREA]), ylo), yhi)
    return acc[_ACC_AREA], px, py, acc[_ACC_G : _ACC_G + 3], acc[_ACC_GDOT : _ACC_GDOT + 3]


@njit(cache=True, inline="always")
def _centroid_in_body(px, py, basis, centre, ux, uy, uz):
    """The silhouette's centroid (px, py in the plane) in body axes, on the plane through
    the origin normal to u.

    The plane coordinates are those of the centred vertices; the centre's own projection,
    ``c - (c . u) u``, is added back (and is the answer when the area is zero).
    """
    e1x, e1y, e1z, e2x, e2y, e2z = basis
    cu = centre[0] * ux + centre[1] * uy + centre[2] * uz
    return (
        px * e1x + py * e2x + centre[0] - cu * ux,
        px * e1y + py * e2y + centre[1] - cu * uy,
        px * e1z + py * e2z + centre[2] - cu * uz,
    )


@njit(cache=True)
def _direction(mesh, sc, vx, vy, vz, w, need, out):
    """One direction v (any non-zero length) and body rate w (3-tuple) into the result row
    ``out`` (RESULT_* columns; G and G' NaN when not in ``need``); returns the number of
    chain edges (``sc.picked[:n]``), or -1 (a row of NaN) when v is zero or not finite."""
    ux, uy, uz, ok = unit_vector(vx, vy, vz)
    if not ok:
        for k in range(RESULT_SIZE):
            out[k] = np.nan
        return -1
    status, side, picked, weight = sc.status, sc.side, sc.picked, sc.weight
    _facing(mesh.cones, mesh.normals, mesh.patch_face_start, status, side, ux, uy, uz)
    n = _pick_chain(mesh, status, side, picked, weight)
    chain_f = np.empty((n, _CHAIN_SIZE))
    n_int, n_float = _sweep_sizes(n)
    iwork = np.empty(n_int, np.int64)
    fwork = np.empty(n_float)
    chain_k = iwork[:n]  # the weights: the first view of _sweep_int_views
    basis = _plane_basis(ux, uy, uz, 0)
    m = 0
    for turn in range(_MAX_TURNS):  # a basis in which no chain edge is vertical
        basis = _plane_basis(ux, uy, uz, turn)
        m, n_vertical = _project_chain(
            mesh.vertices, mesh.edges, picked, weight, n, basis, chain_f, chain_k
        )
        if n_vertical == 0:
            break
    area, px, py, g, gdot = _silhouette(chain_f, m, basis, w, need, iwork, fwork)
    cx, cy, cz = _centroid_in_body(px, py, basis, mesh.centre, ux, uy, uz)
    out[RESULT_AREA] = area
    out[RESULT_CENTROID], out[RESULT_CENTROID + 1], out[RESULT_CENTROID + 2] = cx, cy, cz
    for c in range(3):
        out[RESULT_G + c] = g[c] if need >= NEED_G else np.nan
        out[RESULT_GDOT + c] = gdot[c] if need >= NEED_GDOT else np.nan
    return n


@njit(cache=True)
def mesh_rows(fbuf, ibuf, scratch, vf, wf, need, out):
    """Rows of the (N, 3) directions vf with body rates wf ((N, 3), or (0, 3): w = 0) into
    out (N, RESULT_SIZE); the first bad row or -1.

    The entry point for other compiled kernels (an environment's step): ``fbuf``, ``ibuf``
    from :func:`pack_mesh` (``MeshGeometry.kernel_arrays``), ``scratch`` of their size
    (a caller running in parallel allocates its own), ``need`` one of NEED_AREA, NEED_G,
    NEED_GDOT.
    """
    mesh = _views(fbuf, ibuf)
    sc, _ = _scratch_views(ibuf, scratch)
    bad = -1
    w = (0.0, 0.0, 0.0)
    for r in range(vf.shape[0]):
        if wf.shape[0] > 0:
            w = (wf[r, 0], wf[r, 1], wf[r, 2])
        if _direction(mesh, sc, vf[r, 0], vf[r, 1], vf[r, 2], w, need, out[r]) < 0 and bad < 0:
            bad = r
    return bad


@njit(cache=True, inline="always")
def _chain_mode(picked, n):
    """The face-visibility mode id of a chain: bit ``e mod`` :data:`MODE_BITS` set for each
    of its edges ``e`` (the contour is what the mode is: it changes exactly when a face
    turns edge-on)."""
    mode = np.int64(0)
    for i in range(n):
        mode |= np.int64(1) << (picked[i] % MODE_BITS)
    return mode


@njit(cache=True)
def mesh_eval_one(v, w, need, fbuf, ibuf, tol, fwork, iwork):
    """:func:`seff_gym.engine.area.eval_one` for a mesh: the same arguments and results,
    so that the environments' compiled step runs on either engine (their mesh tiers).

    Evaluates direction ``v`` (3,) with body rate ``w`` (3,), or ``w`` empty for w = 0,
    into the end of ``fwork`` in the polygon engine's layout (S_eff at
    ``- area.RESULT_SEFF``, G, G', the mode id, and with ``need | area.NEED_CENTROID`` the
    centroid); ``need`` is encoded as there. ``fbuf``, ``ibuf`` are the packed mesh
    (:func:`pack_mesh`), ``iwork`` its scratch (as long as ``MeshArrays.scratch``), ``fwork``
    at least ``area.RESULT_SIZE`` floats; ``tol`` is unused (nothing here has a
    tolerance). False if ``v`` is zero or not finite.
    """
    mesh = _views(fbuf, ibuf)
    sc, _ = _scratch_views(ibuf, iwork)
    w3 = (w[0], w[1], w[2]) if w.shape[0] > 0 else (0.0, 0.0, 0.0)
    level = need & AREA_NEED_LEVEL
    row = np.empty(RESULT_SIZE)
    n = _direction(mesh, sc, v[0], v[1], v[2], w3, level, row)
    if n < 0:
        return False
    end = fwork.shape[0]
    fwork[end - AREA_SEFF] = row[RESULT_AREA]
    for c in range(3):
        fwork[end - AREA_G + c] = row[RESULT_G + c]
        fwork[end - AREA_GDOT + c] = row[RESULT_GDOT + c]
    fwork[end - AREA_MODE] = _chain_mode(sc.picked, n)
    if need & AREA_NEED_CENTROID:
        for c in range(3):
            fwork[end - AREA_CENTROID + c] = row[RESULT_CENTROID + c]
    return True


@njit(cache=True, nogil=True)
def mesh_area_of_each(vf, fbuf, ibuf, fwork, iwork, out):  # pragma: no cover (compiled)
    """S_eff of each direction ``vf[3 i : 3 i + 3]`` into ``out[i]`` (NaN if bad), through
    :func:`mesh_eval_one` with the argument types of an environment's call, so that the
    range search and the step share one compiled engine (as
    :mod:`seff_gym.engine.area_range` does for the polygon engine). Runs without the GIL."""
    no_rate = vf[:0]
    for i in range(out.shape[0]):
        v = vf[3 * i : 3 * i + 3]
        ok = mesh_eval_one(v, no_rate, AREA_NEED_AREA, fbuf, ibuf, 0.0, fwork, iwork)
        out[i] = fwork[fwork.shape[0] - AREA_SEFF] if ok else np.nan


@njit(cache=True)
def _modes_of_each(vf, fbuf, ibuf, fwork, iwork, out):  # pragma: no cover (compiled)
    """The mode id (:func:`mesh_eval_one`) of each direction ``vf[3 i : 3 i + 3]``."""
    no_rate = vf[:0]
    for i in range(out.shape[0]):
        v = vf[3 * i : 3 * i + 3]
        ok = mesh_eval_one(v, no_rate, AREA_NEED_AREA, fbuf, ibuf, 0.0, fwork, iwork)
        out[i] = np.int64(fwork[fwork.shape[0] - AREA_MODE]) if ok else -1


@njit(cache=True, parallel=True)
def _rows_parallel(fbuf, ibuf, vf, wf, need, out):
    """:func:`mesh_rows` in parallel chunks, each with its own scratch."""
    n = vf.shape[0]
    n_chunks = min(n, 64)
    n_scratch = _scratch_size(ibuf)
    bad = np.full(n_chunks, -1, np.int64)
    for ch in prange(n_chunks):
        scratch = np.empty(n_scratch, np.int64)
        lo, hi = (ch * n) // n_chunks, ((ch + 1) * n) // n_chunks
        w_rows = wf[lo:hi] if wf.shape[0] > 0 else wf
        bad[ch] = mesh_rows(fbuf, ibuf, scratch, vf[lo:hi], w_rows, need, out[lo:hi])
        if bad[ch] >= 0:
            bad[ch] += lo
    for ch in range(n_chunks):
        if bad[ch] >= 0:
            return bad[ch]
    return -1


# --------------------------------------------------------------------------- public API
_NO_RATES = np.zeros((0, 3))


def _rates(w: Any, shape: tuple[int, ...]) -> np.ndarray:
    """The body rates as a (N, 3) float array matching the directions' shape."""
    arr = np.ascontiguousarray(w, dtype=np.float64)
    if arr.shape != shape:
        raise ValueError(f"w must have shape {shape} to match v_body, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("w must be finite")
    return arr.reshape(-1, 3)


def mesh_area_rows(geom: MeshGeometry, v_body: Any, w: Any = None, need: int = NEED_G):
    """Raw results, (RESULT_SIZE,) for a direction (3,) or (N, RESULT_SIZE) for (N, 3):
    S_eff at RESULT_AREA, the centroid from RESULT_CENTROID, G from RESULT_G, G' from
    RESULT_GDOT (NaN beyond ``need``: NEED_AREA, NEED_G or NEED_GDOT; the area and the
    centroid alone cost less). ``w``: body rate(s) of the shape of ``v_body`` (G' only).

    Only the direction of ``v_body`` matters; zero, NaN or inf raises ValueError. Calls for
    one direction or small batches use the mesh's own scratch (``kernel_arrays``): do not
    call them for the same mesh from several Python threads at once.
    """
    k = geom.kernel_arrays
    v = np.asarray(v_body, dtype=np.float64)
    if v.ndim != 2 and v.shape != (3,) or v.ndim == 2 and v.shape[1] != 3:
        raise ValueError(f"v_body must have shape (3,) or (N, 3), got {v.shape}")
    wf = _NO_RATES if w is None else _rates(w, v.shape)
    if v.shape == (3,):
        out = np.empty((1, RESULT_SIZE))
        v1 = np.ascontiguousarray(v).reshape(1, 3)
        if mesh_rows(k.fbuf, k.ibuf, k.scratch, v1, wf, need, out) >= 0:
            raise ValueError(f"v_body must be finite and non-zero, got {v}")
        return out[0]
    v = np.ascontiguousarray(v)
    out = np.empty((v.shape[0], RESULT_SIZE))
    if v.shape[0] == 0:
        return out
    if v.shape[0] < _PARALLEL_MIN:  # waking the thread pool costs more than it saves
        bad = mesh_rows(k.fbuf, k.ibuf, k.scratch, v, wf, need, out)
    else:
        bad = _rows_parallel(k.fbuf, k.ibuf, v, wf, need, out)
    if bad >= 0:
        raise ValueError(f"v_body[{bad}] must be finite and non-zero, got {v[bad]}")
    return out


def _columns(out: np.ndarray, start: int, n: int) -> np.ndarray | float:
    if n == 1:
        return float(out[start]) if out.ndim == 1 else out[:, start].copy()
    return out[start : start + n].copy() if out.ndim == 1 else out[:, start : start + n].copy()


def mesh_effective_area(geom: MeshGeometry, v_body: Any) -> float | np.ndarray:
    """S_eff [m^2] of the mesh seen along ``v_body`` (body axes), shape (3,) or (N, 3).

    Exact: the area of the union of the projections of all faces (module docstring).
    """
    return _columns(mesh_area_rows(geom, v_body, need=NEED_AREA), RESULT_AREA, 1)


def mesh_silhouette_centroid(geom: MeshGeometry, v_body: Any) -> np.ndarray:
    """Centroid [m] of the silhouette seen along ``v_body``, in body axes: (3,) or (N, 3).

    On the plane through the body origin normal to ``v_body`` (as
    :func:`seff_gym.engine.area.silhouette_centroid`).
    """
    return _columns(mesh_area_rows(geom, v_body, need=NEED_AREA), RESULT_CENTROID, 3)


def mesh_area_jacobian(geom: MeshGeometry, v_body: Any) -> np.ndarray:
    """G [m^2/rad] with S' = G w for body rate w and inertially fixed v: (3,) or (N, 3).

    Exact within a face-visibility mode; G . v_body = 0 (rotation about the flow leaves
    the area unchanged).
    """
    return _columns(mesh_area_rows(geom, v_body, need=NEED_G), RESULT_G, 3)


def mesh_area_jacobian_rate(geom: MeshGeometry, v_body: Any, w: Any) -> np.ndarray:
    """G' = dG/dt [m^2/rad/s] along v^b' = v^b x w (body rate w), exact within a mode."""
    return _columns(mesh_area_rows(geom, v_body, w, need=NEED_GDOT), RESULT_GDOT, 3)


def mesh_area_derivatives(geom: MeshGeometry, v_body: Any, w: Any):
    """(S, G, G') in one pass, as :func:`seff_gym.engine.area.area_derivatives`."""
    out = mesh_area_rows(geom, v_body, w, need=NEED_GDOT)
    return (
        _columns(out, RESULT_AREA, 1),
        _columns(out, RESULT_G, 3),
        _columns(out, RESULT_GDOT, 3),
    )


def mesh_visibility_mode(geom: MeshGeometry, v_body: Any) -> int | np.ndarray:
    """Face-visibility mode id (:func:`mesh_eval_one`: a bit per contour edge) along
    ``v_body``, (3,) or (N, 3): it changes exactly when a face turns edge-on."""
    k = geom.kernel_arrays
    v = np.asarray(v_body, dtype=np.float64)
    one = v.shape == (3,)
    if not one and (v.ndim != 2 or v.shape[1] != 3):
        raise ValueError(f"v_body must have shape (3,) or (N, 3), got {v.shape}")
    rows = np.ascontiguousarray(v).reshape(-1, 3)
    out = np.empty(rows.shape[0], np.int64)
    _modes_of_each(rows.reshape(-1), k.fbuf, k.ibuf, np.zeros(AREA_RESULT_SIZE), k.scratch, out)
    bad = np.flatnonzero(out < 0)
    if bad.size:
        raise ValueError(f"v_body must be finite and non-zero, got {rows[bad[0]]}")
    return int(out[0]) if one else out
