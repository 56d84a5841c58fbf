"""Tests for the backstepping baselines (paper Section 4, docs/physics.md "Control laws")."""

from __future__ import annotations

import numpy as np
import pytest

from baselines import BacksteppingSunTracking, BacksteppingTracking, SunTrackingGains, TrackingGains
from baselines.laws import damped_pinv, sun_tracking_terms, tracking_terms
from baselines.simulate import simulate_closed_loop
from seff_gym import paper_cubesat
from seff_gym.dynamics.attitude import (
    body_vector,
    euler_yz_from_direction,
    quat_from_euler_zyx,
    rk4_step,
)
from seff_gym.engine.sun import sun_error_and_jacobian
from seff_gym.envs.attitude.references import SinusoidReference

SAT = paper_cubesat()
VI = np.array([1.0, 0.0, 0.0])
KI = np.array([0.0, 1.0, 1.0]) / np.sqrt(2.0)
NB = np.array([1.0, 0.0, 0.0])
Q0 = np.array([0.96, 0.14, 0.20, 0.14]) / np.linalg.norm([0.96, 0.14, 0.20, 0.14])


def _random_states(n: int, seed: int = 0) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    qs = rng.normal(size=(n, 4))
    return list(qs / np.linalg.norm(qs, axis=1, keepdims=True))


def _q_seeing(u: np.ndarray) -> np.ndarray:
    """A quaternion with R(q)^T v^i = u for v^i = e_x."""
    th, ps = euler_yz_from_direction(u)
    return quat_from_euler_zyx(0.0, float(th), float(ps))


def test_dynamics_convention_matches_paper() -> None:
    """I w' - S(I w) w = tau with S(a) b = a x b, as the laws assume."""
    inertia = SAT.inertia
    w = np.array([0.3, -0.2, 0.5])
    tau = np.array([1e-3, -2e-3, 5e-4])
    h = 1e-6
    _, w1 = rk4_step(Q0, w, tau, inertia, np.linalg.inv(inertia), h)
    lhs = inertia @ (w1 - w) / h - np.cross(inertia @ w, w)
    np.testing.assert_allclose(lhs, tau, rtol=1e-4, atol=1e-9)


def test_damped_pinv_derivative() -> None:
    g = np.array([0.01, -0.02, 0.005])
    gd = np.array([0.003, 0.001, -0.002])
    eps, dt = 1e-3, 1e-7
    gp, gpd, rho = damped_pinv(g, gd, eps)
    gp2, _, _ = damped_pinv(g + dt * gd, gd, eps)
    np.testing.assert_allclose((gp2 - gp) / dt, gpd, rtol=1e-5)
    assert rho == pytest.approx(g @ g / (g @ g + eps**2))


@pytest.mark.parametrize("q", _random_states(8, seed=1))
def test_tracking_error_dynamics_with_w_equal_xi(q: np.ndarray) -> None:
    """w = xi gives e_e' = -k_e e_e (paper's proof), up to the damping 1 - rho."""
    gains = TrackingGains(k_e=0.5, k_z=0.05)
    s_d, s_dd = 0.03, 2e-3
    xi = tracking_terms(q, np.zeros(3), s_d, s_dd, 0.0, SAT, VI, gains, pinv_eps=1e-9).xi
    t = tracking_terms(q, xi, s_d, s_dd, 0.0, SAT, VI, gains, pinv_eps=1e-9)
    if np.linalg.norm(t.g) < 1e-4:
        pytest.skip("G ~ 0")
    assert t.e_e_dot == pytest.approx(-gains.k_e * t.e_e, rel=1e-6, abs=1e-12)
    np.testing.assert_allclose(t.z1, 0.0, atol=1e-12)


@pytest.mark.parametrize("q", _random_states(8, seed=2))
def test_g_orthogonal_to_h(q: np.ndarray) -> None:
    """Paper's Corollary: G H^T = 0 (H parallel to v^b, G orthogonal to v^b)."""
    v_b = body_vector(q, VI)
    g = SAT.area_jacobian(v_b)
    _, h = sun_error_and_jacobian(v_b, body_vector(q, KI), NB)
    assert abs(g @ h) <= 1e-12 * (1 + np.linalg.norm(g) * np.linalg.norm(h))


@pytest.mark.parametrize("q", _random_states(8, seed=3))
def test_paper_sun_law_es_rate(q: np.ndarray) -> None:
    """Paper variant: w = xi and S_d' + k_e e_e = 0 give e_s' = -k_s e_s |H|^2 (exact J)."""
    gains = SunTrackingGains()
    s = SAT.effective_area(body_vector(q, VI))
    s_d = s + 0.001
    s_dd = -gains.k_e * (s_d - s)  # a = 0
    xi = sun_tracking_terms(q, np.zeros(3), s_d, s_dd, 0.0, SAT, VI, KI, NB, gains).xi
    t = sun_tracking_terms(q, xi, s_d, s_dd, 0.0, SAT, VI, KI, NB, gains)
    _, h = sun_error_and_jacobian(body_vector(q, VI), body_vector(q, KI), NB)
    assert t.e_s_dot == pytest.approx(-gains.k_s * t.e_s * (h @ h), rel=1e-9, abs=1e-14)


@pytest.mark.parametrize("q", _random_states(12, seed=4))
def test_exact_sun_law_es_nonincreasing(q: np.ndarray) -> None:
    """Exact variant: w = xi gives e_s' <= 0 with the area feed-forward on (a != 0)."""
    gains = SunTrackingGains()
    kw = {"sun_jacobian": "exact", "null_eps": 1e-3}
    s_d, s_dd, s_ddd = 0.04, 5e-3, 1e-3
    xi = sun_tracking_terms(q, np.zeros(3), s_d, s_dd, s_ddd, SAT, VI, KI, NB, gains, **kw).xi
    t = sun_tracking_terms(q, xi, s_d, s_dd, s_ddd, SAT, VI, KI, NB, gains, **kw)
    assert np.all(np.isfinite(t.tau))
    assert t.e_s_dot <= 1e-4 * max(t.e_s, 1e-3)
    # the paper's H law does not guarantee this: its e_s' contains J G^+ a


def _smooth_run(ctl, q0, w0, ref, t_final=1.5, h=0.005):
    tr = simulate_closed_loop(ctl.law, SAT, ref, q0, w0, t_final=t_final, h=h)
    assert len(np.unique(tr.mode)) == 1, "test start must stay in one smooth region"
    return tr


def test_tracking_closed_loop_decreases_v2() -> None:
    """Smooth region, constant S_d: V2' = -k_e rho e_e^2 - z1^T K_z z1 < 0."""
    ctl = BacksteppingTracking(satellite=SAT, gains=TrackingGains(k_e=0.2, k_z=0.05))
    ref = SinusoidReference(mean=0.045, amplitude=0.0, period=20.0)
    tr = _smooth_run(ctl, Q0, (0.02, -0.03, 0.01), ref)
    dv = np.diff(tr.v2)
    assert np.all(dv < 0)
    assert tr.v2[-1] < 0.5 * tr.v2[0]


@pytest.mark.parametrize("sun_jacobian", ["paper", "exact"])
def test_sun_closed_loop_lyapunov(sun_jacobian: str) -> None:
    """Exact variant: V2 decreases; paper variant: only in e_s (e_s' = H w is not exact)."""
    ctl = BacksteppingSunTracking(satellite=SAT, sun_jacobian=sun_jacobian)
    ref = SinusoidReference(mean=0.05, amplitude=0.0, period=20.0)
    q0 = _q_seeing(np.array([0.5, -0.4, 0.6]) / np.linalg.norm([0.5, -0.4, 0.6]))
    tr = _smooth_run(ctl, q0, (0.0, 0.0, 0.0), ref, t_final=0.3)
    if sun_jacobian == "exact":
        assert np.all(np.diff(tr.v2) <= 1e-12)
    assert tr.e_s[-1] < tr.e_s[0]
    assert np.all(np.isfinite(tr.tau_cmd))


@pytest.mark.parametrize(
    "ctl",
    [
        BacksteppingTracking(satellite=SAT),
        BacksteppingSunTracking(satellite=SAT),
        BacksteppingSunTracking(satellite=SAT, sun_jacobian="exact"),
    ],
    ids=["tracking", "sun-paper", "sun-exact"],
)
def test_xi_dot_matches_finite_difference(ctl) -> None:
    """xi' (analytic) = d/dt xi along a simulated trajectory (central differences)."""
    ref = SinusoidReference(mean=0.05, amplitude=0.005, period=20.0)
    h = 1e-3
    tr = simulate_closed_loop(ctl.law, SAT, ref, Q0, (0.01, 0.02, -0.01), t_final=0.3, h=h)
    s_d, s_dd, s_ddd = ref.evaluate(tr.t)
    terms = [
        ctl.terms(q, w, a, b, c) for q, w, a, b, c in zip(tr.q, tr.w, s_d, s_dd, s_ddd, strict=True)
    ]
    xi = np.array([t.xi for t in terms])
    xi_dot = np.array([t.xi_dot for t in terms])
    fd = (xi[2:] - xi[:-2]) / (2 * h)
    same = (tr.mode[2:] == tr.mode[:-2]) & (tr.mode[1:-1] == tr.mode[2:])
    assert same.sum() > 200
    scale = np.max(np.abs(xi_dot[1:-1][same]))
    np.testing.assert_allclose(fd[same], xi_dot[1:-1][same], atol=1e-3 * scale + 1e-9)


def test_finite_difference_route_agrees_in_smooth_region() -> None:
    a = tracking_terms(Q0, [0.01, 0.02, 0.03], 0.06, 1e-3, 0.0, SAT, VI)
    b = tracking_terms(
        Q0, [0.01, 0.02, 0.03], 0.06, 1e-3, 0.0, SAT, VI, derivatives="finite_difference"
    )
    np.testing.assert_allclose(b.g, a.g, rtol=1e-5)
    np.testing.assert_allclose(b.tau, a.tau, rtol=1e-3, atol=1e-9)


_SPECIAL = {
    "S_eff max": np.array([0.986, 0.014, 0.166]),
    "minimum (end face)": np.array([0.0, 0.0, 1.0]),
    "side faces edge-on": np.array([1.0, 0.0, 0.0]),
    "panel edge-on": np.array([0.0, 0.6, 0.8]),
    "diagonal kink": np.array([1.0, 1.0, 0.0]),
}


@pytest.mark.parametrize("where", list(_SPECIAL))
@pytest.mark.parametrize("derivatives", ["exact", "finite_difference"])
def test_finite_output_at_maximum_and_kinks(where: str, derivatives: str) -> None:
    u = _SPECIAL[where] / np.linalg.norm(_SPECIAL[where])
    q = _q_seeing(u)
    ctls = [
        BacksteppingTracking(satellite=SAT, derivatives=derivatives),
        BacksteppingSunTracking(satellite=SAT, derivatives=derivatives),
        BacksteppingSunTracking(satellite=SAT, derivatives=derivatives, sun_jacobian="exact"),
    ]
    for ctl in ctls:
        for w in (np.zeros(3), np.array([0.1, -0.2, 0.05])):
            t = ctl.terms(q, w, 0.06, 7.8e-3, -2e-3)
            for x in (t.tau, t.xi, t.xi_dot, [t.v2]):
                assert np.all(np.isfinite(x)), (where, ctl, x)


def _obs(q, w, s_d, s_dd, s_ddd, e_s=0.5) -> np.ndarray:
    from seff_gym.envs.attitude.config import OBS_SCALES

    return np.array(
        [
            *q,
            *(np.asarray(w) / OBS_SCALES["w"]),
            0.0,
            e_s,
            s_d / OBS_SCALES["S_d"],
            s_dd / OBS_SCALES["S_d_dot"],
            s_ddd / OBS_SCALES["S_d_ddot"],
        ],
        dtype=np.float32,
    )


@pytest.mark.parametrize("cls", [BacksteppingTracking, BacksteppingSunTracking])
def test_predict_single_and_batch(cls) -> None:
    ctl = cls(satellite=SAT, torque_limit=5e-3)
    qs = _random_states(5, seed=7)
    rng = np.random.default_rng(7)
    obs = np.stack([_obs(q, rng.normal(scale=0.05, size=3), 0.03, 2e-3, -1e-3) for q in qs])
    act1, st = ctl.predict(obs[0])
    assert act1.shape == (3,) and act1.dtype == np.float32 and st is None
    actn, _ = ctl.predict(obs, state="s", episode_start=np.ones(5, bool))
    assert actn.shape == (5, 3)
    assert np.all(np.abs(actn) <= 1.0)
    np.testing.assert_allclose(actn[0], act1)
    q, w, s_d, s_dd, s_ddd = ctl.decode(obs[1])
    ref = np.clip(ctl.torque(q, w, s_d, s_dd, s_ddd) / 5e-3, -1, 1)
    np.testing.assert_allclose(actn[1], ref, rtol=1e-5, atol=1e-6)
    with pytest.raises(ValueError, match="reference features"):
        ctl.predict(obs[:, :9])


def test_from_config_and_env() -> None:
    gym = pytest.importorskip("gymnasium")
    from seff_gym.envs.attitude.config import EnvConfig

    cfg = EnvConfig(sun_pointing=True, torque_limit=2e-3)
    ctl = BacksteppingSunTracking.from_config(cfg)
    assert ctl.torque_limit == 2e-3
    np.testing.assert_allclose(ctl.sun_inertial, cfg.sun_inertial)
    env = gym.make("seff_gym/SeffTracking-v0")
    ctl1 = BacksteppingTracking.from_env(env)
    obs, _ = env.reset(seed=0)
    act, _ = ctl1.predict(obs)
    assert act.shape == (3,) and np.all(np.isfinite(act))
    env.close()
