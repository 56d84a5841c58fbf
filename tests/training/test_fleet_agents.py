"""The shared-parameter route of ``DragConstellation-v0``: the satellite rows against the
Gymnasium id and the PettingZoo view, the shaped reward against its definition, the fleet's
same-step reset, and a smoke run that resumes and loads."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from seff_gym.dynamics.mean_elements import min_time_double_integrator  # noqa: E402
from seff_gym.envs.constellation.env import ConstellationEnv  # noqa: E402
from training.fleet_agents import (  # noqa: E402
    FleetAgentsVecEnv,
    FleetPolicy,
    FleetTrainConfig,
    train,
)

SMALL = {"n_satellites": 4, "episode_seconds": 20 * 86400.0}


def _levels(rng: np.random.Generator, venv: FleetAgentsVecEnv) -> np.ndarray:
    return rng.integers(0, 3, venv.num_envs)


def test_row_f_n_plus_k_is_satellite_k_of_fleet_f() -> None:
    """Fleet ``f`` of the rows is the single env seeded ``s + f`` flying the same levels
    (levels 0, 1, 2: commands -1, 0, +1), satellite by satellite."""
    venv = FleetAgentsVecEnv(3, env_kwargs=SMALL)
    venv.seed(7)
    obs = venv.reset()
    envs = [ConstellationEnv(**SMALL, action_levels=3) for _ in range(3)]
    single = [env.reset(seed=7 + f)[0] for f, env in enumerate(envs)]
    rng = np.random.default_rng(0)
    for _ in range(30):
        np.testing.assert_array_equal(obs, np.concatenate(single).reshape(12, 8))
        levels = _levels(rng, venv)
        venv.step_async(levels)
        obs, reward, dones, infos = venv.step_wait()
        single = [env.step(levels[4 * f : 4 * f + 4])[0] for f, env in enumerate(envs)]
        assert not dones.any()


def test_the_shaped_reward_is_minus_one_plus_the_drop_in_time_to_go() -> None:
    """``-1 + (T - T') / T_d`` per satellite, ``T`` the double integrator's minimum time at
    half the satellite's span, recomputed here from the scalar formula."""
    venv = FleetAgentsVecEnv(2, env_kwargs=SMALL)
    venv.seed(1)
    venv.reset()
    model, rows = venv.model, venv.venv.rows
    period = model.config.decision_period

    def times() -> np.ndarray:
        half = 0.5 * model.authority
        return np.array(
            [
                [
                    min_time_double_integrator(
                        rows.phase_error[f, k], rows.drift_error[f, k], half[k]
                    )
                    for k in range(4)
                ]
                for f in range(2)
            ]
        )

    rng = np.random.default_rng(2)
    for _ in range(10):
        before = times()
        venv.step_async(_levels(rng, venv))
        _, reward, _, _ = venv.step_wait()
        want = -1.0 + (before - times()) / period - rows.safe
        np.testing.assert_allclose(reward, want.ravel().astype(np.float32), rtol=1e-6, atol=1e-4)
    team = FleetAgentsVecEnv(2, reward="team", env_kwargs=SMALL)
    team.seed(1)
    team.reset()
    team.step_async(np.ones(8, np.int64))
    _, reward, _, _ = team.step_wait()
    assert reward[0] == reward[3] and reward[4] == reward[7]  # the fleet's, per satellite


def test_a_fleet_that_ends_is_reset_in_the_same_step_with_its_final_rows_kept() -> None:
    """Satellites released closer than the minimum separation collide at the first
    decision: every row of the fleet is done, pays the penalty, keeps its final
    observation, and starts again from a fresh release."""
    kw = {**SMALL, "release_spacing_m": 400.0, "min_separation_m": 450.0}
    venv = FleetAgentsVecEnv(1, collision_penalty=100.0, env_kwargs=kw)
    venv.seed(3)
    first = venv.reset()
    venv.step_async(np.ones(4, np.int64))
    obs, reward, dones, infos = venv.step_wait()
    assert dones.all() and (reward < -99.0).all()
    for i in range(4):
        assert infos[i]["fleet"] == {"captured": False, "days": infos[i]["fleet"]["days"]}
        assert infos[i]["episode"]["l"] == 1
        assert infos[i]["terminal_observation"].shape == (8,)
        assert not infos[i]["TimeLimit.truncated"]
    assert obs[:, 7].max() == 0.0  # the new episode's first observation (elapsed share 0)
    assert not np.array_equal(obs, first)  # a new draw from the fleet's generator


def test_bad_settings_are_named() -> None:
    with pytest.raises(ValueError, match="reward"):
        FleetAgentsVecEnv(1, reward="mine")
    with pytest.raises(ValueError, match="n_fleets"):
        FleetTrainConfig(n_fleets=0)
    with pytest.raises(ValueError, match="learning_rate"):
        FleetTrainConfig(learning_rate=float("nan"))


def test_a_smoke_run_resumes_from_its_checkpoint_and_loads_as_a_law(tmp_path) -> None:
    kw = dict(n_fleets=2, n_steps=16, batch_size=64, n_epochs=1, env_kwargs=SMALL)
    first = FleetTrainConfig(total_steps=128, checkpoint_every=128, **kw)
    train(first, tmp_path, log=False)
    record = json.loads((tmp_path / "config.json").read_text())
    assert record["timesteps"] == 128 and len(record["history"]) == 1
    assert record["resolved"]["env_kwargs"] == {**SMALL, "action_levels": 3}
    assert (tmp_path / "checkpoints" / "ppo_128_steps.zip").is_file()
    more = FleetTrainConfig(total_steps=256, checkpoint_every=128, **kw)
    path = train(more, tmp_path, log=False)  # goes on from the checkpoint
    record = json.loads((tmp_path / "config.json").read_text())
    assert record["timesteps"] == 256 and [h["timesteps"] for h in record["history"]] == [128, 256]
    env = ConstellationEnv(**SMALL)
    obs, _ = env.reset(seed=0)
    level = FleetPolicy(path, command="level")
    action = level(obs)
    assert action.shape == (4,) and set(action.tolist()) <= {-1.0, 0.0, 1.0}
    sb3 = level.model.predict(obs.reshape(4, 8), deterministic=True)[0]
    np.testing.assert_array_equal(level.levels(obs), sb3)
    mean = FleetPolicy(path)  # the mean of SB3's own distribution: p(high) - p(low)
    obs_t, _ = mean.model.policy.obs_to_tensor(obs.reshape(4, 8))
    probs = mean.model.policy.get_distribution(obs_t).distribution.probs.detach().numpy()
    np.testing.assert_allclose(mean(obs), probs[:, 2] - probs[:, 0], rtol=1e-6, atol=1e-7)
    with pytest.raises(ValueError, match="command"):
        FleetPolicy(path, command="sample")
