"""Self-intersection of triangle surfaces, and the density mass properties it guards."""

from __future__ import annotations

import numpy as np
import pytest

from seff_gym.engine.intersection import first_self_intersection
from seff_gym.engine.mesh import MeshGeometry, box_mesh, satellite_mesh

trimesh = pytest.importorskip("trimesh")


def _two(a, b):
    """Two triangles (3, 3) each as one mesh of their own vertices."""
    return np.concatenate([a, b]), np.array([[0, 1, 2], [3, 4, 5]])


TRIANGLE = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


@pytest.mark.parametrize(
    ("other", "crosses"),
    [
        # pierces the triangle's interior
        ([[0.2, 0.2, -0.5], [0.3, 0.2, 0.5], [0.25, 0.6, 0.5]], True),
        # crosses its edge x = 0 (half in, half out)
        ([[-0.3, 0.3, -0.5], [0.3, 0.3, -0.5], [0.0, 0.3, 0.5]], True),
        # above it, parallel
        ([[0.0, 0.0, 0.1], [1.0, 0.0, 0.1], [0.0, 1.0, 0.1]], False),
        # coplanar and overlapping: not a crossing
        ([[0.1, 0.1, 0.0], [0.9, 0.0, 0.0], [0.0, 0.9, 0.0]], False),
        # touches it at one vertex (not a shared index)
        ([[0.0, 0.0, 0.0], [-1.0, 0.0, 0.5], [0.0, -1.0, 0.5]], False),
        # passes its plane beside it
        ([[2.0, 2.0, -0.5], [2.5, 2.0, 0.5], [2.0, 2.5, 0.5]], False),
        # meets its plane in a segment that stops short of it
        ([[0.6, 0.6, -0.5], [0.9, 0.9, 0.5], [0.6, 0.9, 0.5]], False),
    ],
    ids=["pierces", "crosses_an_edge", "parallel", "coplanar", "vertex_touch", "beside", "short"],
)
def test_two_triangles(other, crosses):
    v, f = _two(TRIANGLE, np.array(other, float))
    assert (first_self_intersection(v, f) is not None) is crosses
    # the order of the faces does not matter
    assert (first_self_intersection(v, f[::-1]) is not None) is crosses


def test_closed_surfaces_that_do_not_cross():
    for tm in (
        trimesh.creation.icosphere(subdivisions=3),
        trimesh.creation.torus(1.0, 0.3, major_sections=24, minor_sections=12),
        trimesh.creation.box(extents=(0.1, 0.1, 0.15)),
    ):
        assert first_self_intersection(tm.vertices, tm.faces) is None


def test_a_sphere_pulled_through_itself_is_refused_for_density():
    # the north pole pulled through to below the south pole: its fan of faces crosses
    # the southern faces; one closed, consistently wound component
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=0.5)
    v = np.asarray(sphere.vertices).copy()
    v[int(np.argmax(v[:, 2]))] = [0.0, 0.0, -1.0]
    geom = MeshGeometry.from_arrays(v, sphere.faces, name="pulled")
    assert geom.is_closed and geom.n_components == 1
    assert first_self_intersection(geom.vertices, geom.faces) is not None
    with pytest.raises(
        ValueError, match=r"pulled: faces \d+ and \d+ of closed component\(s\) \[0\]"
    ):
        satellite_mesh(geom, density=2700.0)
    # S_eff does not care (the union of projections is the silhouette), and given mass
    # properties are taken as given
    sat = satellite_mesh(geom, mass=1.0, inertia=[0.1, 0.1, 0.1], center_of_mass=[0, 0, 0])
    assert sat.effective_area(np.array([1.0, 0.0, 0.0])) > 0


def test_interpenetrating_boxes_are_refused_but_touching_ones_are_not():
    def pair(offset):
        (va, fa), (vb, fb) = box_mesh((0.2, 0.2, 0.2)), box_mesh((0.2, 0.2, 0.2), offset)
        return MeshGeometry.from_arrays(np.concatenate([va, vb]), np.concatenate([fa, fb + 8]))

    with pytest.raises(ValueError, match=r"closed component\(s\) \[0, 1\] cross each other"):
        satellite_mesh(pair((0.1, 0.05, 0.03)), density=1000.0)
    # face to face: no region counted twice; the mass is the two boxes'
    touching = satellite_mesh(pair((0.2, 0.0, 0.0)), density=1000.0)
    assert touching.mass == pytest.approx(2 * 1000.0 * 0.2**3, rel=1e-12)
