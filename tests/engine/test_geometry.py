"""Satellite geometry: validation, mass model, loaders."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from seff_gym import Box, Plate, Satellite, paper_cubesat
from seff_gym.engine.geometry import polygon_normal_area

SQUARE = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float) * 0.1


def test_paper_cubesat_inertia_reproduces_table_1():
    sat = paper_cubesat()
    np.testing.assert_allclose(sat.inertia, np.diag([2.479167e-2, 0.895833e-2, 2.25e-2]), atol=1e-8)
    assert sat.mass == pytest.approx(3.0)
    np.testing.assert_allclose(sat.center_of_mass, [0.05 / 3, 0, 0], atol=1e-15)
    np.testing.assert_allclose(sat.panel_normal, [1, 0, 0])
    assert sat.n_polygons == 8


def test_box_faces_point_outward():
    box = Box(size=(0.1, 0.2, 0.3), center=(0.5, -0.2, 0.1))
    for face in box.polygons():
        n, area = polygon_normal_area(face)
        assert (face.mean(axis=0) - np.asarray(box.center)) @ n > 0
        assert area > 0


def test_plate_and_box_inertia_against_closed_forms():
    a, b, m = 0.3, 0.2, 2.0
    plate = Plate(
        [[0, -a / 2, -b / 2], [0, a / 2, -b / 2], [0, a / 2, b / 2], [0, -a / 2, b / 2]], mass=m
    )
    np.testing.assert_allclose(
        plate.inertia_about(np.zeros(3)),
        m / 12 * np.diag([a * a + b * b, b * b, a * a]),
        atol=1e-15,
    )
    # parallel-axis theorem
    box = Box(size=(0.1, 0.2, 0.3), mass=1.5, center=(0.1, 0, 0))
    i0 = box.inertia_about(np.zeros(3))
    assert i0[1, 1] == pytest.approx(1.5 / 12 * (0.01 + 0.09) + 1.5 * 0.01)
    # a non-convex L-shaped plate: inertia = sum of its two rectangles
    ell = Plate(
        np.array([[0, 0, 0], [2, 0, 0], [2, 1, 0], [1, 1, 0], [1, 2, 0], [0, 2, 0]]) * 0.1, mass=3.0
    )
    r1 = Plate(np.array([[0, 0, 0], [2, 0, 0], [2, 1, 0], [0, 1, 0]]) * 0.1, mass=2.0)
    r2 = Plate(np.array([[0, 1, 0], [1, 1, 0], [1, 2, 0], [0, 2, 0]]) * 0.1, mass=1.0)
    p = np.array([0.03, 0.07, 0.0])
    np.testing.assert_allclose(
        ell.inertia_about(p), r1.inertia_about(p) + r2.inertia_about(p), atol=1e-15
    )


@pytest.mark.parametrize(
    ("polygon", "message"),
    [
        (SQUARE[:2], "at least 3 vertices"),
        (np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0]], float), "zero area"),
        (np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0.2]], float), "not planar"),
        (np.array([[0, 0, 0], [1, 0, np.nan], [1, 1, 0]], float), "NaN or inf"),
        (np.array([[0, 0, 0], [1, 0, np.inf], [1, 1, 0]], float), "NaN or inf"),
        (np.ones((4, 2)), r"shape \(k, 3\)"),
    ],
)
def test_bad_polygons_name_the_polygon_and_the_fault(polygon, message):
    with pytest.raises(ValueError, match=rf"polygons\[1\].*{message}"):
        Satellite.from_polygons([SQUARE, polygon])


def test_bad_masses_and_bodies():
    with pytest.raises(ValueError, match="Plate.mass"):
        Plate(SQUARE, mass=-1.0)
    with pytest.raises(ValueError, match="Box.mass"):
        Box(size=(1, 1, 1), mass=float("nan"))
    with pytest.raises(ValueError, match="Box.size"):
        Box(size=(1, 0, 1))
    faces = Box(size=(0.1, 0.1, 0.1)).polygons()
    with pytest.raises(ValueError, match="body 0: faces do not close up"):
        Satellite.from_polygons(faces[:5], body=[0] * 5)
    flipped = [f[::-1] for f in faces]  # inward normals: closed but outside-in
    with pytest.raises(ValueError, match="body 0"):
        Satellite.from_polygons(flipped, body=[0] * 6)
    with pytest.raises(ValueError, match="inertia"):
        Satellite.from_polygons([SQUARE], inertia=np.diag([1.0, 1.0, 3.0]))
    with pytest.raises(ValueError, match="inertia"):
        Satellite.from_polygons([SQUARE], inertia=-np.eye(3))
    with pytest.raises(ValueError, match="satellite.inertia is None"):
        Satellite.from_polygons([SQUARE]).require_inertia()


def test_files_round_trip(tmp_path):
    spec = {
        "parts": [
            {"box": {"size": [0.1, 0.1, 0.15], "mass": 2.0}},
            {
                "plate": {
                    "vertices": [
                        [0.05, 0.05, -0.075],
                        [0.05, 0.2, -0.075],
                        [0.05, 0.2, 0.075],
                        [0.05, 0.05, 0.075],
                    ],
                    "mass": 0.5,
                }
            },
            {
                "plate": {
                    "vertices": [
                        [0.05, -0.2, -0.075],
                        [0.05, -0.05, -0.075],
                        [0.05, -0.05, 0.075],
                        [0.05, -0.2, 0.075],
                    ],
                    "mass": 0.5,
                }
            },
        ]
    }
    ref = paper_cubesat()
    u = np.random.default_rng(0).normal(size=(100, 3))
    (tmp_path / "sat.json").write_text(json.dumps(spec))
    import yaml

    (tmp_path / "sat.yaml").write_text(yaml.safe_dump(spec))
    for name in ("sat.json", "sat.yaml"):
        sat = Satellite.from_file(tmp_path / name)
        np.testing.assert_allclose(sat.inertia, ref.inertia, atol=1e-15)
        np.testing.assert_allclose(sat.effective_area(u), ref.effective_area(u), atol=1e-15)
    (tmp_path / "bad.yaml").write_text("parts:\n  - sphere: {radius: 1}\n")
    with pytest.raises(ValueError, match="unknown part kind 'sphere'"):
        Satellite.from_file(tmp_path / "bad.yaml")
    (tmp_path / "bad2.yaml").write_text("parts:\n  - box: {size: [1, 1, 1], colour: red}\n")
    with pytest.raises(ValueError, match=r"parts\[0\] \(box\)"):
        Satellite.from_file(tmp_path / "bad2.yaml")
    (tmp_path / "bad3.yaml").write_text("wings: 2\n")
    with pytest.raises(ValueError, match="unknown keys"):
        Satellite.from_file(tmp_path / "bad3.yaml")


# --------------------------------------------------------------------------- hostile input
BOW_TIE = [[0, 0, 0], [3, 0, 0], [0, 2, 0], [1, 3, 0]]  # edges 1 and 3 cross


@pytest.mark.parametrize(
    "polygon",
    [
        BOW_TIE,
        [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0.5, -0.5, 0], [0, 1, 0]],  # a spike through an edge
        [[0, 0, 0], [2, 0, 0], [2, 2, 0], [1, 0, 0], [0, 2, 0]],  # a vertex on an edge
    ],
)
def test_non_simple_polygons_are_refused(polygon):
    with pytest.raises(ValueError, match=r"polygons\[0\]: not simple"):
        Satellite.from_polygons([polygon])
    with pytest.raises(ValueError, match="not simple"):
        Plate(polygon)


def test_simple_non_convex_polygons_pass():
    star = [
        [np.cos(a) * r, np.sin(a) * r, 0.0]
        for a, r in zip(np.arange(10) * np.pi / 5, [0.15, 0.06] * 5, strict=True)
    ]
    comb = [
        [0, 0, 0],
        [3, 0, 0],
        [3, 1, 0],
        [2, 1, 0],
        [2, 0.2, 0],
        [1, 0.2, 0],
        [1, 1, 0],
        [0, 1, 0],
    ]
    sat = Satellite.from_polygons([star, comb])
    assert sat.n_polygons == 2


def test_numbers_must_be_numbers(tmp_path):
    with pytest.raises(ValueError, match=r"polygons\[0\]: vertices: expected numbers.*'0.1'"):
        Satellite.from_polygons([[["0.1", 0, 0], [1, 0, 0], [1, 1, 0]]])
    with pytest.raises(ValueError, match="Box.mass: expected a number"):
        Box(size=(1, 1, 1), mass="2.0")
    with pytest.raises(ValueError, match="Box.size: expected numbers"):
        Box(size=("1", 1, 1))
    with pytest.raises(ValueError, match="Box.center: expected numbers"):
        Box(size=(1, 1, 1), center=(0, True, 0))
    with pytest.raises(ValueError, match="inertia: expected numbers"):
        Satellite.from_polygons([SQUARE], inertia=["1", "1", "1"])
    (tmp_path / "s.yaml").write_text("parts:\n  - box: {size: ['0.1', 0.1, 0.1], mass: 1}\n")
    with pytest.raises(ValueError, match=r"s.yaml: parts\[0\].*Box.size: expected numbers"):
        Satellite.from_file(tmp_path / "s.yaml")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("polygons: 5\n", "polygons: expected a list"),
        ("parts: {box: 1}\n", "parts: expected a list"),
        ("parts:\n  - box: 3\n", r"parts\[0\] \(box\): expected a mapping"),
        ("parts:\n  - box: {size: [1, 1, 1]\n", "line 3: invalid YAML"),
        ("a: [1, 2\nb: 3\n", "line 2: invalid YAML"),
    ],
)
def test_bad_yaml_files_are_named(tmp_path, text, message):
    (tmp_path / "sat.yaml").write_text(text)
    with pytest.raises(ValueError, match=rf"sat.yaml: {message}"):
        Satellite.from_file(tmp_path / "sat.yaml")


def test_bad_json_names_the_file_and_line(tmp_path):
    (tmp_path / "sat.json").write_text('{"parts": [\n  {"box": {"size": [1, 1, 1],}}\n]}\n')
    with pytest.raises(ValueError, match=r"sat.json: line 2: invalid JSON"):
        Satellite.from_file(tmp_path / "sat.json")


def test_billion_laughs_is_refused_quickly(tmp_path):
    lines = ["a0: &a0 [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]"]
    for k in range(1, 10):
        prev = f"*a{k - 1}"
        lines.append(f"a{k}: &a{k} [{', '.join([prev] * 10)}]")
    lines.append("polygons: [*a9]")
    (tmp_path / "laughs.yaml").write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match="unknown keys"):  # the anchors' keys
        Satellite.from_file(tmp_path / "laughs.yaml")
    doc = "polygons:\n  - &a0 [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]\n"
    for k in range(1, 10):
        doc += f"  - &a{k} [{', '.join([f'*a{k - 1}'] * 10)}]\n"
    (tmp_path / "laughs2.yaml").write_text(doc)
    assert len(doc) < 1000
    import time

    t0 = time.perf_counter()
    with pytest.raises(ValueError, match=r"laughs2.yaml: satellite file: \d+ values.*MAX_VALUES"):
        Satellite.from_file(tmp_path / "laughs2.yaml")
    assert time.perf_counter() - t0 < 5.0  # linear in the document, not in its expansion


def test_oversized_file_is_refused(tmp_path, monkeypatch):
    from seff_gym.engine import geometry

    monkeypatch.setattr(geometry, "MAX_FILE_BYTES", 100)
    (tmp_path / "big.yaml").write_text("polygons: []\n" + "#" * 200 + "\n")
    with pytest.raises(ValueError, match="big.yaml: .*bytes, more than MAX_FILE_BYTES"):
        Satellite.from_file(tmp_path / "big.yaml")


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="POSIX FIFOs")
@pytest.mark.parametrize("name", ["sat.yaml", "sat.json", "sat.stl"])
def test_fifo_is_refused_before_it_is_opened(tmp_path, name):
    """Opening a FIFO for reading waits for a writer forever: it is refused by type."""
    os.mkfifo(tmp_path / name)
    with pytest.raises(ValueError, match=rf"{name}: not a regular file"):
        Satellite.from_file(tmp_path / name)


def _write(path, data):
    (path.write_bytes if isinstance(data, bytes) else path.write_text)(data)
    return path


BAD_FILES = [
    ("deep.yaml", "polygons: " + "[" * 100_000 + "]" * 100_000, "invalid YAML|nested too deeply"),
    ("deep.json", '{"polygons": ' + "[" * 100_000 + "]" * 100_000 + "}", "nested too deeply"),
    ("latin1.yaml", b"polygons: []\n# caf\xe9\n", r"not UTF-8 text \(byte 18"),
    (
        "aliases.yaml",  # 3 MB, 10^6 aliases, 9 M values once expanded
        "polygons:\n  - &a [[0,0,0],[1,0,0],[1,1,0]]\n"
        + ("  - [" + ",".join(["*a"] * 1000) + "]\n") * 1000,
        r"\d+ values once aliases are expanded, more than MAX_VALUES",
    ),
]


@pytest.mark.parametrize(("name", "data", "message"), BAD_FILES, ids=[b[0] for b in BAD_FILES])
def test_hostile_files_are_refused_naming_the_file(tmp_path, name, data, message):
    path = _write(tmp_path / name, data)
    with pytest.raises(ValueError, match=rf"{name}: .*({message})"):
        Satellite.from_file(path)


def test_a_folder_or_a_missing_file_is_named(tmp_path):
    with pytest.raises(ValueError, match="not a regular file"):
        Satellite.from_file(tmp_path)
    with pytest.raises(ValueError, match="nope.yaml: cannot read"):
        Satellite.from_file(tmp_path / "nope.yaml")


@pytest.mark.parametrize("s", [1e100, 1.0e4, -2e3])
def test_coordinates_beyond_the_stated_range_are_refused(s):
    """At 1e100 m the engine's products overflowed and S_eff came out 0 for the whole
    satellite; beyond MAX_COORDINATE (1 km) a polygon is refused by name."""
    from seff_gym.engine.geometry import MAX_COORDINATE

    assert abs(s) > MAX_COORDINATE
    with pytest.raises(ValueError, match=r"polygons\[1\]: a vertex coordinate .* MAX_COORDINATE"):
        Satellite.from_polygons([SQUARE, [[0, 0, s], [s, 0, s], [s, s, s]]])
    near = 0.9 * MAX_COORDINATE  # inside the range: exact, no overflow
    sat = Satellite.from_polygons([[[0, 0, near], [near, 0, near], [near, near, near]]])
    assert sat.effective_area([0, 0, 1]) == pytest.approx(0.5 * near**2, rel=1e-12)


def test_the_engine_entry_names_the_compiled_entry_and_its_buffers():
    """A polygon satellite that never shows more than grid_min regions takes the scan
    entry, one that may the grid entry, a mesh-engine satellite the mesh entry; each
    evaluates through its entry with the scratch the entry sizes, as from Python."""
    from seff_gym.engine.area import (
        NEED_GDOT,
        RESULT_G,
        RESULT_SEFF,
        eval_one,
        eval_one_scan,
    )

    rng = np.random.default_rng(0)
    sq = np.array([[-0.05, -0.05, 0.0], [0.05, -0.05, 0.0], [0.05, 0.05, 0.0], [-0.05, 0.05, 0.0]])
    plates = [
        sq @ np.linalg.qr(rng.normal(size=(3, 3)))[0] + rng.normal(size=3) * 0.2 for _ in range(40)
    ]
    many = Satellite.from_polygons(plates, np.diag([0.04, 0.05, 0.06]))
    v, w = np.array([0.3, -0.5, 0.8]), np.array([0.01, 0.02, -0.03])
    for sat, kind, entry_fn in ((paper_cubesat(), "scan", eval_one_scan), (many, "grid", eval_one)):
        entry = sat.engine_entry
        assert entry.kind == kind and entry is sat.engine_entry  # cached
        fwork, iwork = entry.scratch()
        assert fwork.shape == (entry.n_fwork,) and iwork.dtype == np.int64
        assert entry_fn(v, w, NEED_GDOT, entry.fgeo, entry.igeo, entry.tol, fwork, iwork)
        s, g, _ = sat.area_derivatives(v, w)
        assert fwork[-RESULT_SEFF] == s
        np.testing.assert_array_equal(fwork[fwork.size - RESULT_G : fwork.size - RESULT_G + 3], g)
    pytest.importorskip("trimesh")
    from seff_gym.gallery import gallery_satellite

    assert gallery_satellite("12u-dish").engine_entry.kind == "mesh"
