"""SeffEnv: checkers, physics, determinism, options, errors, pickling, soak, rendering."""

from __future__ import annotations

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import seff_gym  # noqa: F401  (registers the ids)
from seff_gym.dynamics.attitude import body_vector, rk4_propagate
from seff_gym.engine.sun import sun_error, sun_projection
from seff_gym.envs import SeffEnv
from seff_gym.envs.attitude.config import AREA_SCALE, PAPER_Q0, W_SCALE, EnvConfig
from seff_gym.envs.attitude.episode import draw_reference
from seff_gym.envs.attitude.references import (
    RandomSmoothReference,
    SinusoidReference,
    SmoothStepReference,
    paper_reference,
)

IDS = ("seff_gym/SeffTracking-v0", "seff_gym/SeffSunTracking-v0")
RANDOM = {"reference": "random", "initial_state": "random"}


def rollout(env, seed, n, action_seed=0, options=None):
    obs, info = env.reset(seed=seed, options=options)
    rng = np.random.default_rng(action_seed)
    out = [(obs, 0.0, info["S_eff"])]
    for _ in range(n):
        obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
        out.append((obs, r, info["S_eff"]))
        if term or trunc:
            break
    return out


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_checker(env_id):
    env = gym.make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=True)
    # the env truncates itself: no registered TimeLimit that could disagree with it
    assert env.spec.max_episode_steps is None
    assert env.unwrapped.config.max_episode_steps == 400


def test_episode_length_follows_the_control_period_under_gym_make():
    """A shorter control period lengthens the episode; no TimeLimit cuts it at 400 steps."""
    env = gym.make(IDS[0], control_substeps=5)
    env.reset(seed=0)
    n, trunc = 0, False
    while not trunc:
        _, _, term, trunc, _ = env.step(np.zeros(3))
        assert not term
        n += 1
    assert n == 800 == env.unwrapped.config.max_episode_steps


@pytest.mark.parametrize("env_id", IDS)
def test_sb3_checker(env_id):
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_checker.check_env(gym.make(env_id, **RANDOM).unwrapped, warn=True)


@pytest.mark.parametrize(("env_id", "case"), [(IDS[0], 1), (IDS[1], 2)])
def test_paper_start(env_id, case):
    env = gym.make(env_id)
    obs, info = env.reset(seed=0)
    assert env.unwrapped.config.sun_pointing == (case == 2)
    assert info["S_eff"] == pytest.approx(575.93e-4, abs=0.01e-4)  # docs/physics.md
    assert info["S_d"] == pytest.approx(600e-4)  # both cases peak at t = 0
    assert info["t"] == 0.0 and info["saturated"] == 0 and not info["tumbled"]
    assert np.allclose(obs[0:4], PAPER_Q0, atol=1e-7)
    assert np.allclose(obs[4:7], 0.0)
    assert obs[7] == pytest.approx(info["e_e"] / AREA_SCALE, rel=1e-6)
    assert obs[9] == pytest.approx(6.0)
    _, dsd, ddsd = paper_reference(case).evaluate(0.0)
    assert obs[10] == pytest.approx(dsd / 1e-2, abs=1e-7)
    assert obs[11] == pytest.approx(ddsd / 5e-3, rel=1e-6)


def test_info_matches_the_python_engines():
    env = SeffEnv(**RANDOM)
    env.reset(seed=3)
    sat = env.satellite
    v_i = np.array(env.config.velocity_inertial)
    k_i = np.array(env.config.sun_inertial)
    n_b = np.array(env.config.panel_normal_body())
    rng = np.random.default_rng(1)
    for _ in range(30):
        obs, r, _, _, info = env.step(rng.uniform(-1, 1, 3))
        q, w, t = env.state
        v_b, k_b = body_vector(q, v_i), body_vector(q, k_i)
        assert info["S_eff"] == pytest.approx(sat.effective_area(v_b), abs=1e-12)
        assert info["mode"] == sat.visibility_mode(v_b)
        assert info["e_s"] == pytest.approx(sun_error(v_b, k_b, n_b), abs=1e-12)
        assert info["sun_projection"] == pytest.approx(sun_projection(n_b, k_b), abs=1e-12)
        s_d = env.reference.evaluate(t)[0]
        assert info["S_d"] == pytest.approx(s_d, abs=1e-12)
        assert info["e_e"] == pytest.approx(s_d - info["S_eff"], abs=1e-12)
        assert np.allclose(obs[4:7], w / W_SCALE, atol=1e-5)
        sign = 1.0 if q[0] >= 0 else -1.0
        assert obs[0] >= 0 and np.allclose(obs[0:4], sign * q, atol=1e-7)
        rew = env.config.reward_config
        a = info["torque"] / env.config.torque_limit
        task = rew.track_weight / (1 + (info["e_e"] / rew.sigma_e) ** 2)
        expect = (1 - rew.effort_weight) * task + rew.effort_weight * (1 - (a @ a) / 3)
        assert r == pytest.approx(expect, abs=1e-12)


def test_integration_matches_the_attitude_module():
    """The kernel's scalar RK4 is the attitude module's RK4 with zero-order-hold torque."""
    env = SeffEnv(initial_state=([0.9, 0.1, -0.3, 0.2], [0.05, -0.02, 0.03]))
    env.reset(seed=0)
    q0, w0, _ = env.state
    sat = env.satellite
    action = np.array([0.3, -0.7, 0.2])
    for _ in range(20):
        env.step(action)
    inertia = sat.inertia
    qs, ws = rk4_propagate(
        q0, w0, action * env.config.torque_limit, inertia, np.linalg.inv(inertia), 0.01, 200
    )
    q, w, t = env.state
    assert t == pytest.approx(2.0)
    assert np.allclose(q, qs[-1], atol=1e-12) and np.allclose(w, ws[-1], atol=1e-12)


def test_zero_action_from_rest_keeps_attitude_and_area():
    env = gym.make(IDS[0], initial_state="random")
    obs0, info0 = env.reset(seed=5, options={"initial_state": ([0.7, 0.2, -0.4, 0.5], [0, 0, 0])})
    q0 = env.unwrapped.state[0]
    for _ in range(100):
        obs, r, term, trunc, info = env.step(np.zeros(3, np.float32))
        assert info["S_eff"] == info0["S_eff"] and info["mode"] == info0["mode"]
    assert np.array_equal(env.unwrapped.state[0], q0)
    assert np.array_equal(obs[:7], obs0[:7])


def test_constant_torque_about_a_principal_axis_spins_up_analytically():
    env = SeffEnv(initial_state=([1, 0, 0, 0], [0, 0, 0]))
    env.reset(seed=0)
    inertia = env.satellite.inertia
    assert np.allclose(inertia, np.diag(np.diag(inertia)), atol=1e-15)
    a = 0.4
    for _ in range(30):
        env.step(np.array([0.0, 0.0, a]))
    q, w, t = env.state
    alpha = a * env.config.torque_limit / inertia[2, 2]
    assert np.allclose(w, [0, 0, alpha * t], atol=1e-12)
    angle = 0.5 * alpha * t**2
    assert np.allclose(q, [np.cos(angle / 2), 0, 0, np.sin(angle / 2)], atol=1e-10)


def test_actions_are_clipped_and_counted():
    env = SeffEnv()
    env.reset(seed=0)
    _, r, _, _, info = env.step(np.array([5.0, -2.0, 0.5]))
    tl = env.config.torque_limit
    assert info["saturated"] == 2
    assert np.allclose(info["torque"], [tl, -tl, 0.5 * tl])
    assert r <= 1.0
    _, _, _, _, info = env.step([0.1, 0.2, 0.3])  # lists are fine
    assert info["saturated"] == 0


@pytest.mark.parametrize("bad", [[np.nan, 0, 0], [0, np.inf, 0], [0, 0, -np.inf]])
def test_non_finite_actions_raise(bad):
    env = SeffEnv()
    env.reset(seed=0)
    before = env.state
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array(bad, np.float32))
    after = env.state
    assert np.array_equal(before[0], after[0]) and before[2] == after[2]


@pytest.mark.parametrize("bad", [np.zeros(2), np.zeros(4), np.zeros((2, 3))])
def test_wrong_action_shapes_raise(bad):
    env = SeffEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(bad)


@pytest.mark.parametrize(
    "options",
    [
        {"bogus": 1},
        {"initial_state": "sideways"},
        {"initial_state": ([1, 0, 0], [0, 0, 0])},
        {"initial_state": ([1, 0, 0, 0], [5.0, 0, 0])},  # above max_rate
        {"reference": "sine"},
        {"reference": SinusoidReference(mean=0.05, amplitude=0.03, period=20.0)},  # > S_max
        "paper",
    ],
)
def test_bad_reset_options_raise(options):
    env = SeffEnv()
    with pytest.raises(ValueError):
        env.reset(seed=0, options=options)


def test_bad_constructor_arguments_raise():
    with pytest.raises(TypeError, match="unexpected keyword argument 'torque_limt'"):
        gym.make(IDS[0], torque_limt=1e-3)
    with pytest.raises(ValueError, match="render_mode"):
        SeffEnv(render_mode="ascii")
    with pytest.raises(ValueError, match="config"):
        SeffEnv(config={"dt": 0.01})


def test_overrides_through_gym_make():
    env = gym.make(
        IDS[1],
        torque_limit=1e-3,
        include_reference=False,
        max_episode_steps=40,
        episode_seconds=4.0,
    )
    cfg = env.unwrapped.config
    assert cfg.sun_pointing and cfg.torque_limit == 1e-3
    assert env.observation_space.shape == (9,)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (9,) and obs.dtype == np.float32
    n = 0
    trunc = False
    while not trunc:
        _, _, _, trunc, _ = env.step(np.zeros(3))
        n += 1
    assert n == 40


def test_truncation_at_episode_seconds_and_paper_rate():
    env = SeffEnv(control_substeps=1, episode_seconds=0.5)  # the paper's 100 Hz
    env.reset(seed=0)
    for k in range(1, 51):
        _, _, term, trunc, info = env.step(np.zeros(3))
        assert info["t"] == pytest.approx(0.01 * k)
        assert not term and trunc == (k == 50)


def test_same_seed_same_trajectory_different_seeds_differ():
    env = SeffEnv(**RANDOM)
    a = rollout(env, 11, 50)
    b = rollout(env, 11, 50)
    c = rollout(SeffEnv(**RANDOM), 12, 50)
    assert all(np.array_equal(x[0], y[0]) and x[1] == y[1] for x, y in zip(a, b, strict=True))
    assert not np.array_equal(a[0][0], c[0][0])
    env.reset(seed=11)
    ref_a = env.reference
    env.reset(seed=12)
    assert ref_a != env.reference
    assert isinstance(ref_a, RandomSmoothReference)


def test_reset_options_apply_to_one_episode():
    env = SeffEnv()
    env.reset(seed=0, options={"reference": "steps", "initial_state": "random"})
    assert isinstance(env.reference, SmoothStepReference)
    assert not np.allclose(env.state[0], PAPER_Q0)
    env.reset()
    assert env.reference == paper_reference(1)
    assert np.allclose(env.state[0], PAPER_Q0)
    ref = SinusoidReference(mean=0.03, amplitude=0.01, period=10.0)
    _, info = env.reset(options={"reference": ref})
    assert env.reference is ref and info["S_d"] == pytest.approx(0.04)


def test_mixed_reference_draws_both_kinds():
    env = SeffEnv(reference="mixed")
    kinds = set()
    for seed in range(20):
        env.reset(seed=seed)
        kinds.add(type(env.reference).__name__)
    assert kinds == {"SinusoidReference", "RandomSmoothReference"}


@pytest.mark.parametrize("mode", ["random", "steps"])
def test_random_references_stay_inside_the_margin(mode):
    env = SeffEnv(reference=mode)
    s_min, s_max = env.area_range
    margin = env.config.reference_margin * (s_max - s_min)
    t = np.linspace(0, 40, 801)
    for seed in range(10):
        env.reset(seed=seed)
        s = env.reference.evaluate(t)[0]
        assert s.min() >= s_min + margin - 1e-12 and s.max() <= s_max - margin + 1e-12


def test_fast_random_reference_draws_equal_the_reference_sampler():
    cfg = EnvConfig(reference="random")
    s_range = (0.01, 0.06)
    packed, build = draw_reference(np.random.default_rng(7), cfg, s_range)
    margin = cfg.reference_margin * (s_range[1] - s_range[0])
    expect = RandomSmoothReference.sample(
        np.random.default_rng(7),
        *s_range,
        margin=margin,
        n_components=3,
        max_frequency=0.1,
        min_frequency=0.01,
    )
    assert build() == expect
    env = SeffEnv(reference=expect)
    env.reset(seed=0)
    assert np.array_equal(packed, env._ref)


def test_tumbling_terminates_with_flag():
    env = gym.make(IDS[0])
    env.reset(seed=0)
    space = env.observation_space
    for _ in range(400):
        obs, r, term, trunc, info = env.step(np.array([1.0, 1.0, 1.0], np.float32))
        assert space.contains(obs)
        if term:
            break
    assert term and info["tumbled"] and not trunc
    assert np.linalg.norm(env.unwrapped.state[1]) > env.unwrapped.config.max_rate
    assert r >= 0  # rewards are never negative: ending early forfeits reward


def test_mode_changes_as_the_satellite_rotates():
    env = SeffEnv(initial_state=([1, 0, 0, 0], [0.2, 0.3, 0.1]))
    env.reset(seed=0)
    modes = {env.step(np.zeros(3))[4]["mode"] for _ in range(100)}
    assert len(modes) >= 3


def test_pickle_round_trip_continues_identically():
    env = SeffEnv(**RANDOM)
    env.reset(seed=4)
    rng = np.random.default_rng(0)
    for _ in range(10):
        env.step(rng.uniform(-1, 1, 3))
    clone = pickle.loads(pickle.dumps(env))
    assert clone.config == env.config
    for _ in range(20):
        a = rng.uniform(-1, 1, 3)
        o1, r1, *_ = env.step(a)
        o2, r2, *_ = clone.step(a)
        assert np.array_equal(o1, o2) and r1 == r2
    assert np.array_equal(env.reset()[0], clone.reset()[0])  # generator state travelled


@pytest.mark.parametrize("env_id", IDS)
def test_soak_random_actions(env_id):
    env = gym.make(env_id, reference="mixed", initial_state="random")
    space = env.observation_space
    n = 0
    for seed in range(4):
        obs, info = env.reset(seed=seed, options={"reference": ("steps", "random")[seed % 2]})
        env.action_space.seed(seed)
        for _ in range(500):
            a = env.action_space.sample() * 1.5  # some out of range: clipped
            obs, r, term, trunc, info = env.step(a)
            n += 1
            assert space.contains(obs)
            assert np.isfinite(r) and 0.0 <= r <= 1.0
            for key in ("S_eff", "S_d", "e_e", "e_s", "sun_projection", "t"):
                assert np.isfinite(info[key]), key
            assert np.all(np.isfinite(info["torque"]))
            if term or trunc:
                obs, info = env.reset()
    assert n == 2000


def test_render_rgb_array():
    pytest.importorskip("seff_gym.envs.attitude.rendering")
    env = gym.make(IDS[1], render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(5):
        env.step(np.zeros(3, np.float32))
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
    assert frame.std() > 0
    env.close()
    assert SeffEnv().render() is None  # no render_mode: warns, returns None
