"""Tests for :mod:`seff_gym.engine.sun` (paper Section 4.3, docs/physics.md "Control laws")."""

from __future__ import annotations

import numpy as np
import pytest

from seff_gym.dynamics.attitude import body_vector, normalize_quaternion
from seff_gym.engine.sun import (
    DEFAULT_PANEL_NORMAL,
    sun_error,
    sun_error_and_jacobian,
    sun_error_full_jacobian,
    sun_error_rate,
    sun_full_jacobian_rate,
    sun_jacobian_rate,
    sun_projection,
)


def _unit(x: np.ndarray) -> np.ndarray:
    return x / np.linalg.norm(x)


def _expm_skew(w: np.ndarray, t: float) -> np.ndarray:
    """exp(S(w) t) by Rodrigues."""
    th = np.linalg.norm(w) * t
    if th == 0:
        return np.eye(3)
    k = _unit(w)
    s = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(th) * s + (1 - np.cos(th)) * s @ s


def _moved(v: np.ndarray, k: np.ndarray, w: np.ndarray, t: float) -> tuple:
    """Body components after the body turns with constant rate w for time t.

    R(t) = R(0) exp(S(w) t), so x^b(t) = exp(S(w) t)^T x^b(0) for inertially fixed x.
    """
    e = _expm_skew(w, t).T
    return e @ v, e @ k


def _cases(n: int, seed: int) -> list[tuple[np.ndarray, ...]]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        v, k, nn = (_unit(rng.normal(size=3)) for _ in range(3))
        out.append((v, k, nn, rng.normal(size=3)))
    return out


def test_known_answer_and_range() -> None:
    v = np.array([0.0, 0.0, 1.0])
    n = np.array([1.0, 0.0, 0.0])
    for a in np.linspace(-np.pi, np.pi, 13):
        k = _unit(np.array([np.cos(a), np.sin(a), 0.7]))
        e, h = sun_error_and_jacobian(v, k, n)
        assert e == pytest.approx(1 - np.cos(a), abs=1e-14)
        # k_perp x n_perp = -sin(a) z
        np.testing.assert_allclose(h, [0, 0, -np.sin(a)], atol=1e-14)
    for v, k, nn, _ in _cases(200, 0):
        e = sun_error(v, k, nn)
        assert 0.0 <= e <= 2.0


def test_h_parallel_to_v_and_orthogonal_to_any_g_normal_to_v() -> None:
    rng = np.random.default_rng(1)
    for v, k, nn, _ in _cases(50, 1):
        _, h = sun_error_and_jacobian(v, k, nn)
        np.testing.assert_allclose(np.cross(h, v), 0.0, atol=1e-14)
        g = np.cross(v, rng.normal(size=3))  # any G orthogonal to v
        assert g @ h == pytest.approx(0.0, abs=1e-14)


def test_sign_of_h_rotation_about_flow() -> None:
    """e_s' = +H w for w || v (the paper's sign of H is right)."""
    d = 1e-6
    for v, k, nn, _ in _cases(30, 2):
        w = 0.7 * v
        e, h = sun_error_and_jacobian(v, k, nn)
        vp, kp = _moved(v, k, w, d)
        vm, km = _moved(v, k, w, -d)
        fd = (sun_error(vp, kp, nn) - sun_error(vm, km, nn)) / (2 * d)
        assert fd == pytest.approx(h @ w, abs=1e-8)
        assert abs(h @ w) > 1e-6 or abs(e) < 1e-3 or abs(e - 2) < 1e-3


def test_full_jacobian_matches_finite_differences_for_any_rate() -> None:
    d = 1e-6
    for v, k, nn, w in _cases(40, 3):
        e, j = sun_error_full_jacobian(v, k, nn)
        assert e == sun_error(v, k, nn)
        vp, kp = _moved(v, k, w, d)
        vm, km = _moved(v, k, w, -d)
        fd = (sun_error(vp, kp, nn) - sun_error(vm, km, nn)) / (2 * d)
        assert fd == pytest.approx(j @ w, abs=1e-7 * (1 + abs(fd)))
        assert sun_error_rate(v, k, nn, w) == pytest.approx(j @ w, rel=1e-14, abs=1e-16)
        # e_s is invariant under rotations about the body-fixed normal n, so J . n = 0,
        # and J agrees with H about the flow
        assert j @ nn == pytest.approx(0.0, abs=1e-14)
        assert j @ v == pytest.approx(sun_error_and_jacobian(v, k, nn)[1] @ v, abs=1e-14)


def test_paper_h_misses_tilt_term_when_panel_not_normal_to_flow() -> None:
    """At the paper's initial attitude (n = +x_b) J != H, and J = H when n is normal to v."""
    q0 = normalize_quaternion([0.96, 0.14, 0.20, 0.14])
    v = body_vector(q0, np.array([1.0, 0, 0]))
    k = body_vector(q0, np.array([0.0, 1, 1]) / np.sqrt(2))
    _, h = sun_error_and_jacobian(v, k, DEFAULT_PANEL_NORMAL)
    _, j = sun_error_full_jacobian(v, k, DEFAULT_PANEL_NORMAL)
    assert np.linalg.norm(j - h) > 0.5 * np.linalg.norm(h)
    assert j @ v == pytest.approx(h @ v, abs=1e-14)  # same component about the flow
    # a panel normal perpendicular to v: the paper's H is exact
    n_perp = _unit(np.cross(v, [0.3, -0.2, 0.9]))
    _, h2 = sun_error_and_jacobian(v, k, n_perp)
    _, j2 = sun_error_full_jacobian(v, k, n_perp)
    np.testing.assert_allclose(j2, h2, atol=1e-15)


def test_jacobian_rates_match_finite_differences() -> None:
    d = 1e-5
    for v, k, nn, w in _cases(40, 4):
        vp, kp = _moved(v, k, w, d)
        vm, km = _moved(v, k, w, -d)
        fd_h = sun_error_and_jacobian(vp, kp, nn)[1] - sun_error_and_jacobian(vm, km, nn)[1]
        fd_j = sun_error_full_jacobian(vp, kp, nn)[1] - sun_error_full_jacobian(vm, km, nn)[1]
        hd = sun_jacobian_rate(v, k, nn, w)
        jd = sun_full_jacobian_rate(v, k, nn, w)
        np.testing.assert_allclose(fd_h / (2 * d), hd, atol=1e-6 * (1 + np.abs(hd).max()))
        np.testing.assert_allclose(fd_j / (2 * d), jd, atol=1e-6 * (1 + np.abs(jd).max()))


def test_not_invariant_about_flow() -> None:
    """Rotating about v leaves v^b fixed but changes e_s: that is the freedom used."""
    v, k, nn = np.array([0.0, 0, 1]), _unit(np.array([1.0, 0.2, 0.5])), np.array([1.0, 0, 0])
    values = []
    for ang in np.linspace(0, 2 * np.pi, 9)[:-1]:
        vr, kr = _moved(v, k, v, ang)
        np.testing.assert_allclose(vr, v, atol=1e-15)
        values.append(sun_error(vr, kr, nn))
    assert max(values) - min(values) > 1.5


@pytest.mark.parametrize(
    ("v", "k", "n"),
    [
        ([0.0, 0, 1], [0.0, 0, 1], [1.0, 0, 0]),  # k || v
        ([0.0, 0, 1], [0.0, 0, -1], [1.0, 0, 0]),  # k antiparallel to v
        ([1.0, 0, 0], [0.0, 1, 0], [1.0, 0, 0]),  # n || v (default normal, flow on x)
        ([1.0, 0, 0], [1.0, 0, 0], [1.0, 0, 0]),  # all parallel
    ],
)
def test_degenerate_cases_are_finite(v: list, k: list, n: list) -> None:
    v, k, n = (np.array(x, dtype=np.float64) for x in (v, k, n))
    w = np.array([0.1, -0.2, 0.3])
    e, h = sun_error_and_jacobian(v, k, n)
    e2, j = sun_error_full_jacobian(v, k, n)
    assert e == 1.0 and e2 == 1.0
    for x in (h, j, sun_jacobian_rate(v, k, n, w), sun_full_jacobian_rate(v, k, n, w)):
        np.testing.assert_array_equal(x, 0.0)
    assert sun_error_rate(v, k, n, w) == 0.0


def test_sun_projection() -> None:
    assert sun_projection(DEFAULT_PANEL_NORMAL, np.array([1.0, 0, 0])) == 1.0
    assert sun_projection(DEFAULT_PANEL_NORMAL, np.array([0.0, 2.0, 0])) == 0.0
    k = np.array([-1.0, 1.0, 0])
    assert sun_projection(DEFAULT_PANEL_NORMAL, k) == pytest.approx(-1 / np.sqrt(2))
