"""S_eff engine: exact area against closed forms, an independent oracle, and derivatives."""

from __future__ import annotations

import numpy as np
import pytest

from seff_gym import Box, Plate, Satellite, paper_cubesat
from seff_gym.dynamics.attitude import rotation_matrix
from seff_gym.engine.geometry import polygon_normal_area

shapely = pytest.importorskip("shapely")


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _rotate(v, axis_angle):
    """Rodrigues rotation of vector(s) v by the rotation vector axis_angle."""
    th = np.linalg.norm(axis_angle)
    if th == 0:
        return v.copy()
    k = axis_angle / th
    return (
        v * np.cos(th)
        + np.cross(k, v) * np.sin(th)
        + np.outer(v @ k, k).reshape(v.shape) * (1 - np.cos(th))
    )


def _convex_formula(polys, u):
    """S = 1/2 sum |n.u| A for a closed convex body."""
    out = 0.0
    for p in polys:
        n, a = polygon_normal_area(p)
        out += 0.5 * abs(n @ u) * a
    return out


def _prism(rng, n_sides=7, height=0.2):
    """A random convex prism (convex polygon base), faces outward-CCW."""
    ang = np.sort(rng.uniform(0, 2 * np.pi, n_sides))
    r = 0.1
    base = np.stack([r * np.cos(ang), r * np.sin(ang), np.zeros(n_sides)], axis=1)
    top = base + [0.0, 0.0, height]
    faces = [base[::-1], top]  # bottom faces -z, top faces +z
    for i in range(n_sides):
        j = (i + 1) % n_sides
        faces.append(np.array([base[i], base[j], top[j], top[i]]))
    m = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    if np.linalg.det(m) < 0:
        m[:, 0] *= -1
    shift = rng.normal(size=3) * 0.05
    return [f @ m.T + shift for f in faces]


def _shapely_area(polys, u):
    """Oracle: union of the projected polygons with shapely (GEOS overlay)."""
    from shapely import union_all
    from shapely.geometry import Polygon

    a = np.array([1.0, 0, 0]) if abs(u[0]) < 0.9 else np.array([0, 1.0, 0])
    e1 = _unit(np.cross(u, a))
    e2 = np.cross(u, e1)
    shapes = []
    for p in polys:
        n, _ = polygon_normal_area(p)
        if abs(n @ u) < 1e-9:
            continue
        shapes.append(Polygon(np.stack([p @ e1, p @ e2], axis=1)))
    return union_all(shapes).area


# --------------------------------------------------------------------------- closed forms
def test_box_matches_convex_formula():
    rng = np.random.default_rng(0)
    for _ in range(5):
        box = Box(size=rng.uniform(0.05, 0.5, 3), center=rng.normal(size=3) * 0.1)
        sat = Satellite.from_parts([box])
        u = _unit(rng.normal(size=(500, 3)))
        expected = np.array([_convex_formula(box.polygons(), x) for x in u])
        np.testing.assert_allclose(sat.effective_area(u), expected, rtol=0, atol=1e-14)


@pytest.mark.parametrize("as_body", [True, False])
def test_random_convex_prisms(as_body):
    """Convex bodies, handled as one silhouette or as separate two-sided plates."""
    rng = np.random.default_rng(1)
    for _ in range(5):
        faces = _prism(rng)
        body = [0] * len(faces) if as_body else None
        sat = Satellite.from_polygons(faces, body=body)
        u = _unit(rng.normal(size=(300, 3)))
        expected = np.array([_convex_formula(faces, x) for x in u])
        np.testing.assert_allclose(sat.effective_area(u), expected, rtol=0, atol=1e-13)


def test_cauchy_mean_projected_area():
    """Mean over uniform directions of a convex body = surface area / 4 (Cauchy)."""
    rng = np.random.default_rng(2)
    faces = _prism(rng, n_sides=9)
    sat = Satellite.from_polygons(faces, body=[0] * len(faces))
    n = 40_000
    s = sat.effective_area(rng.normal(size=(n, 3)))
    surface = sum(polygon_normal_area(f)[1] for f in faces)
    assert abs(s.mean() - surface / 4) < 4 * s.std() / np.sqrt(n)


def test_two_parallel_plates_closed_form_across_the_kink():
    a, d = 0.15, 0.08
    sq = np.array([[0, 0, 0], [a, 0, 0], [a, a, 0], [0, a, 0]], float)
    sat = Satellite.from_polygons([sq, sq + [0, 0, d]])
    theta = np.linspace(0.0, np.pi / 2 - 1e-3, 501)  # kink at tan(theta) = a / d
    u = np.stack([np.sin(theta), np.zeros_like(theta), np.cos(theta)], axis=1)
    expected = a * a * np.cos(theta) + a * np.minimum(a * np.cos(theta), d * np.sin(theta))
    np.testing.assert_allclose(sat.effective_area(u), expected, rtol=0, atol=1e-15)
    assert np.any(np.tan(theta) < a / d) and np.any(np.tan(theta) > a / d)


# --------------------------------------------------------------------------- invariances
def test_symmetry_scale_and_rotation_invariance():
    sat = paper_cubesat()
    rng = np.random.default_rng(3)
    u = rng.normal(size=(2000, 3))
    s = sat.effective_area(u)
    np.testing.assert_allclose(sat.effective_area(-u), s, rtol=0, atol=1e-15)
    np.testing.assert_allclose(sat.effective_area(u * 1e3), s, rtol=0, atol=1e-15)
    np.testing.assert_allclose(sat.effective_area(u * 1e-6), s, rtol=0, atol=1e-15)
    lam = 3.7
    np.testing.assert_allclose(sat.scaled(lam).effective_area(u), lam**2 * s, rtol=1e-12)
    g = sat.area_jacobian(u)
    # Proposition 1: G . v = 0
    assert np.max(np.abs(np.sum(g * _unit(u), axis=1))) < 1e-15
    # rotating about v leaves S unchanged: S' = G w = 0 for w || v
    assert np.max(np.abs(np.sum(g * u, axis=1))) < 1e-15 * np.max(np.linalg.norm(u, axis=1))


# --------------------------------------------------------------------------- the paper's CubeSat
def test_paper_cubesat_facts():
    sat = paper_cubesat()
    np.testing.assert_allclose(np.diag(sat.inertia), [2.479e-2, 0.896e-2, 2.250e-2], atol=1e-5)
    np.testing.assert_allclose(np.round(np.diag(sat.inertia), 4), [0.0248, 0.0090, 0.0225])
    assert sat.effective_area([0, 0, 1]) == pytest.approx(100e-4, abs=1e-15)
    rng = np.random.default_rng(4)
    s = sat.effective_area(rng.normal(size=(200_000, 3)))
    assert s.min() >= 100e-4 - 1e-15
    assert s.max() <= 608.34e-4
    assert sat.effective_area([0.986, 0.014, 0.166]) * 1e4 == pytest.approx(608.33, abs=0.01)
    q0 = np.array([0.96, 0.14, 0.20, 0.14])
    q0 /= np.linalg.norm(q0)
    v_b = rotation_matrix(q0).T @ np.array([1.0, 0, 0])
    assert sat.effective_area(v_b) * 1e4 == pytest.approx(575.93, abs=0.005)


def test_paper_cubesat_maximum_by_local_search():
    """The largest S over a fine search is about 608.33 cm^2, near [0.986, 0.014, 0.166]."""
    sat = paper_cubesat()
    rng = np.random.default_rng(5)
    best = _unit(np.array([0.986, 0.014, 0.166]))
    s_best = sat.effective_area(best)
    for scale in (1e-2, 1e-3, 1e-4):
        cand = _unit(best + scale * rng.normal(size=(4000, 3)))
        s = sat.effective_area(cand)
        if s.max() > s_best:
            best, s_best = cand[np.argmax(s)], s.max()
    assert s_best * 1e4 == pytest.approx(608.33, abs=0.01)
    assert abs(sat.area_jacobian(best)).max() < 5e-4  # near-stationary (kinked maximum)


# --------------------------------------------------------------------------- independent oracle
def _random_assembly(rng):
    parts = []
    for _ in range(rng.integers(1, 4)):
        parts.append(Box(size=rng.uniform(0.05, 0.3, 3), center=rng.normal(size=3) * 0.08))
    for _ in range(rng.integers(1, 4)):
        kind = rng.integers(3)
        c = rng.normal(size=3) * 0.1
        frame = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        if kind == 0:  # rectangle
            pts2 = np.array([[0, 0], [1, 0], [1, 1], [0, 1]]) * rng.uniform(0.05, 0.3, 2)
        elif kind == 1:  # L-shape (non-convex)
            pts2 = np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]) * 0.08
        else:  # star (non-convex)
            k = 5
            ang = np.arange(2 * k) * np.pi / k
            rad = np.where(np.arange(2 * k) % 2 == 0, 0.15, 0.06)
            pts2 = np.stack([rad * np.cos(ang), rad * np.sin(ang)], axis=1)
        verts = c + pts2[:, :1] * frame[0] + pts2[:, 1:] * frame[1]
        parts.append(Plate(verts))
    return parts


def test_engine_matches_shapely_oracle_on_random_nonconvex_assemblies():
    rng = np.random.default_rng(6)
    worst = 0.0
    for _ in range(25):
        parts = _random_assembly(rng)
        sat = Satellite.from_parts(parts)
        polys = [p for part in parts for p in part.polygons()]
        u = _unit(rng.normal(size=(20, 3)))
        s = sat.effective_area(u)
        ref = np.array([_shapely_area(polys, x) for x in u])
        worst = max(worst, float(np.max(np.abs(s - ref))))
    assert worst < 1e-9


def test_engine_matches_oracle_on_paper_cubesat_including_flush_edges():
    """Axis-aligned and near-axis views make the panels' edges collinear with the hull's."""
    sat = paper_cubesat()
    polys = list(sat.polygons)
    rng = np.random.default_rng(7)
    dirs = [np.eye(3)[i] * s for i in range(3) for s in (1, -1)]
    dirs += [_unit(np.array(d, float)) for d in ([1, 1, 0], [1, 0, 1], [0, 1, 1], [1, 1, 1])]
    dirs += list(_unit(rng.normal(size=(50, 3))))
    dirs += list(_unit(np.eye(3)[rng.integers(3, size=30)] + 1e-7 * rng.normal(size=(30, 3))))
    for u in dirs:
        assert sat.effective_area(u) == pytest.approx(_shapely_area(polys, u), abs=1e-9)


def test_batch_equals_single():
    sat = paper_cubesat()
    u = np.random.default_rng(8).normal(size=(300, 3))
    single = np.array([sat.effective_area(x) for x in u])
    np.testing.assert_array_equal(sat.effective_area(u), single)
    w = np.random.default_rng(9).normal(size=(300, 3))
    s, g, gd = sat.area_derivatives(u, w)
    for k in (0, 17, 299):
        s1, g1, gd1 = sat.area_derivatives(u[k], w[k])
        assert s[k] == s1
        np.testing.assert_array_equal(g[k], g1)
        np.testing.assert_array_equal(gd[k], gd1)


# --------------------------------------------------------------------------- derivatives
def _smooth_samples(sat, rng, n, h):
    """Random (v, w) whose visibility mode is the same at +-h along the rotation."""
    out = []
    while len(out) < n:
        v = _unit(rng.normal(size=3))
        w = rng.normal(size=3)
        vp, vm = _rotate(v, -h * w), _rotate(v, h * w)
        modes = {sat.visibility_mode(x) for x in (v, vp, vm)}
        if len(modes) == 1:
            out.append((v, w, vp, vm))
    return out


def _satellite_and_smooth_samples(sat_name, seed, h, n=200):
    """The named satellite ("cubesat" or a random "assembly") and ``n`` smooth samples."""
    rng = np.random.default_rng(seed)
    sat = paper_cubesat() if sat_name == "cubesat" else Satellite.from_parts(_random_assembly(rng))
    return sat, _smooth_samples(sat, rng, n, h)


@pytest.mark.parametrize("sat_name", ["cubesat", "assembly"])
def test_jacobian_matches_central_differences(sat_name):
    h = 1e-6
    sat, samples = _satellite_and_smooth_samples(sat_name, 10, h)
    for v, w, vp, vm in samples:
        # body rate w: v^b' = v^b x w, i.e. v(t) = exp(-S(w) t) v
        fd = (sat.effective_area(vp) - sat.effective_area(vm)) / (2 * h)
        assert sat.area_jacobian(v) @ w == pytest.approx(fd, abs=1e-9)


@pytest.mark.parametrize("sat_name", ["cubesat", "assembly"])
def test_jacobian_rate_matches_differences_of_g(sat_name):
    h = 1e-6
    sat, samples = _satellite_and_smooth_samples(sat_name, 11, h)
    for v, w, vp, vm in samples:
        fd = (sat.area_jacobian(vp) - sat.area_jacobian(vm)) / (2 * h)
        np.testing.assert_allclose(sat.area_jacobian_rate(v, w), fd, rtol=0, atol=1e-8)


def test_derivatives_are_finite_on_kinks_and_at_the_maximum():
    sat = paper_cubesat()
    w = np.array([0.1, -0.2, 0.3])
    for v in (np.eye(3)[0], np.eye(3)[1], np.eye(3)[2], [1.0, 1.0, 0.0], [0.986, 0.014, 0.166]):
        s, g, gd = sat.area_derivatives(np.asarray(v, float), w)
        assert np.isfinite(s) and np.all(np.isfinite(g)) and np.all(np.isfinite(gd))


def test_visibility_mode_switches_when_a_face_goes_edge_on():
    sat = paper_cubesat()
    # rotating about y from +z to +x: the end face leaves, the panels' face arrives
    ang = np.linspace(0.01, np.pi / 2 - 0.01, 50)
    u = np.stack([np.sin(ang), np.zeros_like(ang), np.cos(ang)], axis=1)
    modes = sat.visibility_mode(u)
    assert sat.visibility_mode([0, 0, 1.0]) != sat.visibility_mode([1.0, 0, 0])
    assert len(set(modes.tolist())) >= 1
    tilt = sat.visibility_mode(_unit(np.array([0.3, 0.2, 1.0])))
    assert tilt != sat.visibility_mode([0, 0, 1.0])


# --------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "bad", [[0.0, 0.0, 0.0], [np.nan, 1.0, 0.0], [np.inf, 0.0, 0.0], [1.0, -np.inf, 0.0]]
)
def test_bad_directions_raise(bad):
    sat = paper_cubesat()
    with pytest.raises(ValueError, match="v_body"):
        sat.effective_area(bad)
    with pytest.raises(ValueError, match=r"v_body\[1\]"):
        sat.effective_area(np.array([[1.0, 0, 0], bad]))
    with pytest.raises(ValueError, match="v_body"):
        sat.area_derivatives(bad, np.zeros(3))


def test_bad_shapes_and_rates_raise():
    sat = paper_cubesat()
    with pytest.raises(ValueError, match="shape"):
        sat.effective_area([1.0, 0.0])
    with pytest.raises(ValueError, match="shape"):
        sat.effective_area(np.ones((3, 4)))
    with pytest.raises(ValueError, match="w"):
        sat.area_jacobian_rate([1.0, 0, 0], [np.nan, 0, 0])
    with pytest.raises(ValueError, match="w"):
        sat.area_jacobian_rate(np.ones((4, 3)), np.ones((3, 3)))
    assert sat.effective_area(np.zeros((0, 3))).shape == (0,)


@pytest.mark.parametrize(
    "case",
    [
        "duplicate",
        "reversed_duplicate",
        "coplanar_overlap",
        "t_junction",
        "tiled",
        "touching_boxes",
    ],
)
def test_degenerate_coincidences_match_the_oracle(case):
    """Coincident, collinear and touching edges: the cases a tolerance must get right."""
    sq = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float) * 0.1
    if case == "touching_boxes":
        parts = [
            Box((0.1, 0.1, 0.1)),
            Box((0.1, 0.1, 0.1), center=(0.1, 0, 0)),
            Box((0.1, 0.1, 0.1), center=(0.05, 0.1, 0)),
        ]
        sat = Satellite.from_parts(parts)
        polys = [p for part in parts for p in part.polygons()]
    else:
        polys = {
            "duplicate": [sq, sq.copy()],
            "reversed_duplicate": [sq, sq[::-1].copy()],
            "coplanar_overlap": [sq, sq + [0.05, 0.03, 0]],
            "t_junction": [
                sq,
                np.array([[0.1, 0.02, 0], [0.2, 0.02, 0], [0.2, 0.08, 0], [0.1, 0.08, 0]]),
            ],
            "tiled": [sq, sq + [0, 0.1, 0], sq + [0.1, 0, 0]],
        }[case]
        sat = Satellite.from_polygons(polys)
    rng = np.random.default_rng(12)
    dirs = [np.array([0, 0, 1.0]), _unit(np.array([0.3, 0.2, 1.0]))]
    dirs += list(_unit(rng.normal(size=(30, 3))))
    for u in dirs:
        assert sat.effective_area(u) == pytest.approx(_shapely_area(polys, u), abs=1e-12)


@pytest.mark.parametrize("scale", [1e-300, 1e-160, 1e-154, 1e154, 1e160, 1e300])
def test_tiny_and_huge_directions_are_normalised(scale):
    """Only the direction matters, whatever its magnitude (the squares would under/overflow)."""
    sat = paper_cubesat()
    u = _unit(np.random.default_rng(13).normal(size=(5, 3)))
    for x in u:
        assert sat.effective_area(x * scale) == pytest.approx(sat.effective_area(x), abs=1e-15)
        np.testing.assert_allclose(sat.area_jacobian(x * scale), sat.area_jacobian(x), atol=1e-15)
    np.testing.assert_allclose(sat.effective_area(u * scale), sat.effective_area(u), atol=1e-15)
    big = np.array([1.7e308, -1.7e308, 1e308])  # |v| overflows, v does not
    assert sat.effective_area(big) == pytest.approx(sat.effective_area(big / 1e308), abs=1e-15)


# --------------------------------------------------------------------------- centroid
def _shapely_centroid(polys, u):
    """Oracle: centroid of the union of the projected polygons, lifted to body axes."""
    from shapely import union_all
    from shapely.geometry import Polygon

    u = u / np.linalg.norm(u)
    a = np.array([1.0, 0, 0]) if abs(u[0]) < 0.9 else np.array([0, 1.0, 0])
    e1 = _unit(np.cross(u, a))
    e2 = np.cross(u, e1)
    shapes = []
    for p in polys:
        n, _ = polygon_normal_area(p)
        if abs(n @ u) < 1e-9:
            continue
        shapes.append(Polygon(np.stack([p @ e1, p @ e2], axis=1)))
    c = union_all(shapes).centroid
    return c.x * e1 + c.y * e2


def test_centroid_matches_shapely_on_paper_cubesat_including_flush_views():
    sat = paper_cubesat()
    polys = list(sat.polygons)
    rng = np.random.default_rng(14)
    dirs = [np.eye(3)[i] * s for i in range(3) for s in (1, -1)]
    dirs += [_unit(np.array(d, float)) for d in ([1, 1, 0], [1, 0, 1], [0, 1, 1], [1, 1, 1])]
    dirs += list(_unit(rng.normal(size=(40, 3))))
    dirs += list(_unit(np.eye(3)[rng.integers(3, size=20)] + 1e-7 * rng.normal(size=(20, 3))))
    got = sat.silhouette_centroid(np.array(dirs))
    for u, c in zip(dirs, got, strict=True):
        np.testing.assert_allclose(c, _shapely_centroid(polys, u), atol=1e-10)
        assert abs(c @ u) < 1e-15  # on the plane through the body origin normal to v
        np.testing.assert_array_equal(sat.silhouette_centroid(u), c)  # single == batch
        np.testing.assert_allclose(sat.silhouette_centroid(u * 3.7), c, atol=1e-15)


def test_centroid_matches_shapely_on_random_nonconvex_assemblies():
    rng = np.random.default_rng(15)
    for _ in range(15):
        parts = _random_assembly(rng)
        sat = Satellite.from_parts(parts)
        polys = [p for part in parts for p in part.polygons()]
        u = _unit(rng.normal(size=(10, 3)))
        got = sat.silhouette_centroid(u)
        for x, c in zip(u, got, strict=True):
            np.testing.assert_allclose(c, _shapely_centroid(polys, x), atol=1e-10)


def test_centroid_moves_with_the_satellite():
    """Translating the body by t moves the centroid by t's projection on the plane."""
    sq = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float) * 0.1
    t = np.array([0.3, -0.2, 0.5])
    a = Satellite.from_polygons([sq, sq + [0.05, 0.05, 0.02]])
    b = Satellite.from_polygons([sq + t, sq + [0.05, 0.05, 0.02] + t])
    u = _unit(np.random.default_rng(16).normal(size=(20, 3)))
    proj_t = t - (u @ t)[:, None] * u
    np.testing.assert_allclose(
        b.silhouette_centroid(u), a.silhouette_centroid(u) + proj_t, atol=1e-12
    )
    # a single square seen face-on: its centre; edge-on (no area): the projected centre
    one = Satellite.from_polygons([sq])
    np.testing.assert_allclose(one.silhouette_centroid(np.array([0, 0, 1.0])), [0.05, 0.05, 0])
    np.testing.assert_allclose(one.silhouette_centroid(np.array([1.0, 0, 0])), [0, 0.05, 0])


def test_kernel_entry_returns_area_and_centroid_together():
    from seff_gym.engine.area import (
        NEED_AREA,
        NEED_CENTROID,
        NEED_GDOT,
        RESULT_CENTROID,
        RESULT_SEFF,
        eval_one,
        packed,
    )

    sat = paper_cubesat()
    fgeo, igeo, tol, fwork, iwork = packed(sat)
    n = fwork.shape[0]
    v, w = np.array([0.3, -0.5, 0.8]), np.array([0.01, 0.02, -0.03])
    assert eval_one(v, w, NEED_GDOT | NEED_CENTROID, fgeo, igeo, tol, fwork, iwork)
    assert fwork[n - RESULT_SEFF] == sat.effective_area(v)
    np.testing.assert_array_equal(
        fwork[n - RESULT_CENTROID : n - RESULT_CENTROID + 3], sat.silhouette_centroid(v)
    )
    s, g, gd = sat.area_derivatives(v, w)
    assert eval_one(v, w, NEED_AREA, fgeo, igeo, tol, fwork, iwork)
    assert fwork[n - RESULT_SEFF] == s


# --------------------------------------------------------------------------- region grid
def _many_part_satellite(rng, n_plates=120, n_boxes=4):
    """Tiles of a sail (touching, collinear edges), random plates and a few boxes."""
    sq = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float) * 0.02
    polys = [sq + [0.02 * (k % 8), 0.02 * (k // 8), 0.3] for k in range(n_plates // 2)]
    for _ in range(n_plates - len(polys)):
        frame = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        pts = np.array([[0, 0], [1, 0], [1, 1], [0, 1]]) * rng.uniform(0.01, 0.08, 2)
        polys.append(rng.normal(size=3) * 0.15 + pts[:, :1] * frame[0] + pts[:, 1:] * frame[1])
    boxes = [
        Box(size=rng.uniform(0.05, 0.2, 3), center=rng.normal(size=3) * 0.1) for _ in range(n_boxes)
    ]
    return Satellite.from_parts(boxes, extra_polygons=polys)


def test_region_grid_gives_the_same_floats_as_the_full_scan():
    from seff_gym.engine.area import (
        GRID_MIN_REGIONS,
        NEED_CENTROID,
        NEED_GDOT,
        RESULT_SIZE,
        area_rows_chunk,
        pack_buffers,
    )

    rng = np.random.default_rng(17)
    sat = _many_part_satellite(rng)
    assert sat.n_polygons > 2 * GRID_MIN_REGIONS
    u = rng.normal(size=(200, 3))
    u[:20] = np.eye(3)[rng.integers(3, size=20)]  # flush views: the tiles' edges collinear
    w = rng.normal(size=(200, 3))
    outs = []
    for grid_min in (GRID_MIN_REGIONS, 10**9):  # the grid, and the scan of every region
        fgeo, igeo, tol, fwork, iwork = pack_buffers(sat, grid_min).packed
        out = np.empty((200, RESULT_SIZE))
        bad = area_rows_chunk(
            u.reshape(-1),
            w.reshape(-1),
            0,
            200,
            NEED_GDOT | NEED_CENTROID,
            fgeo,
            igeo,
            tol,
            fwork,
            iwork,
            out.reshape(-1),
        )
        assert bad < 0
        outs.append(out)
    np.testing.assert_array_equal(outs[0], outs[1])
    polys = list(sat.polygons)
    for x, s in zip(u[:8], sat.effective_area(u[:8]), strict=True):
        assert s == pytest.approx(_shapely_area(polys, _unit(x)), abs=1e-12)


def test_the_scan_entry_gives_the_engines_floats():
    """``eval_one_scan`` (no region grid, the scan tiers' engine) against ``eval_one``:
    the same floats for every need, on the paper's CubeSat (which never takes the grid)
    and on a satellite that does (where the scan tests every region instead)."""
    from seff_gym.engine.area import (
        NEED_AREA,
        NEED_CENTROID,
        NEED_G,
        NEED_GDOT,
        RESULT_SIZE,
        eval_one,
        eval_one_scan,
        may_use_grid,
        packed,
    )

    rng = np.random.default_rng(23)
    sats = [paper_cubesat(), _many_part_satellite(rng)]
    assert [may_use_grid(packed(s)[1]) for s in sats] == [False, True]
    for sat in sats:
        fgeo, igeo, tol, fwork, iwork = packed(sat)
        n = fwork.shape[0]
        for v, w in zip(rng.normal(size=(40, 3)), rng.normal(size=(40, 3)), strict=True):
            for need in (NEED_AREA, NEED_G, NEED_GDOT, NEED_AREA | NEED_CENTROID):
                rows = []
                for entry in (eval_one, eval_one_scan):
                    fwork[:] = 0.0
                    assert entry(v, w, need, fgeo, igeo, tol, fwork, iwork)
                    rows.append(fwork[n - RESULT_SIZE :].copy())
                np.testing.assert_array_equal(rows[0], rows[1])
    assert not eval_one_scan(np.zeros(3), np.zeros(3), NEED_AREA, fgeo, igeo, tol, fwork, iwork)
