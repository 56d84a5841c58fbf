"""Formation agents in ``seff-gym evaluate``: training on the native formation vector env,
held commands, scoring beside the baselines on the same episodes."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3.common.env_util import make_vec_env  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: E402

from baselines.formation.evaluate import decision_steps, run_episode  # noqa: E402
from seff_gym.envs.formation.env import FormationEnv  # noqa: E402
from seff_gym.envs.registration import FORMATION_ID  # noqa: E402
from training.artifacts import discover_agents  # noqa: E402
from training.formation_scoring import score_formation  # noqa: E402
from training.sb3_vec_env import make_sb3_vec_env  # noqa: E402
from training.train import TrainConfig, check_env_kwargs, train  # noqa: E402

SHORT = {"control_period": 600.0, "episode_seconds": 6000.0, "task": "mixed"}  # 10 steps


def test_native_adapter_matches_dummy_vec_env_bit_for_bit() -> None:
    ours = make_sb3_vec_env(FORMATION_ID, 3, seed=5, env_kwargs=SHORT)
    ref = make_vec_env(FORMATION_ID, n_envs=3, seed=5, env_kwargs=SHORT, vec_env_cls=DummyVecEnv)
    assert np.array_equal(ours.reset(), ref.reset())
    rng = np.random.default_rng(0)
    done = 0
    for _ in range(25):
        act = rng.uniform(-1, 1, (3, 1)).astype(np.float32)
        oa, ra, da, ia = ours.step(act)
        ob, rb, db, ib = ref.step(act)
        assert np.array_equal(oa, ob) and np.array_equal(ra, rb) and np.array_equal(da, db)
        for a, b in zip(ia, ib, strict=True):
            assert a["TimeLimit.truncated"] == b["TimeLimit.truncated"]
            if "terminal_observation" in b:
                assert np.array_equal(a["terminal_observation"], b["terminal_observation"])
                assert a["episode"]["r"] == b["episode"]["r"]
        done += int(da.sum())
    assert done == 6  # two 10-step episodes per sub-env


def test_formation_env_kwargs_are_checked_against_formation_config() -> None:
    cfg = check_env_kwargs(FORMATION_ID, {"control_period": 600.0, "task": "mixed"})
    assert cfg.control_period == 600.0 and cfg.task.name == "mixed"
    with pytest.raises(ValueError, match="torque_limit"):
        check_env_kwargs(FORMATION_ID, {"torque_limit": 0.01})
    with pytest.raises(ValueError, match="task"):
        check_env_kwargs(FORMATION_ID, {"task": "loiter"})


class _Counting:
    """Commands +1 then -1 alternately, and counts its calls."""

    def __init__(self, period=None):
        if period is not None:
            self.control_period = period
        self.calls = 0

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        self.calls += 1
        return np.array([1.0 if self.calls % 2 else -1.0], np.float32), state


def test_held_commands_decide_every_kth_step() -> None:
    env = FormationEnv(episode_seconds=3600.0)  # 60 steps of 60 s
    assert decision_steps(_Counting(), 60.0) == 1 and decision_steps(_Counting(600), 60.0) == 10
    with pytest.raises(ValueError, match="control_period"):
        decision_steps(_Counting(90.0), 60.0)
    ctl = _Counting(600.0)
    ep = run_episode(env, ctl, 0, "rendezvous")
    assert ctl.calls == 6
    cmd = ep["series"][1:, 4]  # the command of each step: constant over each 10-step block
    assert all(np.ptp(cmd[k : k + 10]) == 0.0 for k in range(0, 60, 10))
    assert cmd[0] != cmd[10]


def test_a_formation_agent_is_scored_beside_the_baselines(tmp_path: Path) -> None:
    train(
        TrainConfig(
            algo="ppo",
            env_id=FORMATION_ID,
            seed=0,
            total_timesteps=64,
            n_envs=2,
            out_dir=tmp_path / "runs",
            eval_freq=0,
            checkpoint_freq=0,
            progress_bar=False,
            tensorboard=False,
            env_kwargs=SHORT,
            hyperparams={"n_steps": 32, "batch_size": 32, "n_epochs": 1},
            ship_to=tmp_path / "agents",
        )
    )
    agents = discover_agents(tmp_path / "agents", (FORMATION_ID,))
    assert len(agents) == 1
    notes: list[str] = []
    res = score_formation(tmp_path / "out", agents, 1, notes, figures=False)
    assert not notes
    rows = res["results"]
    assert {"saturated_lqr", "backstepping", "ppo seed0", "ppo (1 seeds)"} <= set(rows)
    assert res["decision_period_s"] == {"ppo seed0": 600.0}
    for task in ("rendezvous", "station_keeping"):
        assert rows["ppo (1 seeds)"][task]["episodes"] == rows["ppo seed0"][task]["episodes"]
        assert np.isfinite(rows["ppo seed0"][task]["episodes"][0]["final_position_error_m"])
    saved = json.loads((tmp_path / "out" / "formation_results.json").read_text())
    assert set(saved["results"]) == set(rows)
