"""Tests of ``seff-gym evaluate`` on a tiny episode set, and of the bootstrap."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from training.evaluate import (  # noqa: E402
    ENV_IDS,
    POLICY_NAMES,
    ROW_METRICS,
    EvalConfig,
    episode_specs,
    evaluate,
    main,
)
from training.stats import bootstrap_mean_ci_over_seeds, stratified_bootstrap_ci  # noqa: E402
from training.train import TrainConfig, train  # noqa: E402

SECONDS = 2.0  # 20 actions per episode
TINY = dict(episodes=1, episode_seconds=SECONDS, n_boot=200, quiet=True)


@pytest.fixture(scope="module")
def agents_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Two smoke-trained PPO seeds on the tracking env, one SAC seed on the Sun env."""
    root = tmp_path_factory.mktemp("agents")
    short = {"episode_seconds": SECONDS, "reference_rise_time": 0.2}
    common = dict(
        out_dir=root,
        eval_freq=64,
        eval_episodes=1,
        checkpoint_freq=0,
        progress_bar=False,
        tensorboard=False,
        env_kwargs=short,
    )
    for seed in (0, 1):
        train(
            TrainConfig(
                algo="ppo",
                env_id=ENV_IDS[0],
                seed=seed,
                total_timesteps=128,
                n_envs=2,
                hyperparams={"n_steps": 32, "batch_size": 32, "n_epochs": 1},
                **common,
            )
        )
    train(
        TrainConfig(
            algo="sac",
            env_id=ENV_IDS[1],
            seed=0,
            total_timesteps=100,
            hyperparams={"learning_starts": 50, "buffer_size": 500, "batch_size": 16},
            **common,
        )
    )
    return root


def test_episode_set_is_the_paper_case_plus_seeded_random_ones() -> None:
    specs = episode_specs(3, 100)
    assert [s.seed for s in specs] == [100, 101, 102, 103]
    assert specs[0].paper_case and specs[0].options == {
        "initial_state": "paper",
        "reference": "paper",
    }
    assert all(s.options["initial_state"] == "random" for s in specs[1:])
    with pytest.raises(ValueError):
        episode_specs(-1, 0)


def test_rows_for_every_policy_with_expected_keys(agents_dir: Path, tmp_path: Path) -> None:
    res = evaluate(EvalConfig(out=tmp_path / "res", agents_dir=agents_dir, **TINY))
    rows = res["rows"]
    got = {(r["env"], r["policy"], r["seed"]) for r in rows}
    for env_id in ENV_IDS:
        for name in ("backstepping-tracking", "backstepping-sun", "zero", "random"):
            assert (env_id, name, None) in got
    assert (ENV_IDS[0], "ppo", 0) in got and (ENV_IDS[0], "ppo", 1) in got
    assert (ENV_IDS[1], "sac", 0) in got
    assert len(rows) == len(got) == 11
    keys = {"env", "policy", "seed", *ROW_METRICS, *(f"paper_case_{k}" for k in ROW_METRICS)}
    for r in rows:
        assert keys <= set(r)
        assert r["policy"] in POLICY_NAMES
        assert r["episodes"] == 2
        assert r["tumble_rate"] in (0.0, 0.5, 1.0)
        assert r["rms_e_e_cm2"] is not None and r["rms_e_e_cm2"] >= 0
    zero = next(r for r in rows if r["policy"] == "zero")
    assert zero["effort_N2m2s"] == 0.0 and zero["torque_tv_per_s"] == 0.0
    # The learned agents' summary has a seed-bootstrap interval around the mean.
    ppo = res["summary"][ENV_IDS[0]]["ppo"]
    assert ppo["n_seeds"] == 2
    lo, hi = ppo["rms_e_e_cm2"]["ci95"]
    assert lo <= ppo["rms_e_e_cm2"]["mean"] <= hi
    assert ppo["return"]["method"] == "stratified-bootstrap-over-seeds"
    out = tmp_path / "res"
    for name in ("results.json", "summary.json", "episodes.json", "results.md"):
        assert (out / name).is_file()
    assert json.loads((out / "results.json").read_text()) == rows
    for name in (
        "learning_curves.png",
        "chattering_vs_error.png",
        "traces_SeffTracking-v0.png",
        "traces_SeffSunTracking-v0.png",
    ):
        assert (out / "plots" / name).stat().st_size > 1000
    md = (out / "results.md").read_text()
    assert "| backstepping-tracking |" in md and "| ppo | 2 |" in md


def test_evaluation_is_deterministic(agents_dir: Path, tmp_path: Path) -> None:
    cfg = dict(agents_dir=agents_dir, plots=False, envs=(ENV_IDS[0],), **TINY)
    evaluate(EvalConfig(out=tmp_path / "a", **cfg))
    evaluate(EvalConfig(out=tmp_path / "b", **cfg))
    for name in ("results.json", "summary.json", "episodes.json"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()


def test_main_prints_table_and_handles_no_agents(tmp_path: Path, capsys) -> None:
    rc = main(
        [
            "--out",
            str(tmp_path / "o"),
            "--agents",
            str(tmp_path / "none"),
            "--episodes",
            "1",
            "--episode-seconds",
            str(SECONDS),
            "--no-plots",
            "--policies",
            "zero",
            "random",
            "ppo",
            "--envs",
            ENV_IDS[1],
        ]
    )
    assert rc == 0
    text = capsys.readouterr().out
    assert "| zero |" in text and "no trained agents found" in text
    rows = json.loads((tmp_path / "o" / "results.json").read_text())
    assert {r["policy"] for r in rows} == {"zero", "random"}


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--envs", "seff_gym/Nope-v0"], "unknown env id"),
        (["--policies", "dqn"], "unknown policy"),
        (["--model", "seff_gym/SeffTracking-v0:ppo:0:missing/model.zip"], "not found"),
        (["--model", "seff_gym/SeffTracking-v0:dqn:0:x.zip"], "unknown algo"),
        (["--episodes", "-2"], "episodes"),
    ],
)
def test_bad_input_is_a_clear_error(tmp_path: Path, argv: list[str], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        main(["--out", str(tmp_path), "--no-plots", "--quiet", *argv])


def test_corrupt_shipped_model_is_a_clear_error(agents_dir: Path, tmp_path: Path, capsys) -> None:
    from training.cli import main as cli_main

    bad = tmp_path / "agents"
    shutil.copytree(
        agents_dir / "SeffTracking-v0" / "ppo" / "seed0", bad / "SeffTracking-v0" / "ppo" / "seed0"
    )
    (bad / "SeffTracking-v0" / "ppo" / "seed0" / "model.zip").write_bytes(b"garbage")
    with pytest.raises(ValueError, match="cannot load PPO model"):
        evaluate(EvalConfig(out=None, agents_dir=bad, plots=False, envs=(ENV_IDS[0],), **TINY))
    rc = cli_main(
        [
            "evaluate",
            "--agents",
            str(bad),
            "--out",
            str(tmp_path / "o"),
            "--envs",
            ENV_IDS[0],
            "--episodes",
            "0",
            "--no-plots",
        ]
    )
    assert rc == 2
    assert "cannot load PPO model" in capsys.readouterr().err


def test_stratified_bootstrap_known_answers() -> None:
    const = np.full((3, 4), 2.5)
    est, lo, hi, method = stratified_bootstrap_ci(const, n_boot=100)
    assert (est, lo, hi, method) == (2.5, 2.5, 2.5, "stratified-bootstrap-over-seeds")
    rng = np.random.default_rng(1)
    x = rng.normal(size=(5, 6))
    a = stratified_bootstrap_ci(x, n_boot=500, seed=7)
    assert a == stratified_bootstrap_ci(x, n_boot=500, seed=7)
    assert a[1] < a[0] < a[2] and a[0] == pytest.approx(x.mean())
    # Seeds that differ only by a constant per seed: the interval spans the seed spread.
    y = np.array([[0.0] * 4, [1.0] * 4])
    _, lo, hi, _ = stratified_bootstrap_ci(y, n_boot=2000, seed=0)
    assert lo < 0.5 < hi and 0.0 <= lo and hi <= 1.0
    one = stratified_bootstrap_ci([[1.0, 2.0, 3.0]], n_boot=500)
    assert one[3] == "bootstrap-over-episodes" and one[1] < 2.0 < one[2]
    mean, lo, hi = bootstrap_mean_ci_over_seeds([[0.0, 1.0], [2.0, 3.0]], n_boot=200)
    np.testing.assert_allclose(mean, [1.0, 2.0])
    assert np.all(lo <= mean) and np.all(mean <= hi)


# Learned agents run torch CPU kernels, whose rounding differs between CPUs (vector width,
# FMA, threading): re-running the committed paper case elsewhere moved figures by up to
# 8.6e-5 relative in results.json and 4e-4 in episodes.json (per episode; torque TV, a sum
# of differences, is the most sensitive). 2e-3 is five times the largest spread seen; a real
# change of agent or evaluation moves these figures by far more (seed to seed: ~10 %).
# Bit-determinism on one machine is checked separately, exactly.
LEARNED_REL = 2e-3


def _committed_paper_case(**overrides):
    from training.evaluate import DEFAULT_AGENTS_DIR

    results = Path(__file__).resolve().parents[1] / "results"
    if not (results / "episodes.json").is_file():
        pytest.skip("no committed results/ yet")
    meta = json.loads((results / "summary.json").read_text())["meta"]
    cfg = dict(
        out=None,
        agents_dir=DEFAULT_AGENTS_DIR,
        episodes=meta["random_episodes"],
        seed=meta["seed"],
        reference=meta["random_reference"],
        episode_indices=(0,),
        policies=tuple(p for p in POLICY_NAMES if p != "random"),
        plots=False,
        quiet=True,
        n_boot=10,
    )
    cfg.update(overrides)
    committed = {
        (e["env"], e["policy"], e["seed"], e["episode"]): e
        for e in json.loads((results / "episodes.json").read_text())
    }
    return evaluate(EvalConfig(**cfg)), committed


def test_committed_results_reproduce_on_the_paper_case() -> None:
    """Re-running the paper's case gives the committed per-episode figures: exactly for the
    model-based policies, within LEARNED_REL for the learned agents."""
    res, committed = _committed_paper_case()
    assert res["episodes"]
    learned = 0
    for e in res["episodes"]:
        ref = committed[(e["env"], e["policy"], e["seed"], e["episode"])]
        for key in ("return", "rms_e_e_cm2", "torque_tv_per_s", "tumble_rate"):
            if e["seed"] is None:  # baselines, zero: numpy/numba only, the same everywhere
                assert e[key] == ref[key], (e["policy"], key)
            else:
                assert e[key] == pytest.approx(ref[key], rel=LEARNED_REL, abs=1e-12), (
                    e["policy"],
                    e["seed"],
                    key,
                )
        learned += e["seed"] is not None
    assert learned == 12  # 2 envs x 2 algos x 3 seeds


def test_shipped_agents_are_bit_deterministic_on_one_machine() -> None:
    """Same machine, same figures to the last bit (what LEARNED_REL must not hide)."""
    short = dict(episode_seconds=5.0, policies=("ppo", "sac"))
    a, _ = _committed_paper_case(**short)
    b, _ = _committed_paper_case(**short)
    assert a["episodes"] and a["episodes"] == b["episodes"]
