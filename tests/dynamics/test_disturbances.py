"""Aerodynamic torque against independent oracles built with shapely."""

from __future__ import annotations

import numpy as np
import pytest

shapely = pytest.importorskip("shapely")
from shapely.geometry import Polygon  # noqa: E402
from shapely.ops import unary_union  # noqa: E402

from seff_gym import paper_cubesat  # noqa: E402
from seff_gym.dynamics.disturbances import (  # noqa: E402
    SOLAR_PRESSURE_1AU,
    AerodynamicsConfig,
    SolarPressureConfig,
    aerodynamic_wrench,
    solar_pressure_wrench,
)

RHO, CD, SPEED = 3e-12, 2.2, 7.67e3


def _basis(v):
    v = v / np.linalg.norm(v)
    a = np.cross(v, [1.0, 0.0, 0.0] if abs(v[0]) < 0.9 else [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    return v, a, np.cross(v, a)


def _projected(sat, v):
    v, e1, e2 = _basis(v)
    polys = [Polygon(np.column_stack([p @ e1, p @ e2])) for p in sat.polygons]
    return v, e1, e2, [p for p in polys if p.area > 1e-14]


def _union_centroid(sat, v):
    """Oracle 1: area and centroid of shapely's union of the projected faces (3D)."""
    v, e1, e2, polys = _projected(sat, v)
    u = unary_union(polys)
    return u.area, u.centroid.x * e1 + u.centroid.y * e2


def _sampled_torque(sat, v, r_cm, n=500):
    """Oracle 2: sum (x - r_cm) x dF over a pixel grid of the silhouette (no union, no
    centroid), dF = -1/2 rho C_D V^2 v dA on every pixel covered by some projected face."""
    v, e1, e2, polys = _projected(sat, v)
    xs = np.concatenate([np.asarray(p.exterior.coords) for p in polys])
    lo, hi = xs.min(axis=0), xs.max(axis=0)
    gx = np.linspace(lo[0], hi[0], n + 1)
    gy = np.linspace(lo[1], hi[1], n + 1)
    cx, cy = np.meshgrid(0.5 * (gx[1:] + gx[:-1]), 0.5 * (gy[1:] + gy[:-1]))
    cx, cy = cx.ravel(), cy.ravel()
    covered = np.zeros(cx.size, bool)
    for p in polys:
        covered |= shapely.contains_xy(p, cx, cy)
    da = (gx[1] - gx[0]) * (gy[1] - gy[0])
    pts = cx[covered, None] * e1 + cy[covered, None] * e2
    df = -0.5 * RHO * CD * SPEED**2 * v * da
    return np.cross(pts - r_cm, df).sum(axis=0), covered.sum() * da


DIRECTIONS = [
    [1.0, 0.0, 0.0],
    [0.986, 0.014, 0.166],  # near the S_eff maximum
    [0.3, 0.8, 0.5],
    [-0.6, 0.2, 0.77],
    [0.1, -0.95, 0.3],
]


@pytest.mark.parametrize("v", DIRECTIONS)
def test_torque_matches_the_pressure_integral(v):
    sat = paper_cubesat()
    v = np.asarray(v) / np.linalg.norm(v)
    area, c = _union_centroid(sat, v)
    assert area == pytest.approx(float(sat.effective_area(v)), rel=1e-9)
    cfg = AerodynamicsConfig(center_of_mass_offset=(0.004, -0.003, 0.01))
    r_cm = sat.center_of_mass + np.asarray(cfg.center_of_mass_offset)
    force, tau = aerodynamic_wrench(RHO, CD, area, SPEED, v, c, r_cm)
    np.testing.assert_allclose(force, -0.5 * RHO * CD * area * SPEED**2 * v, rtol=1e-14)
    tau_grid, area_grid = _sampled_torque(sat, v, r_cm)
    assert area_grid == pytest.approx(area, rel=5e-3)
    scale = np.linalg.norm(force) * 0.2  # |F| times the satellite's size
    np.testing.assert_allclose(tau, tau_grid, atol=1e-3 * scale)  # grid error ~2e-4
    assert np.linalg.norm(tau) > 0.01 * scale  # a real lever arm: the check is not vacuous


def test_no_torque_with_the_centre_of_mass_on_the_flow_line():
    sat = paper_cubesat()
    v = np.array([0.3, 0.8, 0.5]) / np.linalg.norm([0.3, 0.8, 0.5])
    area, c = _union_centroid(sat, v)
    for s in (-0.1, 0.0, 0.05):
        force, tau = aerodynamic_wrench(RHO, CD, area, SPEED, v, c, c + s * v)
        assert np.linalg.norm(tau) < 1e-14 * 0.2 * np.linalg.norm(force)  # round-off only
    # moving the centre of pressure along the flow changes nothing either
    _, t1 = aerodynamic_wrench(RHO, CD, area, SPEED, v, c, sat.center_of_mass)
    _, t2 = aerodynamic_wrench(RHO, CD, area, SPEED, v, c + 0.3 * v, sat.center_of_mass)
    np.testing.assert_allclose(t1, t2, rtol=1e-12, atol=1e-25)
    assert np.linalg.norm(t1) > 0


def test_drag_opposes_the_velocity_and_scales_with_density():
    f1, _ = aerodynamic_wrench(1e-12, CD, 0.05, SPEED, [0, 1, 0], [0, 0, 0], [0, 0, 0])
    f2, _ = aerodynamic_wrench(2e-12, CD, 0.05, SPEED, [0, 1, 0], [0, 0, 0], [0, 0, 0])
    assert f1[1] < 0 and f1[0] == f1[2] == 0.0
    np.testing.assert_allclose(f2, 2 * f1, rtol=1e-15)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"drag_coefficient": 0.0}, "drag_coefficient"),
        ({"drag_coefficient": float("nan")}, "drag_coefficient"),
        ({"center_of_mass_offset": (0.0, float("nan"), 0.0)}, "center_of_mass_offset"),
        ({"center_of_mass_offset": (0.0, 0.0)}, "center_of_mass_offset"),
    ],
)
def test_bad_input_names_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        AerodynamicsConfig(**kwargs)


# --------------------------------------------------------------------------- solar pressure
def test_solar_pressure_on_a_flat_plate_is_the_closed_form():
    """A 0.3 x 0.2 m plate (normal +x) on a 0.4 m arm, lit at angle theta: F = -P C_R A
    |cos theta| k and tau = (p - r_cm) x F, p the plate's centre."""
    from seff_gym import Satellite

    centre = np.array([0.0, 0.4, 0.1])
    plate = centre + np.array([[0, -0.15, -0.1], [0, 0.15, -0.1], [0, 0.15, 0.1], [0, -0.15, 0.1]])
    sat = Satellite.from_polygons([plate])
    cfg = SolarPressureConfig(reflectivity=0.5)
    assert cfg.coefficient == pytest.approx(1.5 * SOLAR_PRESSURE_1AU)
    r_cm = np.array([0.01, -0.02, 0.0])
    for theta in np.radians([0.0, 20.0, 55.0, 89.0, 130.0]):
        k = np.array([np.cos(theta), np.sin(theta), 0.0])
        f, tau = solar_pressure_wrench(
            cfg, sat.effective_area(k), k, sat.silhouette_centroid(k), r_cm
        )
        want_f = -cfg.coefficient * 0.06 * abs(np.cos(theta)) * k
        np.testing.assert_allclose(f, want_f, rtol=1e-12, atol=1e-25)
        np.testing.assert_allclose(tau, np.cross(centre - r_cm, want_f), rtol=1e-11, atol=1e-24)


@pytest.mark.parametrize("k", DIRECTIONS)
def test_solar_pressure_matches_the_shapely_silhouette(k):
    """The lit silhouette of the non-convex CubeSat (panels flush with the hull) along the
    Sun line: the engine's area and centroid against shapely's union."""
    sat = paper_cubesat()
    cfg = SolarPressureConfig()
    area, centroid = _union_centroid(sat, np.asarray(k))
    r_cm = sat.center_of_mass + np.array([0.003, -0.002, 0.004])
    f, tau = solar_pressure_wrench(cfg, sat.effective_area(k), k, sat.silhouette_centroid(k), r_cm)
    want_f, want_tau = solar_pressure_wrench(cfg, area, k, centroid, r_cm)
    np.testing.assert_allclose(f, want_f, rtol=1e-9)
    np.testing.assert_allclose(tau, want_tau, rtol=1e-7, atol=1e-9 * np.abs(want_tau).max())


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [({"reflectivity": -0.1}, "reflectivity"), ({"reflectivity": 1.5}, "reflectivity"),
     ({"pressure": 0.0}, "pressure"), ({"pressure": float("nan")}, "pressure")],
)  # fmt: skip
def test_bad_solar_pressure_names_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        SolarPressureConfig(**kwargs)
