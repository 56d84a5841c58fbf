"""``python -m training.campaign`` says what it will do before doing it."""

from __future__ import annotations

from training.campaign import PLAN, main


def test_fresh_clone_says_everything_is_shipped(capsys) -> None:
    n = sum(len(seeds) for algos in PLAN.values() for seeds in algos.values())
    assert main(["--dry-run"]) == 0
    out = capsys.readouterr().out
    assert f"{n} already shipped" in out and "0 to train" in out and "nothing to train" in out


def test_plan_lists_runs_to_start_and_resume(tmp_path, capsys) -> None:
    runs = tmp_path / "runs"
    ckpts = runs / "SeffTracking-v0" / "sac" / "seed1" / "checkpoints"
    ckpts.mkdir(parents=True)
    (ckpts / "sac_100_steps.zip").write_bytes(b"")
    assert (
        main(
            [
                "--dry-run",
                "--agents",
                str(tmp_path / "none"),
                "--out-dir",
                str(runs),
                "--algos",
                "sac",
                "--seeds",
                "1",
                "--envs",
                "seff_gym/SeffTracking-v0",
                "seff_gym/SeffSunTracking-v0",
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "2 to train" in out
    assert "SeffTracking-v0-sac-seed1 (resumes its checkpoint)" in out
    assert "SeffSunTracking-v0-sac-seed1: log" in out


def test_off_policy_runs_checkpoint_their_replay_buffer(tmp_path) -> None:
    """A SAC run of the campaign saves its replay buffer with each checkpoint (it resumes
    across sessions with it); a PPO run has none to save."""
    from argparse import Namespace

    from training.campaign import plan

    args = Namespace(
        algos=["sac", "ppo"], envs=["seff_gym/SeffTracking-v0"], seeds=[0],
        agents_dir=tmp_path / "none", out_dir=tmp_path / "runs", sac_steps=1000, ppo_steps=None,
    )  # fmt: skip
    jobs, shipped = plan(args)
    assert shipped == [] and len(jobs) == 2
    (sac, _), (ppo, _) = jobs
    assert "--save-replay-buffer" in sac and sac[sac.index("--timesteps") + 1] == "1000"
    assert ppo[ppo.index("--algo") + 1] == "ppo" and "--save-replay-buffer" not in ppo


def test_the_plan_is_data_and_narrows(tmp_path, capsys) -> None:
    args = ["--dry-run", "--agents", str(tmp_path / "none"), "--out-dir", str(tmp_path)]
    assert main([*args, "--envs", "seff_gym/DragFormation-v0"]) == 0
    out = capsys.readouterr().out
    assert "6 to train" in out and "DragFormation-v0-sac-seed2: log" in out
    flight_sac = ["--envs", "seff_gym/SeffTrackingFlight-v0", "--algos", "sac"]
    assert main([*args, *flight_sac]) == 0
    out = capsys.readouterr().out
    assert "5 to train" in out and "SeffTrackingFlight-v0-sac-seed4: log" in out
    assert main([*args, *flight_sac, "--seeds", "7"]) == 0
    out = capsys.readouterr().out
    assert "1 to train" in out and "SeffTrackingFlight-v0-sac-seed7: log" in out
