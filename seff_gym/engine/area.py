r"""Exact effective surface area S_eff of a polyhedral satellite and its derivatives.

S_eff(v^b) is the area of the union of the projections of all polygons onto the plane
normal to v^b (docs/physics.md "S_eff and its derivatives"; the paper's Section 3).  It is
computed exactly, with no rasterising or sampling:

1. Project the vertices onto a plane normal to ``u = v^b/|v^b|`` and form regions,
   counter-clockwise vertex loops: each plate not seen edge-on (|n . u| < ``EDGE_ON``),
   oriented by the sign of n . u, and for each closed convex body (a ``Box``) its
   silhouette, the loop of its edges between a face turned towards u and one that is
   not (a convex body's front faces tile its silhouette, so its inner edges would only
   cancel).
2. Boundary of the union: each region edge is cut where it enters or leaves the
   other regions (a winding count along the edge with a half-open side rule, as in
   KACTL's ``PolygonUnion``); an edge piece that lies inside no other polygon is on
   the boundary.  Collinear overlapping edges running the same way are kept once,
   running opposite ways they cancel (a panel flush with a hull face).  Side tests use a
   distance tolerance of ``REL_TOL`` times the satellite's size.
3. Green's theorem: $S = \frac{1}{2} \sum_{\text{pieces}} \int (x\,dy - y\,dx)$.

Derivatives, with the face-visibility mode (which edge pieces form the boundary)
held fixed, are exact too:

* G (the paper's eq. for S' = G w, body rate w, v^i fixed): moving the boundary with
  the body gives dS = sum over pieces of the integral of the normal velocity, which for
  a piece [s0, s1] of edge A->B is ``cross(A', d) alpha + cross(B', d) beta`` with
  d = B - A, alpha = (s1 - s0) - (s1^2 - s0^2)/2, beta = (s1^2 - s0^2)/2.  The cut points
  slide along the boundary and add nothing at first order.
* G' = dG/dt along the motion v^b' = v^b x w: the derivative of the same sum, including
  the motion of the cut points s0, s1 (quotient rule on the edge-edge intersection).

On a kink (a face going edge-on, edges becoming collinear: the paper's switching
surfaces) S is continuous but G jumps; the engine then returns the derivative of the
mode selected by its tolerances, i.e. a one-sided derivative from one of the adjacent
smooth pieces (which one is not specified).  It never returns NaN.

``G . v^b = 0`` holds to rounding (rotation about v^b leaves the silhouette's area
unchanged: the paper's Proposition 1).

All heavy work happens in numba kernels; the public functions take a
:class:`~seff_gym.engine.geometry.Satellite`.
"""

from __future__ import annotations

from collections import namedtuple
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numba import njit, prange

from seff_gym.engine.polygons import polygon_normal_area

if TYPE_CHECKING:  # the geometry imports this module, never the other way round
    from seff_gym.engine.geometry import Satellite

__all__ = [
    "EDGE_ON",
    "MODE_BITS",
    "NEED_AREA",
    "NEED_CENTROID",
    "NEED_G",
    "NEED_GDOT",
    "NEED_LEVEL",
    "REL_TOL",
    "RESULT_CENTROID",
    "RESULT_G",
    "RESULT_GDOT",
    "RESULT_MODE",
    "RESULT_SEFF",
    "RESULT_SIZE",
    "area_derivatives",
    "area_jacobian",
    "area_jacobian_rate",
    "effective_area",
    "eval_one",
    "eval_one_scan",
    "may_use_grid",
    "packed",
    "silhouette_centroid",
    "unit_vector",
    "visibility_mode",
]

#: Polygons with |n . u| below this are edge-on and dropped (their area is below
#: EDGE_ON times their own area).
EDGE_ON = 1e-9
#: Side-test distance tolerance, relative to the satellite's size.
REL_TOL = 1e-10
#: With more regions than this in a view, the regions that may cut an edge are looked up
#: in a uniform grid of their bounding boxes (near-linear in the number of polygons)
#: instead of testing every region's box (quadratic); the results are the same.
GRID_MIN_REGIONS = 32
#: Grid cells per region at most, and cells one region may cover before it is tested
#: against every edge instead (a "big" region).
_GRID_CELLS_PER_REGION, _GRID_ITEMS_PER_REGION = 4, 16

#: What a kernel call computes (``need``): a level (each includes the ones below) ...
NEED_AREA, NEED_G, NEED_GDOT = 0, 1, 2
#: ... plus, or-ed in, the flag for the silhouette's centroid (``NEED_AREA | NEED_CENTROID``)
NEED_CENTROID = 4
#: The level bits of a ``need`` (without its centroid flag): ``need & NEED_LEVEL``
NEED_LEVEL = 3
#: Direction norms outside this range are computed after scaling by the largest component
#: (their squares would under- or overflow); inside it, directly.
_NORM_MIN, _NORM_MAX = 1e-150, 1e150
#: mode ids travel in a float64 slot: 52 bits stay exact
MODE_BITS = 52

#: The result of one direction: the last RESULT_SIZE floats of ``fwork`` (and one row of
#: the batched output). The RESULT_* offsets count from the END: S_eff is
#: ``fwork[fwork.shape[0] - RESULT_SEFF]``, G is the 3 floats from ``- RESULT_G``, G' the 3
#: from ``- RESULT_GDOT``, the visibility mode id is at ``- RESULT_MODE``.
RESULT_SIZE = 11
#: the silhouette's centroid (3) in body axes, on the plane through the body origin normal
#: to v: computed only with NEED_CENTROID (otherwise left as it was)
RESULT_CENTROID = 11
RESULT_SEFF = 8
RESULT_G = 7
RESULT_GDOT = 4
RESULT_MODE = 1


# --------------------------------------------------------------------------- packing
# The kernels see a satellite as two flat arrays (few arguments keep numba's call
# overhead low), cut into named views by :func:`_views`:
#   fgeo = [unique vertices (U, 3) centred on the bounding box, normals (P, 3)]
#   igeo = [header (_HEADER_SIZE), polygon vertex ids, polygon offsets (P+1), body id per
#           polygon (P), convex-body edges (E, _BODY_EDGE_SIZE), body offsets]


def _pack(sat: Satellite, grid_min: int) -> tuple[np.ndarray, np.ndarray, float, int, int]:
    allv = np.concatenate(sat.polygons)
    lo, hi = allv.min(axis=0), allv.max(axis=0)
    tol = REL_TOL * float(np.linalg.norm(hi - lo))
    centre = 0.5 * (lo + hi)
    ids: dict[tuple[int, ...], int] = {}
    uverts: list[np.ndarray] = []
    pverts: list[int] = []
    grid = max(tol, 1e-300)
    for poly in sat.polygons:
        for p in poly:
            key = tuple(np.round((p - centre) / grid).astype(np.int64))
            if key not in ids:
                ids[key] = len(uverts)
                uverts.append(p - centre)
            pverts.append(ids[key])
    sizes = [len(p) for p in sat.polygons]
    pstart = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    normals = np.array([polygon_normal_area(p)[0] for p in sat.polygons])
    body = sat.body
    bodies = np.unique(body[body >= 0])
    body_index = np.full(len(body), -1, np.int64)
    gedges: list[tuple[int, int, int, int]] = []
    gstart = [0]
    for k, b in enumerate(bodies):
        owner: dict[tuple[int, int], int] = {}
        for f in np.flatnonzero(body == b):
            body_index[f] = k
            vs = pverts[pstart[f] : pstart[f + 1]]
            for m, a in enumerate(vs):
                owner[(a, vs[(m + 1) % len(vs)])] = int(f)
        for (a, c), f in owner.items():
            if a < c:
                gedges.append((a, c, f, owner[(c, a)]))
        gstart.append(len(gedges))
    n_plate_edges = int(sum(n for n, b in zip(sizes, body, strict=True) if b < 0))
    emax = n_plate_edges + len(gedges)
    rmax = int(np.sum(body < 0)) + len(bodies)
    header = [0] * _HEADER_SIZE
    header[_H_VERTICES], header[_H_POLYGONS], header[_H_BODIES] = (
        len(uverts),
        len(sizes),
        len(bodies),
    )
    header[_H_BODY_EDGES], header[_H_POLYGON_VERTICES] = len(gedges), len(pverts)
    header[_H_MAX_SLOTS], header[_H_MAX_REGIONS] = emax, rmax
    header[_H_GRID_MIN] = grid_min
    igeo = np.concatenate(
        [header, pverts, pstart, body_index, np.array(gedges, np.int64).reshape(-1), gstart]
    ).astype(np.int64)
    fgeo = np.concatenate([np.array(uverts).reshape(-1), normals.reshape(-1), centre])
    n_fwork, n_iwork = _scratch_sizes(igeo)
    return fgeo, igeo, tol, int(n_fwork), int(n_iwork)


class KernelBuffers(NamedTuple):
    """A satellite's packed geometry and scratch (cached as ``Satellite.kernel_buffers``)."""

    #: (fgeo, igeo, tol, fwork, iwork): what :func:`packed` returns
    packed: tuple[np.ndarray, np.ndarray, float, np.ndarray, np.ndarray]
    #: (f_all, i_all, n_fgeo, n_igeo, tol): geometry and scratch in one float and one int
    #: buffer, so that the single-direction entry point takes few arguments (numba's
    #: dispatch costs about 0.1 us per array)
    single: tuple[np.ndarray, np.ndarray, int, int, float]


def pack_buffers(sat: Satellite, grid_min: int = GRID_MIN_REGIONS) -> KernelBuffers:
    """Pack ``sat`` for the kernels (use the cached ``sat.kernel_buffers``)."""
    fgeo, igeo, tol, n_f, n_i = _pack(sat, grid_min)
    f_all = np.concatenate([fgeo, np.zeros(n_f)])
    i_all = np.concatenate([igeo, np.zeros(n_i, np.int64)])
    nfg, nig = fgeo.shape[0], igeo.shape[0]
    return KernelBuffers(
        (f_all[:nfg], i_all[:nig], tol, f_all[nfg:], i_all[nig:]), (f_all, i_all, nfg, nig, tol)
    )


def packed(sat: Satellite) -> tuple[np.ndarray, np.ndarray, float, np.ndarray, np.ndarray]:
    """(fgeo, igeo, tol, fwork, iwork) for the kernels, cached on the satellite.

    fwork and iwork are this satellite's scratch for calls from Python; compiled callers
    running in parallel allocate their own of the same sizes.
    """
    return sat.kernel_buffers.packed


# --------------------------------------------------------------------------- layouts
# Named record layouts of the flat arrays (offsets inside one record, and its size).
# igeo header
_H_VERTICES, _H_POLYGONS, _H_BODIES, _H_BODY_EDGES, _H_POLYGON_VERTICES = 0, 1, 2, 3, 4
_H_MAX_SLOTS, _H_MAX_REGIONS, _H_GRID_MIN, _HEADER_SIZE = 5, 6, 7, 8
# a convex body's edge in geometry.body_edges: vertex a, vertex b, face left of a->b, face right
_EDGE_A, _EDGE_B, _EDGE_LEFT, _EDGE_RIGHT, _BODY_EDGE_SIZE = 0, 1, 2, 3, 4
# a projected vertex in scratch.proj: plane coordinates x, y and their rates
_X, _Y, _XDOT, _YDOT, _PROJ_SIZE = 0, 1, 2, 3, 4
# a region's bounding box in scratch.region_box
_XMIN, _XMAX, _YMIN, _YMAX, _BOX_SIZE = 0, 1, 2, 3, 4
# an event in scratch.events (its parameter t along the edge is in scratch.event_t):
# the change of the covering count, the kind, and the vertices c, d that made it
_EV_STEP, _EV_KIND, _EV_C, _EV_D, _EVENT_SIZE = 0, 1, 2, 3, 4

#: Event kinds: what cuts an edge A->B at parameter t.
EVENT_END = 0  # an end of the edge itself (t = 0 or t = 1)
EVENT_CROSSING = 1  # edge C->D of another region crosses it: the covering count changes
EVENT_OVERLAP = 2  # an end of a collinear, same-direction edge C->D of a lower region

Geometry = namedtuple(
    "Geometry",
    "vertices normals centre polygon_vertices polygon_start polygon_body body_edges body_start "
    "grid_min",
)
Geometry.__doc__ = """Views of the packed geometry (flat arrays, see :func:`_pack`).

vertices (3 U), normals (3 P): vertex coordinates centred on the bounding box, unit normals;
polygon_vertices, polygon_start (P + 1): vertex ids of each polygon; polygon_body (P): the
convex body of each polygon, -1 for a plate; body_edges, body_start (bodies + 1): each body's
edges (:data:`_BODY_EDGE_SIZE` ints each).
"""

Scratch = namedtuple(
    "Scratch",
    "proj slot_xy region_box event_t result "
    "slot_vertex region_start region_poly events order front next_vertex "
    "cell_start cell_items big candidates stamp",
)
Scratch.__doc__ = """Views of the scratch buffers of one evaluation.

Floats: proj (per vertex), slot_xy (x, y per region slot), region_box (per region), event_t
(per event), result (:data:`RESULT_SIZE`, last). Ints: slot_vertex (vertex id per region
slot), region_start (slot offsets of the regions), region_poly (polygon of a plate region,
-1 for a body's silhouette), events, order (sorted events), front (+1/-1/0 per polygon: its
normal towards u, away, edge-on), next_vertex (silhouette chaining), and the region grid:
cell_start, cell_items (regions of each cell, ascending), big (regions covering too many
cells), candidates (regions that may cut the current edge), stamp (last edge that listed
each region).
"""


@njit(cache=True, inline="always")
def _take(buf, start, n):
    """The view buf[start : start + n] and the offset after it."""
    return buf[start : start + n], start + n


@njit(cache=True, inline="always")
def _views(fgeo, igeo, fwork, iwork):
    """Named views of the packed geometry and of the scratch, and the scratch sizes used."""
    nu, npl, nb = igeo[_H_VERTICES], igeo[_H_POLYGONS], igeo[_H_BODIES]
    n_slots, n_regions = igeo[_H_MAX_SLOTS], igeo[_H_MAX_REGIONS]
    at = _HEADER_SIZE
    polygon_vertices, at = _take(igeo, at, igeo[_H_POLYGON_VERTICES])
    polygon_start, at = _take(igeo, at, npl + 1)
    polygon_body, at = _take(igeo, at, npl)
    body_edges, at = _take(igeo, at, _BODY_EDGE_SIZE * igeo[_H_BODY_EDGES])
    body_start, at = _take(igeo, at, nb + 1)
    vertices, at = _take(fgeo, 0, 3 * nu)
    normals, at = _take(fgeo, at, 3 * npl)
    centre, at = _take(fgeo, at, 3)
    geo = Geometry(
        vertices,
        normals,
        centre,
        polygon_vertices,
        polygon_start,
        polygon_body,
        body_edges,
        body_start,
        igeo[_H_GRID_MIN],
    )
    n_events = 2 * n_slots + 2  # both ends, a crossing per other edge, 2 per collinear edge
    f = 0
    proj, f = _take(fwork, f, _PROJ_SIZE * nu)
    slot_xy, f = _take(fwork, f, 2 * n_slots)
    region_box, f = _take(fwork, f, _BOX_SIZE * n_regions)
    event_t, f = _take(fwork, f, n_events)
    result, f = _take(fwork, f, RESULT_SIZE)  # last: at the end of fwork
    i = 0
    slot_vertex, i = _take(iwork, i, n_slots)
    region_start, i = _take(iwork, i, n_regions + 1)
    region_poly, i = _take(iwork, i, n_regions)
    events, i = _take(iwork, i, _EVENT_SIZE * n_events)
    order, i = _take(iwork, i, n_events)
    front, i = _take(iwork, i, npl)
    next_vertex, i = _take(iwork, i, nu)
    cell_start, i = _take(iwork, i, _GRID_CELLS_PER_REGION * n_regions + 2)
    cell_items, i = _take(iwork, i, _GRID_ITEMS_PER_REGION * n_regions)
    big, i = _take(iwork, i, n_regions)
    candidates, i = _take(iwork, i, n_regions)
    stamp, i = _take(iwork, i, n_regions)
    scratch = Scratch(
        proj,
        slot_xy,
        region_box,
        event_t,
        result,
        slot_vertex,
        region_start,
        region_poly,
        events,
        order,
        front,
        next_vertex,
        cell_start,
        cell_items,
        big,
        candidates,
        stamp,
    )
    return geo, scratch, f, i


@njit(cache=True)
def _scratch_sizes(igeo):
    """(floats, ints) of scratch that the kernels need for this packed geometry."""
    _, _, n_float, n_int = _views(np.empty(0), igeo, np.empty(0), np.empty(0, np.int64))
    return n_float, n_int


# --------------------------------------------------------------------------- kernels
@njit(cache=True, inline="always")
def _sgn_tol(x: float, tol: float) -> int:
    """Sign of x with a dead band of +-tol."""
    if x > tol:
        return 1
    if x < -tol:
        return -1
    return 0


@njit(cache=True, inline="always")
def _cross3(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True, inline="always")
def _plane_basis(ux, uy, uz):
    """(e1, e2), with (e1, e2, u) orthonormal and right-handed, as 6 floats."""
    ax, ay, az = abs(ux), abs(uy), abs(uz)
    if ax <= ay and ax <= az:
        e1x, e1y, e1z = 0.0, uz, -uy
    elif ay <= az:
        e1x, e1y, e1z = -uz, 0.0, ux
    else:
        e1x, e1y, e1z = uy, -ux, 0.0
    n1 = np.sqrt(e1x * e1x + e1y * e1y + e1z * e1z)
    e1x, e1y, e1z = e1x / n1, e1y / n1, e1z / n1
    e2x, e2y, e2z = _cross3(ux, uy, uz, e1x, e1y, e1z)
    return e1x, e1y, e1z, e2x, e2y, e2z


@njit(cache=True, inline="always")
def _project_vertices(uv, proj, next_vertex, basis, w, with_rates):
    """Plane coordinates of every vertex (and, with_rates, of its velocity w x p)."""
    e1x, e1y, e1z, e2x, e2y, e2z = basis
    wx, wy, wz = w
    for g in range(uv.shape[0] // 3):
        px, py, pz = uv[3 * g], uv[3 * g + 1], uv[3 * g + 2]
        o = _PROJ_SIZE * g
        proj[o + _X] = e1x * px + e1y * py + e1z * pz
        proj[o + _Y] = e2x * px + e2y * py + e2z * pz
        if with_rates:
            cx, cy, cz = _cross3(wx, wy, wz, px, py, pz)
            proj[o + _XDOT] = e1x * cx + e1y * cy + e1z * cz
            proj[o + _YDOT] = e2x * cx + e2y * cy + e2z * cz
        next_vertex[g] = -1


@njit(cache=True, inline="always")
def _classify_faces(normals, polygon_body, front, ux, uy, uz):
    """front[p] = +1/-1/0 (normal towards u, away, edge-on); mode bits of front body faces."""
    mode = 0
    for p in range(front.shape[0]):
        d = normals[3 * p] * ux + normals[3 * p + 1] * uy + normals[3 * p + 2] * uz
        front[p] = 1 if d > EDGE_ON else (-1 if d < -EDGE_ON else 0)
        if polygon_body[p] >= 0 and front[p] == 1:
            mode |= np.int64(1) << (p % MODE_BITS)
    return mode


@njit(cache=True, inline="always")
def _add_slot(g, n, slot_vertex, slot_xy, proj):
    """Append vertex g as region slot n; returns n + 1."""
    slot_vertex[n] = g
    slot_xy[2 * n] = proj[_PROJ_SIZE * g + _X]
    slot_xy[2 * n + 1] = proj[_PROJ_SIZE * g + _Y]
    return n + 1


@njit(cache=True, inline="always")
def _add_plate_regions(pv, ps, body, front, slot_vertex, slot_xy, proj, region_start, region_poly):
    """Each plate not seen edge-on, counter-clockwise about u; returns (regions, slots).

    ``pv``, ``ps``, ``body``: the polygons' vertex ids, offsets and bodies (:class:`Geometry`).
    """
    n_reg = 0
    n_slot = 0
    region_start[0] = 0
    for p in range(front.shape[0]):
        if body[p] >= 0 or front[p] == 0:
            continue
        k0, k1 = ps[p], ps[p + 1]
        for m in range(k1 - k0):
            g = pv[k0 + m] if front[p] > 0 else pv[k1 - 1 - m]
            n_slot = _add_slot(g, n_slot, slot_vertex, slot_xy, proj)
        region_poly[n_reg] = p
        n_reg += 1
        region_start[n_reg] = n_slot
    return n_reg, n_slot


@njit(cache=True, inline="always")
def _add_body_silhouettes(
    ge, gs, front, nxt, slot_vertex, slot_xy, proj, region_start, region_poly, n_reg, n_slot
):
    """Each convex body's silhouette: its edges between a face turned towards u and one that
    is not, chained (``nxt``) into counter-clockwise loops. Returns (regions, slots).

    ``ge``, ``gs``: the bodies' edges and offsets (:class:`Geometry`).
    """
    for k in range(gs.shape[0] - 1):
        for m in range(gs[k], gs[k + 1]):
            e = _BODY_EDGE_SIZE * m
            a, b = ge[e + _EDGE_A], ge[e + _EDGE_B]
            left, right = front[ge[e + _EDGE_LEFT]] == 1, front[ge[e + _EDGE_RIGHT]] == 1
            if left and not right:
                nxt[a] = b
            elif right and not left:
                nxt[b] = a
        for m in range(gs[k], gs[k + 1]):
            e = _BODY_EDGE_SIZE * m
            for start in (ge[e + _EDGE_A], ge[e + _EDGE_B]):
                g = start
                while nxt[g] >= 0:  # follow the loop, consuming it
                    n_slot = _add_slot(g, n_slot, slot_vertex, slot_xy, proj)
                    g_next = nxt[g]
                    nxt[g] = -1
                    g = g_next
                if n_slot > region_start[n_reg]:
                    region_poly[n_reg] = -1
                    n_reg += 1
                    region_start[n_reg] = n_slot
    return n_reg, n_slot


@njit(cache=True, inline="always")
def _region_boxes(slot_xy, region_start, box, n_reg):
    """Bounding box of each region's slots."""
    for r in range(n_reg):
        xmin, xmax, ymin, ymax = np.inf, -np.inf, np.inf, -np.inf
        for m in range(region_start[r], region_start[r + 1]):
            xmin, xmax = min(xmin, slot_xy[2 * m]), max(xmax, slot_xy[2 * m])
            ymin, ymax = min(ymin, slot_xy[2 * m + 1]), max(ymax, slot_xy[2 * m + 1])
        o = _BOX_SIZE * r
        box[o + _XMIN], box[o + _XMAX], box[o + _YMIN], box[o + _YMAX] = xmin, xmax, ymin, ymax


@njit(cache=True, inline="always")
def _cell(x, x0, width, n):
    """Index of the grid cell holding coordinate x (clamped to 0..n-1)."""
    k = int((x - x0) / width) if width > 0.0 else 0
    return min(max(k, 0), n - 1)


@njit(cache=True, inline="always", error_model="numpy")
def _build_grid(box, n_reg, cell_start, cell_items, big, stamp):
    """Bin the regions' boxes in a uniform grid; returns (x0, y0, cell w, cell h, nx, ny, n_big).

    About one cell per region, shaped by the mean box size; a region covering more than
    _GRID_ITEMS_PER_REGION cells goes to the ``big`` list instead. Each cell lists its
    regions in ascending order (a counting sort over the regions in order).
    """
    x0, x1, y0, y1 = np.inf, -np.inf, np.inf, -np.inf
    mean_w = mean_h = 0.0
    for r in range(n_reg):
        o = _BOX_SIZE * r
        x0, x1 = min(x0, box[o + _XMIN]), max(x1, box[o + _XMAX])
        y0, y1 = min(y0, box[o + _YMIN]), max(y1, box[o + _YMAX])
        mean_w += (box[o + _XMAX] - box[o + _XMIN]) / n_reg
        mean_h += (box[o + _YMAX] - box[o + _YMIN]) / n_reg
        stamp[r] = -1
    nx = max(1, min(n_reg, int((x1 - x0) / mean_w))) if mean_w > 0.0 else 1
    ny = max(1, min(n_reg, int((y1 - y0) / mean_h))) if mean_h > 0.0 else 1
    max_cells = _GRID_CELLS_PER_REGION * n_reg
    while nx * ny > max_cells:
        nx, ny = max(1, nx // 2), max(1, ny // 2)
    cw, ch = (x1 - x0) / nx, (y1 - y0) / ny
    n_cells = nx * ny
    for c in range(n_cells + 2):
        cell_start[c] = 0
    n_big = 0
    for pass_ in range(2):  # 0: count the regions of each cell, 1: list them
        for r in range(n_reg):
            o = _BOX_SIZE * r
            ix0, ix1 = _cell(box[o + _XMIN], x0, cw, nx), _cell(box[o + _XMAX], x0, cw, nx)
            iy0, iy1 = _cell(box[o + _YMIN], y0, ch, ny), _cell(box[o + _YMAX], y0, ch, ny)
            if (ix1 - ix0 + 1) * (iy1 - iy0 + 1) > _GRID_ITEMS_PER_REGION:
                if pass_ == 0:
                    big[n_big] = r
                    n_big += 1
                continue
            for iy in range(iy0, iy1 + 1):
                for ix in range(ix0, ix1 + 1):
                    c = iy * nx + ix
                    if pass_ == 0:
                        cell_start[c + 2] += 1
                    else:
                        cell_items[cell_start[c + 1]] = r
                        cell_start[c + 1] += 1
        if pass_ == 0:  # cell_start[c + 1] = start of cell c (the fill cursor)
            for c in range(2, n_cells + 2):
                cell_start[c] += cell_start[c - 1]
    # now cell_start[c] = start of cell c, cell_start[c + 1] = its end
    return x0, y0, cw, ch, nx, ny, n_big


@njit(cache=True, inline="always", error_model="numpy")
def _grid_candidates(grid, near, edge_id, cell_start, cell_items, big, stamp, candidates):
    """Regions whose box may overlap ``near`` = (x0, x1, y0, y1), ascending, into candidates.

    Returns their number. ``stamp`` marks the regions already listed for ``edge_id``.
    """
    x0, y0, cw, ch, nx, ny, n_big = grid
    ex0, ex1, ey0, ey1 = near
    n = 0
    for k in range(n_big):
        candidates[n] = big[k]
        stamp[big[k]] = edge_id
        n += 1
    for iy in range(_cell(ey0, y0, ch, ny), _cell(ey1, y0, ch, ny) + 1):
        for ix in range(_cell(ex0, x0, cw, nx), _cell(ex1, x0, cw, nx) + 1):
            c = iy * nx + ix
            for m in range(cell_start[c], cell_start[c + 1]):
                r = cell_items[m]
                if stamp[r] != edge_id:
                    stamp[r] = edge_id
                    candidates[n] = r
                    n += 1
    # shell sort (Ciura's gaps): the same order as a scan of all regions
    for gap in (701, 301, 132, 57, 23, 10, 4, 1):
        for m in range(gap, n):
            r = candidates[m]
            q = m
            while q >= gap and candidates[q - gap] > r:
                candidates[q] = candidates[q - gap]
                q -= gap
            candidates[q] = r
    return n


@njit(cache=True, inline="always")
def _set_event(event_t, events, n, t, step, kind, c, d):
    """Write event n; returns n + 1."""
    event_t[n] = t
    o = _EVENT_SIZE * n
    events[o + _EV_STEP], events[o + _EV_KIND] = step, kind
    events[o + _EV_C], events[o + _EV_D] = c, d
    return n + 1


@njit(cache=True, inline="always")
def _cut_by_region(slot_xy, slot_vertex, event_t, events, t_lo, t_hi, lower, n_e, edge, tolc):
    """Append the events where a region (slots t_lo..t_hi-1) cuts the edge A->B.

    ``edge`` = (Ax, Ay, Bx, By, dx, dy, dd, c_ab): d = B - A, and the line A->B is
    dx y - dy x = c_ab. Each edge C->D of the region whose ends lie on opposite sides of the
    line (side test with a dead band of ``tolc``; an end on the line counts with the
    negative side) changes the covering count by +-1 where it crosses; a collinear edge
    running the same way covers A->B between its ends if the region is ``lower``-numbered
    (so that the edge is kept once).
    """
    Ax, Ay, Bx, By, dx, dy, dd, c_ab = edge
    Dx, Dy = slot_xy[2 * t_lo], slot_xy[2 * t_lo + 1]
    side_d = _sgn_tol(dx * Dy - dy * Dx - c_ab, tolc)  # side of a vertex: +1 left of A->B
    for c_slot in range(t_lo, t_hi):
        d_slot = c_slot + 1 if c_slot + 1 < t_hi else t_lo
        Cx, Cy, side_c = Dx, Dy, side_d
        Dx, Dy = slot_xy[2 * d_slot], slot_xy[2 * d_slot + 1]
        side_d = _sgn_tol(dx * Dy - dy * Dx - c_ab, tolc)
        if side_c == side_d and side_c != 0:
            continue
        if side_c != side_d:
            if min(side_c, side_d) < 0:  # C->D crosses the line: the count changes
                fx, fy = Dx - Cx, Dy - Cy
                cross_a = fx * (Ay - Cy) - fy * (Ax - Cx)
                cross_b = fx * (By - Cy) - fy * (Bx - Cx)
                step = 1 if side_c > side_d else -1
                n_e = _set_event(
                    event_t,
                    events,
                    n_e,
                    cross_a / (cross_a - cross_b),
                    step,
                    EVENT_CROSSING,
                    slot_vertex[c_slot],
                    slot_vertex[d_slot],
                )
        elif lower and dx * (Dx - Cx) + dy * (Dy - Cy) > 0.0:
            # collinear, same direction: keep the lower-numbered region's edge
            t_c = (dx * (Cx - Ax) + dy * (Cy - Ay)) / dd
            n_e = _set_event(event_t, events, n_e, t_c, 1, EVENT_OVERLAP, slot_vertex[c_slot], -1)
            t_d = (dx * (Dx - Ax) + dy * (Dy - Ay)) / dd
            n_e = _set_event(event_t, events, n_e, t_d, -1, EVENT_OVERLAP, slot_vertex[d_slot], -1)
    return n_e


@njit(cache=True, inline="always")
def _sort_events(event_t, events, order, n_e):
    """order[:n_e] = the events sorted by (t, step): insertion sort (short lists).

    The first two events (the edge's ends, t = 0 and t = 1) are in order already.
    """
    for m in range(n_e):
        order[m] = m
    for m in range(2, n_e):
        o = order[m]
        q = m - 1
        while q >= 0 and (
            event_t[order[q]] > event_t[o]
            or (
                event_t[order[q]] == event_t[o]
                and events[_EVENT_SIZE * order[q]] > events[_EVENT_SIZE * o]
            )
        ):
            order[q + 1] = order[q]
            q -= 1
        order[q + 1] = o


@njit(cache=True, inline="always", error_model="numpy")
def _cut_rate(event_t, events, proj, o, a, b):
    """Rate of change of the parameter t of event ``o`` on the edge a->b (vertex ids)."""
    t = event_t[o]
    kind = events[_EVENT_SIZE * o + _EV_KIND]
    if kind == EVENT_END or t < 0.0 or t > 1.0:
        return 0.0  # edge end point, or clamped
    pa, pb = _PROJ_SIZE * a, _PROJ_SIZE * b
    Ax, Ay, Adx, Ady = proj[pa + _X], proj[pa + _Y], proj[pa + _XDOT], proj[pa + _YDOT]
    Bx, By, Bdx, Bdy = proj[pb + _X], proj[pb + _Y], proj[pb + _XDOT], proj[pb + _YDOT]
    dx, dy = Bx - Ax, By - Ay
    ddx, ddy = Bdx - Adx, Bdy - Ady
    pc = _PROJ_SIZE * events[_EVENT_SIZE * o + _EV_C]
    Cx, Cy, Cdx, Cdy = proj[pc + _X], proj[pc + _Y], proj[pc + _XDOT], proj[pc + _YDOT]
    if kind == EVENT_CROSSING:  # with edge C->D: t = cross(C-A, D-C) / cross(B-A, D-C)
        pd = _PROJ_SIZE * events[_EVENT_SIZE * o + _EV_D]
        fx, fy = proj[pd + _X] - Cx, proj[pd + _Y] - Cy
        fdx, fdy = proj[pd + _XDOT] - Cdx, proj[pd + _YDOT] - Cdy
        den = dx * fy - dy * fx
        if den == 0.0:
            return 0.0
        num_d = ((Cdx - Adx) * fy - (Cdy - Ady) * fx) + ((Cx - Ax) * fdy - (Cy - Ay) * fdx)
        den_d = (ddx * fy - ddy * fx) + (dx * fdy - dy * fdx)
        return (num_d - t * den_d) / den
    # EVENT_OVERLAP: end point C projected on A->B, t = (C-A).d / d.d
    dd = dx * dx + dy * dy
    num_d = (Cdx - Adx) * dx + (Cdy - Ady) * dy + (Cx - Ax) * ddx + (Cy - Ay) * ddy
    return (num_d - 2.0 * t * (dx * ddx + dy * ddy)) / dd


@njit(cache=True, inline="always", error_model="numpy")
def _piece_moments(uv, proj, event_t, events, a, b, dx, dy, s0, s1, o0, o1, basis, w, need):
    """Contributions of the boundary piece [s0, s1] of edge a->b (events o0, o1) to G and G'.

    Moving the boundary with the body, dS is the integral of the normal velocity along the
    piece: ``cross(A', d) alpha + cross(B', d) beta`` (see the module docstring), with the
    covector (dy, -dx) lifted to 3-D as m = dy e1 - dx e2. Returns (G (3), G' (3)).
    """
    e1x, e1y, e1z, e2x, e2y, e2z = basis
    wx, wy, wz = w
    alpha = (s1 - s0) - 0.5 * (s1 * s1 - s0 * s0)
    beta = 0.5 * (s1 * s1 - s0 * s0)
    mx = dy * e1x - dx * e2x
    my = dy * e1y - dx * e2y
    mz = dy * e1z - dx * e2z
    Pax, Pay, Paz = uv[3 * a], uv[3 * a + 1], uv[3 * a + 2]
    Pbx, Pby, Pbz = uv[3 * b], uv[3 * b + 1], uv[3 * b + 2]
    c1x, c1y, c1z = _cross3(Pax, Pay, Paz, mx, my, mz)
    c2x, c2y, c2z = _cross3(Pbx, Pby, Pbz, mx, my, mz)
    gx = alpha * c1x + beta * c2x
    gy = alpha * c1y + beta * c2y
    gz = alpha * c1z + beta * c2z
    hx = hy = hz = 0.0
    if need >= NEED_GDOT:
        rate0 = _cut_rate(event_t, events, proj, o0, a, b)
        rate1 = _cut_rate(event_t, events, proj, o1, a, b)
        alpha_d = (rate1 - rate0) - (s1 * rate1 - s0 * rate0)
        beta_d = s1 * rate1 - s0 * rate0
        pa, pb = _PROJ_SIZE * a, _PROJ_SIZE * b
        ddx = proj[pb + _XDOT] - proj[pa + _XDOT]
        ddy = proj[pb + _YDOT] - proj[pa + _YDOT]
        # rate of the lifted covector, plus m x w from the second-order motion of the vertices
        mwx, mwy, mwz = _cross3(mx, my, mz, wx, wy, wz)
        ma0 = ddy * e1x - ddx * e2x + mwx
        ma1 = ddy * e1y - ddx * e2y + mwy
        ma2 = ddy * e1z - ddx * e2z + mwz
        d1x, d1y, d1z = _cross3(Pax, Pay, Paz, ma0, ma1, ma2)
        d2x, d2y, d2z = _cross3(Pbx, Pby, Pbz, ma0, ma1, ma2)
        hx = alpha_d * c1x + beta_d * c2x + alpha * d1x + beta * d2x
        hy = alpha_d * c1y + beta_d * c2y + alpha * d1y + beta * d2y
        hz = alpha_d * c1z + beta_d * c2z + alpha * d1z + beta * d2z
    return gx, gy, gz, hx, hy, hz


@njit(cache=True, inline="always", error_model="numpy")
def _direction(ux, uy, uz, w, need, with_centroid, tol, grid_min, grid_path, geo, sc):
    """(S, G (3), G' (3), mode, centroid (3)) for the unit direction u and body rate w.

    ``need``: NEED_AREA, NEED_G or NEED_GDOT; the centroid is computed if ``with_centroid``
    (else zeros).
    """
    uv = geo.vertices
    proj, rxy, rv, box = sc.proj, sc.slot_xy, sc.slot_vertex, sc.region_box
    region_start, region_poly = sc.region_start, sc.region_poly
    event_t, ev, order = sc.event_t, sc.events, sc.order
    # 1. project the vertices (and, for G', their velocities)
    basis = _plane_basis(ux, uy, uz)
    _project_vertices(uv, proj, sc.next_vertex, basis, w, need >= NEED_GDOT)
    # 2. regions: counter-clockwise loops of the plates and of the bodies' silhouettes
    mode = _classify_faces(geo.normals, geo.polygon_body, sc.front, ux, uy, uz)
    n_reg, n_slot = _add_plate_regions(
        geo.polygon_vertices,
        geo.polygon_start,
        geo.polygon_body,
        sc.front,
        rv,
        rxy,
        proj,
        region_start,
        region_poly,
    )
    n_reg, n_slot = _add_body_silhouettes(
        geo.body_edges,
        geo.body_start,
        sc.front,
        sc.next_vertex,
        rv,
        rxy,
        proj,
        region_start,
        region_poly,
        n_reg,
        n_slot,
    )
    _region_boxes(rxy, region_start, box, n_reg)
    candidates = sc.candidates
    use_grid = grid_path and n_reg > grid_min
    grid = (0.0, 0.0, 0.0, 0.0, 1, 1, 0)
    if use_grid:
        grid = _build_grid(box, n_reg, sc.cell_start, sc.cell_items, sc.big, sc.stamp)
    edge_id = 0
    area = 0.0
    gx = gy = gz = 0.0
    hx = hy = hz = 0.0
    moment_x = moment_y = 0.0  # 6 times the first moments of the silhouette, in the plane
    # 3. boundary pieces of the union, edge by edge
    for i in range(n_reg):
        contributes = False
        s_lo, s_hi = region_start[i], region_start[i + 1]
        for a_slot in range(s_lo, s_hi):
            b_slot = a_slot + 1 if a_slot + 1 < s_hi else s_lo
            a, b = rv[a_slot], rv[b_slot]
            Ax, Ay = rxy[2 * a_slot], rxy[2 * a_slot + 1]
            Bx, By = rxy[2 * b_slot], rxy[2 * b_slot + 1]
            dx, dy = Bx - Ax, By - Ay
            dd = dx * dx + dy * dy
            if dd <= tol * tol:
                continue
            length = np.sqrt(dd)
            c_ab = dx * Ay - dy * Ax  # the line A->B: dx y - dy x = c_ab
            edge = (Ax, Ay, Bx, By, dx, dy, dd, c_ab)
            tolc = tol * length
            ex0, ex1 = min(Ax, Bx) - tol, max(Ax, Bx) + tol
            ey0, ey1 = min(Ay, By) - tol, max(Ay, By) + tol
            n_e = _set_event(event_t, ev, 0, 0.0, 0, EVENT_END, a, b)
            n_e = _set_event(event_t, ev, n_e, 1.0, 0, EVENT_END, a, b)
            near = (ex0, ex1, ey0, ey1)
            n_cand = n_reg  # every region, or those listed in the grid cells the edge meets
            if use_grid:
                edge_id += 1
                n_cand = _grid_candidates(
                    grid, near, edge_id, sc.cell_start, sc.cell_items, sc.big, sc.stamp, candidates
                )
            for q in range(n_cand):
                j = q
                if use_grid:
                    j = candidates[q]
                o = _BOX_SIZE * j
                if j == i or (
                    box[o + _XMIN] > ex1
                    or box[o + _XMAX] < ex0
                    or box[o + _YMIN] > ey1
                    or box[o + _YMAX] < ey0
                ):
                    continue
                n_e = _cut_by_region(
                    rxy,
                    rv,
                    event_t,
                    ev,
                    region_start[j],
                    region_start[j + 1],
                    j < i,
                    n_e,
                    edge,
                    tolc,
                )
            _sort_events(event_t, ev, order, n_e)
            # 4. Green's theorem on the pieces that no other region covers
            covered = ev[_EVENT_SIZE * order[0] + _EV_STEP]
            for m in range(1, n_e):
                o0, o1 = order[m - 1], order[m]
                s0 = min(max(event_t[o0], 0.0), 1.0)
                s1 = min(max(event_t[o1], 0.0), 1.0)
                if covered == 0 and s1 > s0:
                    area += 0.5 * (Ax * By - Ay * Bx) * (s1 - s0)
                    if with_centroid:  # first moments: x0 + x1 = 2 A + (s0 + s1) d
                        twice = (Ax * By - Ay * Bx) * (s1 - s0)
                        moment_x += (2.0 * Ax + (s0 + s1) * dx) * twice
                        moment_y += (2.0 * Ay + (s0 + s1) * dy) * twice
                    if (s1 - s0) * length > tol:
                        contributes = True
                    if need >= NEED_G:
                        pg = _piece_moments(
                            uv, proj, event_t, ev, a, b, dx, dy, s0, s1, o0, o1, basis, w, need
                        )
                        gx += pg[0]
                        gy += pg[1]
                        gz += pg[2]
                        if need >= NEED_GDOT:
                            hx += pg[3]
                            hy += pg[4]
                            hz += pg[5]
                covered += ev[_EVENT_SIZE * o1 + _EV_STEP]
        if contributes and region_poly[i] >= 0:
            mode |= np.int64(1) << (region_poly[i] % MODE_BITS)
    cx = cy = cz = 0.0
    if with_centroid:
        cx, cy, cz = _centroid_in_body(moment_x, moment_y, area, basis, geo.centre, ux, uy, uz)
    return area, gx, gy, gz, hx, hy, hz, mode, cx, cy, cz


@njit(cache=True, inline="always", error_model="numpy")
def _centroid_in_body(moment_x, moment_y, area, basis, centre, ux, uy, uz):
    """The silhouette's centroid in body axes, on the plane through the origin normal to u.

    (moment_x, moment_y) / 6 are the first moments of the silhouette in the plane
    coordinates of the packed (centred) vertices (Green's theorem: the integral of x dA is
    the boundary integral of x^2 / 2 dy, i.e. the sum over boundary pieces P0 -> P1 of
    (x0 + x1) cross(P0, P1) / 6). The packed origin is the bounding-box centre c, whose
    projection c - (c . u) u is added back. With no area (every polygon edge-on) the
    centroid is that projection.
    """
    e1x, e1y, e1z, e2x, e2y, e2z = basis
    px = py = 0.0
    if area > 0.0:
        px, py = moment_x / (6.0 * area), moment_y / (6.0 * area)
    cu = centre[0] * ux + centre[1] * uy + centre[2] * uz
    return (
        px * e1x + py * e2x + centre[0] - cu * ux,
        px * e1y + py * e2y + centre[1] - cu * uy,
        px * e1z + py * e2z + centre[2] - cu * uz,
    )


@njit(cache=True, inline="always")
def unit_vector(vx, vy, vz):
    """``(ux, uy, uz, ok)``: v / |v| for any non-zero length, scaling by the largest
    component first where |v|^2 would under- or overflow; ``ok`` False (and zeros) for a
    zero or non-finite v."""
    vn = np.sqrt(vx * vx + vy * vy + vz * vz)
    if not (vn > _NORM_MIN and vn < _NORM_MAX):
        big = max(abs(vx), abs(vy), abs(vz))
        if np.isfinite(vx) and np.isfinite(vy) and np.isfinite(vz) and big > 0.0:
            vx, vy, vz = vx / big, vy / big, vz / big
            vn = np.sqrt(vx * vx + vy * vy + vz * vz)
    if not (vn > 0.0 and vn < np.inf):
        return 0.0, 0.0, 0.0, False
    return vx / vn, vy / vn, vz / vn, True


@njit(cache=True, inline="always", error_model="numpy")
def _store(outf, row, res, with_centroid):
    """Row ``row`` of ``outf`` (:data:`RESULT_SIZE` floats laid out as the end of fwork)
    from one :func:`_direction` result; the centroid only ``with_centroid``."""
    area, gx, gy, gz, hx, hy, hz, mode, cx, cy, cz = res
    o = RESULT_SIZE * (row + 1)
    if with_centroid:
        c = o - RESULT_CENTROID
        outf[c], outf[c + 1], outf[c + 2] = cx, cy, cz
    outf[o - RESULT_SEFF] = area
    outf[o - RESULT_G], outf[o - RESULT_G + 1], outf[o - RESULT_G + 2] = gx, gy, gz
    outf[o - RESULT_GDOT], outf[o - RESULT_GDOT + 1], outf[o - RESULT_GDOT + 2] = hx, hy, hz
    outf[o - RESULT_MODE] = mode


@njit(cache=True, inline="always", error_model="numpy")
def _row_loop(vf, wf, lo, hi, need, tol, geo, sc, outf, grid_path):
    """Directions lo..hi-1 of vf (flat, 3 per row) into rows of RESULT_SIZE floats of outf.

    Row r, ``outf[RESULT_SIZE r : RESULT_SIZE (r + 1)]``, is laid out as the end of fwork
    (:data:`RESULT_SEFF`, ...), for direction ``vf[3 r : 3 r + 3]`` (any non-zero length) and
    body rate ``wf[3 r : 3 r + 3]`` (``wf`` empty: w = 0); ``need`` is the highest of
    NEED_AREA, NEED_G, NEED_GDOT wanted, or-ed with NEED_CENTROID for the centroid. A zero
    or non-finite direction gives NaN in its row. ``grid_path``: views of more than
    ``grid_min`` regions look the regions up in the grid, else every region is scanned (the
    same floats). Returns the first bad row, or -1.
    """
    level, with_centroid = need & NEED_LEVEL, (need & NEED_CENTROID) != 0
    first_bad = -1
    w = (0.0, 0.0, 0.0)
    for row in range(lo, hi):
        ux, uy, uz, ok = unit_vector(vf[3 * row], vf[3 * row + 1], vf[3 * row + 2])
        if not ok:
            for k in range(RESULT_SIZE * row, RESULT_SIZE * (row + 1)):
                outf[k] = np.nan
            first_bad = row if first_bad < 0 else first_bad
            continue
        if wf.shape[0] > 0:
            w = (wf[3 * row], wf[3 * row + 1], wf[3 * row + 2])
        res = _direction(ux, uy, uz, w, level, with_centroid, tol, geo.grid_min, grid_path, geo, sc)
        _store(outf, row, res, with_centroid)
    return first_bad


@njit(cache=True, error_model="numpy")
def _rows_with_grid(vf, wf, lo, hi, need, tol, geo, sc, outf):
    """:func:`_row_loop` with the region grid: a compiled copy of its own, which only a
    satellite that may show more than ``grid_min`` regions calls."""
    return _row_loop(vf, wf, lo, hi, need, tol, geo, sc, outf, True)


@njit(cache=True, inline="always", error_model="numpy")
def _rows(vf, wf, lo, hi, need, tol, geo, sc, outf):
    """:func:`_row_loop` for any satellite: with the grid if it may show more regions than
    ``grid_min`` (:func:`_rows_with_grid`), else the scan of every region."""
    if sc.region_poly.shape[0] > geo.grid_min:  # more regions than grid_min possible
        return _rows_with_grid(vf, wf, lo, hi, need, tol, geo, sc, outf)
    return _row_loop(vf, wf, lo, hi, need, tol, geo, sc, outf, False)


@njit(cache=True, error_model="numpy")
def eval_one(v, w, need, fgeo, igeo, tol, fwork, iwork):
    """Evaluate direction v (3,) with body rate w (3,) into the end of fwork; False if v is bad.

    The entry point for other compiled kernels (one call per environment step): S_eff is
    ``fwork[fwork.shape[0] - RESULT_SEFF]``, G starts at ``- RESULT_G``, G' at
    ``- RESULT_GDOT``, the mode is at ``- RESULT_MODE``. With ``need | NEED_CENTROID`` the
    silhouette's centroid (body axes) is also written, from ``- RESULT_CENTROID``.
    """
    geo, sc, _, _ = _views(fgeo, igeo, fwork, iwork)
    return _rows(v, w, 0, 1, need, tol, geo, sc, sc.result) < 0


@njit(cache=True, error_model="numpy")
def eval_one_scan(v, w, need, fgeo, igeo, tol, fwork, iwork):
    """:func:`eval_one` without the region grid: bit for bit the same
    results for a satellite that :func:`may_use_grid` is false for (the paper's CubeSat and
    every satellite of up to ``GRID_MIN_REGIONS`` plates and bodies), from a compiled copy
    half the size: numba compiles every function a kernel names, whether the branch that
    calls it is taken or not, and this entry names no grid path. The environments of such
    a satellite step with it."""
    geo, sc, _, _ = _views(fgeo, igeo, fwork, iwork)
    return _row_loop(v, w, 0, 1, need, tol, geo, sc, sc.result, False) < 0


def may_use_grid(igeo: np.ndarray) -> bool:
    """Whether the packed satellite ``igeo`` can show more regions (plates and bodies'
    silhouettes) than its ``grid_min`` in one view, so that :func:`eval_one` may look the
    regions up in the grid; if not, :func:`eval_one_scan` gives the same results."""
    return bool(igeo[_H_MAX_REGIONS] > igeo[_H_GRID_MIN])


@njit(cache=True, error_model="numpy")
def _area_single(v, f_all, i_all, nfg, nig, tol):
    """S_eff [m^2] for one direction v (3,), or NaN if v is zero or not finite.

    ``f_all``, ``i_all``: the satellite's [geometry | scratch] buffers (:func:`pack_buffers`).
    """
    fwork = f_all[nfg:]
    # the environments' compiled copy of the engine (eval_one for NEED_AREA), not one more
    if not eval_one(v, v[:0], NEED_AREA, f_all[:nfg], i_all[:nig], tol, fwork, i_all[nig:]):
        return np.nan
    return fwork[fwork.shape[0] - RESULT_SEFF]


@njit(cache=True, error_model="numpy")
def area_rows_chunk(vf, wf, lo, hi, need, fgeo, igeo, tol, fwork, iwork, outf):
    """Rows lo..hi-1 of the flat directions vf into outf; first bad row or -1."""
    geo, sc, _, _ = _views(fgeo, igeo, fwork, iwork)
    return _rows(vf, wf, lo, hi, need, tol, geo, sc, outf)


@njit(cache=True, parallel=True)
def _batch(vf, wf, need, fgeo, igeo, tol, n_fwork, n_iwork, outf):
    """All rows of the flat directions vf, in parallel chunks; first bad row or -1."""
    n = vf.shape[0] // 3
    n_chunks = min(n, 64)
    bad = np.full(n_chunks, -1, np.int64)
    for ch in prange(n_chunks):
        fwork = np.zeros(n_fwork)
        iwork = np.zeros(n_iwork, np.int64)
        lo, hi = (ch * n) // n_chunks, ((ch + 1) * n) // n_chunks
        bad[ch] = area_rows_chunk(vf, wf, lo, hi, need, fgeo, igeo, tol, fwork, iwork, outf)
    for ch in range(n_chunks):
        if bad[ch] >= 0:
            return bad[ch]
    return -1


# --------------------------------------------------------------------------- public API
_ZERO3 = np.zeros(3)
_F64 = np.dtype(np.float64)
#: Batches smaller than this run on the calling thread.
_PARALLEL_MIN = 1024


def _check_rate(w, shape) -> np.ndarray:
    w = np.ascontiguousarray(w, dtype=np.float64)
    if w.shape != shape:
        raise ValueError(f"w must have shape {shape} to match v_body, got {w.shape}")
    if not np.all(np.isfinite(w)):
        raise ValueError("w must be finite")
    return w


#: Columns of a result row (the RESULT_* offsets count from its end).
_SEFF = RESULT_SIZE - RESULT_SEFF
_G = slice(RESULT_SIZE - RESULT_G, RESULT_SIZE - RESULT_G + 3)
_GDOT = slice(RESULT_SIZE - RESULT_GDOT, RESULT_SIZE - RESULT_GDOT + 3)
_MODE = RESULT_SIZE - RESULT_MODE
_CENTROID = slice(RESULT_SIZE - RESULT_CENTROID, RESULT_SIZE - RESULT_CENTROID + 3)


def _evaluate(sat: Satellite, v_body, w, need: int) -> np.ndarray:
    """(RESULT_SIZE,) or (N, RESULT_SIZE) raw kernel output: S, G, G', mode."""
    v = np.asarray(v_body, dtype=np.float64)
    fgeo, igeo, tol, fwork, iwork = packed(sat)
    if v.shape == (3,):
        w1 = _ZERO3 if w is None else _check_rate(w, (3,))
        if not eval_one(v, w1, need, fgeo, igeo, tol, fwork, iwork):
            raise ValueError(f"v_body must be finite and non-zero, got {v}")
        return fwork[fwork.shape[0] - RESULT_SIZE :]
    if v.ndim != 2 or v.shape[1] != 3:
        raise ValueError(f"v_body must have shape (3,) or (N, 3), got {v.shape}")
    wf = np.zeros(0) if w is None else _check_rate(w, v.shape).reshape(-1)
    vf = np.ascontiguousarray(v).reshape(-1)
    out = np.empty((v.shape[0], RESULT_SIZE))
    if v.shape[0] == 0:
        return out
    outf = out.reshape(-1)
    if v.shape[0] < _PARALLEL_MIN:  # waking the thread pool costs more than it saves
        bad = area_rows_chunk(vf, wf, 0, v.shape[0], need, fgeo, igeo, tol, fwork, iwork, outf)
    else:
        bad = _batch(vf, wf, need, fgeo, igeo, tol, fwork.shape[0], iwork.shape[0], outf)
    if bad >= 0:
        raise ValueError(f"v_body[{bad}] must be finite and non-zero, got {v[bad]}")
    return out


def effective_area(sat: Satellite, v_body) -> float | np.ndarray:
    """S_eff [m^2] for velocity direction(s) in body axes, shape (3,) or (N, 3).

    Only the direction of ``v_body`` matters; zero, NaN or inf raises ValueError.
    """
    if type(v_body) is np.ndarray and v_body.dtype == _F64 and v_body.shape == (3,):
        # the common single-direction call, with no conversion to do
        area = _area_single(v_body, *sat.kernel_buffers.single)
        if area == area:  # not NaN
            return area
    out = _evaluate(sat, v_body, None, NEED_AREA)
    return float(out[_SEFF]) if out.ndim == 1 else out[:, _SEFF].copy()


def area_jacobian(sat: Satellite, v_body) -> np.ndarray:
    """G [m^2/rad], with S' = G w for body rate w and inertially fixed v (docs/physics.md).

    Returns (3,) or (N, 3). G is orthogonal to v_body (paper's Proposition 1) and
    independent of |v_body|.
    """
    out = _evaluate(sat, v_body, None, NEED_G)
    return out[_G].copy() if out.ndim == 1 else out[:, _G].copy()


def area_jacobian_rate(sat: Satellite, v_body, w) -> np.ndarray:
    """G' = dG/dt [m^2/rad/s] along v^b' = v^b x w (body rate w), exact within a mode."""
    out = _evaluate(sat, v_body, w, NEED_GDOT)
    return out[_GDOT].copy() if out.ndim == 1 else out[:, _GDOT].copy()


def area_derivatives(sat: Satellite, v_body, w):
    """(S, G, G') in one pass: what the backstepping controllers need each step."""
    out = _evaluate(sat, v_body, w, NEED_GDOT)
    if out.ndim == 1:
        return float(out[_SEFF]), out[_G].copy(), out[_GDOT].copy()
    return out[:, _SEFF].copy(), out[:, _G].copy(), out[:, _GDOT].copy()


def silhouette_centroid(sat: Satellite, v_body) -> np.ndarray:
    """Centroid [m] of the silhouette seen along ``v_body``, in body axes: (3,) or (N, 3).

    The exact centroid of the union of the projected polygons (first moments of the same
    boundary as S_eff, by Green's theorem), on the plane through the body origin normal to
    ``v_body``; the centre of pressure of a projected-area drag model.
    """
    out = _evaluate(sat, v_body, None, NEED_AREA | NEED_CENTROID)
    return out[_CENTROID].copy() if out.ndim == 1 else out[:, _CENTROID].copy()


def visibility_mode(sat: Satellite, v_body) -> int | np.ndarray:
    """Face-visibility mode: bit p set when polygon p has a piece of the silhouette boundary.

    It changes exactly when a face goes edge-on, or starts or stops showing in the
    silhouette: the switching surfaces of the paper's switched system (Section 3.3).
    Polygons beyond 52 share bits (p mod 52).
    """
    out = _evaluate(sat, v_body, None, NEED_AREA)
    return int(out[_MODE]) if out.ndim == 1 else out[:, _MODE].astype(np.int64)
