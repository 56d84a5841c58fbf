"""Exact effective surface area S_eff of a polyhedral satellite and its derivatives.

S_eff(v^b) is the area of the union of the projections of all polygons onto the plane
normal to v^b (SPEC "S_eff and its derivatives"; the paper's Section 3).  It is
computed exactly, with no rasterising or sampling:

1. Project every polygon onto a plane normal to ``u = v^b/|v^b|``, orient it
   counter-clockwise, drop polygons seen edge-on (|n . u| < ``EDGE_ON``) and, for
   faces of closed bodies, those facing away from the flow (back-face culling).
2. Boundary of the union: each projected edge is cut where it enters or leaves the
   other polygons (a winding count along the edge with a half-open side rule, as in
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

import numpy as np
from numba import njit, prange

from .geometry import Satellite, polygon_normal_area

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
    n_ev = 2 * emax + 2
    n_fwork = 4 * len(uverts) + 4 * rmax + n_ev + 8
    n_iwork = 2 * emax + 2 * rmax + 1 + 5 * n_ev + len(sizes) + len(uverts)
    return fgeo, igeo, tol, n_fwork, n_iwork


def packed(sat: Satellite) -> tuple[np.ndarray, np.ndarray, float, np.ndarray, np.ndarray]:
    """(fgeo, igeo, tol, fwork, iwork) for the kernels, cached on the satellite."""
    cache = sat.__dict__.get("_area_pack")
    if cache is None:
        fgeo, igeo, tol, n_f, n_i = _pack(sat)
        cache = (fgeo, igeo, tol, np.zeros(n_f), np.zeros(n_i, np.int64))
        object.__setattr__(sat, "_area_pack", cache)
    return cache


# --------------------------------------------------------------------------- kernels
@njit(cache=True, inline="always")
def _sgn_tol(x: float, tol: float) -> int:
    if x > tol:
        return 1
    if x < -tol:
        return -1
    return 0


@njit(cache=True, inline="always")
def _cross3(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True, error_model="numpy")
def _core(ux, uy, uz, wx, wy, wz, need, fgeo, igeo, tol, fwork, iwork):
    """S, G, G' and the mode id for one unit direction u and body rate w.

    Writes [S, Gx, Gy, Gz, G'x, G'y, G'z, mode] into ``fwork[-8:]``; ``need`` is the
    highest of _NEED_AREA, _NEED_G, _NEED_GDOT wanted.
    """
    nu, npl, nb, neg, npv, emax, rmax = (
        igeo[0], igeo[1], igeo[2], igeo[3], igeo[4], igeo[5], igeo[6]
    )
    o_pv = _HDR
    o_ps = o_pv + npv
    o_bd = o_ps + npl + 1
    o_ge = o_bd + npl
    o_gs = o_ge + 4 * neg
    uverts = fgeo[: 3 * nu]
    normals = fgeo[3 * nu : 3 * nu + 3 * npl]
    n_ev = 2 * emax + 2
    # scratch
    px = fwork[0:nu]
    py = fwork[nu : 2 * nu]
    pxd = fwork[2 * nu : 3 * nu]
    pyd = fwork[3 * nu : 4 * nu]
    abox = fwork[4 * nu : 4 * nu + 4 * rmax]
    ev_t = fwork[4 * nu + 4 * rmax : 4 * nu + 4 * rmax + n_ev]
    out = fwork[fwork.shape[0] - 8 :]
    rea = iwork[0:emax]
    reb = iwork[emax : 2 * emax]
    rstart = iwork[2 * emax : 2 * emax + rmax + 1]
    rpoly = iwork[2 * emax + rmax + 1 : 2 * emax + 2 * rmax + 1]
    o = 2 * emax + 2 * rmax + 1
    ev_s = iwork[o : o + n_ev]
    ev_k = iwork[o + n_ev : o + 2 * n_ev]
    ev_c = iwork[o + 2 * n_ev : o + 3 * n_ev]
    ev_d = iwork[o + 3 * n_ev : o + 4 * n_ev]
    order = iwork[o + 4 * n_ev : o + 5 * n_ev]
    front = iwork[o + 5 * n_ev : o + 5 * n_ev + npl]
    side = iwork[o + 5 * n_ev + npl : o + 5 * n_ev + npl + nu]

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

    # 1. project the vertices (and their 2-D velocities proj(w x p) for G')
    for g in range(nu):
        vx, vy, vz = uverts[3 * g], uverts[3 * g + 1], uverts[3 * g + 2]
        px[g] = e1x * vx + e1y * vy + e1z * vz
        py[g] = e2x * vx + e2y * vy + e2z * vz
        if need >= _NEED_GDOT:
            cx, cy, cz = _cross3(wx, wy, wz, vx, vy, vz)
            pxd[g] = e1x * cx + e1y * cy + e1z * cz
            pyd[g] = e2x * cx + e2y * cy + e2z * cz

    # 2. regions as sets of counter-clockwise directed edges: each plate that is not
    #    edge-on, and the silhouette of each convex body (edges between a face turned
    #    towards u and one that is not)
    mode = 0
    for p in range(npl):
        d = normals[3 * p] * ux + normals[3 * p + 1] * uy + normals[3 * p + 2] * uz
        front[p] = 1 if d > EDGE_ON else (-1 if d < -EDGE_ON else 0)
        if igeo[o_bd + p] >= 0 and front[p] == 1:
            mode |= np.int64(1) << (p % _MODE_BITS)
    nr = 0
    ne = 0
    rstart[0] = 0
    for p in range(npl):
        if igeo[o_bd + p] >= 0 or front[p] == 0:
            continue
        k0, k1 = igeo[o_ps + p], igeo[o_ps + p + 1]
        for m in range(k0, k1):
            a = igeo[o_pv + m]
            b = igeo[o_pv + (m + 1 if m + 1 < k1 else k0)]
            if front[p] < 0:
                a, b = b, a
            rea[ne], reb[ne] = a, b
            ne += 1
        rpoly[nr] = p
        nr += 1
        rstart[nr] = ne
    for k in range(nb):
        for m in range(igeo[o_gs + k], igeo[o_gs + k + 1]):
            a, b = igeo[o_ge + 4 * m], igeo[o_ge + 4 * m + 1]
            fl, fr = front[igeo[o_ge + 4 * m + 2]] == 1, front[igeo[o_ge + 4 * m + 3]] == 1
            if fl and not fr:
                rea[ne], reb[ne] = a, b
                ne += 1
            elif fr and not fl:
                rea[ne], reb[ne] = b, a
                ne += 1
        if ne > rstart[nr]:
            rpoly[nr] = -1
            nr += 1
            rstart[nr] = ne
    for r in range(nr):
        xmin, xmax, ymin, ymax = np.inf, -np.inf, np.inf, -np.inf
        for m in range(rstart[r], rstart[r + 1]):
            g = rea[m]
            xmin, xmax = min(xmin, px[g]), max(xmax, px[g])
            ymin, ymax = min(ymin, py[g]), max(ymax, py[g])
        abox[4 * r], abox[4 * r + 1], abox[4 * r + 2], abox[4 * r + 3] = xmin, xmax, ymin, ymax

    area = 0.0
    gx = gy = gz = 0.0
    hx = hy = hz = 0.0
    # 3. boundary pieces of the union, edge by edge
    for i in range(nr):
        contributes = False
        for k in range(rstart[i], rstart[i + 1]):
            a, b = rea[k], reb[k]
            Ax, Ay, Bx, By = px[a], py[a], px[b], py[b]
            dx, dy = Bx - Ax, By - Ay
            dd = dx * dx + dy * dy
            if dd <= tol * tol:
                continue
            L = np.sqrt(dd)
            tolc = tol * L
            ex0, ex1 = min(Ax, Bx) - tol, max(Ax, Bx) + tol
            ey0, ey1 = min(Ay, By) - tol, max(Ay, By) + tol
            # side of every vertex relative to the line A->B (+1 left, -1 right, 0 on it)
            for g in range(nu):
                side[g] = _sgn_tol(dx * (py[g] - Ay) - dy * (px[g] - Ax), tolc)
            ev_t[0], ev_s[0], ev_k[0] = 0.0, 0, 0
            ev_t[1], ev_s[1], ev_k[1] = 1.0, 0, 0
            n_e = 2
            for j in range(nr):
                if j == i:
                    continue
                if (
                    abox[4 * j] > ex1
                    or abox[4 * j + 1] < ex0
                    or abox[4 * j + 2] > ey1
                    or abox[4 * j + 3] < ey0
                ):
                    continue
                for m in range(rstart[j], rstart[j + 1]):
                    c, e = rea[m], reb[m]
                    sc, sd = side[c], side[e]
                    if sc != sd:
                        if min(sc, sd) < 0:
                            Cx, Cy, Dx, Dy = px[c], py[c], px[e], py[e]
                            fx, fy = Dx - Cx, Dy - Cy
                            sa = fx * (Ay - Cy) - fy * (Ax - Cx)
                            sb = fx * (By - Cy) - fy * (Bx - Cx)
                            ev_t[n_e] = sa / (sa - sb)
                            ev_s[n_e] = 1 if sc > sd else -1
                            ev_k[n_e], ev_c[n_e], ev_d[n_e] = 1, c, e
                            n_e += 1
                    elif sc == 0 and j < i and dx * (px[e] - px[c]) + dy * (py[e] - py[c]) > 0.0:
                        Cx, Cy, Dx, Dy = px[c], py[c], px[e], py[e]
                        ev_t[n_e] = (dx * (Cx - Ax) + dy * (Cy - Ay)) / dd
                        ev_s[n_e], ev_k[n_e], ev_c[n_e] = 1, 2, c
                        n_e += 1
                        ev_t[n_e] = (dx * (Dx - Ax) + dy * (Dy - Ay)) / dd
                        ev_s[n_e], ev_k[n_e], ev_c[n_e] = -1, 2, e
                        n_e += 1
            if n_e == 2:  # nothing else near this edge: all of it is boundary
                order[0], order[1] = 0, 1
            else:  # sort events by (t, sign): insertion sort, lists are short
                for m in range(n_e):
                    order[m] = m
                for m in range(1, n_e):
                    oo = order[m]
                    q = m - 1
                    while q >= 0 and (
                        ev_t[order[q]] > ev_t[oo]
                        or (ev_t[order[q]] == ev_t[oo] and ev_s[order[q]] > ev_s[oo])
                    ):
                        order[q + 1] = order[q]
                        q -= 1
                    order[q + 1] = oo
            cnt = ev_s[order[0]]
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
                        Pax, Pay, Paz = uverts[3 * a], uverts[3 * a + 1], uverts[3 * a + 2]
                        Pbx, Pby, Pbz = uverts[3 * b], uverts[3 * b + 1], uverts[3 * b + 2]
                        c1x, c1y, c1z = _cross3(Pax, Pay, Paz, mx, my, mz)
                        c2x, c2y, c2z = _cross3(Pbx, Pby, Pbz, mx, my, mz)
                        gx += alpha * c1x + beta * c2x
                        gy += alpha * c1y + beta * c2y
                        gz += alpha * c1z + beta * c2z
                        if need >= _NEED_GDOT:
                            sd0 = _event_rate(o0, ev_t, ev_k, ev_c, ev_d, a, b, px, py, pxd, pyd)
                            sd1 = _event_rate(o1, ev_t, ev_k, ev_c, ev_d, a, b, px, py, pxd, pyd)
                            alpha_d = (sd1 - sd0) - (s1 * sd1 - s0 * sd0)
                            beta_d = s1 * sd1 - s0 * sd0
                            ddx = pxd[b] - pxd[a]
                            ddy = pyd[b] - pyd[a]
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
                cnt += ev_s[o1]
        if contributes and rpoly[i] >= 0:
            mode |= np.int64(1) << (rpoly[i] % _MODE_BITS)
    out[0] = area
    out[1], out[2], out[3] = gx, gy, gz
    out[4], out[5], out[6] = hx, hy, hz
    out[7] = mode


@njit(cache=True, inline="always", error_model="numpy")
def _event_rate(o, ev_t, ev_k, ev_c, ev_d, a, b, px, py, pxd, pyd):
    """Rate of change of the cut parameter of event ``o`` on edge a->b."""
    t = ev_t[o]
    k = ev_k[o]
    if k == 0 or t < 0.0 or t > 1.0:
        return 0.0  # edge end point, or clamped
    Ax, Ay, Bx, By = px[a], py[a], px[b], py[b]
    Adx, Ady, Bdx, Bdy = pxd[a], pyd[a], pxd[b], pyd[b]
    dx, dy = Bx - Ax, By - Ay
    ddx, ddy = Bdx - Adx, Bdy - Ady
    c = ev_c[o]
    Cx, Cy, Cdx, Cdy = px[c], py[c], pxd[c], pyd[c]
    if k == 1:  # crossing with edge C->D: t = cross(C-A, D-C) / cross(B-A, D-C)
        e = ev_d[o]
        fx, fy = px[e] - Cx, py[e] - Cy
        fdx, fdy = pxd[e] - Cdx, pyd[e] - Cdy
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
    """Normalise v and evaluate into fwork[-8:]; False for a zero or non-finite direction."""
    n = np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    if not (n > 0.0 and n < np.inf):
        return False
    _core(v[0] / n, v[1] / n, v[2] / n, w[0], w[1], w[2], need, fgeo, igeo, tol, fwork, iwork)
    return True


@njit(cache=True, parallel=True)
def _batch(V, W, need, fgeo, igeo, tol, n_fwork, n_iwork, out):
    """Evaluate the rows of V (and W) in parallel chunks; index of the first bad row or -1."""
    n = V.shape[0]
    n_chunks = min(n, 64)
    bad = np.full(n_chunks, -1, np.int64)
    for ch in prange(n_chunks):
        fwork = np.zeros(n_fwork)
        iwork = np.zeros(n_iwork, np.int64)
        res = fwork[n_fwork - 8 :]
        w_row = np.zeros(3)
        for r in range((ch * n) // n_chunks, ((ch + 1) * n) // n_chunks):
            if W.shape[0] > 0:
                w_row = W[r]
            if _eval_one(V[r], w_row, need, fgeo, igeo, tol, fwork, iwork):
                out[r, :] = res
            else:
                out[r, :] = np.nan
                if bad[ch] < 0:
                    bad[ch] = r
    for ch in range(n_chunks):
        if bad[ch] >= 0:
            return bad[ch]
    return -1


# --------------------------------------------------------------------------- public API
_ZERO3 = np.zeros(3)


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
    wb = np.zeros((0, 3)) if w is None else _check_rate(w, v.shape)
    v = np.ascontiguousarray(v)
    out = np.empty((v.shape[0], 8))
    if v.shape[0] == 0:
        return out
    bad = _batch(v, wb, need, fgeo, igeo, tol, fwork.shape[0], iwork.shape[0], out)
    if bad >= 0:
        raise ValueError(f"v_body[{bad}] must be finite and non-zero, got {v[bad]}")
    return out


def effective_area(sat: Satellite, v_body) -> float | np.ndarray:
    """S_eff [m^2] for velocity direction(s) in body axes, shape (3,) or (N, 3).

    Only the direction of ``v_body`` matters; zero, NaN or inf raises ValueError.
    """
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
