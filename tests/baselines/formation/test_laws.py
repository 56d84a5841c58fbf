"""Tests of the formation baselines and of the 'attitude' inner loop they sit on."""

from __future__ import annotations

import numpy as np
import pytest

from baselines import BacksteppingTracking
from baselines.formation.laws import BacksteppingFormation, LeonardSwitching, SaturatedLQR
from seff_gym.envs.attitude.config import EnvConfig
from seff_gym.envs.formation.config import IDEAL_LAG_S, IDEAL_SLEW_RATE
from seff_gym.envs.formation.env import FormationEnv
from seff_gym.envs.formation.inner_loop import measure_inner_loop

CONTROLLERS = (LeonardSwitching, SaturatedLQR, BacksteppingFormation)


def _run(env, ctl, seed, task):
    obs, _ = env.reset(seed=seed, options={"task": task})
    errs = []
    while True:
        obs, _, term, trunc, info = env.step(ctl.predict(obs)[0])
        errs.append((info["position_error"], info["drift_rate"]))
        if term or trunc:
            return np.array(errs), info


@pytest.mark.parametrize("cls", CONTROLLERS)
@pytest.mark.parametrize("task", ["rendezvous", "station_keeping"])
def test_baselines_converge(cls, task):
    env = FormationEnv()
    ctl = cls.from_env(env)
    errs, info = _run(env, ctl, 2, task)  # seed 2: a 6.9 km rendezvous
    last6h = errs[-360:]
    assert last6h[:, 0].max() < 50.0  # tens of metres
    assert np.abs(last6h[:, 1]).max() < 2e-3  # mm/s of secular drift
    assert not info["lost"]


def test_predict_interface():
    env = FormationEnv()
    obs, _ = env.reset(seed=0)
    for cls in CONTROLLERS:
        ctl = cls.from_env(env)
        a, state = ctl.predict(obs, state="s")
        assert a.shape == (1,) and a.dtype == np.float32 and state == "s"
        batch, _ = ctl.predict(np.stack([obs, obs]))
        assert batch.shape == (2, 1) and np.all(np.abs(batch) <= 1)
        np.testing.assert_array_equal(batch[0], a)


def test_decoupled_coordinates_without_input():
    """ybar' = -3 h and h' = 0 with no differential drag; the oscillator keeps its energy."""
    env = FormationEnv(leader_area=None)
    obs, info = env.reset(seed=0, options={"initial_state": [40.0, 1000.0, 0, 0.02, 0.01, 0]})
    ctl = LeonardSwitching.from_env(env)
    s_eq = ctl.model.s_eq
    action = np.array([ctl.model.action_of(s_eq)], np.float32)
    for _ in range(30):  # let S_eff settle on the drag-free area
        obs, *_ = env.step(action)
    e0, h0, xi0, eta0 = ctl.decoupled(ctl.decode(obs))
    for _ in range(200):
        obs, *_ = env.step(action)
    e1, h1, xi1, eta1 = ctl.decoupled(ctl.decode(obs))
    assert h1 == pytest.approx(h0, rel=1e-4)
    assert e1 - e0 == pytest.approx(-3.0 * h0 * 200 * 60.0, rel=1e-3)
    assert xi1**2 + eta1**2 == pytest.approx(xi0**2 + eta0**2, rel=1e-3)


def test_ideal_loop_figures_are_measured():
    fig = measure_inner_loop(BacksteppingTracking.from_config(EnvConfig()))
    assert fig["lag_time_constant"] == pytest.approx(IDEAL_LAG_S, rel=0.02)
    assert fig["slew_rate"] == pytest.approx(IDEAL_SLEW_RATE, rel=0.02)
    assert fig["small_step_final_error"] < 1e-5 and fig["large_step_final_error"] < 1e-4


def test_ideal_and_attitude_loops_agree_on_a_slow_command():
    kw = {"episode_seconds": 3600.0}
    ideal = FormationEnv(**kw)
    att = FormationEnv(
        inner_loop="attitude", inner_controller="baselines:BacksteppingTracking", **kw
    )
    ideal.reset(seed=0)
    att.reset(seed=0)
    for k in range(6):
        a = np.array([0.8 * np.cos(2 * np.pi * k / 16)], np.float32)
        _, ri, _, _, ii = ideal.step(a)
        _, ra, _, _, ia = att.step(a)
        # within the lag: the area differs by far less than one lag's worth of slew
        assert abs(ii["S_eff"] - ia["S_eff"]) < 1e-4 * IDEAL_LAG_S
        assert abs(ii["S_mean"] - ia["S_mean"]) < 1e-4 * IDEAL_LAG_S
    np.testing.assert_allclose(att.state, ideal.state, rtol=1e-5, atol=1e-4)
    assert "inner_saturated" in ia


def test_attitude_mode_controller_resolution():
    with pytest.raises(ValueError, match="inner_controller"):
        FormationEnv(inner_loop="attitude", inner_controller="nowhere:Nothing")
    with pytest.raises(ValueError, match="inner_controller"):
        FormationEnv(inner_loop="attitude", inner_controller=object())
    env = FormationEnv(inner_loop="attitude", inner_controller=BacksteppingTracking)
    env.reset(seed=0)
    _, r, term, trunc, info = env.step(np.zeros(1, np.float32))
    assert 0.0 <= r <= 1.0 and not term and np.isfinite(info["S_eff"])


def test_evaluate_formation_writes_results(tmp_path):
    import json

    from baselines.formation.evaluate import evaluate_formation, results_table

    res = evaluate_formation(
        tmp_path,
        seeds=1,
        tasks=("station_keeping",),
        baselines=("backstepping", "passive"),
        episode_seconds=6 * 3600.0,
    )
    data = json.loads((tmp_path / "formation_results.json").read_text())
    assert data["results"].keys() == {"backstepping", "passive"}
    sk = data["results"]["backstepping"]["station_keeping"]["summary"]
    assert sk["converged"] == 1 and sk["final_position_error_m"]["mean"] < 50.0
    passive = data["results"]["passive"]["station_keeping"]["summary"]
    assert passive["command_tv_cm2"]["mean"] == 0.0
    # drag is not free: both satellites lose altitude, by S/m-proportional amounts
    assert sk["altitude_loss_leader_m"]["mean"] > 100.0
    assert "| backstepping | station_keeping | 1/1 |" in results_table(res)
    with pytest.raises(ValueError, match="baselines"):
        evaluate_formation(tmp_path, baselines=("ppo",))
