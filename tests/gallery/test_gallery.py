"""The gallery: files current, mass properties right, two engines agree, every env flies it."""

from __future__ import annotations

import numpy as np
import pytest

from seff_gym.gallery import GALLERY, gallery_file, gallery_satellite
from seff_gym.gallery.build import SATELLITES, build, mass_properties

trimesh = pytest.importorskip("trimesh")


def test_the_committed_files_are_what_the_builder_writes():
    assert set(GALLERY) == set(SATELLITES)
    assert build(check=True) == []


def test_the_builder_writes_atomically_into_a_folder(tmp_path):
    assert build(tmp_path) == [] and build(tmp_path, check=True) == []
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        f"{n}.{ext}" for n in GALLERY for ext in ("obj", "yaml")
    )


@pytest.mark.parametrize("name", GALLERY)
def test_mass_properties_match_an_independent_integration(name):
    """Boxes through trimesh's mass properties, sheets by the centroid rule on a fine
    subdivision of each triangle (error O(1/n^2))."""
    parts = SATELLITES[name][0]()
    mass, first, second = 0.0, np.zeros(3), np.zeros((3, 3))
    for p in parts:
        if p.closed:
            tm = trimesh.Trimesh(p.vertices, p.faces, process=False)
            tm.density = p.mass / tm.volume
            mp = tm.mass_properties
            c = np.asarray(mp.center_mass)
            # trimesh's inertia is about the part's centre of mass
            sec = (
                np.trace(mp.inertia) / 2 * np.eye(3)
                - np.asarray(mp.inertia)
                + p.mass * np.outer(c, c)
            )
        else:  # centroid rule on the n^2 equal sub-triangles of each face
            tri = p.vertices[p.faces]
            a, b = _subtriangle_centroids(40)
            pts = tri[:, None, 0] + a[None, :, None] * (tri[:, 1] - tri[:, 0])[:, None]
            pts = pts + b[None, :, None] * (tri[:, 2] - tri[:, 0])[:, None]
            edges = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
            area = 0.5 * np.linalg.norm(edges, axis=1)
            w = (p.mass * area / area.sum())[:, None] / a.size * np.ones(a.size)
            c = np.einsum("tp,tpi->i", w, pts) / p.mass
            sec = np.einsum("tp,tpi,tpj->ij", w, pts, pts)
        mass += p.mass
        first += p.mass * c
        second += sec
    com = first / mass
    about = second - mass * np.outer(com, com)
    inertia = np.trace(about) * np.eye(3) - about
    m, c, j = mass_properties(parts)
    assert m == pytest.approx(mass, rel=1e-12)
    np.testing.assert_allclose(c, com, atol=1e-3 * np.abs(parts[0].vertices).max())
    np.testing.assert_allclose(j, inertia, rtol=2e-3, atol=2e-3 * np.trace(inertia))
    sat = gallery_satellite(name)
    assert sat.mass == pytest.approx(m, rel=1e-11)
    np.testing.assert_allclose(sat.inertia, 0.5 * (j + j.T), rtol=1e-10, atol=1e-12 * np.trace(j))


def _subtriangle_centroids(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Barycentric (a, b) of the centroids of the n^2 equal sub-triangles of a triangle."""
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    lower = i + j <= n - 1
    upper = i + j <= n - 2
    a = np.concatenate([(i[lower] + 1 / 3) / n, (i[upper] + 2 / 3) / n])
    b = np.concatenate([(j[lower] + 1 / 3) / n, (j[upper] + 2 / 3) / n])
    return a, b


@pytest.mark.parametrize("name", GALLERY)
def test_the_polygon_and_the_mesh_engines_agree(name):
    from seff_gym.engine.mesh import satellite_mesh

    poly = gallery_satellite(name)
    mesh = satellite_mesh(gallery_file(name).with_suffix(".obj"))
    d = np.random.default_rng(7).normal(size=(300, 3))
    d = np.concatenate([d / np.linalg.norm(d, axis=1, keepdims=True), np.eye(3), -np.eye(3)])
    s = poly.effective_area(d)
    np.testing.assert_allclose(mesh.effective_area(d), s, rtol=1e-9, atol=1e-12 * s.max())
    lo, hi = poly.area_range
    assert 0 < lo < s.min() + 1e-12 and s.max() - 1e-12 < hi


@pytest.mark.parametrize("name", GALLERY)
def test_every_attitude_env_flies_a_gallery_satellite(name):
    import gymnasium as gym

    import seff_gym  # noqa: F401

    for env_id in ("seff_gym/SeffTracking-v0", "seff_gym/SeffSunTrackingFlight-v0"):
        env = gym.make(env_id, satellite=name)
        obs, info = env.reset(seed=1)
        for _ in range(5):
            obs, reward, term, trunc, info = env.step(env.action_space.sample())
        assert np.all(np.isfinite(obs)) and np.isfinite(reward)
        lo, hi = gallery_satellite(name).area_range
        assert lo - 1e-12 <= info["S_eff"] <= hi + 1e-12
        env.close()


def test_an_unknown_gallery_name_is_named():
    with pytest.raises(ValueError, match="unknown gallery name 'cube'"):
        gallery_file("cube")


def test_the_docs_page_shows_what_the_code_computes():
    """docs/gallery.md (python -m seff_gym.gallery.maps) against a fresh computation: its
    figures are printed to 2 decimals, which other CPUs reproduce (the ranges agree to
    ~1e-12 relative)."""
    from pathlib import Path

    from seff_gym.gallery.maps import gallery_rows, page

    docs = Path(__file__).resolve().parents[2] / "docs"
    assert (docs / "gallery.md").read_text() == page(gallery_rows())
    for name in GALLERY:
        assert (docs / "gallery" / f"{name}.png").stat().st_size > 10_000


def test_the_equal_area_grid_averages_to_cauchys_mean_projected_area():
    from seff_gym import Box, Satellite
    from seff_gym.gallery.maps import equal_area_grid

    az, z, dirs = equal_area_grid(120, 60)
    assert dirs.shape == (60, 120, 3) and az.shape == (120,) and z.shape == (60,)
    np.testing.assert_allclose(np.linalg.norm(dirs, axis=-1), 1.0)
    box = Satellite.from_parts([Box(size=(0.1, 0.2, 0.3), mass=1.0)])
    mean = box.effective_area(dirs.reshape(-1, 3)).mean()
    surface = 2 * (0.1 * 0.2 + 0.1 * 0.3 + 0.2 * 0.3)
    assert mean == pytest.approx(surface / 4, rel=2e-3)  # convex: mean projection = A / 4
