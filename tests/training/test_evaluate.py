"""Tests of ``seff-gym evaluate`` on a tiny episode set, and of the bootstrap."""

from __future__ import annotations

import dataclasses
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from seff_gym.envs.registration import FORMATION_ID  # noqa: E402
from training.artifacts import write_manifest  # noqa: E402
from training.evaluate import (  # noqa: E402
    ENV_IDS,
    POLICY_NAMES,
    ROW_METRICS,
    TRAINING_ONLY_KEYS,
    EvalConfig,
    evaluate,
    main,
)
from training.policies import BASELINE_POLICIES  # noqa: E402
from training.recording import episode_specs  # noqa: E402
from training.residual import RESIDUAL_LABELS  # noqa: E402
from training.statistics import bootstrap_mean_ci_over_seeds, seed_bootstrap_ci  # noqa: E402
from training.train import TrainConfig, train  # noqa: E402

SECONDS = 2.0  # 20 actions per episode
TINY = dict(episodes=1, episode_seconds=SECONDS, n_boot=200, quiet=True, formation_seeds=1)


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
    write_manifest(root)  # as shipping does: agents are hash-checked before they load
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
        for name in (*BASELINE_POLICIES, "zero", "random"):
            assert (env_id, name, None) in got
    assert (ENV_IDS[0], "ppo", 0) in got and (ENV_IDS[0], "ppo", 1) in got
    assert (ENV_IDS[1], "sac", 0) in got
    # the shipped residual agents (training/residual_agents), one per attitude id at least
    from training.artifacts import discover_agents
    from training.options import RESIDUAL_AGENTS_DIR

    shipped = {
        (a.env_id, RESIDUAL_LABELS[a.algo], a.seed)
        for a in discover_agents(RESIDUAL_AGENTS_DIR, ENV_IDS)
    }
    assert {e for e, p, _ in shipped if p == "residual"} == set(ENV_IDS)
    assert {(e, p, s) for e, p, s in got if p in RESIDUAL_LABELS.values()} == shipped
    # per env: the model-based policies, zero and random; learned: 2 + 1 agents in the
    # fixture and the residual agents
    n_fixed = len(ENV_IDS) * (len(BASELINE_POLICIES) + 2) + 3
    assert len(rows) == len(got) == n_fixed + len(shipped)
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
    # the formation env: its baselines on one episode per task, in the same report
    assert "### DragFormation-v0" in md and "| saturated_lqr | rendezvous | " in md
    formation = json.loads((out / "formation" / "formation_results.json").read_text())
    assert formation["results"]["backstepping"]["rendezvous"]["summary"]["episodes"] == 1


def test_full_protocol_scores_the_heldout_set(agents_dir: Path, tmp_path: Path) -> None:
    from training.heldout import N_PER_ENV, heldout_episodes

    cfg = EvalConfig(
        out=tmp_path / "full",
        agents_dir=agents_dir,
        envs=(ENV_IDS[0],),
        policies=("backstepping-tracking", "ppo", "zero"),
        protocol="full",
        episode_seconds=SECONDS,
        n_boot=100,
        quiet=True,
    )
    res = evaluate(cfg)
    seeds = [e.seed for e in heldout_episodes(ENV_IDS[0])]
    eps = [e for e in res["episodes"] if e["policy"] == "zero"]
    assert [e["episode_seed"] for e in eps] == seeds and len(eps) == N_PER_ENV
    assert eps[0]["paper_case"] and not any(e["paper_case"] for e in eps[1:])
    p2 = json.loads((tmp_path / "full" / "protocol_v2.json").read_text())
    entry = p2["envs"][ENV_IDS[0]]
    assert entry["policies"]["ppo"]["seeds"] == [0, 1]
    assert entry["verdict"]["best_model_based"] == "backstepping-tracking"
    assert set(entry["probability_of_improvement"]["ppo"]) == {"backstepping-tracking"}
    assert "protocol v2" in res["markdown"] and "P(improvement)" in res["markdown"]
    assert (tmp_path / "full" / "plots" / "performance_profiles.png").stat().st_size > 1000
    assert res["summary"]["meta"]["protocol"] == "full"
    with pytest.raises(ValueError, match="protocol"):
        evaluate(dataclasses.replace(cfg, protocol="long"))


def test_evaluation_is_deterministic(agents_dir: Path, tmp_path: Path) -> None:
    cfg = dict(agents_dir=agents_dir, plots=False, envs=(ENV_IDS[0],), **TINY)
    evaluate(EvalConfig(out=tmp_path / "a", **cfg))
    evaluate(EvalConfig(out=tmp_path / "b", **cfg))
    for name in ("results.json", "summary.json", "episodes.json"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()


def test_a_requested_policy_without_agents_is_an_error(tmp_path: Path, capsys) -> None:
    """``--agents /nonexistent --policies ppo`` used to exit 0 with no ppo rows."""
    from training.cli import main as cli_main

    argv = ["evaluate", "--out", str(tmp_path / "o"), "--episodes", "1", "--no-plots"]
    argv += ["--episode-seconds", str(SECONDS), "--envs", ENV_IDS[1]]
    rc = cli_main([*argv, "--agents", str(tmp_path / "none"), "--policies", "zero", "ppo"])
    assert rc == 2 and "--agents" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    rc = cli_main([*argv, "--agents", str(tmp_path / "empty"), "--policies", "zero", "ppo"])
    assert rc == 2 and "no ppo agents under" in capsys.readouterr().err
    assert not (tmp_path / "o" / "results.json").exists()
    assert cli_main([*argv, "--policies", "zero", "random"]) == 0  # no learned policy asked
    text = capsys.readouterr().out
    assert "| zero |" in text
    rows = json.loads((tmp_path / "o" / "results.json").read_text())
    assert {r["policy"] for r in rows} == {"zero", "random"}


def _copy_agents(agents_dir: Path, dest: Path) -> Path:
    shutil.copytree(agents_dir, dest)
    return dest


def test_agents_folder_without_manifest_is_refused_unless_unverified(
    agents_dir: Path, tmp_path: Path
) -> None:
    root = _copy_agents(agents_dir, tmp_path / "agents")
    (root / "MANIFEST.sha256").unlink()
    cfg = dict(out=None, agents_dir=root, plots=False, envs=(ENV_IDS[0],), **TINY)
    cfg["policies"] = ("zero", "ppo")
    with pytest.raises(ValueError, match="has no MANIFEST.sha256.*--unverified-agents"):
        evaluate(EvalConfig(**cfg))
    res = evaluate(EvalConfig(**cfg, verify_agents=False))  # the user's explicit opt-out
    assert {r["policy"] for r in res["rows"]} == {"zero", "ppo"}


def test_a_deleted_listed_file_is_an_error_not_an_unnormalised_agent(
    agents_dir: Path, tmp_path: Path
) -> None:
    """Deleting a listed vecnormalize.npz had PPO seed 0 scored unnormalised, silently."""
    root = _copy_agents(agents_dir, tmp_path / "agents")
    vn = root / "SeffTracking-v0" / "ppo" / "seed0" / "vecnormalize.npz"
    assert vn.is_file()
    vn.unlink()
    cfg = dict(out=None, agents_dir=root, plots=False, envs=(ENV_IDS[0],), **TINY)
    with pytest.raises(ValueError, match="vecnormalize.npz is listed in .* but missing"):
        evaluate(EvalConfig(**cfg, policies=("ppo",)))
    (root / "MANIFEST.sha256").unlink()  # unchecked, the agent's own record still tells
    with pytest.raises(ValueError, match="observation normalisation, but .* is missing"):
        evaluate(EvalConfig(**cfg, policies=("ppo",), verify_agents=False))


def test_a_user_model_with_only_a_pickled_normaliser_is_refused(
    agents_dir: Path, tmp_path: Path
) -> None:
    run = _copy_agents(agents_dir / "SeffTracking-v0" / "ppo" / "seed0", tmp_path / "mine")
    (run / "vecnormalize.npz").rename(run / "vecnormalize.pkl")
    with pytest.raises(ValueError, match="vecnormalize.pkl is a pickle"):
        main(["--out", str(tmp_path / "o"), "--model", f"{ENV_IDS[0]}:ppo:0:{run / 'model.zip'}"])


def test_the_output_folder_is_one_unit_with_a_manifest_and_one_writer(
    tmp_path: Path, monkeypatch
) -> None:
    from seff_gym.io import OUTPUT_MANIFEST, output_unit, verify_output

    out = tmp_path / "res"
    cfg = dict(out=out, policies=("zero",), envs=(ENV_IDS[0],), **TINY)
    evaluate(EvalConfig(**cfg))
    assert verify_output(out) == []
    listed = json.loads((out / OUTPUT_MANIFEST).read_text())["files"]
    assert {"results.json", "summary.json", "episodes.json", "results.md"} <= set(listed)
    assert any(name.startswith("plots/") for name in listed)
    with output_unit(out, "another evaluate"):  # a second writer is refused at once
        with pytest.raises(ValueError, match="being written by another run"):
            evaluate(EvalConfig(**cfg))
    import training.plots

    def killed(*args, **kwargs):
        raise KeyboardInterrupt  # a kill while plotting: the JSON is new, the figures old

    monkeypatch.setattr(training.plots, "write_plots", killed)
    with pytest.raises(KeyboardInterrupt):
        evaluate(EvalConfig(**{**cfg, "seed": 7}))
    assert any("did not finish" in p for p in verify_output(out))  # the mix is marked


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
    cfg = dict(out=None, agents_dir=bad, plots=False, envs=(ENV_IDS[0],), **TINY)
    with pytest.raises(ValueError, match="cannot load PPO model"):  # no manifest to stop it
        evaluate(EvalConfig(**cfg, verify_agents=False))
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
            "--unverified-agents",
        ]
    )
    assert rc == 2
    assert "cannot load PPO model" in capsys.readouterr().err


def test_stratified_bootstrap_known_answers() -> None:
    const = np.full((3, 4), 2.5)
    est, lo, hi, method = seed_bootstrap_ci(const, n_boot=100)
    assert (est, lo, hi, method) == (2.5, 2.5, 2.5, "stratified-bootstrap-over-seeds")
    rng = np.random.default_rng(1)
    x = rng.normal(size=(5, 6))
    a = seed_bootstrap_ci(x, n_boot=500, seed=7)
    assert a == seed_bootstrap_ci(x, n_boot=500, seed=7)
    assert a[1] < a[0] < a[2] and a[0] == pytest.approx(x.mean())
    # Seeds that differ only by a constant per seed: the interval spans the seed spread.
    y = np.array([[0.0] * 4, [1.0] * 4])
    _, lo, hi, _ = seed_bootstrap_ci(y, n_boot=2000, seed=0)
    assert lo < 0.5 < hi and 0.0 <= lo and hi <= 1.0
    one = seed_bootstrap_ci([[1.0, 2.0, 3.0]], n_boot=500)
    assert one[3] == "bootstrap-over-episodes" and one[1] < 2.0 < one[2]
    mean, lo, hi = bootstrap_mean_ci_over_seeds([[0.0, 1.0], [2.0, 3.0]], n_boot=200)
    np.testing.assert_allclose(mean, [1.0, 2.0])
    assert np.all(lo <= mean) and np.all(mean <= hi)


# The model-based policies (numpy and numba, which compiles for the host CPU: FMA
# contraction, vector width) are not bit-identical across CPUs either: on the paper case
# the committed figures and this machine's differ by up to 1.4e-15 relative
# (backstepping-tracking's return on SeffTrackingFlight-v0: 198.32927987826764 against
# ...758). Each is compared within the rule of ``seff-gym reproduce``
# (baselines.reproduce.tolerance): max(REL_FLOOR = 1e-9, SPREAD_FACTOR = 10 x the largest
# relative change of its figures when q0 moves by 1e-12), measured here on two perturbed
# starts. For the smooth laws that change is ~1e-11, so the tolerance is 1e-9: the ~1e-16
# rounding of each operation, over 400 control steps of a smooth closed loop, adds up to
# ~1e-14 at most, and a change of law, gain or env moves the figures by far more than 1e-9.
# MPPI's weighting of its sampled plans amplifies a push by up to ~1e9 (change 9e-4 on
# SeffSunTracking-v0), and its tolerance follows. A chaotic figure (change > CHAOTIC_REL =
# 1e-3) is not compared: its value is one draw, not a number to reproduce.
SENSITIVITY_MEMBERS = 2


def _paper_case_sensitivity(episodes: list[dict]) -> dict[tuple[str, str], float]:
    """``(env, policy) -> `` largest relative change of a model-based policy's paper-case
    figures over starts with q0 moved by 1e-12 (``baselines.reproduce.perturbed_starts``)."""
    from baselines.reproduce import perturbed_starts
    from training.policies import ZeroPolicy, make_backstepping
    from training.recording import EpisodeSpec, make_envs, run_episodes
    from training.scoring import score_rows

    out = {}
    for env_id in ENV_IDS:
        seed = next(e["episode_seed"] for e in episodes if e["env"] == env_id)
        options = [{"initial_state": "paper", "reference": "paper"}] + [
            {"initial_state": {"q": q.tolist(), "w": [0.0] * 3}, "reference": "paper"}
            for q in perturbed_starts(SENSITIVITY_MEMBERS)
        ]
        specs = [EpisodeSpec(k, seed, o, k == 0) for k, o in enumerate(options)]
        envs = make_envs(env_id, len(specs), {})
        limit = float(envs[0].config.torque_limit)
        for name in (*BASELINE_POLICIES, "zero"):
            policy = ZeroPolicy() if name == "zero" else make_backstepping(name, envs[0])
            _, eps = score_rows(env_id, name, None, specs, run_episodes(policy, envs, specs), limit)
            out[env_id, name] = max(
                abs(e[k] - eps[0][k]) / max(abs(e[k]), abs(eps[0][k]))
                for e in eps[1:]
                for k, v in eps[0].items()
                if isinstance(v, float) and max(abs(e[k]), abs(v)) > 0
            )
    return out


def _committed_paper_case(**overrides):
    from training.evaluate import DEFAULT_AGENTS_DIR

    results = Path(__file__).resolve().parents[2] / "results"
    if not (results / "episodes.json").is_file():
        pytest.skip("no committed results/ yet")
    meta = json.loads((results / "summary.json").read_text())["meta"]
    episodes = json.loads((results / "episodes.json").read_text())
    scored = {e["policy"] for e in episodes}
    cfg = dict(
        out=None,
        envs=ENV_IDS,
        protocol=meta.get("protocol", "quick"),
        agents_dir=DEFAULT_AGENTS_DIR,
        episodes=meta["random_episodes"],
        seed=meta["seed"],
        reference=meta["random_reference"],
        episode_indices=(0,),
        # the committed rows' policies (an algorithm without shipped agents has none; the
        # residual agents' committed figures are results/residual, which tests/training/
        # test_residual.py re-runs)
        policies=tuple(
            p
            for p in POLICY_NAMES
            if p in scored and p != "random" and p not in RESIDUAL_LABELS.values()
        ),
        plots=False,
        quiet=True,
        n_boot=10,
    )
    cfg.update(overrides)
    committed = {(e["env"], e["policy"], e["seed"], e["episode"]): e for e in episodes}
    return evaluate(EvalConfig(**cfg)), committed


def test_committed_results_reproduce_on_the_paper_case(learned_rel) -> None:
    """Re-running the paper's case gives the committed per-episode figures: every figure of
    a model-based policy within its tolerance (see above; chaotic ones not compared), the
    learned agents' within ``learned_rel`` (tests/training/conftest.py)."""
    from baselines.reproduce import CHAOTIC_REL, REL_FLOOR, SPREAD_FACTOR

    res, committed = _committed_paper_case()
    assert res["episodes"]
    change = _paper_case_sensitivity(res["episodes"])
    learned = compared = 0
    for e in res["episodes"]:
        ref = committed[(e["env"], e["policy"], e["seed"], e["episode"])]
        if e["seed"] is None:  # baselines, zero
            if change[e["env"], e["policy"]] > CHAOTIC_REL:
                continue
            tol = max(REL_FLOOR, SPREAD_FACTOR * change[e["env"], e["policy"]])
            for key, value in ref.items():
                if isinstance(value, float):
                    assert e[key] == pytest.approx(value, rel=tol, abs=0), (e["policy"], key, tol)
                else:
                    assert e[key] == value, (e["policy"], key)
            compared += 1
        else:
            for key in ("return", "rms_e_e_cm2", "torque_tv_per_s", "tumble_rate"):
                assert e[key] == pytest.approx(ref[key], rel=learned_rel, abs=1e-12), (
                    e["policy"],
                    e["seed"],
                    key,
                )
        learned += e["seed"] is not None
    from training.artifacts import discover_agents
    from training.evaluate import DEFAULT_AGENTS_DIR

    # the smooth laws and zero are never chaotic on the paper case (MPPI, at up to 9e-4,
    # may be taken for chaotic on another CPU, and is then not compared)
    smooth = [k for k in change if k[1] != "mppi"]
    assert all(change[k] <= CHAOTIC_REL for k in smooth), change
    assert compared >= len(smooth)
    assert learned == len(discover_agents(DEFAULT_AGENTS_DIR, ENV_IDS)) > 0


def test_model_based_figures_are_bit_identical_on_one_machine() -> None:
    """Same machine, same model-based figures to the last bit (what the tolerance above must
    not hide): the paper case twice, every baseline and zero, compared exactly."""
    short = dict(episode_seconds=5.0, policies=(*BASELINE_POLICIES, "zero"))
    a, _ = _committed_paper_case(**short)
    b, _ = _committed_paper_case(**short)
    assert a["episodes"] and a["episodes"] == b["episodes"]


def test_shipped_agents_are_bit_deterministic_on_one_machine() -> None:
    """Same machine, same figures to the last bit (what ``learned_rel`` must not hide)."""
    short = dict(episode_seconds=5.0, policies=("ppo", "sac"))
    a, _ = _committed_paper_case(**short)
    b, _ = _committed_paper_case(**short)
    assert a["episodes"] and a["episodes"] == b["episodes"]


# --- user models, output folder, progress (issue: evaluate --model, writes into the checkout) --


def _user_model(agents_dir: Path, seed: int = 0, label: str | None = None):
    from training.evaluate import _parse_model

    path = agents_dir / "SeffTracking-v0" / "ppo" / f"seed{seed}" / "model.zip"
    return _parse_model(f"SeffTracking-v0:ppo:{seed}:{path}", label)


def test_user_models_get_their_own_rows(agents_dir: Path) -> None:
    cfg = dict(out=None, agents_dir=agents_dir, plots=False, envs=(ENV_IDS[0],), **TINY)
    res = evaluate(
        EvalConfig(policies=("ppo", "zero"), extra_agents=[_user_model(agents_dir)], **cfg)
    )
    rows = {(r["policy"], r["seed"]) for r in res["rows"]}
    assert rows == {("ppo", 0), ("ppo", 1), ("ppo-user", 0), ("zero", None)}
    assert res["summary"][ENV_IDS[0]]["ppo"]["n_seeds"] == 2  # not pooled into the shipped row
    assert "| ppo-user | 1 |" in res["markdown"]
    # an algo left out of --policies: the named model is still scored, in its own row
    res = evaluate(
        EvalConfig(policies=("zero",), extra_agents=[_user_model(agents_dir, 1, "mine")], **cfg)
    )
    assert {(r["policy"], r["seed"]) for r in res["rows"]} == {("mine", 1), ("zero", None)}


def test_user_model_errors_are_named(agents_dir: Path, tmp_path: Path) -> None:
    cfg = dict(out=None, agents_dir=agents_dir, plots=False, envs=(ENV_IDS[0],), **TINY)
    twice = [_user_model(agents_dir, 0), _user_model(agents_dir, 0)]
    with pytest.raises(ValueError, match="both ppo-user seed 0"):
        evaluate(EvalConfig(extra_agents=twice, **cfg))
    with pytest.raises(ValueError, match="not among --envs"):
        evaluate(EvalConfig(**{**cfg, "envs": (ENV_IDS[1],)}, extra_agents=twice[:1]))
    with pytest.raises(ValueError, match="built-in policy name"):
        evaluate(EvalConfig(extra_agents=[_user_model(agents_dir, 0, "ppo")], **cfg))
    argv = ["--out", str(tmp_path / "o"), "--no-plots", "--quiet"]
    with pytest.raises(ValueError, match="unknown env id 'Tracking'"):
        main([*argv, "--model", f"Tracking:ppo:0:{twice[0].model_path}"])
    with pytest.raises(ValueError, match="unknown env id"):
        main([*argv, "--envs", "SeffNope-v0"])


def test_short_env_ids_are_accepted(tmp_path: Path) -> None:
    rc = main(
        [
            "--out",
            str(tmp_path),
            "--no-plots",
            "--quiet",
            "--episodes",
            "0",
            "--episode-seconds",
            str(SECONDS),
            "--policies",
            "zero",
            "--envs",
            "SeffSunTracking-v0",
        ]
    )
    assert rc == 0
    rows = json.loads((tmp_path / "results.json").read_text())
    assert [r["env"] for r in rows] == [ENV_IDS[1]]


def test_default_output_is_outside_the_checkout(tmp_path: Path, monkeypatch) -> None:
    from training.evaluate import COMMITTED_RESULTS, DEFAULT_OUT

    assert EvalConfig().out == DEFAULT_OUT and DEFAULT_OUT.resolve() != COMMITTED_RESULTS
    gitignore = (COMMITTED_RESULTS.parent / ".gitignore").read_text().splitlines()
    assert f"/{DEFAULT_OUT}/" in gitignore
    monkeypatch.chdir(tmp_path)
    small = [
        "--no-plots",
        "--quiet",
        "--episodes",
        "0",
        "--episode-seconds",
        str(SECONDS),
        "--policies",
        "zero",
        "--envs",
        ENV_IDS[0],
    ]
    assert main(small) == 0
    assert (tmp_path / DEFAULT_OUT / "results.json").is_file()
    with pytest.raises(ValueError, match="--update-committed"):
        main(["--out", str(COMMITTED_RESULTS), *small])
    import training.evaluate as ev

    monkeypatch.setattr(ev, "COMMITTED_RESULTS", tmp_path / "site-packages" / "results")
    with pytest.raises(ValueError, match="source checkout"):
        main(["--update-committed", *small])


def test_unusable_output_folder_fails_before_the_work(tmp_path: Path, monkeypatch) -> None:
    import seff_gym.io as report  # where the output folder is checked
    import training.evaluate as ev

    ran = []
    monkeypatch.setattr(ev, "run_episodes", lambda *a: ran.append(1))
    cfg = dict(agents_dir=tmp_path, plots=False, envs=(ENV_IDS[0],), policies=("zero",), **TINY)
    (tmp_path / "file").write_text("x")
    with pytest.raises(ValueError, match="not a folder"):
        evaluate(EvalConfig(out=tmp_path / "file", **cfg))
    with pytest.raises(ValueError, match="cannot create"):
        evaluate(EvalConfig(out=tmp_path / "file" / "sub", **cfg))

    def read_only(*a, **k):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(report.tempfile, "mkstemp", read_only)
    with pytest.raises(ValueError, match="not writable: Permission denied"):
        evaluate(EvalConfig(out=tmp_path / "ro", **cfg))
    monkeypatch.undo()
    monkeypatch.setattr(ev, "run_episodes", lambda *a: ran.append(1))

    class Full:
        free = 1024

    monkeypatch.setattr(report.shutil, "disk_usage", lambda p: Full)
    with pytest.raises(ValueError, match="MiB free"):
        evaluate(EvalConfig(out=tmp_path / "full", **cfg))
    assert ran == []


def test_progress_lines_on_stderr(tmp_path: Path, capsys) -> None:
    main(
        [
            "--out",
            str(tmp_path),
            "--no-plots",
            "--episodes",
            "0",
            "--episode-seconds",
            str(SECONDS),
            "--policies",
            "zero",
            "random",
            "--envs",
            ENV_IDS[0],
        ]
    )
    err = capsys.readouterr().err
    assert "SeffTracking-v0: zero (1 episodes" in err and "SeffTracking-v0: random" in err


def test_altered_shipped_agent_is_refused(tmp_path: Path) -> None:
    from training.artifacts import write_manifest
    from training.evaluate import DEFAULT_AGENTS_DIR

    src = DEFAULT_AGENTS_DIR / "SeffTracking-v0" / "ppo" / "seed0"
    dst = tmp_path / "SeffTracking-v0" / "ppo" / "seed0"
    shutil.copytree(src, dst)
    write_manifest(tmp_path)
    cfg = dict(
        out=None, agents_dir=tmp_path, plots=False, envs=(ENV_IDS[0],), policies=("ppo",), **TINY
    )
    assert evaluate(EvalConfig(**cfg))["rows"]
    (dst / "vecnormalize.npz").write_bytes((dst / "vecnormalize.npz").read_bytes() + b"\0")
    with pytest.raises(ValueError, match="does not match"):
        evaluate(EvalConfig(**cfg))
    (dst / "extra").mkdir()
    shutil.copy(dst / "model.zip", dst / "extra" / "model.zip")
    shutil.move(dst / "extra", tmp_path / "SeffTracking-v0" / "ppo" / "seed7")
    write_manifest(tmp_path)
    (tmp_path / "MANIFEST.sha256").write_text(
        "\n".join(
            line
            for line in (tmp_path / "MANIFEST.sha256").read_text().splitlines()
            if "seed7" not in line
        )
        + "\n"
    )
    with pytest.raises(ValueError, match="not listed"):
        evaluate(EvalConfig(**cfg))


def test_shipped_manifest_lists_every_shipped_file() -> None:
    from training.artifacts import SHIPPED_FILES, discover_agents, read_manifest, sha256_file
    from training.evaluate import DEFAULT_AGENTS_DIR, EVAL_IDS

    manifest = read_manifest(DEFAULT_AGENTS_DIR)
    files = sorted(
        p.relative_to(DEFAULT_AGENTS_DIR).as_posix()
        for p in DEFAULT_AGENTS_DIR.rglob("*")
        if p.name in SHIPPED_FILES
    )
    agents = discover_agents(DEFAULT_AGENTS_DIR, EVAL_IDS)
    listed = sorted(p.relative_to(DEFAULT_AGENTS_DIR).as_posix() for a in agents for p in a.files())
    assert sorted(manifest) == files == listed  # no stray file, none unlisted
    # every agent has its config; those trained with observation normalisation its statistics
    assert all(a.config_path is not None and a.normalization_problem() is None for a in agents)
    assert all(sha256_file(DEFAULT_AGENTS_DIR / f) == h for f, h in manifest.items())
    assert not list(DEFAULT_AGENTS_DIR.rglob("*.pkl"))


def test_evaluate_scores_the_model_based_policies_on_a_gallery_satellite():
    pytest.importorskip("trimesh")
    cfg = EvalConfig(
        out=None,
        envs=("seff_gym/SeffTracking-v0", FORMATION_ID),
        policies=("backstepping-tracking", "mppi", "ppo", "zero"),
        satellite="6u-wings",
        plots=False,
        **TINY,
    )
    result = evaluate(cfg)
    rows = result["rows"]
    assert {(r["env"], r["policy"]) for r in rows} == {
        ("seff_gym/SeffTracking-v0", p) for p in ("backstepping-tracking", "mppi", "zero")
    }
    assert result["formation"] is None
    assert any("satellite 6u-wings" in n for n in result["notes"])
    assert all(r["paper_case_rms_e_e_cm2"] is None for r in rows)  # NaN, cleaned for JSON
    assert all(not e["paper_case"] for e in result["episodes"])
    assert all(math.isfinite(r["rms_e_e_cm2"]) for r in rows)
    with pytest.raises(ValueError, match="--satellite: .*neither a file nor a gallery name"):
        evaluate(dataclasses.replace(cfg, satellite="no-such-sat"))
    with pytest.raises(ValueError, match="drop --satellite"):
        main(["--update-committed", "--satellite", "6u-wings"])


def test_agents_trained_on_other_episodes_or_rewards_are_scored_not_other_plants():
    """The keys an agent may have trained with other values of: the episode distribution
    and the reward (both only shape training), never the plant or the observation."""
    assert {"reference", "initial_state", "episode_seconds", "reward"} <= TRAINING_ONLY_KEYS
    assert (
        not {"satellite", "flight", "torque_limit", "sun_pointing", "include_reference"}
        & TRAINING_ONLY_KEYS
    )


_LONG_BUDGET_ROWS = {"ppo": ("ppo_5m", "ppo-5m"), "sac": ("sac_long", "sac-long")}
"""algo -> (folder under results/, row label) of the longer-budget agents' committed figures
(``seff-gym evaluate --protocol full ... --model ENV:ALGO:SEED:training/long_agents/...``)."""


def test_the_longer_budget_agents_reproduce_their_committed_paper_cases(
    assert_paper_cases_match,
):
    """Every agent in training/long_agents (PPO to 5 M steps, SAC to 0.6-1 M) re-runs the
    committed protocol's paper case within the learned agents' tolerance across CPUs."""
    root = Path(__file__).resolve().parents[2]
    envs = ("seff_gym/SeffTracking-v0", "seff_gym/SeffSunTracking-v0")
    res = evaluate(
        EvalConfig(
            out=None,
            agents_dir=root / "training" / "long_agents",
            policies=tuple(_LONG_BUDGET_ROWS),
            envs=envs,
            protocol="full",
            episode_indices=(0,),
            plots=False,
            n_boot=200,
            quiet=True,
        )
    )
    got = {(e["policy"], e["env"], e["seed"]): e for e in res["episodes"]}
    want = {}
    for algo, (folder, label) in _LONG_BUDGET_ROWS.items():
        committed = json.loads((root / "results" / folder / "episodes.json").read_text())
        for e in committed:
            if e["policy"] == label and e["paper_case"]:
                want[(algo, e["env"], e["seed"])] = e
    # 10 PPO agents and SAC's 10 (seeds 0-4 on both ideal ids)
    assert set(got) == set(want) and len(want) >= 20
    assert_paper_cases_match(got, want)
