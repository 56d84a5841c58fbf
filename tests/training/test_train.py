"""Smoke tests of ``seff-gym train``: both algorithms on both ids, save/load, resume, errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from training.artifacts import (  # noqa: E402
    SHIPPED_FILES,
    companion_paths,
    discover_agents,
    latest_checkpoint,
    run_dir,
    ship_run,
    verify_manifest,
    write_manifest,
)
from training.policies import AgentPolicy  # noqa: E402
from training.serialization import load_algo  # noqa: E402
from training.train import TrainConfig, main, train  # noqa: E402
from training.zoo_config import LinearSchedule, load_section, safe_eval  # noqa: E402

ENV_IDS = ("seff_gym/SeffTracking-v0", "seff_gym/SeffSunTracking-v0")
ROOT = Path(__file__).resolve().parents[2]


def _spaces(env_id: str = ENV_IDS[0]) -> tuple:
    import gymnasium as gym

    env = gym.make(env_id, **SHORT)
    return env.observation_space, env.action_space


# Short episodes (3 s = 30 actions) keep the evaluation callback cheap (the step reference's
# rise time must fit in an episode quarter).
SHORT = {"episode_seconds": 3.0, "reference_rise_time": 0.5}
SMOKE_HP = {
    "ppo": {"n_steps": 64, "batch_size": 64, "n_epochs": 2},
    "sac": {"learning_starts": 50, "buffer_size": 2000, "batch_size": 32},
    "tqc": {"learning_starts": 50, "buffer_size": 2000, "batch_size": 32},
}


def _config(tmp_path: Path, algo: str, env_id: str = ENV_IDS[0], **kw) -> TrainConfig:
    base = dict(
        algo=algo,
        env_id=env_id,
        seed=3,
        total_timesteps=256 if algo == "ppo" else 160,
        out_dir=tmp_path,
        n_envs=2 if algo == "ppo" else 1,
        eval_freq=128 if algo == "ppo" else 80,
        eval_episodes=1,
        checkpoint_freq=128 if algo == "ppo" else 80,
        progress_bar=False,
        env_kwargs=dict(SHORT),
        hyperparams=dict(SMOKE_HP[algo]),
    )
    base.update(kw)
    return TrainConfig(**base)


@pytest.mark.parametrize("algo", ["ppo", "sac"])
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_smoke_training_writes_artifacts(tmp_path: Path, algo: str, env_id: str) -> None:
    out = train(_config(tmp_path, algo, env_id))
    assert out == run_dir(tmp_path, env_id, algo, 3)
    for name in (
        "model.zip",
        "vecnormalize.npz",
        "evaluations.npz",
        "config.json",
        "best_model.zip",
        "best_model_vecnormalize.npz",
    ):
        assert (out / name).is_file(), name
    assert list((out / "monitor").glob("*.monitor.csv"))
    assert list((out / "tb").iterdir())
    ckpt = latest_checkpoint(out)
    assert ckpt is not None and companion_paths(ckpt)[0].is_file()
    rec = json.loads((out / "config.json").read_text())
    assert rec["status"] == "finished"
    assert rec["num_timesteps"] >= rec["resolved"]["n_timesteps"]
    assert rec["resolved"]["env_kwargs"]["reference"] == "mixed"
    assert rec["resolved"]["env_kwargs"]["episode_seconds"] == 3.0
    assert rec["train_config"]["seed"] == 3
    with np.load(out / "evaluations.npz") as d:
        assert d["results"].shape == (len(d["timesteps"]), 1)
        assert d["timesteps"][-1] == rec["num_timesteps"]
        assert np.all(np.diff(d["timesteps"]) > 0)
    assert not list(out.rglob("*.tmp"))  # atomic writes leave no temporaries
    assert not list(out.rglob("*.pkl"))  # no pickle is written
    agents = discover_agents(tmp_path, ENV_IDS)
    assert [(a.env_id, a.algo, a.seed) for a in agents] == [(env_id, algo, 3)]
    shipped = ship_run(out, tmp_path / "agents")
    assert sorted(p.name for p in shipped.iterdir()) == sorted(SHIPPED_FILES)
    assert [a.model_path for a in discover_agents(tmp_path / "agents", ENV_IDS)] == [
        shipped / "model.zip"
    ]


def test_save_load_round_trip_with_normalisation(tmp_path: Path) -> None:
    import gymnasium as gym
    from stable_baselines3 import PPO

    out = train(_config(tmp_path, "ppo", checkpoint_freq=256))
    spaces = _spaces()
    policy = AgentPolicy("ppo", out / "model.zip", out / "vecnormalize.npz", spaces=spaces)
    vn = policy.vec_normalize
    assert vn.norm_obs and np.any(np.abs(vn.mean) > 1e-3)  # learned statistics, not defaults

    # Independent reload through SB3's own (pickling) API gives the same actions.
    model = PPO.load(out / "model.zip", device="cpu")
    env = gym.make(ENV_IDS[0], **SHORT)
    opts = {"initial_state": "random", "reference": "random"}
    obs = np.stack([env.reset(seed=s, options=opts)[0] for s in range(5)])
    assert len(np.unique(obs[:, 0])) == 5
    # row by row, as AgentPolicy predicts (a batched matmul rounds differently)
    a_ref = np.stack([model.predict(vn.normalize_obs(o), deterministic=True)[0] for o in obs])
    a, _ = policy.predict(obs)
    np.testing.assert_array_equal(a, a_ref)
    # The statistics matter: raw observations would give other actions.
    a_raw, _ = model.predict(obs, deterministic=True)
    assert not np.allclose(a_raw, a)
    # Reloading twice is reproducible (no hidden state in the policy wrapper).
    again = AgentPolicy("ppo", out / "model.zip", out / "vecnormalize.npz", spaces=spaces)
    np.testing.assert_array_equal(again.predict(obs)[0], a)


def test_resume_continues_the_step_count(tmp_path: Path) -> None:
    first = train(_config(tmp_path, "ppo", total_timesteps=256, checkpoint_freq=128))
    ckpt = first / "checkpoints" / "ppo_128_steps.zip"
    assert ckpt.is_file()
    out = train(_config(tmp_path, "ppo", total_timesteps=512, resume=ckpt))
    rec = json.loads((out / "config.json").read_text())
    assert rec["resumed_from"] == str(ckpt)
    assert rec["num_timesteps"] == 512
    assert load_algo("ppo", out / "model.zip", spaces=_spaces()).num_timesteps == 512
    with np.load(out / "evaluations.npz") as d:
        ts = list(d["timesteps"])
    assert ts[0] == 128 and ts[-1] == 512 and ts == sorted(set(ts))
    # A run folder resumes from its newest checkpoint; nothing left to do -> same count.
    again = train(_config(tmp_path, "ppo", total_timesteps=512, resume=out))
    assert json.loads((again / "config.json").read_text())["num_timesteps"] == 512


@pytest.mark.parametrize("algo", ["sac", "tqc"])
def test_off_policy_resume_with_replay_buffer(tmp_path: Path, algo: str) -> None:
    out = train(
        _config(
            tmp_path,
            algo,
            total_timesteps=120,
            checkpoint_freq=60,
            save_replay_buffer=True,
            eval_freq=0,
        )
    )
    ckpt = latest_checkpoint(out)
    _, rb = companion_paths(ckpt)
    assert rb.is_file()
    assert len(list((out / "checkpoints").glob("*_replay_buffer.npz"))) == 1
    out2 = train(_config(tmp_path, algo, total_timesteps=180, resume=ckpt, eval_freq=0))
    model = load_algo(algo, out2 / "model.zip", spaces=_spaces())
    assert model.num_timesteps == 180
    assert type(model).__name__ == algo.upper()
    assert json.loads((out2 / "config.json").read_text())["status"] == "finished"


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--algo", "dqn"], "unknown algo"),
        (["--algo", "ppo", "--env", "seff_gym/Nope-v0"], "unknown env id"),
        (["--algo", "ppo", "--env", "CartPole-v1"], "no section"),
        (["--algo", "ppo", "--seed", "-1"], "seed"),
        (["--algo", "ppo", "--conf-file", "missing.yml"], "not found"),
        (["--algo", "ppo", "--resume", "missing.zip"], "checkpoint not found"),
    ],
)
def test_bad_input_raises_value_error(tmp_path: Path, argv: list[str], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        main([*argv, "--out-dir", str(tmp_path), "--no-progress-bar"])


def test_cli_exit_code_2_on_bad_input(tmp_path: Path, capsys) -> None:
    from training.cli import main as cli_main

    assert cli_main(["train", "--algo", "dqn", "--out-dir", str(tmp_path)]) == 2
    assert "unknown algo" in capsys.readouterr().err


def test_corrupt_checkpoint_is_a_clear_error(tmp_path: Path) -> None:
    bad = tmp_path / "ppo_10_steps.zip"
    bad.write_bytes(b"not a zip")
    (tmp_path / "ppo_10_steps_vecnormalize.npz").write_bytes(b"junk")
    with pytest.raises(ValueError, match="cannot"):
        train(_config(tmp_path, "ppo", resume=bad))
    with pytest.raises(ValueError, match="cannot load PPO model"):
        load_algo("ppo", bad, spaces=_spaces())


def test_zoo_files_parse_for_every_algo_and_id() -> None:
    from training.algorithms import ALGOS

    for algo in ALGOS:
        for env_id in ENV_IDS:
            s = load_section(ROOT / "training" / "hyperparams" / f"{algo}.yml", env_id)
            assert s.normalize is not None and s.normalize["norm_reward"] is False
            assert s.env_kwargs == {"reference": "mixed", "initial_state": "random"}
            assert isinstance(s.algo_kwargs["policy_kwargs"], dict)


def test_safe_eval_accepts_zoo_literals_and_rejects_code() -> None:
    import torch.nn as nn

    v = safe_eval("dict(net_arch=dict(pi=[64, 64], vf=[64]), activation_fn=nn.Tanh, x=-1e-3)")
    assert v == {"net_arch": {"pi": [64, 64], "vf": [64]}, "activation_fn": nn.Tanh, "x": -1e-3}
    for bad in ("__import__('os').system('true')", "open('x')", "nn.Module", "dict(**x)"):
        with pytest.raises(ValueError):
            safe_eval(bad)
    assert LinearSchedule(3e-4)(0.5) == pytest.approx(1.5e-4)


# --- run folders, stops and resumes (issue: work lost on stop, run folders mix runs) -------


def _argv(tmp_path: Path, algo: str = "ppo", **extra: str) -> list[str]:
    """CLI arguments equivalent to :func:`_config`."""
    cfg = _config(tmp_path, algo)
    argv = [
        "--algo",
        algo,
        "--env",
        cfg.env_id,
        "--seed",
        "3",
        "--out-dir",
        str(tmp_path),
        "--timesteps",
        str(cfg.total_timesteps),
        "--n-envs",
        str(cfg.n_envs),
        "--eval-freq",
        str(cfg.eval_freq),
        "--eval-episodes",
        "1",
        "--checkpoint-freq",
        str(cfg.checkpoint_freq),
        "--no-progress-bar",
        "--no-tensorboard",
        "--env-kwargs",
        *[f"{k}={v}" for k, v in SHORT.items()],
        "--hyperparams",
        *[f"{k}={v}" for k, v in SMOKE_HP[algo].items()],
    ]
    for k, v in extra.items():
        argv += [f"--{k.replace('_', '-')}", v]
    return argv


def test_fresh_run_into_a_used_folder_is_refused_unless_overwrite(tmp_path: Path) -> None:
    out = train(_config(tmp_path, "ppo", checkpoint_freq=64))
    assert len(list((out / "checkpoints").glob("*.zip"))) == 3  # 128, 192, 256 (keep 3)
    with pytest.raises(ValueError, match="already holds a run"):
        train(_config(tmp_path, "ppo"))
    again = train(_config(tmp_path, "ppo", total_timesteps=128, overwrite=True))
    # the old run's checkpoints are gone: a later resume cannot pick them
    assert sorted(p.name for p in (again / "checkpoints").glob("*.zip")) == ["ppo_128_steps.zip"]
    assert json.loads((again / "config.json").read_text())["num_timesteps"] == 128


def test_resume_keeps_the_interrupted_runs_budget_and_appends_monitor_logs(
    tmp_path: Path,
) -> None:
    first = train(_config(tmp_path, "ppo", total_timesteps=384, checkpoint_freq=128))
    monitor = sorted((first / "monitor").glob("*.monitor.csv"))
    before = [len(p.read_text().splitlines()) for p in monitor]
    ckpt = first / "checkpoints" / "ppo_256_steps.zip"
    out = train(_config(tmp_path, "ppo", total_timesteps=None, resume=ckpt))
    rec = json.loads((out / "config.json").read_text())
    assert rec["resolved"]["n_timesteps"] == 384  # not the YAML's 2e6
    assert rec["num_timesteps"] == 384
    after = [len(p.read_text().splitlines()) for p in monitor]
    assert all(a > b for a, b in zip(after, before, strict=True))  # appended, not truncated
    for p in monitor:  # one header block only
        assert sum(line.startswith("#") for line in p.read_text().splitlines()) == 1


def test_resume_falls_back_past_a_corrupt_newest_checkpoint(tmp_path: Path, capsys) -> None:
    first = train(_config(tmp_path, "ppo", total_timesteps=256, checkpoint_freq=128))
    (first / "checkpoints" / "ppo_256_steps.zip").write_bytes(b"torn")
    out = train(_config(tmp_path, "ppo", total_timesteps=384, resume=first))
    rec = json.loads((out / "config.json").read_text())
    assert rec["resumed_from"].endswith("ppo_128_steps.zip") and rec["num_timesteps"] == 384
    assert "skipping ppo_256_steps.zip" in capsys.readouterr().err


def test_failed_resume_leaves_nothing_behind(tmp_path: Path) -> None:
    first = train(_config(tmp_path / "a", "ppo", total_timesteps=128, checkpoint_freq=128))
    ckpt = first / "checkpoints" / "ppo_128_steps.zip"
    other = tmp_path / "b"
    kwargs = {**SHORT, "include_reference": False}  # 9 observations instead of 12
    with pytest.raises(ValueError, match="observations of shape"):
        train(_config(other, "ppo", resume=ckpt, env_kwargs=kwargs))
    assert not other.exists()
    snapshot = {p: p.stat().st_mtime_ns for p in first.rglob("*") if p.is_file()}
    with pytest.raises(ValueError, match="observations of shape"):
        train(_config(tmp_path / "a", "ppo", resume=ckpt, env_kwargs=kwargs))
    assert {p: p.stat().st_mtime_ns for p in first.rglob("*") if p.is_file()} == snapshot


def test_interrupt_writes_a_checkpoint_and_a_verbatim_resume_command(
    tmp_path: Path, monkeypatch, capsys
) -> None:
    import shlex

    from training.callbacks import FixedEpisodeEvalCallback

    real = FixedEpisodeEvalCallback.evaluate_now

    def stop_at_first_eval(self):
        if self.model.num_timesteps < 256:
            raise KeyboardInterrupt
        return real(self)

    monkeypatch.setattr(FixedEpisodeEvalCallback, "evaluate_now", stop_at_first_eval)
    assert main(_argv(tmp_path)) == 130
    out = run_dir(tmp_path, ENV_IDS[0], "ppo", 3)
    assert json.loads((out / "config.json").read_text())["status"] == "interrupted"
    assert latest_checkpoint(out) is not None
    line = [s for s in capsys.readouterr().err.splitlines() if s.startswith("  seff-gym train")]
    argv = shlex.split(line[-1])
    assert argv[:2] == ["seff-gym", "train"] and "--algo" in argv
    monkeypatch.setattr(FixedEpisodeEvalCallback, "evaluate_now", real)
    assert main(argv[2:]) == 0  # verbatim
    rec = json.loads((out / "config.json").read_text())
    assert rec["status"] == "finished" and rec["num_timesteps"] == 256


def test_sac_interrupt_saves_the_replay_buffer_by_default(tmp_path: Path, monkeypatch) -> None:
    from training.callbacks import FixedEpisodeEvalCallback

    def stop(self):
        raise KeyboardInterrupt

    monkeypatch.setattr(FixedEpisodeEvalCallback, "evaluate_now", stop)
    with pytest.raises(KeyboardInterrupt):
        train(_config(tmp_path, "sac", checkpoint_freq=1000))
    ckpt = latest_checkpoint(run_dir(tmp_path, ENV_IDS[0], "sac", 3))
    assert ckpt is not None and companion_paths(ckpt)[1].is_file()


def test_stop_after_learn_returns_still_saves_the_model(tmp_path: Path, monkeypatch) -> None:
    """SIGTERM during the final evaluation: the model is saved and the status is right."""
    import os
    import signal

    from training.callbacks import FixedEpisodeEvalCallback

    real = FixedEpisodeEvalCallback.evaluate_now

    def sigterm_at_the_end(self):
        if self.model.num_timesteps >= 256:  # after learn() returned
            os.kill(os.getpid(), signal.SIGTERM)
        return real(self)

    monkeypatch.setattr(FixedEpisodeEvalCallback, "evaluate_now", sigterm_at_the_end)
    rc = main(_argv(tmp_path, eval_freq="1000"))
    out = run_dir(tmp_path, ENV_IDS[0], "ppo", 3)
    assert rc == 130
    assert (out / "model.zip").is_file() and (out / "vecnormalize.npz").is_file()
    assert json.loads((out / "config.json").read_text())["status"] == "finished"


def test_ship_to_does_not_replace_a_shipped_agent_without_force(tmp_path: Path) -> None:
    agents = tmp_path / "agents"
    out = train(_config(tmp_path, "ppo", total_timesteps=128, ship_to=agents))
    shipped = agents / "SeffTracking-v0" / "ppo" / "seed3" / "model.zip"
    first = shipped.read_bytes()
    write_manifest(agents)
    with pytest.raises(ValueError, match="already holds a shipped agent"):  # before training
        train(_config(tmp_path, "ppo", total_timesteps=128, ship_to=agents, overwrite=True))
    assert (out / "model.zip").is_file()  # the refused run did not clear the old one
    with pytest.raises(ValueError, match="--force"):
        ship_run(out, agents)
    train(_config(tmp_path, "ppo", total_timesteps=192, ship_to=agents, overwrite=True, force=True))
    assert shipped.read_bytes() != first
    verify_manifest(agents, [shipped])  # shipping rewrote the manifest


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ({"hyperparams": {"learning_rate": "abc"}}, "learning_rate='abc': expected a number"),
        ({"hyperparams": {"n_steps": 6.5}}, "n_steps=6.5: expected an integer"),
        ({"hyperparams": {"learnin_rate": 1e-3}}, "unknown PPO hyperparameter 'learnin_rate'"),
        ({"env_kwargs": {"episode_seconds": 1e9}}, "steps per episode"),
        ({"env_kwargs": {**SHORT, "dt": 1e-9}}, "dt must be in"),
        ({"env_kwargs": {"frameskip": 2}}, "frameskip"),
    ],
)
def test_bad_settings_are_named_before_anything_is_built(
    tmp_path: Path, override: dict, message: str
) -> None:
    with pytest.raises(ValueError, match=message.replace("(", r"\(")):
        train(_config(tmp_path, "ppo", **override))
    assert not any(tmp_path.iterdir())


def test_caps_hyperparameters_pass_beside_the_algorithms_own() -> None:
    """CAPS keys do not hide PPO's own parameters from the name and type check."""
    from training.train import _check_hyperparams

    _check_hyperparams("ppo", {"caps_temporal": 1.0, "learning_rate": 1e-3, "n_steps": 64})
    with pytest.raises(ValueError, match="unknown PPO hyperparameter 'learnin_rate'"):
        _check_hyperparams("ppo", {"caps_temporal": 1.0, "learnin_rate": 1e-3})


def test_command_line_values_read_as_yaml_with_exponent_numbers() -> None:
    from training.train import parse_key_value

    assert parse_key_value("learning_rate=3e-4") == ("learning_rate", 3e-4)  # YAML 1.1: a string
    assert parse_key_value("n_steps=64") == ("n_steps", 64)
    assert parse_key_value("gamma=0.99") == ("gamma", 0.99)
    assert parse_key_value("reference=mixed") == ("reference", "mixed")
    assert parse_key_value("learning_rate=lin_3e-4") == ("learning_rate", "lin_3e-4")


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ({"hyperparams": {**SMOKE_HP["ppo"], "n_steps": 0}}, r"n_steps=0: must be in \[1"),
        ({"hyperparams": {**SMOKE_HP["ppo"], "batch_size": 0}}, r"batch_size=0: must be in \[2"),
        ({"hyperparams": {**SMOKE_HP["ppo"], "gamma": 1.5}}, r"gamma=1.5: must be in"),
        ({"device": "bogus"}, "device: 'bogus' is not a torch device"),
    ],
)
def test_hyperparameters_and_device_out_of_range_are_named_before_any_file(
    tmp_path: Path, override: dict, message: str
) -> None:
    """SB3 would stop them with a bare assert (after the run folder exists, which then
    blocked every later run) or a torch RuntimeError."""
    with pytest.raises(ValueError, match=message):
        train(_config(tmp_path, "ppo", **override))
    assert not any(tmp_path.iterdir())


def test_unusable_output_folders_are_named_before_training(tmp_path: Path) -> None:
    a_file = tmp_path / "afile"
    a_file.write_text("x")
    with pytest.raises(ValueError, match="cannot create output folder .*afile"):
        train(_config(a_file, "ppo"))
    with pytest.raises(ValueError, match="afile exists and is not a folder"):
        train(_config(tmp_path / "runs", "ppo", ship_to=a_file))  # not after training
    assert not (tmp_path / "runs" / "SeffTracking-v0" / "ppo" / "seed3" / "model.zip").exists()


def _kill_before_the_final_evaluation(tmp_path: Path, monkeypatch) -> Path:
    """A run whose last checkpoint is at the budget, killed before its final evaluation
    and save (what SIGKILL leaves: status 'running', no model.zip)."""
    from training import train as train_module

    def killed(*args, **kwargs):
        raise SystemExit("killed")  # nothing after learn() runs

    monkeypatch.setattr(train_module, "finish_run", killed)
    with pytest.raises(SystemExit):
        train(_config(tmp_path, "ppo", checkpoint_freq=128))
    monkeypatch.undo()
    out = run_dir(tmp_path, ENV_IDS[0], "ppo", 3)
    assert (out / "checkpoints" / "ppo_256_steps.zip").is_file()
    assert not (out / "model.zip").exists()
    return out


def test_resume_after_the_last_checkpoint_finishes_the_run(tmp_path: Path, monkeypatch) -> None:
    """Resuming at the budget ran no learn(), so the evaluation callback was never
    initialised (it raised AttributeError): now it evaluates and saves the model."""
    out = _kill_before_the_final_evaluation(tmp_path, monkeypatch)
    assert json.loads((out / "config.json").read_text())["status"] == "running"
    train(_config(tmp_path, "ppo", total_timesteps=None, resume=out))
    rec = json.loads((out / "config.json").read_text())
    assert rec["status"] == "finished" and rec["num_timesteps"] == 256
    assert (out / "model.zip").is_file()
    with np.load(out / "evaluations.npz") as ev:
        assert int(ev["timesteps"][-1]) == 256


def test_resuming_a_finished_run_is_a_no_op_that_says_so(tmp_path: Path, capsys) -> None:
    out = train(_config(tmp_path, "ppo", checkpoint_freq=128))
    snapshot = {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()}
    assert main(_argv(tmp_path, resume=str(out))) == 0
    assert "already finished at 256 steps" in capsys.readouterr().err
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()} == snapshot
    assert json.loads((out / "config.json").read_text())["status"] == "finished"


def test_a_run_killed_before_its_first_checkpoint_resumes_from_step_0(
    tmp_path: Path, monkeypatch, capsys
) -> None:
    from training.callbacks import FixedEpisodeEvalCallback

    def killed(self):
        raise SystemExit("killed")

    monkeypatch.setattr(FixedEpisodeEvalCallback, "evaluate_now", killed)
    with pytest.raises(SystemExit):
        train(_config(tmp_path, "ppo", checkpoint_freq=1000))
    monkeypatch.undo()
    out = run_dir(tmp_path, ENV_IDS[0], "ppo", 3)
    assert latest_checkpoint(out) is None and (out / "config.json").is_file()
    with pytest.raises(ValueError, match="already holds a run; resume it"):
        train(_config(tmp_path, "ppo"))
    train(_config(tmp_path, "ppo", resume=out))  # what that message says to do
    assert "before its first checkpoint; starting it again" in capsys.readouterr().err
    rec = json.loads((out / "config.json").read_text())
    assert rec["status"] == "finished" and rec["num_timesteps"] == 256


def test_an_unreadable_learning_curve_stops_the_resume(tmp_path: Path) -> None:
    """It used to be dropped silently (the curve restarted at the checkpoint)."""
    out = train(_config(tmp_path, "ppo", total_timesteps=128, checkpoint_freq=128))
    np.savez(out / "evaluations.npz", timesteps=np.array([1, "a"], dtype=object))
    with pytest.raises(ValueError, match="cannot read the learning curve"):
        train(_config(tmp_path, "ppo", total_timesteps=256, resume=out))


def test_init_from_starts_a_fresh_run_from_an_agents_weights_and_statistics(
    tmp_path: Path,
) -> None:
    """``--init-from`` (fine-tuning a student): the new run's policy, before any update, is
    the agent's, parameter for parameter, and its observation statistics are the agent's;
    the step count starts at 0 and the record names the source. A network of another
    shape, a missing agent and a combination with resume are refused by name."""
    import torch

    from training.serialization import load_obs_normalizer
    from training.train import build_envs, build_model, prepare_run

    source = train(_config(tmp_path / "a", "ppo", eval_freq=0, checkpoint_freq=0))
    cfg = _config(tmp_path / "b", "ppo", seed=4, init_from=source)
    run = prepare_run(cfg)
    build_envs(run)
    build_model(run)
    trained = load_algo("ppo", source / "model.zip", spaces=_spaces())
    for (k, mine), (_, theirs) in zip(
        run.model.policy.state_dict().items(), trained.policy.state_dict().items(), strict=True
    ):
        assert torch.equal(mine, theirs), k
    stats = load_obs_normalizer(source / "vecnormalize.npz", _spaces()[0].shape)
    np.testing.assert_array_equal(run.venv.obs_rms.mean, stats.mean)
    np.testing.assert_array_equal(run.venv.obs_rms.var, stats.var)
    # a fresh run of a fresh seed would start elsewhere: the copy is what made them equal
    plain = prepare_run(_config(tmp_path / "c", "ppo", seed=4))
    build_envs(plain)
    build_model(plain)
    assert not torch.equal(plain.model.policy.action_net.weight, run.model.policy.action_net.weight)
    run.venv.close()
    out = train(_config(tmp_path / "d", "ppo", seed=4, init_from=source / "model.zip"))
    rec = json.loads((out / "config.json").read_text())
    assert rec["num_timesteps"] == 256 and rec["status"] == "finished"
    assert rec["train_config"]["init_from"] == str(source / "model.zip")
    wide = {**SMOKE_HP["ppo"], "policy_kwargs": "dict(net_arch=[16])"}
    with pytest.raises(ValueError, match="init_from: .*network differs"):
        train(_config(tmp_path / "e", "ppo", init_from=source, hyperparams=wide))
    assert not (tmp_path / "e").exists()  # refused before anything is written
    with pytest.raises(ValueError, match="init_from: no model zip"):
        train(_config(tmp_path / "f", "ppo", init_from=tmp_path / "nowhere"))
    with pytest.raises(ValueError, match="init_from .*resume"):
        train(_config(tmp_path / "g", "ppo", init_from=source, resume=source))
    # a plain agent does not start a residual run, nor a residual agent a plain one
    with pytest.raises(ValueError, match="init_from: .*a plain agent, this run trains a residual"):
        train(_config(tmp_path / "h", "ppo", init_from=source, residual_scale=0.3, n_envs=1,
                      vec_env="dummy"))  # fmt: skip
    residual = train(_config(tmp_path / "i", "ppo", eval_freq=0, checkpoint_freq=0,
                             residual_scale=0.3, n_envs=1, vec_env="dummy"))  # fmt: skip
    with pytest.raises(ValueError, match="init_from: .*scale 0.3, this run trains a plain"):
        train(_config(tmp_path / "j", "ppo", init_from=residual))
    assert not (tmp_path / "h").exists() and not (tmp_path / "j").exists()
