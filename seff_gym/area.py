"""Exact effective surface area S_eff of a polyhedral satellite and its derivatives.

S_eff(v^b) is the area of the union of the projections of all polygons onto the plane
normal to v^b (SPEC "S_eff and its derivatives"; the paper's Section 3).  It is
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
3. Green's theorem: S = 1/2 sum over boundary pieces of (x dy - y dx).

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
:class:`~seff_gym.geometry.Satellite`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numba import njit, prange

from .polygons import polygon_normal_area

if TYPE_CHECKING:  # the geometry imports this module, never the other way round
    from .geometry import Satellite

__all__ = [
    "EDGE_ON",
    "REL_TOL",
    "area_derivatives",
    "area_jacobian",
    "area_jacobian_rate",
    "effective_area",
    "packed",
    "visibility_mode",
]

#: Polygons with |n . u| below this are edge-on and dropped (their area is below
#: EDGE_ON times their own area).
EDGE_ON = 1e-9
#: Side-test distance tolerance, relative to the satellite's size.
REL_TOL = 1e-10

# output slots of the core kernel
_NEED_AREA, _NEED_G, _NEED_GDOT = 0, 1, 2
#: mode ids travel in a float64 slot: 52 bits stay exact
_MODE_BITS = 52


# --------------------------------------------------------------------------- packing
# The kernels see a satellite as two flat arrays (few arguments keep numba's call
# overhead low):
#   fgeo = [unique vertices (U, 3) centred on the bounding box, normals (P, 3)]
#   igeo = [header (7), polygon vertex ids, polygon offsets (P+1), body id per polygon (P),
#           convex-body edges (E, 4) as (a, b, face left of a->b, face right), body offsets]
_HDR = 7


def _pack(sat: Satellite) -> tuple[np.ndarray, np.ndarray, float, int, int]:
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
    header = [len(uverts), len(sizes), len(bodies), len(gedges), len(pverts), emax, rmax]
    igeo = np.concatenate(
        [header, pverts, pstart, body_index, np.array(gedges, np.int64).reshape(-1), gstart]
    ).astype(np.int64)
    fgeo = np.concatenate([np.array(uverts).reshape(-1), normals.reshape(-1)])
    lay = _layout(len(uverts), len(sizes), emax, rmax)
    n_fwork, n_iwork = lay[4], lay[-1]
    return fgeo, igeo, tol, n_fwork, n_iwork


class KernelBuffers(NamedTuple):
    """A satellite's packed geometry and scratch (cached as ``Satellite.kernel_buffers``)."""

    #: (fgeo, igeo, tol, fwork, iwork): what :func:`packed` returns
    packed: tuple[np.ndarray, np.ndarray, float, np.ndarray, np.ndarray]
    #: (f_all, i_all, n_fgeo, n_igeo, tol): geometry and scratch in one float and one int
    #: buffer, so that the single-direction entry point takes few arguments (numba's
    #: dispatch costs about 0.1 us per array)
    single: tuple[np.ndarray, np.ndarray, int, int, float]


def pack_buffers(sat: Satellite) -> KernelBuffers:
    """Pack ``sat`` for the kernels (use the cached ``sat.kernel_buffers``)."""
    fgeo, igeo, tol, n_f, n_i = _pack(sat)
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


# --------------------------------------------------------------------------- kernels
@njit(cache=True, inline="always")
def _layout(nu, npl, emax, rmax):
    """Offsets of the scratch arrays in fwork (float) and iwork (int), and their sizes.

    fwork: proj (4 per vertex: x, y and their rates), rxy (2 per region slot), box (4 per
           region), ev_t (event parameters), out (8, last).
    iwork: rv (vertex id per region slot), rstart (region offsets), rpoly (polygon id per
           region, -1 for a body's silhouette), ev (4 per event: sign, kind, c, d), order,
           front (per polygon), nxt (per vertex), side (per region slot).
    """
    n_ev = 2 * emax + 2
    f_proj = 0
    f_rxy = f_proj + 4 * nu
    f_box = f_rxy + 2 * emax
    f_evt = f_box + 4 * rmax
    n_f = f_evt + n_ev + 8
    i_rv = 0
    i_rstart = i_rv + emax
    i_rpoly = i_rstart + rmax + 1
    i_ev = i_rpoly + rmax
    i_order = i_ev + 4 * n_ev
    i_front = i_order + n_ev
    i_nxt = i_front + npl
    i_side = i_nxt + nu
    n_i = i_side + emax
    return f_proj, f_rxy, f_box, f_evt, n_f, i_rv, i_rstart, i_rpoly, i_ev, i_order, \
        i_front, i_nxt, i_side, n_i


@njit(cache=True, inline="always")
def _views(fgeo, igeo, fwork, iwork):
    """Named views of the packed geometry and of the scratch buffers."""
    nu, npl, nb, neg, npv, emax, rmax = (
        igeo[0], igeo[1], igeo[2], igeo[3], igeo[4], igeo[5], igeo[6]
    )
    (f_proj, f_rxy, f_box, f_evt, n_f, i_rv, i_rstart, i_rpoly, i_ev, i_order, i_front, i_nxt,
     i_side, n_i) = _layout(nu, npl, emax, rmax)
    o_ps = _HDR + npv
    o_bd = o_ps + npl + 1
    o_ge = o_bd + npl
    o_gs = o_ge + 4 * neg
    geo = (
        fgeo[: 3 * nu],  # uv: vertices (flat x, y, z)
        fgeo[3 * nu : 3 * nu + 3 * npl],  # nrm: unit normals (flat)
        igeo[_HDR:o_ps],  # pv: vertex ids of the polygons
        igeo[o_ps:o_bd],  # ps: polygon offsets into pv
        igeo[o_bd:o_ge],  # bd: body of each polygon (-1: plate)
        igeo[o_ge:o_gs],  # ge: body edges (a, b, face left, face right), flat
        igeo[o_gs : o_gs + nb + 1],  # gs: body offsets into ge
    )
    scratch = (
        fwork[f_proj:f_rxy], fwork[f_rxy:f_box], fwork[f_box:f_evt], fwork[f_evt : n_f - 8],
        fwork[n_f - 8 : n_f],
        iwork[i_rv:i_rstart], iwork[i_rstart:i_rpoly], iwork[i_rpoly:i_ev],
        iwork[i_ev:i_order], iwork[i_order:i_front], iwork[i_front:i_nxt],
        iwork[i_nxt:i_side], iwork[i_side:n_i],
    )
    return geo, scratch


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
def _add_slot(g, n, rv, rxy, proj):
    rv[n] = g
    rxy[2 * n] = proj[4 * g]
    rxy[2 * n + 1] = proj[4 * g + 1]
    return n + 1


@njit(cache=True, inline="always", error_model="numpy")
def _core(vf, wf, lo, hi, need, tol, geo, scratch, outf):
    """S, G, G' and the mode id for the directions lo..hi-1 of vf (flat, 3 per row).

    Row r of the output, ``outf[8 r : 8 r + 8]``, receives [S, Gx, Gy, Gz, G'x, G'y, G'z,
    mode] for direction ``vf[3 r : 3 r + 3]`` (any non-zero length) and body rate
    ``wf[3 r : 3 r + 3]`` (``wf`` empty: w = 0); ``need`` is the highest of _NEED_AREA,
    _NEED_G, _NEED_GDOT wanted. A zero or non-finite direction gives NaN in its row.
    Returns the first bad row, or -1. (The loop over rows lives here so that the views in
    ``geo`` and ``scratch`` are unpacked once, not once per direction.)
    """
    uv, nrm, pv, ps, bd, ge, gs = geo
    proj, rxy, box, ev_t, _, rv, rstart, rpoly, ev, order, front, nxt, side = scratch
    nu, npl, nb = uv.shape[0] // 3, bd.shape[0], gs.shape[0] - 1
    has_w = wf.shape[0] > 0
    wx = wy = wz = 0.0
    first_bad = -1
    for row in range(lo, hi):
        vx, vy, vz = vf[3 * row], vf[3 * row + 1], vf[3 * row + 2]
        vn = np.sqrt(vx * vx + vy * vy + vz * vz)
        if not (vn > 0.0 and vn < np.inf):
            for k in range(8):
                outf[8 * row + k] = np.nan
            if first_bad < 0:
                first_bad = row
            continue
        ux, uy, uz = vx / vn, vy / vn, vz / vn
        if has_w:
            wx, wy, wz = wf[3 * row], wf[3 * row + 1], wf[3 * row + 2]

        # orthonormal basis (e1, e2, u), right-handed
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

        # 1. project the vertices (and, for G', their velocities proj(w x p))
        for g in range(nu):
            vx, vy, vz = uv[3 * g], uv[3 * g + 1], uv[3 * g + 2]
            proj[4 * g] = e1x * vx + e1y * vy + e1z * vz
            proj[4 * g + 1] = e2x * vx + e2y * vy + e2z * vz
            if need >= _NEED_GDOT:
                cx, cy, cz = _cross3(wx, wy, wz, vx, vy, vz)
                proj[4 * g + 2] = e1x * cx + e1y * cy + e1z * cz
                proj[4 * g + 3] = e2x * cx + e2y * cy + e2z * cz
            nxt[g] = -1

        # 2. regions: counter-clockwise vertex loops -- each plate that is not edge-on, and
        #    the silhouette of each convex body (its edges between a face turned towards u
        #    and one that is not, chained into a loop)
        mode = 0
        for p in range(npl):
            d = nrm[3 * p] * ux + nrm[3 * p + 1] * uy + nrm[3 * p + 2] * uz
            front[p] = 1 if d > EDGE_ON else (-1 if d < -EDGE_ON else 0)
            if bd[p] >= 0 and front[p] == 1:
                mode |= np.int64(1) << (p % _MODE_BITS)
        nr = 0
        ns = 0
        rstart[0] = 0
        for p in range(npl):
            if bd[p] >= 0 or front[p] == 0:
                continue
            k0, k1 = ps[p], ps[p + 1]
            for m in range(k1 - k0):
                ns = _add_slot(pv[k0 + m] if front[p] > 0 else pv[k1 - 1 - m], ns, rv, rxy, proj)
            rpoly[nr] = p
            nr += 1
            rstart[nr] = ns
        for k in range(nb):
            for m in range(gs[k], gs[k + 1]):
                a, b = ge[4 * m], ge[4 * m + 1]
                fl, fr = front[ge[4 * m + 2]] == 1, front[ge[4 * m + 3]] == 1
                if fl and not fr:
                    nxt[a] = b
                elif fr and not fl:
                    nxt[b] = a
            for m in range(gs[k], gs[k + 1]):
                for start in (ge[4 * m], ge[4 * m + 1]):
                    g = start
                    while nxt[g] >= 0:  # follow the loop, consuming it
                        ns = _add_slot(g, ns, rv, rxy, proj)
                        g_next = nxt[g]
                        nxt[g] = -1
                        g = g_next
                    if ns > rstart[nr]:
                        rpoly[nr] = -1
                        nr += 1
                        rstart[nr] = ns
        for r in range(nr):
            xmin, xmax, ymin, ymax = np.inf, -np.inf, np.inf, -np.inf
            for m in range(rstart[r], rstart[r + 1]):
                xmin, xmax = min(xmin, rxy[2 * m]), max(xmax, rxy[2 * m])
                ymin, ymax = min(ymin, rxy[2 * m + 1]), max(ymax, rxy[2 * m + 1])
            box[4 * r], box[4 * r + 1], box[4 * r + 2], box[4 * r + 3] = xmin, xmax, ymin, ymax

        area = 0.0
        gx = gy = gz = 0.0
        hx = hy = hz = 0.0
        # 3. boundary pieces of the union, edge by edge
        for i in range(nr):
            contributes = False
            s_lo, s_hi = rstart[i], rstart[i + 1]
            for sa in range(s_lo, s_hi):
                sb = sa + 1 if sa + 1 < s_hi else s_lo
                a, b = rv[sa], rv[sb]
                Ax, Ay, Bx, By = rxy[2 * sa], rxy[2 * sa + 1], rxy[2 * sb], rxy[2 * sb + 1]
                dx, dy = Bx - Ax, By - Ay
                dd = dx * dx + dy * dy
                if dd <= tol * tol:
                    continue
                L = np.sqrt(dd)
                tolc = tol * L
                c_ab = dx * Ay - dy * Ax  # the line A->B: dx y - dy x = c_ab
                ex0, ex1 = min(Ax, Bx) - tol, max(Ax, Bx) + tol
                ey0, ey1 = min(Ay, By) - tol, max(Ay, By) + tol
                ev_t[0], ev[0], ev[1] = 0.0, 0, 0
                ev_t[1], ev[4], ev[5] = 1.0, 0, 0
                n_e = 2
                for j in range(nr):
                    if j == i or (
                        box[4 * j] > ex1 or box[4 * j + 1] < ex0
                        or box[4 * j + 2] > ey1 or box[4 * j + 3] < ey0
                    ):
                        continue
                    t_lo, t_hi = rstart[j], rstart[j + 1]
                    # side of region j's vertices relative to the line A->B (+1 left)
                    for m in range(t_lo, t_hi):
                        cr = dx * rxy[2 * m + 1] - dy * rxy[2 * m] - c_ab
                        side[m] = _sgn_tol(cr, tolc)
                    for sc_ in range(t_lo, t_hi):
                        sd_ = sc_ + 1 if sc_ + 1 < t_hi else t_lo
                        sc, sd = side[sc_], side[sd_]
                        if sc == sd and sc != 0:
                            continue
                        Cx, Cy = rxy[2 * sc_], rxy[2 * sc_ + 1]
                        Dx, Dy = rxy[2 * sd_], rxy[2 * sd_ + 1]
                        if sc != sd:
                            if min(sc, sd) < 0:  # C->D crosses the line: winding changes
                                fx, fy = Dx - Cx, Dy - Cy
                                na = fx * (Ay - Cy) - fy * (Ax - Cx)
                                nb_ = fx * (By - Cy) - fy * (Bx - Cx)
                                ev_t[n_e] = na / (na - nb_)
                                ev[4 * n_e] = 1 if sc > sd else -1
                                ev[4 * n_e + 1] = 1
                                ev[4 * n_e + 2], ev[4 * n_e + 3] = rv[sc_], rv[sd_]
                                n_e += 1
                        elif j < i and dx * (Dx - Cx) + dy * (Dy - Cy) > 0.0:
                            # collinear, same direction: keep the lower-numbered region's edge
                            ev_t[n_e] = (dx * (Cx - Ax) + dy * (Cy - Ay)) / dd
                            ev[4 * n_e], ev[4 * n_e + 1], ev[4 * n_e + 2] = 1, 2, rv[sc_]
                            n_e += 1
                            ev_t[n_e] = (dx * (Dx - Ax) + dy * (Dy - Ay)) / dd
                            ev[4 * n_e], ev[4 * n_e + 1], ev[4 * n_e + 2] = -1, 2, rv[sd_]
                            n_e += 1
                # sort the events by (t, sign): insertion sort, the lists are short
                for m in range(n_e):
                    order[m] = m
                for m in range(2, n_e):  # the first two (t = 0 and t = 1) are in order
                    o = order[m]
                    q = m - 1
                    while q >= 0 and (
                        ev_t[order[q]] > ev_t[o]
                        or (ev_t[order[q]] == ev_t[o] and ev[4 * order[q]] > ev[4 * o])
                    ):
                        order[q + 1] = order[q]
                        q -= 1
                    order[q + 1] = o
                cnt = ev[4 * order[0]]
                for m in range(1, n_e):
                    o0, o1 = order[m - 1], order[m]
                    s0 = min(max(ev_t[o0], 0.0), 1.0)
                    s1 = min(max(ev_t[o1], 0.0), 1.0)
                    if cnt == 0 and s1 > s0:
                        # 4. Green's theorem on the piece [s0, s1] of edge A->B
                        area += 0.5 * (Ax * By - Ay * Bx) * (s1 - s0)
                        if (s1 - s0) * L > tol:
                            contributes = True
                        if need >= _NEED_G:
                            alpha = (s1 - s0) - 0.5 * (s1 * s1 - s0 * s0)
                            beta = 0.5 * (s1 * s1 - s0 * s0)
                            # covector (dy, -dx) lifted to 3-D: m = dy e1 - dx e2
                            mx = dy * e1x - dx * e2x
                            my = dy * e1y - dx * e2y
                            mz = dy * e1z - dx * e2z
                            Pax, Pay, Paz = uv[3 * a], uv[3 * a + 1], uv[3 * a + 2]
                            Pbx, Pby, Pbz = uv[3 * b], uv[3 * b + 1], uv[3 * b + 2]
                            c1x, c1y, c1z = _cross3(Pax, Pay, Paz, mx, my, mz)
                            c2x, c2y, c2z = _cross3(Pbx, Pby, Pbz, mx, my, mz)
                            gx += alpha * c1x + beta * c2x
                            gy += alpha * c1y + beta * c2y
                            gz += alpha * c1z + beta * c2z
                            if need >= _NEED_GDOT:
                                sd0 = _event_rate(ev_t[o0], ev, o0, a, b, proj)
                                sd1 = _event_rate(ev_t[o1], ev, o1, a, b, proj)
                                alpha_d = (sd1 - sd0) - (s1 * sd1 - s0 * sd0)
                                beta_d = s1 * sd1 - s0 * sd0
                                ddx = proj[4 * b + 2] - proj[4 * a + 2]
                                ddy = proj[4 * b + 3] - proj[4 * a + 3]
                                # rate of the lifted covector, plus m x w from the second-order
                                # motion of the vertices
                                mwx, mwy, mwz = _cross3(mx, my, mz, wx, wy, wz)
                                ma0 = ddy * e1x - ddx * e2x + mwx
                                ma1 = ddy * e1y - ddx * e2y + mwy
                                ma2 = ddy * e1z - ddx * e2z + mwz
                                d1x, d1y, d1z = _cross3(Pax, Pay, Paz, ma0, ma1, ma2)
                                d2x, d2y, d2z = _cross3(Pbx, Pby, Pbz, ma0, ma1, ma2)
                                hx += alpha_d * c1x + beta_d * c2x + alpha * d1x + beta * d2x
                                hy += alpha_d * c1y + beta_d * c2y + alpha * d1y + beta * d2y
                                hz += alpha_d * c1z + beta_d * c2z + alpha * d1z + beta * d2z
                    cnt += ev[4 * o1]
            if contributes and rpoly[i] >= 0:
                mode |= np.int64(1) << (rpoly[i] % _MODE_BITS)
        o = 8 * row
        outf[o], outf[o + 1], outf[o + 2], outf[o + 3] = area, gx, gy, gz
        outf[o + 4], outf[o + 5], outf[o + 6], outf[o + 7] = hx, hy, hz, mode
    return first_bad


@njit(cache=True, inline="always", error_model="numpy")
def _event_rate(t, ev, o, a, b, proj):
    """Rate of change of the cut parameter t of event ``o`` on edge a->b (vertex ids)."""
    kind = ev[4 * o + 1]
    if kind == 0 or t < 0.0 or t > 1.0:
        return 0.0  # edge end point, or clamped
    Ax, Ay, Adx, Ady = proj[4 * a], proj[4 * a + 1], proj[4 * a + 2], proj[4 * a + 3]
    Bx, By, Bdx, Bdy = proj[4 * b], proj[4 * b + 1], proj[4 * b + 2], proj[4 * b + 3]
    dx, dy = Bx - Ax, By - Ay
    ddx, ddy = Bdx - Adx, Bdy - Ady
    c = ev[4 * o + 2]
    Cx, Cy, Cdx, Cdy = proj[4 * c], proj[4 * c + 1], proj[4 * c + 2], proj[4 * c + 3]
    if kind == 1:  # crossing with edge C->D: t = cross(C-A, D-C) / cross(B-A, D-C)
        e = ev[4 * o + 3]
        fx, fy = proj[4 * e] - Cx, proj[4 * e + 1] - Cy
        fdx, fdy = proj[4 * e + 2] - Cdx, proj[4 * e + 3] - Cdy
        den = dx * fy - dy * fx
        if den == 0.0:
            return 0.0
        num_d = ((Cdx - Adx) * fy - (Cdy - Ady) * fx) + ((Cx - Ax) * fdy - (Cy - Ay) * fdx)
        den_d = (ddx * fy - ddy * fx) + (dx * fdy - dy * fdx)
        return (num_d - t * den_d) / den
    # collinear end point C projected on A->B: t = (C-A).d / d.d
    dd = dx * dx + dy * dy
    num_d = (Cdx - Adx) * dx + (Cdy - Ady) * dy + (Cx - Ax) * ddx + (Cy - Ay) * ddy
    return (num_d - 2.0 * t * (dx * ddx + dy * ddy)) / dd


@njit(cache=True)
def _eval_one(v, w, need, fgeo, igeo, tol, fwork, iwork):
    """Evaluate direction v (3,) with body rate w (3,) into fwork[-8:]; False if v is bad.

    The entry point for other compiled kernels (one call per environment step).
    """
    geo, scratch = _views(fgeo, igeo, fwork, iwork)
    return _core(v, w, 0, 1, need, tol, geo, scratch, scratch[4]) < 0


@njit(cache=True)
def _area_single(v, f_all, i_all, nfg, nig, tol):
    """S_eff [m^2] for one direction v (3,), or NaN if v is zero or not finite.

    ``f_all``, ``i_all``: the satellite's [geometry | scratch] buffers (:func:`pack_buffers`).
    """
    geo, scratch = _views(f_all[:nfg], i_all[:nig], f_all[nfg:], i_all[nig:])
    out = scratch[4]
    if _core(v, v[:0], 0, 1, _NEED_AREA, tol, geo, scratch, out) >= 0:
        return np.nan
    return out[0]


@njit(cache=True)
def _chunk(vf, wf, lo, hi, need, fgeo, igeo, tol, fwork, iwork, outf):
    """Rows lo..hi-1 of the flat directions vf into outf; first bad row or -1."""
    geo, scratch = _views(fgeo, igeo, fwork, iwork)
    return _core(vf, wf, lo, hi, need, tol, geo, scratch, outf)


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
        bad[ch] = _chunk(vf, wf, lo, hi, need, fgeo, igeo, tol, fwork, iwork, outf)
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


def _evaluate(sat: Satellite, v_body, w, need: int) -> np.ndarray:
    """(8,) or (N, 8) raw kernel output: S, G, G', mode."""
    v = np.asarray(v_body, dtype=np.float64)
    fgeo, igeo, tol, fwork, iwork = packed(sat)
    if v.shape == (3,):
        w1 = _ZERO3 if w is None else _check_rate(w, (3,))
        if not _eval_one(v, w1, need, fgeo, igeo, tol, fwork, iwork):
            raise ValueError(f"v_body must be finite and non-zero, got {v}")
        return fwork[-8:]
    if v.ndim != 2 or v.shape[1] != 3:
        raise ValueError(f"v_body must have shape (3,) or (N, 3), got {v.shape}")
    wf = np.zeros(0) if w is None else _check_rate(w, v.shape).reshape(-1)
    vf = np.ascontiguousarray(v).reshape(-1)
    out = np.empty((v.shape[0], 8))
    if v.shape[0] == 0:
        return out
    outf = out.reshape(-1)
    if v.shape[0] < _PARALLEL_MIN:  # waking the thread pool costs more than it saves
        bad = _chunk(vf, wf, 0, v.shape[0], need, fgeo, igeo, tol, fwork, iwork, outf)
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
    out = _evaluate(sat, v_body, None, _NEED_AREA)
    return float(out[0]) if out.ndim == 1 else out[:, 0].copy()


def area_jacobian(sat: Satellite, v_body) -> np.ndarray:
    """G [m^2/rad], with S' = G w for body rate w and inertially fixed v (SPEC).

    Returns (3,) or (N, 3). G is orthogonal to v_body (paper's Proposition 1) and
    independent of |v_body|.
    """
    out = _evaluate(sat, v_body, None, _NEED_G)
    return out[1:4].copy() if out.ndim == 1 else out[:, 1:4].copy()


def area_jacobian_rate(sat: Satellite, v_body, w) -> np.ndarray:
    """G' = dG/dt [m^2/rad/s] along v^b' = v^b x w (body rate w), exact within a mode."""
    out = _evaluate(sat, v_body, w, _NEED_GDOT)
    return out[4:7].copy() if out.ndim == 1 else out[:, 4:7].copy()


def area_derivatives(sat: Satellite, v_body, w):
    """(S, G, G') in one pass: what the backstepping controllers need each step."""
    out = _evaluate(sat, v_body, w, _NEED_GDOT)
    if out.ndim == 1:
        return float(out[0]), out[1:4].copy(), out[4:7].copy()
    return out[:, 0].copy(), out[:, 1:4].copy(), out[:, 4:7].copy()


def visibility_mode(sat: Satellite, v_body) -> int | np.ndarray:
    """Face-visibility mode: bit p set when polygon p has a piece of the silhouette boundary.

    It changes exactly when a face goes edge-on, or starts or stops showing in the
    silhouette: the switching surfaces of the paper's switched system (Section 3.3).
    Polygons beyond 52 share bits (p mod 52).
    """
    out = _evaluate(sat, v_body, None, _NEED_AREA)
    return int(out[7]) if out.ndim == 1 else out[:, 7].astype(np.int64)
