"""Triangle meshes: loading (OBJ, STL, PLY, glTF), validation errors, mass properties."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from seff_gym import Box, Satellite, paper_cubesat
from seff_gym.engine.mesh import (
    EDGE_A,
    EDGE_B,
    EDGE_FACE1,
    EDGE_FACE2,
    EDGE_FACE2_SIGN,
    MeshGeometry,
    box_mesh,
    load_mesh,
    paper_cubesat_mesh,
    satellite_mesh,
)

trimesh = pytest.importorskip("trimesh")


def _box(extents=(0.1, 0.1, 0.15)):
    b = trimesh.creation.box(extents=extents)
    return np.asarray(b.vertices), np.asarray(b.faces)


def _cubesat_scene():
    """The paper's CubeSat as three parts (hull, two panels) of a trimesh Scene."""
    scene = trimesh.Scene()
    scene.add_geometry(trimesh.creation.box(extents=(0.10, 0.10, 0.15)), geom_name="hull")
    for name, (y0, y1) in (("panel_plus", (0.05, 0.20)), ("panel_minus", (-0.20, -0.05))):
        q = [[0.05, y0, -0.075], [0.05, y1, -0.075], [0.05, y1, 0.075], [0.05, y0, 0.075]]
        panel = trimesh.Trimesh(q, [[0, 1, 2], [0, 2, 3]], process=False)
        scene.add_geometry(panel, geom_name=name)
    return scene


def _directions(seed, n):
    d = np.random.default_rng(seed).normal(size=(n, 3))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


# --------------------------------------------------------------------------- structure
def test_edge_table_of_a_box():
    v, f = _box()
    geom = MeshGeometry.from_arrays(v, f, name="box")
    assert geom.n_faces == 12 and geom.n_components == 1 and geom.is_closed
    assert geom.edges.shape == (18, 5)
    for a, b, f1, f2, sign in geom.edges:
        assert f2 >= 0 and sign == -1  # closed and consistently wound
        for face, (p, q) in ((f1, (a, b)), (f2, (b, a))):  # face1 runs a->b, face2 b->a
            ring = list(geom.faces[face])
            assert ring[(ring.index(p) + 1) % 3] == q
    np.testing.assert_allclose(np.linalg.norm(geom.normals, axis=1), 1.0)
    assert geom.areas.sum() == pytest.approx(2 * (0.01 + 0.015 + 0.015))


def test_components_open_and_closed():
    v, f = _box()
    sheet_v = np.array([[1.0, 0, 0], [2.0, 0, 0], [2.0, 1.0, 0], [1.0, 1.0, 0]])
    geom = MeshGeometry.from_arrays(
        np.concatenate([v, sheet_v]), np.concatenate([f, [[8, 9, 10], [8, 10, 11]]])
    )
    np.testing.assert_array_equal(geom.closed, [True, False])
    np.testing.assert_array_equal(geom.component, [0] * 12 + [1, 1])
    boundary = geom.edges[geom.edges[:, EDGE_FACE2] < 0]
    assert len(boundary) == 4 and np.all(boundary[:, EDGE_FACE2_SIGN] == 0)
    assert set(boundary[:, EDGE_FACE1]) == {12, 13}
    assert {(int(a), int(b)) for a, b in boundary[:, [EDGE_A, EDGE_B]]} == {
        (8, 9),
        (9, 10),
        (10, 11),
        (11, 8),
    }
    assert not geom.is_closed


def test_box_mesh_and_the_paper_cubesat_mesh():
    v, f = box_mesh((0.3, 0.2, 0.1), center=(1.0, 2.0, 3.0))
    tm = trimesh.Trimesh(v, f, process=False)
    assert tm.is_watertight and tm.is_winding_consistent
    assert tm.volume == pytest.approx(0.3 * 0.2 * 0.1, rel=1e-12)  # outward normals
    np.testing.assert_allclose(tm.center_mass, [1.0, 2.0, 3.0])
    geom = paper_cubesat_mesh()
    np.testing.assert_array_equal(geom.closed, [True, False, False])
    dirs = _directions(3, 500)
    np.testing.assert_allclose(
        geom.effective_area(dirs), paper_cubesat().effective_area(dirs), rtol=1e-12
    )


# --------------------------------------------------------------------------- files
@pytest.mark.parametrize("ext", ["obj", "glb", "ply", "stl"])
def test_files_load_with_their_parts(tmp_path, ext):
    scene = _cubesat_scene()
    path = tmp_path / f"cubesat.{ext}"
    data = scene.export(file_type=ext)
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    dirs = np.concatenate([_directions(1, 500), np.eye(3)])
    want = paper_cubesat().effective_area(dirs)
    if ext in ("ply", "stl"):  # one part: the panels' edges are the hull's (non-manifold)
        with pytest.raises(ValueError, match=rf"cubesat\.{ext}: non-manifold"):
            load_mesh(path)
        geom = load_mesh(path, allow_non_manifold=True)
    else:  # OBJ objects and glTF nodes stay separate parts
        geom = load_mesh(path)
        np.testing.assert_array_equal(np.sort(geom.closed), [False, False, True])
    # glTF and binary STL/PLY store float32 coordinates: the shape moves by ~1e-8
    rtol = 1e-12 if ext == "obj" else 1e-6
    np.testing.assert_allclose(geom.effective_area(dirs), want, rtol=rtol)
    assert geom.name == str(path)


def test_trimesh_objects_and_units(tmp_path):
    geom = load_mesh(_cubesat_scene())
    u = np.array([0.3, -0.5, 0.8])
    want = paper_cubesat().effective_area(u)
    assert geom.effective_area(u) == pytest.approx(want, rel=1e-12)
    in_cm = _cubesat_scene()
    in_cm.apply_scale(100.0)
    assert load_mesh(in_cm, units="cm").effective_area(u) == pytest.approx(want, rel=1e-12)
    mm = trimesh.creation.box(extents=(100.0, 100.0, 150.0))
    path = tmp_path / "hull_mm.stl"
    mm.export(path)
    box_area = load_mesh(path, units="mm").effective_area(u)
    hull = MeshGeometry.from_arrays(*_box())
    assert box_area == pytest.approx(hull.effective_area(u), rel=1e-12)


# --------------------------------------------------------------------------- errors
def test_not_a_mesh_or_empty(tmp_path):
    junk = tmp_path / "junk.obj"
    junk.write_text("hello, this is no mesh\n")
    with pytest.raises(ValueError, match=r"junk\.obj: not a triangle mesh, or an empty one"):
        load_mesh(junk)
    empty = tmp_path / "empty.stl"
    empty.write_bytes(b"")
    with pytest.raises(ValueError, match=r"empty\.stl: empty file"):
        load_mesh(empty)
    odd = tmp_path / "data.xyz"
    odd.write_text("hello")
    with pytest.raises(ValueError, match=r"data\.xyz: not a mesh file trimesh can read"):
        load_mesh(odd)
    with pytest.raises(ValueError, match="no such file"):
        load_mesh(tmp_path / "missing.obj")
    with pytest.raises(ValueError, match="expected a file path or a trimesh"):
        load_mesh(42)
    with pytest.raises(ValueError, match="mesh: empty mesh"):
        MeshGeometry.from_arrays(np.zeros((0, 3)), np.zeros((0, 3), int))


def test_nan_vertices(tmp_path):
    path = tmp_path / "nan.obj"
    path.write_text("v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(ValueError, match=r"nan\.obj: vertices 0 are NaN or inf"):
        load_mesh(path)
    v, f = _box()
    v = v.copy()
    v[3, 1] = np.inf
    with pytest.raises(ValueError, match="hull: vertices 3 are NaN or inf"):
        MeshGeometry.from_arrays(v, f, name="hull")


def test_degenerate_faces():
    v, f = _box()
    f = np.concatenate([f, [[0, 0, 1]]])
    with pytest.raises(ValueError, match="degenerate faces 12"):
        MeshGeometry.from_arrays(v, f)
    line = np.array([[0.0, 0, 0], [1.0, 0, 0], [2.0, 0, 0]])  # collinear: zero area
    with pytest.raises(ValueError, match="degenerate faces 0 .zero area"):
        MeshGeometry.from_arrays(line, [[0, 1, 2]])


def test_non_manifold_edge():
    v = np.array([[0.0, 0, 0], [1.0, 0, 0], [0, 1.0, 0], [0, -1.0, 0], [0, 0, 1.0]])
    f = [[0, 1, 2], [1, 0, 3], [0, 1, 4]]  # edge (0, 1) in three faces
    with pytest.raises(ValueError, match=r"fin: non-manifold mesh: 1 edges .* by 3"):
        MeshGeometry.from_arrays(v, f, name="fin")
    geom = MeshGeometry.from_arrays(v, f, allow_non_manifold=True)
    assert geom.non_manifold == 1 and not geom.closed.any()
    assert len(geom.edges) == 8  # edge (0, 1) as two rows: a pair and a lone face


def test_inconsistent_winding_in_a_closed_component():
    v, f = _box()
    f = f.copy()
    f[5] = f[5, ::-1]
    with pytest.raises(ValueError, match="hull: inconsistent winding in closed component 0"):
        MeshGeometry.from_arrays(v, f, name="hull")


def test_bad_arrays():
    v, f = _box()
    with pytest.raises(ValueError, match="outside 0..7"):
        MeshGeometry.from_arrays(v, np.concatenate([f, [[0, 1, 8]]]))
    with pytest.raises(ValueError, match=r"shape \(F, 3\)"):
        MeshGeometry.from_arrays(v, f[:, :2])
    with pytest.raises(ValueError, match="integer vertex ids"):
        MeshGeometry.from_arrays(v, f.astype(float))
    with pytest.raises(ValueError, match=r"shape \(V, 3\)"):
        MeshGeometry.from_arrays(v[:, :2], f)
    with pytest.raises(ValueError, match="must be numeric"):
        MeshGeometry.from_arrays(v.astype(str), f)


def test_size_limits(tmp_path):
    v, f = _box()
    with pytest.raises(ValueError, match="hull: 12 faces, more than the limit max_faces = 10"):
        MeshGeometry.from_arrays(v, f, name="hull", max_faces=10)
    path = tmp_path / "hull.stl"
    trimesh.Trimesh(v, f).export(path)
    size = path.stat().st_size
    with pytest.raises(ValueError, match=rf"hull\.stl: {size} bytes, more than the limit"):
        load_mesh(path, max_bytes=size - 1)
    with pytest.raises(ValueError, match=r"hull\.stl: 12 faces, more than the limit"):
        load_mesh(path, max_faces=11)
    assert load_mesh(path, max_bytes=size, max_faces=12).n_faces == 12


def test_unknown_units():
    with pytest.raises(ValueError, match="unknown length unit 'yards'"):
        load_mesh(_cubesat_scene(), units="yards")


def test_missing_trimesh_names_the_extra(monkeypatch, tmp_path):
    path = tmp_path / "hull.stl"
    trimesh.Trimesh(*_box()).export(path)
    monkeypatch.setitem(sys.modules, "trimesh", None)  # import trimesh now fails
    with pytest.raises(ImportError, match=r'pip install "seff-gym\[mesh\]"'):
        load_mesh(path)
    geom = MeshGeometry.from_arrays(*_box())  # arrays need no trimesh
    assert geom.effective_area(np.array([0.0, 0.0, 1.0])) == pytest.approx(0.01, rel=1e-15)


# --------------------------------------------------------------------------- satellites
def test_mass_properties_from_a_density_match_the_box():
    density = 2.0 / (0.1 * 0.1 * 0.15)
    sat = satellite_mesh(_cubesat_scene(), density=density)  # panels: no volume, no mass
    box = Box(size=(0.1, 0.1, 0.15), mass=2.0)
    assert sat.mass == pytest.approx(2.0, rel=1e-12)
    np.testing.assert_allclose(sat.center_of_mass, 0.0, atol=1e-15)
    np.testing.assert_allclose(sat.inertia, box.inertia_about(np.zeros(3)), rtol=1e-12)
    shifted = trimesh.creation.box(extents=(0.1, 0.1, 0.15))
    shifted.apply_translation([0.2, 0.0, 0.0])
    shifted.invert()  # inside out: turned outward for the mass properties
    sat2 = satellite_mesh(shifted, density=density, mass=3.0)
    assert sat2.mass == 3.0  # given values override the computed ones
    np.testing.assert_allclose(sat2.center_of_mass, [0.2, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(sat2.inertia, box.inertia_about(np.zeros(3)), rtol=1e-12)


def test_given_mass_properties_and_the_missing_ones():
    inertia = np.diag([2.479e-2, 0.896e-2, 2.250e-2])
    sat = satellite_mesh(_cubesat_scene(), mass=3.0, inertia=inertia, center_of_mass=[0, 0, 0])
    np.testing.assert_array_equal(sat.require_inertia(), inertia)
    with pytest.raises(ValueError, match="missing inertia, center_of_mass"):
        satellite_mesh(_cubesat_scene(), mass=3.0)
    only_shape = satellite_mesh(_cubesat_scene())
    assert only_shape.inertia is None
    with pytest.raises(ValueError, match="no inertia"):
        only_shape.require_inertia()
    with pytest.raises(ValueError, match="density must be finite and > 0"):
        satellite_mesh(_cubesat_scene(), density=-1.0)
    sheet = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], process=False)
    with pytest.raises(ValueError, match="density= needs a closed component"):
        satellite_mesh(sheet, density=1000.0)


def test_mesh_satellite_and_its_polygon_satellite_agree_with_the_paper():
    sat = satellite_mesh(_cubesat_scene(), mass=3.0, inertia=[2.4e-2, 0.9e-2, 2.2e-2],
                         center_of_mass=[0.0, 0.0, 0.0])  # fmt: skip
    dirs = _directions(2, 300)
    want = paper_cubesat().effective_area(dirs)
    np.testing.assert_allclose(sat.effective_area(dirs), want, rtol=1e-12)
    poly = sat.to_satellite()
    np.testing.assert_allclose(poly.effective_area(dirs), want, rtol=1e-12)
    assert poly.mass == 3.0
    np.testing.assert_array_equal(poly.inertia, sat.inertia)
    np.testing.assert_allclose(
        sat.area_jacobian(dirs), paper_cubesat().area_jacobian(dirs), atol=1e-14
    )


# --------------------------------------------------------------------------- Satellite.from_mesh
def test_from_mesh_makes_convex_closed_parts_bodies_and_equals_the_paper():
    paper = paper_cubesat()
    sat = Satellite.from_mesh(_cubesat_scene(), mass=3.0, inertia=paper.inertia,
                              center_of_mass=[0.0, 0.0, 0.0])  # fmt: skip
    # the hull's 12 triangles are one closed convex body, the panels' 4 two-sided plates
    assert sat.n_polygons == 16
    assert sorted(np.unique(sat.body, return_counts=True)[1].tolist()) == [4, 12]
    dirs = np.concatenate([_directions(3, 400), np.eye(3), -np.eye(3)])
    np.testing.assert_allclose(sat.effective_area(dirs), paper.effective_area(dirs), rtol=1e-12)
    w = np.random.default_rng(4).normal(size=(len(dirs), 3))
    for got, want in zip(
        sat.area_derivatives(dirs, w), paper.area_derivatives(dirs, w), strict=True
    ):
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(sat.silhouette_centroid(dirs), paper.silhouette_centroid(dirs),
                               atol=1e-12)  # fmt: skip


def test_from_mesh_turns_an_inside_out_box_outward_and_keeps_a_concave_one_as_plates():
    v, f = box_mesh((0.2, 0.1, 0.3))
    inside_out = Satellite.from_mesh(MeshGeometry.from_arrays(v, f[:, ::-1]))
    assert np.all(inside_out.body == 0)
    dirs = _directions(5, 200)
    # a convex solid: S = 1/2 sum_i |n_i . u| A_i
    want = np.abs(dirs) @ [0.1 * 0.3, 0.2 * 0.3, 0.2 * 0.1]
    np.testing.assert_allclose(inside_out.effective_area(dirs), want, rtol=1e-12)
    # an L-shaped prism: closed but not convex -> two-sided plates, the same S_eff
    geom = MeshGeometry.from_arrays(*_l_prism(), name="L")
    assert geom.is_closed
    ell = Satellite.from_mesh(geom)
    assert np.all(ell.body == -1)
    np.testing.assert_allclose(ell.effective_area(dirs), geom.effective_area(dirs), rtol=1e-11)
    # seen along z it is the L (3 unit squares of 0.1 m), along x a 0.2 x 0.1 rectangle
    np.testing.assert_allclose(ell.effective_area(np.eye(3)), [0.02, 0.02, 0.03], rtol=1e-12)


def _l_prism():
    """A closed L-shaped prism (outline (0,0) (2,0) (2,1) (1,1) (1,2) (0,2) x 0.1 m, 0.1 m
    tall), faces wound outward."""
    xy = 0.1 * np.array([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)], float)
    v = np.concatenate([np.c_[xy, np.zeros(6)], np.c_[xy, np.full(6, 0.1)]])
    cap = [(0, 1, 2), (0, 2, 3), (0, 3, 4), (0, 4, 5)]  # counter-clockwise seen from +z
    faces = [(c, b, a) for a, b, c in cap] + [(a + 6, b + 6, c + 6) for a, b, c in cap]
    for i in range(6):
        j = (i + 1) % 6
        faces += [(i, j, j + 6), (i, j + 6, i + 6)]
    return v, np.array(faces)


def test_from_mesh_needs_complete_mass_properties_and_a_small_enough_mesh():
    with pytest.raises(ValueError, match="missing inertia, center_of_mass"):
        Satellite.from_mesh(_cubesat_scene(), mass=3.0)
    with pytest.raises(ValueError, match="more than max_faces = 10"):
        Satellite.from_mesh(_cubesat_scene(), max_faces=10)
    bare = Satellite.from_mesh(_cubesat_scene())
    with pytest.raises(ValueError, match="inertia"):
        bare.require_inertia()


def test_geometry_files_name_a_mesh(tmp_path):
    paper = paper_cubesat()
    (tmp_path / "parts").mkdir()
    _cubesat_scene().export(str(tmp_path / "parts" / "cubesat.obj"))
    inertia = paper.inertia.tolist()
    (tmp_path / "sat.yaml").write_text(
        "mesh:\n  file: parts/cubesat.obj\n  mass: 3.0\n  center_of_mass: [0, 0, 0]\n"
        f"  inertia: {inertia}\npanel_normal: [1, 0, 0]\n"
    )
    sat = Satellite.from_file(tmp_path / "sat.yaml")
    dirs = _directions(6, 200)
    np.testing.assert_allclose(sat.effective_area(dirs), paper.effective_area(dirs), rtol=1e-12)
    np.testing.assert_array_equal(sat.inertia, paper.inertia)
    # units, density and a bare mesh file
    _cubesat_scene().apply_scale(1000.0).export(str(tmp_path / "mm.obj"))
    (tmp_path / "dense.json").write_text(
        '{"mesh": {"file": "mm.obj", "units": "mm", "density": 2700}}'
    )
    dense = Satellite.from_file(tmp_path / "dense.json")
    assert dense.mass == pytest.approx(2700 * 0.1 * 0.1 * 0.15)
    np.testing.assert_allclose(dense.effective_area(dirs), paper.effective_area(dirs), rtol=1e-9)
    assert Satellite.from_file(tmp_path / "mm.obj").inertia is None
    for text, match in (
        ("mesh: {file: parts/cubesat.obj, colour: red}", r"mesh: unknown keys \['colour'\]"),
        ("mesh: {file: parts/cubesat.obj}\nparts: []", r"remove \['parts'\]"),
        ("mesh: [1, 2]", "mesh: expected a file name or a mapping"),
        ("mesh: {file: nowhere.stl}", "nowhere.stl: no such file"),
        ("mesh: {file: parts/cubesat.obj, mass: 1.0}", "missing inertia, center_of_mass"),
    ):
        (tmp_path / "bad.yaml").write_text(text)
        with pytest.raises(ValueError, match=match):
            Satellite.from_file(tmp_path / "bad.yaml")


def test_mesh_vertices_beyond_the_coordinate_range_are_refused():
    """A mesh in the wrong unit (micrometres read as metres) is refused by name."""
    v, f = _box()
    with pytest.raises(ValueError, match=r"vertices .* beyond MAX_COORDINATE"):
        MeshGeometry(v * 1e6, f, name="huge")
    with pytest.raises(ValueError, match=r"beyond MAX_COORDINATE"):
        load_mesh(trimesh.Trimesh(v * 1e5, f, process=False))


# --------------------------------------------------------------------------- the engine
def test_a_mesh_satellite_evaluates_with_either_engine_to_rounding():
    paper = paper_cubesat()
    sats = {
        engine: Satellite.from_mesh(
            _cubesat_scene(),
            mass=3.0,
            inertia=paper.inertia,
            center_of_mass=[0.0, 0.0, 0.0],
            engine=engine,
        )  # fmt: skip
        for engine in ("polygon", "mesh")
    }
    assert sats["mesh"].engine == "mesh" and sats["mesh"].mesh is not None
    assert sats["polygon"].engine == "polygon" and sats["polygon"].mesh is not None
    # random directions: G and G' are one-sided on the switching surfaces (a face edge-on,
    # such as along a body axis), where the two engines may take different sides
    dirs = _directions(6, 300)
    w = np.random.default_rng(7).normal(size=dirs.shape)
    for got, want in zip(
        sats["mesh"].area_derivatives(dirs, w), paper.area_derivatives(dirs, w), strict=True
    ):
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(sats["mesh"].effective_area(dirs), paper.effective_area(dirs),
                               rtol=1e-12)  # fmt: skip
    np.testing.assert_allclose(sats["mesh"].silhouette_centroid(dirs),
                               paper.silhouette_centroid(dirs), atol=1e-12)  # fmt: skip
    np.testing.assert_allclose(sats["mesh"].area_jacobian(dirs), paper.area_jacobian(dirs),
                               atol=1e-14)  # fmt: skip
    rate = sats["mesh"].area_jacobian_rate(dirs, w)
    np.testing.assert_allclose(rate, paper.area_jacobian_rate(dirs, w), rtol=1e-9, atol=1e-14)
    # the achievable range, searched with each engine
    np.testing.assert_allclose(sats["mesh"].area_range, paper.area_range, rtol=1e-12)
    # scaling keeps the mesh and the engine
    half = sats["mesh"].scaled(0.5)
    assert half.engine == "mesh"
    np.testing.assert_allclose(half.effective_area(dirs), 0.25 * paper.effective_area(dirs),
                               rtol=1e-12)  # fmt: skip


def test_the_mesh_engine_mode_id_changes_exactly_when_a_face_turns_edge_on():
    sat = Satellite.from_mesh(MeshGeometry.from_arrays(*box_mesh((0.2, 0.1, 0.3))),
                              engine="mesh")  # fmt: skip
    # inside one octant every face keeps its side: one mode; crossing x = 0 changes it
    inside = np.array([[0.3, 0.5, 0.8], [0.31, 0.52, 0.79], [0.6, 0.2, 0.3]])
    modes = sat.visibility_mode(inside)
    assert modes.dtype == np.int64 and len(set(modes.tolist())) == 1
    assert sat.visibility_mode(np.array([-0.3, 0.5, 0.8])) != modes[0]
    assert isinstance(sat.visibility_mode(np.array([0.3, 0.5, 0.8])), int)
    with pytest.raises(ValueError, match="v_body"):
        sat.visibility_mode(np.zeros(3))


def test_the_engine_is_chosen_by_size_or_given_and_checked():
    small = Satellite.from_mesh(_cubesat_scene())
    assert small.engine == "polygon"  # 16 faces: the polygon engine is as fast
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=0.3)  # 320 faces
    big = Satellite.from_mesh(sphere)
    assert big.engine == "mesh"
    # a convex body: S = pi r^2 up to the facets, the same on either engine
    dirs = _directions(8, 50)
    as_polygons = Satellite.from_mesh(sphere, engine="polygon")
    np.testing.assert_allclose(big.effective_area(dirs), as_polygons.effective_area(dirs),
                               rtol=1e-12)  # fmt: skip
    with pytest.raises(ValueError, match="engine must be 'auto' or one of"):
        Satellite.from_mesh(sphere, engine="gpu")
    with pytest.raises(ValueError, match="engine='mesh' needs the satellite's mesh"):
        Satellite(paper_cubesat().polygons, paper_cubesat().body, engine="mesh")
    with pytest.raises(ValueError, match="engine must be one of"):
        Satellite(paper_cubesat().polygons, paper_cubesat().body, engine="fast")
