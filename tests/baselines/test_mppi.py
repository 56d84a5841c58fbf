"""Tests for the MPPI baseline (baselines.mppi)."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.mppi import MPPI, MPPIConfig, mppi_weights, predict_reference
from seff_gym.envs.attitude.config import EnvConfig
from seff_gym.envs.attitude.env import SeffEnv

SMALL = {"samples": 16, "horizon": 5}


class _Toy(MPPI):
    """MPPI on a toy cost ``sum_h |u_h - u*|^2`` (no plant)."""

    target = np.array([0.5, -0.5, 0.0])

    def costs(self, q, w, s_ref, u_prev, seqs):
        return np.sum((seqs - self.target) ** 2, axis=(1, 2))


def _env(**kw) -> SeffEnv:
    env = SeffEnv(EnvConfig(**kw))
    return env


def test_toy_cost_returns_the_optimal_constant_torque() -> None:
    ctl = _Toy(EnvConfig(), MPPIConfig(temperature=1e-6, **SMALL))
    grid = np.array(np.meshgrid(*[np.linspace(-1, 1, 5)] * 3)).reshape(3, -1).T
    seqs = np.repeat(grid[:, None, :], 5, axis=1)  # constant sequences, no noise
    plan = ctl.plan_step(
        np.random.default_rng(0),
        np.zeros((5, 3)),
        np.array([1.0, 0, 0, 0]),
        np.zeros(3),
        np.zeros(5),
        np.zeros(3),
        samples=seqs,
    )
    np.testing.assert_allclose(plan, np.tile(_Toy.target, (5, 1)), atol=1e-9)


def test_zero_noise_keeps_the_plan() -> None:
    ctl = _Toy(EnvConfig(), MPPIConfig(noise_std=0.0, **SMALL))
    plan = np.tile([0.2, 0.1, -0.3], (5, 1))
    seqs = ctl.sample(np.random.default_rng(1), plan)
    assert np.array_equal(seqs, np.broadcast_to(plan, seqs.shape))
    out = ctl.plan_step(
        np.random.default_rng(1),
        plan,
        np.array([1.0, 0, 0, 0]),
        np.zeros(3),
        np.zeros(5),
        np.zeros(3),
    )
    np.testing.assert_allclose(out, plan)


def test_weights() -> None:
    w = mppi_weights([1.0, 2.0, np.inf, 3.0], 0.5)
    assert w[2] == 0.0 and w[0] > w[1] > w[3] > 0 and abs(w.sum() - 1) < 1e-12
    with pytest.raises(ValueError):
        mppi_weights([np.nan, np.inf], 1.0)


def test_reference_prediction_is_taylor_and_clipped() -> None:
    t = np.array([0.1, 0.2])
    p = predict_reference(0.03, 0.01, -0.02, 0.0, t, 0.01, 0.06)
    np.testing.assert_allclose(p, 0.03 + 0.01 * t - 0.01 * t**2)
    assert predict_reference(0.059, 1.0, 0.0, 0.0, t, 0.01, 0.06).max() == 0.06


def test_torque_limit_and_reproducibility() -> None:
    env = _env()
    cfg = MPPIConfig(noise_std=3.0, seed=3, **SMALL)
    runs = []
    for seed in (3, 3, 4):
        ctl = MPPI(env.config, MPPIConfig(**{**cfg.__dict__, "seed": seed}))
        obs, _ = env.reset(seed=0, options={"initial_state": "random"})
        acts = []
        for k in range(6):
            a, _ = ctl.predict(obs, episode_start=k == 0)
            assert a.dtype == np.float32 and np.all(np.abs(a) <= 1.0)
            obs, *_, info = env.step(a)
            assert np.all(np.abs(info["torque"]) <= env.config.torque_limit)
            acts.append(a)
        runs.append(np.array(acts))
    assert np.array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])


def test_batch_rows_are_independent_episodes() -> None:
    env = _env()
    obs = [env.reset(seed=s, options={"initial_state": "random"})[0] for s in (1, 2)]
    ctl = MPPI(env.config, MPPIConfig(**SMALL))
    both, _ = ctl.predict(np.stack(obs), episode_start=np.array([True, True]))
    for i in range(2):
        one, _ = MPPI(env.config, MPPIConfig(**SMALL)).predict(obs[i], episode_start=True)
        np.testing.assert_array_equal(both[i], one)


def test_bad_input() -> None:
    env = _env()
    ctl = MPPI(env.config, MPPIConfig(**SMALL))
    obs, _ = env.reset(seed=0)
    bad = obs.copy()
    bad[3] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        ctl.predict(bad)
    with pytest.raises(ValueError):
        ctl.predict(obs[:9])
    with pytest.raises(ValueError, match="horizon"):
        MPPIConfig(horizon=0)
    with pytest.raises(ValueError, match="noise_correlation"):
        MPPIConfig(noise_correlation=1.0)
    with pytest.raises(TypeError):
        MPPI.from_config(env.config, horizn=3)
    with pytest.raises(ValueError, match="include_reference"):
        MPPI(EnvConfig(include_reference=False))


def test_exact_nominal_model_predicts_the_env() -> None:
    """With the env's own substeps the nominal rollout's e_e is the env's (same kernel)."""
    env = _env()
    ctl = MPPI(
        env.config,
        MPPIConfig(model_substeps=None, area_scale=1.0, rate_weight=0.0, basin_weight=0.0, **SMALL),
    )
    obs, _ = env.reset(seed=0)
    q, w, _ = env.state
    seq = np.random.default_rng(0).uniform(-1, 1, size=(1, 5, 3))
    s_ref = np.zeros(5)
    cost = ctl.costs(q, w, s_ref, np.zeros(3), seq)[0]
    s_eff = [env.step(seq[0, h])[4]["S_eff"] for h in range(5)]
    assert cost == pytest.approx(float(np.sum(np.square(s_eff))), rel=1e-12)


def test_smoke_closed_loop_tracks() -> None:
    env = _env()
    ctl = MPPI.from_config(env.config)
    obs, info = env.reset(options={"initial_state": "paper", "reference": "paper"})
    errs = []
    for k in range(30):
        a, _ = ctl.predict(obs, episode_start=k == 0)
        obs, _, term, _, info = env.step(a)
        assert not term
        errs.append(abs(info["e_e"]))
    assert np.mean(errs[-10:]) < 10e-4  # below 10 cm^2 after 2 s (24 cm^2 at the start)
