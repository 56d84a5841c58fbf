"""Tests of the off-screen renderer (seff_gym.envs.attitude.rendering)."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.path import Path

import seff_gym
from seff_gym.dynamics.attitude import rotation_matrix
from seff_gym.envs.attitude.rendering import Renderer, silhouette_polygons

Q0 = np.array([0.96, 0.14, 0.20, 0.14]) / np.linalg.norm([0.96, 0.14, 0.20, 0.14])
V = np.array([1.0, 0.0, 0.0])
SUN = np.array([0.0, 1.0, 1.0]) / np.sqrt(2.0)


def _history(n: int = 201, t_end: float = 20.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.linspace(0.0, t_end, n)
    s_d = (350.0 + 250.0 * np.cos(2.0 * np.pi * t / 20.0)) * 1e-4
    s_eff = s_d - 10e-4 + 30e-4 * np.exp(-t / 3.0) * np.cos(t)
    return t, s_eff, s_d


@pytest.fixture(scope="module")
def sat() -> seff_gym.Satellite:
    return seff_gym.paper_cubesat()


@pytest.fixture()
def renderer():
    r = Renderer()
    yield r
    r.close()


def test_frame_shape_dtype_and_not_blank(sat, renderer):
    frame = renderer.render(sat, Q0, V, SUN, *_history())
    assert frame.shape == (480, 960, 3)
    assert frame.dtype == np.uint8
    assert frame.var() > 0
    # the hull (gold) and the panels (blue) are both drawn
    r, g, b = (frame[..., k].astype(int) for k in range(3))
    assert np.count_nonzero((r > 180) & (b < 120)) > 500
    assert np.count_nonzero((b > 150) & (r < 100)) > 500


def test_configured_size():
    r = Renderer(width=640, height=360)
    frame = r.render(seff_gym.paper_cubesat(), Q0, V, SUN, [], [], [])
    assert frame.shape == (360, 640, 3) and frame.dtype == np.uint8
    r.close()


def test_frame_changes_with_attitude(sat, renderer):
    hist = _history()
    a = renderer.render(sat, Q0, V, SUN, *hist)
    b = renderer.render(sat, np.array([1.0, 0.0, 0.0, 0.0]), V, SUN, *hist)
    assert not np.array_equal(a, b)
    c = renderer.render(sat, Q0, V, SUN, *hist)
    assert np.array_equal(a, c)  # back to the first attitude: same pixels


def test_deterministic(sat):
    hist = _history()
    r1, r2 = Renderer(), Renderer()
    a = r1.render(sat, Q0, V, SUN, *hist)
    b = r1.render(sat, Q0, V, SUN, *hist)
    c = r2.render(sat, Q0, V, SUN, *hist)
    assert np.array_equal(a, b)
    assert np.array_equal(a, c)
    r1.close()
    r2.close()


def test_empty_histories_and_custom_satellite(renderer):
    plate = seff_gym.Satellite.from_polygons(
        [np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]) * 0.1]
    )
    frame = renderer.render(plate, Q0, V, SUN, [], [], [])
    assert frame.shape == (480, 960, 3) and frame.var() > 0
    # switching satellites rebuilds the figure
    frame2 = renderer.render(seff_gym.paper_cubesat(), Q0, V, SUN, np.array([]), [], [])
    assert frame2.shape == (480, 960, 3) and not np.array_equal(frame, frame2)


def test_long_and_large_histories(sat, renderer):
    t, s_eff, s_d = _history(n=1001, t_end=100.0)
    frame = renderer.render(sat, Q0, V, SUN, t, 3.0 * s_eff, s_d, title="custom title")
    assert frame.shape == (480, 960, 3)
    # the time axis grew past 40 s and the area axis past the satellite's maximum
    assert renderer._ax1.get_xlim()[1] >= 100.0
    assert renderer._ax1.get_ylim()[1] >= 3.0 * s_eff.max() * 1e4


def test_close_idempotent_and_reusable(sat):
    r = Renderer()
    r.close()  # before any render
    r.render(sat, Q0, V, SUN, [], [], [])
    r.close()
    r.close()
    frame = r.render(sat, Q0, V, SUN, [], [], [])  # renders again after close
    assert frame.shape == (480, 960, 3)
    r.close()


def test_show_is_safe_headless(sat, renderer):
    frame = renderer.render(sat, Q0, V, SUN, [], [], [])
    renderer.show(frame)  # Agg backend under pytest: a no-op, must not raise
    renderer.close()


def test_bad_inputs(sat, renderer):
    with pytest.raises(ValueError):
        renderer.render(sat, [0, 0, 0, 0], V, SUN, [], [], [])
    with pytest.raises(ValueError):
        renderer.render(sat, Q0, [0, 0, 0], SUN, [], [], [])
    with pytest.raises(ValueError):
        renderer.render(sat, Q0, V, SUN, [0.0, 1.0], [0.01], [0.01, 0.02])
    with pytest.raises(ValueError):
        Renderer(10, 10)


def _raster_union_area(polys: list[np.ndarray], half: float, n: int = 500) -> float:
    """Area of the union of 2-D polygons by sampling an n x n grid on [-half, half]^2."""
    g = (np.arange(n) + 0.5) / n * 2.0 * half - half
    pts = np.column_stack([a.ravel() for a in np.meshgrid(g, g)])
    inside = np.zeros(len(pts), dtype=bool)
    for p in polys:
        inside |= Path(p).contains_points(pts)
    return inside.mean() * (2.0 * half) ** 2


@pytest.mark.parametrize(
    "q", [Q0, np.array([1.0, 0.0, 0.0, 0.0]), np.array([0.9, 0.3, -0.2, 0.25])]
)
def test_silhouette_is_the_view_along_v(sat, q):
    """The drawn silhouette's union has area S_eff (rasterised, ~1 %)."""
    q = q / np.linalg.norm(q)
    polys, depth = silhouette_polygons(sat, q, V)
    assert len(polys) == len(sat.polygons) and depth.shape == (len(polys),)
    s_exact = float(sat.effective_area(rotation_matrix(q).T @ V))
    s_raster = _raster_union_area(polys, half=0.22)
    assert s_raster == pytest.approx(s_exact, rel=0.015)


def test_successive_frames_reuse_the_figure(sat, renderer):
    """Frames after the first redraw the same figure (no timing here: speed is a bench
    figure, never a timed test)."""
    t, s_eff, s_d = _history()
    first = renderer.render(sat, Q0, V, SUN, t, s_eff, s_d)
    fig = renderer._fig if hasattr(renderer, "_fig") else None
    for k in range(3):
        q = Q0 + 0.02 * k * np.array([0.0, 1.0, 0.0, 0.0])
        frame = renderer.render(
            sat, q / np.linalg.norm(q), V, SUN, t[: 100 + k], s_eff[: 100 + k], s_d[: 100 + k]
        )
        assert frame.shape == first.shape and frame.dtype == np.uint8
    if fig is not None:
        assert renderer._fig is fig
