"""Tests for the compiled smooth law (baselines.smooth_kernel): its assembly, its exact
rates against central differences along the true motion, its engine entries, its batch
entry and its errors."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from baselines.smooth_backstepping import BacksteppingSmooth, SmoothGains, face_normals
from baselines.smooth_kernel import kernels_for
from seff_gym import paper_cubesat
from seff_gym.dynamics.attitude import (
    body_vector,
    euler_yz_from_direction,
    quat_from_axis_angle,
    quat_from_euler_zyx,
    quat_multiply,
)
from seff_gym.envs.attitude.config import EnvConfig
from seff_gym.envs.attitude.env import SeffEnv

SAT = paper_cubesat()


def _law(sun: bool) -> BacksteppingSmooth:
    return BacksteppingSmooth.from_config(EnvConfig(sun_pointing=sun))


def _random_states(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, 4))
    w = rng.normal(size=(n, 3)) * 0.1
    ref = np.c_[rng.uniform(0.012, 0.05, n), rng.normal(size=n) * 5e-4, rng.normal(size=n) * 1e-4]
    return q / np.linalg.norm(q, axis=1, keepdims=True), w, ref


@pytest.mark.parametrize("sun", [False, True], ids=["tracking", "sun"])
def test_the_torque_is_the_papers_form_of_the_laws_own_terms(sun: bool) -> None:
    """tau = I xi' - S(I w) w - K_z z1 + G^T e_r - k_s e_s H^T, z1 = w - xi and
    V2 = V1 + 1/2 z1^T I z1, rebuilt in numpy from the terms the kernel returns."""
    ctl = _law(sun)
    inertia, k_z, k_s = SAT.require_inertia(), ctl.gains.k_z_matrix, ctl.gains.k_s
    for q, w, ref in zip(*_random_states(20), strict=True):
        t = ctl.terms(q, w, *ref)
        tau = inertia @ t.xi_dot - np.cross(inertia @ w, w) - k_z @ t.z1 + t.g * t.e_e
        tau -= k_s * t.e_s * t.sun_jac
        np.testing.assert_allclose(t.tau, tau, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(t.z1, w - t.xi, rtol=0, atol=1e-15)
        v1 = 0.5 * t.e_e**2 + 0.5 * k_s * t.e_s**2
        assert t.v2 == pytest.approx(v1 + 0.5 * t.z1 @ inertia @ t.z1, rel=1e-12)
        assert t.e_e == pytest.approx(t.s_r - t.s_eff, rel=1e-12, abs=1e-18)
        assert 0.0 < t.c <= 1.0 and 0.0 <= t.rho < 1.0
        assert (not sun) or t.e_s > 0.0


@pytest.mark.parametrize("sun", [False, True], ids=["tracking", "sun"])
def test_xi_dot_and_the_area_rates_are_the_time_derivatives_along_the_motion(sun: bool) -> None:
    """Along the true motion at a constant rate, q(t) = q0 exp(w t / 2), and a reference
    S_d(t) = S0 + S1 t + S2 t^2 / 2, the central differences of xi, S_r, S_eff and G
    match the kernel's xi', S_r', G w and G' (the flow direction is kept far from every
    crease, where the stencil is not shifted and the law is exact)."""
    ctl = _law(sun)
    u = np.array([0.6, -0.55, 0.58]) / np.linalg.norm([0.6, -0.55, 0.58])
    th, ps = euler_yz_from_direction(u)
    q0 = quat_from_euler_zyx(0.0, float(th), float(ps))  # v^b = u
    w = np.array([0.03, -0.02, 0.04])
    s0, s1, s2 = 0.035, 4e-4, -1e-4

    def at(t: float):
        q = quat_multiply(q0, quat_from_axis_angle(w, float(np.linalg.norm(w)) * t))
        return ctl.terms(q, w, s0 + s1 * t + 0.5 * s2 * t * t, s1 + s2 * t, s2)

    band = 2.0 * (ctl.gains.hysteresis + ctl.gains.layer)  # where the stencil shifts
    v_b = body_vector(q0, np.array(ctl.velocity_inertial, float))
    assert np.min(np.abs(face_normals(SAT) @ v_b)) > band
    mid = at(0.0)
    assert np.linalg.norm(mid.xi) > 1e-3 and mid.c < 1.0 - 1e-6  # xi and its saturation
    h = 1e-4
    plus, minus = at(h), at(-h)
    for name, rate in (
        ("xi", mid.xi_dot),
        ("s_r", mid.s_r_dot),
        ("s_eff", mid.g @ w),
        ("g", mid.g_dot),
    ):
        diff = (np.asarray(getattr(plus, name)) - np.asarray(getattr(minus, name))) / (2 * h)
        scale = float(np.max(np.abs(rate)))
        np.testing.assert_allclose(diff, rate, rtol=0, atol=1e-5 * scale, err_msg=name)
    if sun:
        assert (plus.e_s - minus.e_s) / (2 * h) == pytest.approx(mid.e_s_dot, rel=1e-6)


def test_the_batch_entry_flies_the_terms_torque() -> None:
    """predict (smooth_actions) on a batch of observations is clip(tau / limit, -1, 1)
    of terms (smooth_terms) on each decoded row, and the single-row call is its row."""
    env = SeffEnv(EnvConfig(sun_pointing=True))
    obs = np.array([env.reset(seed=s)[0] for s in range(12)])
    ctl = BacksteppingSmooth.from_env(env)
    act, state = ctl.predict(obs, state="kept")
    assert act.dtype == np.float32 and act.shape == (12, 3) and state == "kept"
    q, w, s_d, s_dd, s_ddd = ctl.decode(obs)
    for i in range(obs.shape[0]):
        tau = ctl.terms(q[i], w[i], s_d[i], s_dd[i], s_ddd[i]).tau
        expected = np.clip(tau / ctl.torque_limit, -1.0, 1.0).astype(np.float32)
        np.testing.assert_array_equal(act[i], expected)
        np.testing.assert_array_equal(ctl.predict(obs[i])[0], act[i])
    assert ctl.predict(obs.reshape(3, 4, -1))[0].shape == (3, 4, 3)


def test_the_law_agrees_on_the_polygon_and_mesh_engines() -> None:
    """The paper CubeSat takes the scan entry, the 12U dish on the polygon engine the
    region grid and on its own the mesh engine (the scan and grid entries agree bit for bit:
    tests/engine/test_area.py): the law compiled against the grid and against the mesh
    entry agree to rounding."""
    pytest.importorskip("trimesh")
    from seff_gym.gallery import gallery_satellite

    assert SAT.engine_entry.kind == "scan"
    states = list(zip(*_random_states(8, seed=3), strict=True))
    mesh_sat = gallery_satellite("12u-dish")
    poly_sat = replace(mesh_sat, engine="polygon")
    assert mesh_sat.engine_entry.kind == "mesh" and poly_sat.engine_entry.kind == "grid"
    on_mesh = replace(_law(False), satellite=mesh_sat)
    on_poly = replace(_law(False), satellite=poly_sat)
    for q, w, ref in states:
        ref = (ref[0] + 0.05, *ref[1:])  # inside the dish's area range
        a, b = on_mesh.terms(q, w, *ref), on_poly.terms(q, w, *ref)
        np.testing.assert_allclose(a.tau, b.tau, rtol=1e-9, atol=1e-13)
        assert a.s_eff == pytest.approx(b.s_eff, rel=1e-12)


def test_bad_input_is_a_value_error_that_names_it() -> None:
    ctl = _law(False)
    with pytest.raises(ValueError, match="q and w must be finite"):
        ctl.terms([np.nan, 0, 0, 1], [0, 0, 0], 0.03, 0, 0)
    with pytest.raises(ValueError, match="q and w must be finite"):
        ctl.terms([0, 0, 0, 0], [0, 0, 0], 0.03, 0, 0)
    obs = SeffEnv(EnvConfig()).reset(seed=0)[0]
    bad = obs.copy()
    bad[5] = np.inf
    with pytest.raises(ValueError, match="q and w must be finite"):
        ctl.predict(bad)
    with pytest.raises(ValueError, match="reference features"):
        ctl.predict(obs[:8])
    wide = replace(ctl, gains=SmoothGains(margin_low=0.05, margin_high=0.05))
    with pytest.raises(ValueError, match="governor band is empty"):
        wide.terms([1, 0, 0, 0], [0, 0, 0], 0.03, 0, 0)
    with pytest.raises(ValueError, match="entry_kind"):
        kernels_for("bogus")
