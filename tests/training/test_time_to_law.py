"""The time-to-law log: batched episode returns equal single-env returns; a smoke run."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from seff_gym.envs import SeffVectorEnv  # noqa: E402
from training.time_to_law import episode_returns, main  # noqa: E402


def test_batched_returns_equal_single_env_returns():
    kw = {"reference": "mixed", "initial_state": "random", "episode_seconds": 3.0}
    seeds = [5, 6, 7]
    act = np.array([0.3, -0.2, 0.1], np.float32)
    venv = SeffVectorEnv(3, **kw)
    got = episode_returns(venv, {"seed": seeds}, lambda o: np.tile(act, (len(o), 1)))
    env = gym.make("seff_gym/SeffTracking-v0", **kw)
    for s, r in zip(seeds, got, strict=True):
        env.reset(seed=s)
        total, done = 0.0, False
        while not done:
            _, rew, term, trunc, _ = env.step(act)
            total += rew
            done = term or trunc
        assert r == pytest.approx(total, rel=1e-12)


def test_smoke_run_writes_the_log(tmp_path, capsys):
    out = tmp_path / "log.json"
    main(
        [
            "--n-envs",
            "2",
            "--timesteps",
            "64",
            "--eval-freq",
            "32",
            "--eval-episodes",
            "1",
            "--hyperparams",
            "n_steps=16",
            "batch_size=32",
            "n_epochs=1",
            "--json",
            str(out),
        ]
    )
    text = capsys.readouterr().out
    assert "paper's law: paper case" in text and "eval set" in text
    data = json.loads(out.read_text())
    assert data["law"]["paper case"] > 0 and len(data["log"]) >= 2
    assert [r["steps"] for r in data["log"]] == sorted(r["steps"] for r in data["log"])
    with pytest.raises(ValueError, match="positive"):
        main(["--eval-freq", "0"])
