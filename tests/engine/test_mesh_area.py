"""Mesh S_eff engine: exact area against independent oracles, centroid and G.

Oracles: (a) a shapely union of the projected faces (the front-facing ones of closed
components, all of open ones); (b) S = 1/2 sum |n . u| A for convex meshes; (c) the
polygon engine on the paper's CubeSat written as a mesh (panels flush with the hull:
coincident and collinear edges). All seeded; no timing.
"""

from __future__ import annotations

import numpy as np
import pytest

from seff_gym import paper_cubesat
from seff_gym.engine import mesh_area
from seff_gym.engine.mesh import MeshGeometry

trimesh = pytest.importorskip("trimesh")
shapely = pytest.importorskip("shapely")


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _directions(seed: int, n: int) -> np.ndarray:
    return _unit(np.random.default_rng(seed).normal(size=(n, 3)))


def _mesh(tm, name: str) -> MeshGeometry:
    return MeshGeometry.from_arrays(tm.vertices, tm.faces, name=name)


def _concatenate(*meshes) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and faces of several meshes, each keeping its own vertices."""
    vs, fs, offset = [], [], 0
    for v, f in meshes:
        vs.append(np.asarray(v, float))
        fs.append(np.asarray(f) + offset)
        offset += len(v)
    return np.concatenate(vs), np.concatenate(fs)


def _grid_sheet(n: int, height) -> tuple[np.ndarray, np.ndarray]:
    """An open sheet over [-1, 1]^2 (n x n quads, 2 triangles each), z = height(x, y)."""
    t = np.linspace(-1.0, 1.0, n + 1)
    x, y = np.meshgrid(t, t, indexing="ij")
    v = np.stack([x.ravel(), y.ravel(), height(x, y).ravel()], axis=1)
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b, c, d = idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]
    f = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1)
                        .reshape(-1, 3)])  # fmt: skip
    return v, f


def _l_prism() -> tuple[np.ndarray, np.ndarray]:
    """A closed L-shaped prism (non-convex), outward normals."""
    base = np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], float)
    tris = np.array([[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 5]])  # counter-clockwise
    n = len(base)
    v = np.concatenate([np.c_[base, np.zeros(n)], np.c_[base, np.full(n, 0.7)]])
    faces = [tris[:, ::-1], tris + n]  # bottom faces -z, top +z
    for i in range(n):
        j = (i + 1) % n
        faces.append(np.array([[i, j, j + n], [i, j + n, i + n]]))
    return v, np.concatenate(faces)


def _cup():
    """A closed cup (thick walls and bottom): concave, revolved about z."""
    profile = np.array([(0, 0), (1, 0), (1, 1), (0.85, 1), (0.85, 0.15), (0, 0.15), (0, 0)])
    return trimesh.creation.revolve(profile, sections=20)


def _dish():
    """An open spherical cap (a dish, concave on one side)."""
    s = trimesh.creation.icosphere(subdivisions=2)
    keep = s.triangles_center[:, 2] > 0.3
    return trimesh.Trimesh(s.vertices, s.faces[keep], process=True)


def cubesat_mesh(shared_vertices: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """The paper's CubeSat: hull 10 x 10 x 15 cm centred at the origin (long axis z), two
    15 x 15 cm panels in the plane x = +5 cm, y in [5, 20] and [-20, -5] cm."""
    hull = trimesh.creation.box(extents=(0.10, 0.10, 0.15))
    parts = [(hull.vertices, hull.faces)]
    for y0, y1 in ((0.05, 0.20), (-0.20, -0.05)):
        q = [[0.05, y0, -0.075], [0.05, y1, -0.075], [0.05, y1, 0.075], [0.05, y0, 0.075]]
        parts.append((np.array(q), np.array([[0, 1, 2], [0, 2, 3]])))
    v, f = _concatenate(*parts)
    if shared_vertices:  # the panels' inner corners are the hull's (non-manifold edges)
        v, inverse = np.unique(v, axis=0, return_inverse=True)
        f = inverse.reshape(-1)[f]
    return v, f


def _box(lo, hi) -> tuple[np.ndarray, np.ndarray]:
    b = trimesh.creation.box(bounds=[lo, hi])
    return b.vertices, b.faces


#: Degenerate on purpose: faces coincident, edges collinear and overlapping, vertices on
#: other components' edges (T-junctions), a plate lying on a face.
ADVERSARIAL = {
    "touching_boxes": lambda: _concatenate(_box([0, 0, 0], [1, 1, 1]), _box([1, 0, 0], [2, 1, 1])),
    "stacked_boxes": lambda: _concatenate(
        _box([0, 0, 0], [2, 2, 1]), _box([0.5, 0, 1], [1.5, 1, 2])
    ),
    "edge_sharing_boxes": lambda: _concatenate(
        _box([0, 0, 0], [1, 1, 1]), _box([1, 1, 0], [2, 2, 1])
    ),
    "box_with_lid": lambda: _concatenate(
        _box([0, 0, 0], [1, 1, 1]),
        (
            np.array([[0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1.0]]),
            np.array([[0, 1, 2], [0, 2, 3]]),
        ),
    ),
}

MESHES = {
    "box": lambda: _mesh(trimesh.creation.box(extents=(0.3, 0.2, 0.1)), "box"),
    "icosphere": lambda: _mesh(trimesh.creation.icosphere(subdivisions=2), "icosphere"),
    "two_boxes": lambda: MeshGeometry.from_arrays(
        *_concatenate(
            (trimesh.creation.box(extents=(1, 1, 1)).vertices, trimesh.creation.box().faces),
            (
                trimesh.creation.box().vertices * [0.5, 2.0, 0.7] + [1.2, 0.3, 0.4],
                trimesh.creation.box().faces,
            ),
        ),  # fmt: skip
        name="two_boxes",
    ),
    "torus": lambda: _mesh(
        trimesh.creation.torus(1.0, 0.3, major_sections=20, minor_sections=10), "torus"
    ),
    "l_prism": lambda: MeshGeometry.from_arrays(*_l_prism(), name="l_prism"),
    "cup": lambda: _mesh(_cup(), "cup"),
    "dish": lambda: _mesh(_dish(), "dish"),
    "plate": lambda: MeshGeometry.from_arrays(*_grid_sheet(3, lambda x, y: 0 * x), name="plate"),
    "wavy_sheet": lambda: MeshGeometry.from_arrays(
        *_grid_sheet(8, lambda x, y: 0.4 * np.sin(3 * x) * np.cos(2 * y)), name="wavy_sheet"
    ),
    "cubesat": lambda: MeshGeometry.from_arrays(*cubesat_mesh(), name="cubesat"),
}


def shapely_area(geom: MeshGeometry, u: np.ndarray) -> float:
    """Oracle: a shapely union of the projected front-facing faces of the closed
    components and of all faces of the open ones."""
    from shapely import union_all
    from shapely.geometry import Polygon

    a = np.array([1.0, 0, 0]) if abs(u[0]) < 0.9 else np.array([0, 1.0, 0])
    e1 = _unit(np.cross(u, a))
    e2 = np.cross(u, e1)
    front = geom.normals @ u > 0
    keep = np.where(geom.closed[geom.component], front, True)
    tri = geom.vertices[geom.faces[keep]]
    shapes = [Polygon(np.stack([t @ e1, t @ e2], axis=1)) for t in tri]
    return union_all([p for p in shapes if p.area > 0]).area


# --------------------------------------------------------------------------- oracles
@pytest.mark.parametrize("name", sorted(MESHES))
def test_area_matches_a_shapely_union(name):
    geom = MESHES[name]()
    dirs = _directions(sum(map(ord, name)), 12)
    got = geom.effective_area(dirs)
    want = np.array([shapely_area(geom, u) for u in dirs])
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=0)
    assert np.all(want > 0)


def raster_area(geom: MeshGeometry, u: np.ndarray, n: int) -> tuple[float, float]:
    """Oracle with no geometry library: the pixels of an n x n grid over the projection
    whose centre lies in some projected face (barycentric signs), times the pixel area;
    and that pixel area times the outline's pixel count, a bound on its error."""
    a = np.array([1.0, 0, 0]) if abs(u[0]) < 0.9 else np.array([0, 1.0, 0])
    e1 = _unit(np.cross(u, a))
    e2 = np.cross(u, e1)
    p = np.stack([geom.vertices @ e1, geom.vertices @ e2], axis=1)
    lo, hi = p.min(axis=0), p.max(axis=0)
    h = (hi - lo) / n
    covered = np.zeros((n, n), bool)
    for tri in p[geom.faces]:
        i0, j0 = np.floor((tri.min(axis=0) - lo) / h).astype(int)
        i1, j1 = np.ceil((tri.max(axis=0) - lo) / h).astype(int)
        xs = lo[0] + (np.arange(i0, min(i1, n)) + 0.5) * h[0]
        ys = lo[1] + (np.arange(j0, min(j1, n)) + 0.5) * h[1]
        x, y = np.meshgrid(xs, ys, indexing="ij")
        d = [
            (tri[(k + 1) % 3, 0] - tri[k, 0]) * (y - tri[k, 1])
            - (tri[(k + 1) % 3, 1] - tri[k, 1]) * (x - tri[k, 0])
            for k in range(3)
        ]
        inside = ((d[0] >= 0) & (d[1] >= 0) & (d[2] >= 0)) | (
            (d[0] <= 0) & (d[1] <= 0) & (d[2] <= 0)
        )
        covered[i0 : i0 + len(xs), j0 : j0 + len(ys)] |= inside
    edge = covered ^ np.roll(covered, 1, 0) | covered ^ np.roll(covered, 1, 1)
    return float(covered.sum() * h[0] * h[1]), float(2 * edge.sum() * h[0] * h[1])


@pytest.mark.parametrize("name", ["dish", "torus", "cup", "cubesat", "wavy_sheet"])
def test_area_matches_a_raster_that_converges_to_it(name):
    """A pixel count of the projected faces converges to the engine's exact area at the
    rate of the outline's pixels (first order in the pixel size)."""
    geom = MESHES[name]()
    errors = []
    for u in _directions(sum(map(ord, name)) + 1, 3):
        exact = float(geom.effective_area(u))
        row = []
        for n in (100, 800):
            area, bound = raster_area(geom, u, n)
            assert abs(area - exact) <= bound
            row.append(abs(area - exact) / exact)
        errors.append(row)
    coarse, fine = np.mean(errors, axis=0)
    # measured: 2e-4 to 1.4e-2 relative at 100 pixels a side, below 1.4e-3 at 400
    assert fine < 1.5e-3 and fine < coarse


@pytest.mark.parametrize(
    "build",
    [
        lambda: trimesh.creation.box(extents=(0.3, 0.2, 0.1)),
        lambda: trimesh.creation.icosphere(subdivisions=3),
        lambda: trimesh.creation.cylinder(radius=0.4, height=1.3, sections=17),
        lambda: trimesh.creation.capsule(height=1.0, radius=0.3, count=[9, 9]),
    ],
    ids=["box", "icosphere", "cylinder", "capsule"],
)
def test_convex_meshes_match_half_the_projected_surface(build):
    tm = build()
    rng = np.random.default_rng(3)
    m = np.linalg.qr(rng.normal(size=(3, 3)))[0] @ np.diag([1.0, 0.5, 2.0])  # stays convex
    geom = MeshGeometry.from_arrays(tm.vertices @ m.T + [0.3, -0.2, 0.1], tm.faces)
    dirs = np.concatenate([_directions(4, 500), np.eye(3), geom.normals[:20]])
    want = 0.5 * np.abs(dirs @ geom.normals.T) @ geom.areas
    np.testing.assert_allclose(geom.effective_area(dirs), want, rtol=1e-12, atol=0)


def _special_directions() -> np.ndarray:
    """Axes, face diagonals and body diagonals: faces edge-on, edges coincident."""
    grid = np.array([[i, j, k] for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)])
    return grid[np.any(grid != 0, axis=1)].astype(float)


@pytest.mark.parametrize("name", sorted(ADVERSARIAL))
def test_coincident_and_collinear_edges_match_a_shapely_union(name):
    geom = MeshGeometry.from_arrays(*ADVERSARIAL[name](), name=name)
    extra = [[1, 2, 0], [2, 1, 1], [0, 1, 2], [1, 0, 2]]
    dirs = _unit(np.concatenate([_special_directions(), extra, _directions(15, 8)]))
    want = np.array([shapely_area(geom, u) for u in dirs])
    np.testing.assert_allclose(geom.effective_area(dirs), want, rtol=1e-12, atol=0)


def test_cubesat_mesh_equals_the_polygon_engine():
    geom = MESHES["cubesat"]()
    sat = paper_cubesat()
    dirs = np.concatenate([_directions(5, 20_000), _special_directions()])
    np.testing.assert_allclose(
        geom.effective_area(dirs), sat.effective_area(dirs), rtol=1e-12, atol=0
    )
    np.testing.assert_allclose(
        geom.silhouette_centroid(dirs), sat.silhouette_centroid(dirs), rtol=0, atol=1e-14
    )


def test_cubesat_mesh_jacobian_equals_the_polygon_engine_off_the_switching_surfaces():
    geom = MESHES["cubesat"]()
    sat = paper_cubesat()
    dirs = _directions(6, 2000)  # random: no face edge-on, no edges coincident in view
    np.testing.assert_allclose(
        geom.area_jacobian(dirs), sat.area_jacobian(dirs), rtol=0, atol=1e-14
    )


def test_cubesat_with_shared_vertices_is_non_manifold_but_exact_when_allowed():
    v, f = cubesat_mesh(shared_vertices=True)
    with pytest.raises(ValueError, match="non-manifold"):
        MeshGeometry.from_arrays(v, f, name="cubesat")
    geom = MeshGeometry.from_arrays(v, f, name="cubesat", allow_non_manifold=True)
    assert geom.non_manifold > 0 and not geom.closed.any()
    dirs = np.concatenate([_directions(7, 3000), _special_directions()])
    np.testing.assert_allclose(
        geom.effective_area(dirs), paper_cubesat().effective_area(dirs), rtol=1e-12, atol=0
    )


# --------------------------------------------------------------------------- properties
@pytest.mark.parametrize("name", ["torus", "cup", "wavy_sheet", "two_boxes"])
def test_symmetric_scale_free_and_batch_equals_single(name):
    geom = MESHES[name]()
    dirs = _directions(8, 100)  # >= the parallel threshold
    batch = geom.effective_area(dirs)
    single = np.array([geom.effective_area(u) for u in dirs])
    np.testing.assert_array_equal(batch, single)
    np.testing.assert_allclose(geom.effective_area(-dirs), batch, rtol=1e-12)
    np.testing.assert_allclose(geom.effective_area(dirs * 1e200), batch, rtol=1e-13)
    np.testing.assert_allclose(geom.effective_area(dirs * 1e-200), batch, rtol=1e-13)


def test_translation_moves_only_the_centroid():
    v, f = _l_prism()
    shift = np.array([0.7, -1.3, 2.1])
    a = MeshGeometry.from_arrays(v, f)
    b = MeshGeometry.from_arrays(v + shift, f)
    dirs = _directions(9, 200)
    np.testing.assert_allclose(b.effective_area(dirs), a.effective_area(dirs), rtol=1e-12)
    projected = shift - (dirs @ shift)[:, None] * dirs
    np.testing.assert_allclose(
        b.silhouette_centroid(dirs), a.silhouette_centroid(dirs) + projected, atol=1e-12
    )


@pytest.mark.parametrize("name", ["l_prism", "torus", "dish"])
def test_centroid_matches_shapely(name):
    from shapely import union_all
    from shapely.geometry import Polygon

    geom = MESHES[name]()
    for u in _directions(10, 5):
        a = np.array([1.0, 0, 0]) if abs(u[0]) < 0.9 else np.array([0, 1.0, 0])
        e1 = _unit(np.cross(u, a))
        e2 = np.cross(u, e1)
        tri = geom.vertices[geom.faces]
        shapes = [Polygon(np.stack([t @ e1, t @ e2], axis=1)) for t in tri]
        c = union_all([p for p in shapes if p.area > 0]).centroid
        want = c.x * e1 + c.y * e2
        np.testing.assert_allclose(geom.silhouette_centroid(u), want, atol=1e-9)


def _rotated(v: np.ndarray, w: np.ndarray, h: float) -> np.ndarray:
    """v^b after time h at body rate w with v^i fixed: v' = v x w (Rodrigues)."""
    th = np.linalg.norm(w) * h
    k = -w / np.linalg.norm(w)
    return v * np.cos(th) + np.cross(k, v) * np.sin(th) + k * (k @ v) * (1 - np.cos(th))


@pytest.mark.parametrize("name", ["torus", "cup", "wavy_sheet", "l_prism"])
def test_jacobian_matches_central_differences(name):
    geom = MESHES[name]()
    h = 1e-7
    for u in _directions(11, 6):
        g = geom.area_jacobian(u)
        assert abs(g @ u) < 1e-12 * geom.size**2
        fd = []
        for w in np.eye(3):
            s_plus = geom.effective_area(_rotated(u, w, h))
            s_minus = geom.effective_area(_rotated(u, w, -h))
            fd.append((s_plus - s_minus) / (2 * h))
        np.testing.assert_allclose(g, fd, rtol=0, atol=1e-6 * geom.size**2)


@pytest.mark.parametrize("name", ["torus", "cup", "wavy_sheet", "two_boxes"])
def test_jacobian_rate_matches_central_differences_of_the_jacobian(name):
    geom = MESHES[name]()
    h = 1e-6
    rng = np.random.default_rng(16)
    for u in _directions(17, 6):
        w = rng.normal(size=3)
        s, g, gdot = geom.area_derivatives(u, w)
        assert s == geom.effective_area(u)
        np.testing.assert_array_equal(g, geom.area_jacobian(u))
        np.testing.assert_array_equal(gdot, geom.area_jacobian_rate(u, w))
        fd = geom.area_jacobian(_rotated(u, w, h)) - geom.area_jacobian(_rotated(u, w, -h))
        np.testing.assert_allclose(gdot, fd / (2 * h), rtol=0, atol=1e-6 * geom.size**2)


def test_cubesat_mesh_jacobian_rate_equals_the_polygon_engine():
    geom = MESHES["cubesat"]()
    dirs = _directions(18, 2000)
    w = np.random.default_rng(19).normal(size=(2000, 3)) * 0.05
    np.testing.assert_allclose(
        geom.area_jacobian_rate(dirs, w), paper_cubesat().area_jacobian_rate(dirs, w), atol=1e-15
    )
    with pytest.raises(ValueError, match="w must have shape"):
        geom.area_jacobian_rate(dirs, w[:3])
    with pytest.raises(ValueError, match="w must be finite"):
        geom.area_jacobian_rate(dirs[0], [np.nan, 0, 0])


def test_edge_on_plate_has_no_area_and_a_bounded_centroid():
    geom = MESHES["plate"]()  # in the plane z = 0, centred at the origin
    for u in ([1.0, 0, 0], [0, 1.0, 0], [1.0, 1.0, 0], [1.0, 0.3, 0]):
        assert abs(geom.effective_area(np.array(u))) < 1e-15  # rounding, seen edge-on
        # no area to speak of: the centroid is only kept in the silhouette's bounding box
        c = geom.silhouette_centroid(np.array(u))
        assert np.linalg.norm(c) <= np.sqrt(2.0) + 1e-12 and abs(c @ u) < 1e-15
    assert geom.effective_area(np.array([0, 0, 1.0])) == pytest.approx(4.0, rel=1e-15)


def test_open_sheet_winding_does_not_matter():
    v, f = _grid_sheet(6, lambda x, y: 0.3 * x * y)
    flipped = f.copy()
    flipped[::3] = flipped[::3, ::-1]  # an inconsistently wound double-sided sheet
    a = MeshGeometry.from_arrays(v, f)
    b = MeshGeometry.from_arrays(v, flipped)
    dirs = _directions(12, 300)
    np.testing.assert_allclose(b.effective_area(dirs), a.effective_area(dirs), rtol=1e-13)
    np.testing.assert_allclose(b.area_jacobian(dirs), a.area_jacobian(dirs), atol=1e-13)


def test_patch_culling_gives_the_same_area_as_every_face_as_its_own_patch(monkeypatch):
    geom = MESHES["torus"]()
    dirs = _directions(13, 300)
    culled = geom.effective_area(dirs)
    monkeypatch.setattr(mesh_area, "patch_size_limit", lambda n: 1)
    single = MeshGeometry.from_arrays(geom.vertices, geom.faces)
    assert single.kernel_arrays.n_patches == single.n_faces
    assert geom.kernel_arrays.n_patches < geom.n_faces
    np.testing.assert_array_equal(single.effective_area(dirs), culled)


def test_bad_directions_raise():
    geom = MESHES["box"]()
    for bad in ([0.0, 0.0, 0.0], [np.nan, 1.0, 0.0], [np.inf, 0.0, 0.0]):
        with pytest.raises(ValueError, match="finite and non-zero"):
            geom.effective_area(np.array(bad))
    with pytest.raises(ValueError, match=r"v_body\[1\]"):
        geom.effective_area(np.array([[1.0, 0, 0], [0, 0, 0]]))
    with pytest.raises(ValueError, match="shape"):
        geom.effective_area(np.ones(4))
    assert geom.effective_area(np.zeros((0, 3))).shape == (0,)


def test_the_bench_meshes_are_closed_and_outward():
    from seff_gym.bench.mesh import icosphere, torus

    for (v, f), n_faces in ((icosphere(2), 320), (torus(12, 6), 144)):
        geom = MeshGeometry.from_arrays(v, f)
        assert geom.n_faces == n_faces and geom.is_closed and geom.n_components == 1
        assert trimesh.Trimesh(v, f, process=False).volume > 0
    geom = MeshGeometry.from_arrays(*icosphere(2))
    dirs = _directions(14, 50)
    want = 0.5 * np.abs(dirs @ geom.normals.T) @ geom.areas
    np.testing.assert_allclose(geom.effective_area(dirs), want, rtol=1e-12)


def test_the_input_arrays_are_copied_not_frozen():
    v, f = _l_prism()
    geom = MeshGeometry.from_arrays(v, f)
    assert v.flags.writeable and f.flags.writeable
    assert not geom.vertices.flags.writeable and not geom.edges.flags.writeable
    v[0] += 10.0  # the mesh keeps its own copy
    assert geom.vertices[0, 0] == 0.0
