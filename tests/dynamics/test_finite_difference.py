"""The paper's finite-difference route against the exact engine."""

from __future__ import annotations

import numpy as np
import pytest

from seff_gym import paper_cubesat
from seff_gym.dynamics.attitude import rotation_matrix
from seff_gym.dynamics.finite_difference import fd_area_derivatives, fd_gradient_hessian

V_I = np.array([1.0, 0.0, 0.0])


def _random_states(rng, n):
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True), rng.normal(size=(n, 3)) * 0.05


def test_fd_route_agrees_with_exact_in_smooth_regions():
    sat = paper_cubesat()
    rng = np.random.default_rng(0)
    qs, ws = _random_states(rng, 40)
    checked = 0
    for q, w in zip(qs, ws, strict=True):
        v_b = rotation_matrix(q).T @ V_I
        # stay away from kinks: same visibility mode in a neighbourhood of the stencil
        near = v_b + 1e-3 * rng.normal(size=(20, 3))
        if len(set(sat.visibility_mode(near).tolist()) | {sat.visibility_mode(v_b)}) > 1:
            continue
        s, g, gd = sat.area_derivatives(v_b, w)
        s_fd, g_fd, gd_fd = fd_area_derivatives(sat, q, w, V_I, h=1e-4)
        assert s_fd == pytest.approx(s, abs=1e-15)
        np.testing.assert_allclose(g_fd, g, atol=1e-9)
        np.testing.assert_allclose(gd_fd, gd, atol=1e-7)
        checked += 1
    assert checked >= 10


def test_fd_gradient_error_is_second_order():
    sat = paper_cubesat()
    q = np.array([0.96, 0.14, 0.20, 0.14])
    q /= np.linalg.norm(q)
    w = np.array([0.01, 0.02, -0.03])
    _, g, _ = sat.area_derivatives(rotation_matrix(q).T @ V_I, w)
    errs = [np.linalg.norm(fd_area_derivatives(sat, q, w, V_I, h)[1] - g) for h in (4e-3, 2e-3)]
    assert errs[0] / errs[1] == pytest.approx(4.0, rel=0.2)


def test_fd_hessian_blows_up_across_a_kink():
    """Within ~h of a kink the FD Hessian is O(1/h) (docs/physics.md "S_eff and its
    derivatives"): it grows as h shrinks."""
    sat = paper_cubesat()
    q = np.array([1.0, 0.0, 0.0, 0.0])  # v^b = +x: the panels' face is exactly face-on
    norms = [np.abs(fd_gradient_hessian(sat, q, [0.0, 0.0, 1.0], h)[2]).max() for h in (1e-3, 1e-4)]
    assert norms[1] > 5 * norms[0]


def test_bad_step_raises():
    with pytest.raises(ValueError, match="h must be"):
        fd_gradient_hessian(paper_cubesat(), [1, 0, 0, 0], V_I, h=0.0)
