"""Residual learning's action wrapper (training.residual): at a zero correction the
wrapped env flies the law exactly; corrections are bounded and reported in info."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import seff_gym  # noqa: F401  (registers the ids)

ENV = "seff_gym/SeffTracking-v0"


@pytest.mark.parametrize("env_id", [ENV, "seff_gym/SeffSunTrackingFlight-v0"])
def test_a_zero_correction_flies_the_law(env_id):
    from baselines import POLICY_REGISTRY
    from training.residual import make_residual_env

    wrapped = make_residual_env(env_id, episode_seconds=3.0)
    plain = gym.make(env_id, episode_seconds=3.0)
    law = POLICY_REGISTRY["backstepping-smooth"](plain)
    obs_w, info_w = wrapped.reset(seed=4)
    obs_p, _ = plain.reset(seed=4)
    done = False
    while not done:
        np.testing.assert_array_equal(obs_w, obs_p)
        action, _ = law.predict(obs_p, deterministic=True)
        obs_w, r_w, term, trunc, info_w = wrapped.step(np.zeros(3, np.float32))
        obs_p, r_p, _, _, _ = plain.step(action)
        assert r_w == r_p
        np.testing.assert_array_equal(info_w["residual"], 0.0)
        done = term or trunc


def test_corrections_are_bounded_and_infos_keep_their_keys():
    from training.residual import ResidualAction

    env = ResidualAction(gym.make(ENV, episode_seconds=2.0), scale=0.25)
    _, info0 = env.reset(seed=0)
    _, _, _, _, info1 = env.step(np.full(3, 5.0, np.float32))  # clipped to 1, then scaled
    assert set(info0) == set(info1)
    assert np.all(info1["residual"] <= 0.25 + 1e-7)
    applied = info1["base_action"] + info1["residual"]
    np.testing.assert_allclose(applied, np.clip(info1["base_action"] + 0.25, -1, 1), atol=1e-6)
    with pytest.raises(ValueError, match="scale"):
        ResidualAction(gym.make(ENV), scale=0.0)
    with pytest.raises(ValueError, match="law"):
        ResidualAction(gym.make(ENV), law="ppo")


# --------------------------------------------------------------------------- training and scoring


def _smoke_run(out_dir, seed: int = 1, **kw):
    """A smoke-sized TrainConfig on the tracking id (PPO, 128 steps)."""
    from training.train import TrainConfig

    base = dict(
        algo="ppo",
        env_id=ENV,
        seed=seed,
        total_timesteps=128,
        out_dir=out_dir,
        n_envs=2,
        eval_freq=0,
        checkpoint_freq=0,
        progress_bar=False,
        tensorboard=False,
        env_kwargs={"episode_seconds": 3.0, "reference_rise_time": 0.5},
        hyperparams={"n_steps": 64, "batch_size": 64, "n_epochs": 1},
    )
    return TrainConfig(**{**base, **kw})


def test_train_validates_the_residual_and_records_it(tmp_path):
    import json

    from training.artifacts import discover_agents
    from training.train import train

    with pytest.raises(ValueError, match="vec_env='dummy'"):
        _smoke_run(tmp_path, residual_scale=0.3).validate()
    with pytest.raises(ValueError, match="residual_scale"):
        _smoke_run(tmp_path, vec_env="dummy", residual_scale=3.0).validate()
    with pytest.raises(ValueError, match="residual_law"):
        _smoke_run(tmp_path, vec_env="dummy", residual_scale=0.3, residual_law="x").validate()
    out = train(_smoke_run(tmp_path, vec_env="dummy", residual_scale=0.25))
    record = json.loads((out / "config.json").read_text())
    assert record["train_config"]["residual_scale"] == 0.25
    assert record["train_config"]["residual_law"] == "backstepping-smooth"
    (agent,) = discover_agents(tmp_path, (ENV,))
    assert agent.residual() == ("backstepping-smooth", 0.25)


def _evaluate(agent, tmp_path, **kw):
    """``training.evaluate.evaluate`` of ``agent`` (None: none) on the tracking id (or
    ``envs``; no shipped plain agents, no files written)."""
    from training import evaluate as ev

    (tmp_path / "agents").mkdir(exist_ok=True)
    config = dict(out=None, agents_dir=tmp_path / "agents", plots=False, envs=(ENV,))
    config.update(n_boot=200, quiet=True, formation_seeds=1, **kw)
    extra = [] if agent is None else [agent]
    return ev.evaluate(ev.EvalConfig(extra_agents=extra, **config))


def test_a_residual_policy_is_the_law_plus_the_bounded_correction():
    from baselines import POLICY_REGISTRY
    from training.residual import ResidualAction, ResidualPolicy

    class Constant:
        def __init__(self, a):
            self.a = np.asarray(a, np.float32)

        def predict(self, obs, deterministic=True):
            return self.a, None

    env = gym.make(ENV, episode_seconds=2.0)
    law = POLICY_REGISTRY["backstepping-smooth"](env.unwrapped)
    obs, _ = env.reset(seed=2)
    base, _ = law.predict(obs, deterministic=True)
    zero = ResidualPolicy(Constant([0.0, 0.0, 0.0]), law, 0.3)
    np.testing.assert_array_equal(zero.predict(obs)[0], np.asarray(base, np.float32))
    push = ResidualPolicy(Constant([4.0, -0.5, 0.2]), law, 0.3)
    want = np.clip(np.asarray(base) + 0.3 * np.array([1.0, -0.5, 0.2]), -1, 1)
    np.testing.assert_allclose(push.predict(obs)[0], want, atol=1e-6)
    np.testing.assert_allclose(push.predict(np.stack([obs, obs]))[0], [want, want], atol=1e-6)
    # the action the wrapper applies in training for the same agent output
    wrapped = ResidualAction(gym.make(ENV, episode_seconds=2.0), scale=0.3)
    wrapped.reset(seed=2)
    np.testing.assert_allclose(wrapped.action(np.array([4.0, -0.5, 0.2])), want, atol=1e-6)


def test_evaluate_scores_a_residual_agent_on_its_law(tmp_path, monkeypatch):
    """A residual run scored by seff-gym evaluate --model: its row is the agent put back
    on its law (a ResidualPolicy of the recorded law and scale), not the bare agent."""
    from training import evaluate as ev
    from training.residual import ResidualPolicy
    from training.train import train

    out = train(_smoke_run(tmp_path / "runs", seed=0, vec_env="dummy", residual_scale=0.3))
    built = []

    class Spy(ResidualPolicy):
        def __init__(self, agent, law, scale):
            super().__init__(agent, law, scale)
            built.append((type(law).__name__, scale))

    monkeypatch.setattr(ev, "ResidualPolicy", Spy)
    agent = ev._parse_model(f"{ENV}:ppo:0:{out / 'model.zip'}", "mine")
    res = _evaluate(agent, tmp_path, policies=("zero",), episodes=1, episode_seconds=2.0)
    assert {(r["policy"], r["seed"]) for r in res["rows"]} == {("mine", 0), ("zero", None)}
    assert built and all(scale == 0.3 for _, scale in built)


_COMMITTED_RESIDUAL_CASES = [
    *[
        ("residual", env_id, policy)
        for env_id in (ENV, "seff_gym/SeffSunTracking-v0")
        for policy in ("residual", "residual-sac")
    ],
    *[
        (f"residual_flight/{name}", f"seff_gym/{name}", policy)
        for name in ("SeffTrackingFlight-v0", "SeffSunTrackingFlight-v0")
        for policy in ("residual", "residual-sac", "residual-tqc")
    ],
]
"""(folder under results/, env id, row) of the committed residual agents' paper cases."""


@pytest.mark.parametrize(("folder", "env_id", "policy"), _COMMITTED_RESIDUAL_CASES)
def test_the_shipped_residual_agent_reproduces_its_committed_paper_case(
    tmp_path, folder, env_id, policy, assert_paper_cases_match
):
    """results/residual and results/residual_flight (seff-gym evaluate --protocol full ...
    --policies ... residual: the agents in training/residual_agents, found by default)
    against a re-run of the paper's case, for each shipped seed: the residual agent's
    figures within 2e-3 relative, the learned agents' tolerance (torch's CPU kernels round
    differently across machines, and the episode compounds it)."""
    import json
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    committed = json.loads((root / "results" / folder / "episodes.json").read_text())
    want = {
        e["seed"]: e for e in committed
        if e["policy"] == policy and e["paper_case"] and e["env"] == env_id
    }  # fmt: skip
    res = _evaluate(
        None, tmp_path, policies=(policy,), envs=(env_id,), protocol="full", episode_indices=(0,)
    )  # the committed protocol's paper case (on the flight tier it also draws the plant)
    got = {e["seed"]: e for e in res["episodes"] if e["policy"] == policy}
    assert set(got) == set(want) and 0 in got  # every shipped seed, each committed
    assert_paper_cases_match(got, want)


def test_the_default_evaluation_finds_the_residual_agents_and_names_a_wrong_one(tmp_path):
    """``residual`` rows come from the residual agents' folder, hash-checked; a folder
    without any gives a note; an agent there trained without a law is refused by name."""
    import shutil

    from training.artifacts import write_manifest
    from training.options import RESIDUAL_AGENTS_DIR

    res = _evaluate(None, tmp_path, policies=("residual",), episodes=0, residual_dir=tmp_path)
    assert res["rows"] == [] and any("no residual agents" in n for n in res["notes"])
    fake = tmp_path / "fake" / "SeffTracking-v0" / "ppo" / "seed0"
    fake.mkdir(parents=True)
    source = RESIDUAL_AGENTS_DIR / "SeffTracking-v0" / "ppo" / "seed0"
    shutil.copy(source / "model.zip", fake / "model.zip")
    write_manifest(tmp_path / "fake")  # no config.json: no law recorded
    with pytest.raises(ValueError, match="not a residual agent"):
        _evaluate(None, tmp_path, policies=("residual",), residual_dir=tmp_path / "fake")


def test_each_algorithm_has_its_own_residual_row(tmp_path):
    """A PPO and a SAC residual agent of the same id and seed get the rows ``residual`` and
    ``residual-sac`` (they used to share ``residual``), ``--policies`` picks either, and
    every algorithm has a row of its own, listed among the policy names."""
    import shutil

    from training import evaluate as ev
    from training.algorithms import ALGOS
    from training.artifacts import write_manifest
    from training.options import RESIDUAL_AGENTS_DIR
    from training.residual import RESIDUAL_LABELS

    assert set(RESIDUAL_LABELS) == set(ALGOS)
    assert len(set(RESIDUAL_LABELS.values())) == len(ALGOS)
    assert set(RESIDUAL_LABELS.values()) <= set(ev.POLICY_NAMES)
    source = RESIDUAL_AGENTS_DIR / "SeffTracking-v0" / "ppo" / "seed0"
    for algo in ALGOS:
        shutil.copytree(source, tmp_path / "SeffTracking-v0" / algo / "seed0")
    write_manifest(tmp_path)

    def rows(*policies):
        config = ev.EvalConfig(envs=(ENV,), policies=policies, residual_dir=tmp_path)
        notes: list[str] = []
        return sorted((a.algo, a.policy) for a in ev._residual_agents(config, notes)), notes

    both = [("ppo", "residual"), ("sac", "residual-sac")]
    assert rows("residual", "residual-sac")[0] == both
    assert rows("residual-sac")[0] == [("sac", "residual-sac")]
    assert rows("residual", "mppi")[0] == [("ppo", "residual")]
    shutil.rmtree(tmp_path / "SeffTracking-v0" / "sac")
    write_manifest(tmp_path)
    none, notes = rows("residual-sac")
    assert none == [] and any("no residual-sac agents" in n for n in notes)


def test_the_residual_action_is_the_clipped_sum_in_float32():
    """residual_action (compiled) against numpy's clip(base + scale * clip(a, -1, 1), -1,
    1) in float32, bit for bit, on actions inside and outside [-1, 1] and NaN."""
    from training.residual import residual_action

    rng = np.random.default_rng(4)
    for scale in (0.3, 0.1, 1.7):
        base = rng.uniform(-1.0, 1.0, (200, 3)).astype(np.float32)
        a = rng.uniform(-3.0, 3.0, (200, 3)).astype(np.float32)
        a[0, 1] = np.nan
        want = np.clip(base + scale * np.clip(a, -1.0, 1.0), -1.0, 1.0)
        assert want.dtype == np.float32
        got = np.array([residual_action(b, x, scale) for b, x in zip(base, a, strict=True)])
        np.testing.assert_array_equal(got, want)
        assert got.dtype == np.float32 and np.isnan(got[0, 1])
    with pytest.raises(ValueError, match="shape"):
        residual_action(np.zeros(3, np.float32), np.zeros(2, np.float32), 0.3)


def test_the_residual_target_is_the_correction_that_flies_the_expert():
    """residual_target inverts residual_action where the expert is within the bound of the
    law (to float32 rounding), and where it is not, gives the saturated correction, whose
    action is the reachable one nearest the expert's."""
    from training.residual import residual_action, residual_target

    rng = np.random.default_rng(5)
    for scale in (0.3, 1.0):
        base = rng.uniform(-1.0, 1.0, (300, 3)).astype(np.float32)
        expert = rng.uniform(-1.0, 1.0, (300, 3)).astype(np.float32)
        target = residual_target(base, expert, scale)
        assert target.dtype == np.float32 and np.all(np.abs(target) <= 1.0)
        flown = np.array([residual_action(b, t, scale) for b, t in zip(base, target, strict=True)])
        reach = np.abs(expert - base) <= scale
        assert reach.any() and (~reach).any()
        np.testing.assert_allclose(flown[reach], expert[reach], atol=1e-6)
        nearest = np.clip(expert, base - np.float32(scale), base + np.float32(scale))
        np.testing.assert_allclose(flown[~reach], np.clip(nearest[~reach], -1, 1), atol=1e-6)
        assert np.all(np.abs(target[~reach]) == 1.0)
    with pytest.raises(ValueError, match="shape"):
        residual_target(np.zeros(3, np.float32), np.zeros(2, np.float32), 0.3)


def test_the_wide_kernel_residual_agents_reproduce_their_committed_paper_cases(
    tmp_path, assert_paper_cases_match
):
    """training/residual_wide_agents (the flight Sun-tracking residual trained on a 4x wider
    tracking kernel, scored as ``residual-wide`` in results/residual_wide) against a re-run
    of the paper's case, every seed within the learned agents' tolerance across CPUs."""
    import json
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    env_id = "seff_gym/SeffSunTrackingFlight-v0"
    committed = json.loads((root / "results" / "residual_wide" / "episodes.json").read_text())
    want = {
        e["seed"]: e for e in committed
        if e["policy"] == "residual-wide" and e["paper_case"] and e["env"] == env_id
    }  # fmt: skip
    res = _evaluate(
        None,
        tmp_path,
        policies=("residual",),
        envs=(env_id,),
        protocol="full",
        episode_indices=(0,),
        residual_dir=root / "training" / "residual_wide_agents",
    )
    got = {e["seed"]: e for e in res["episodes"] if e["policy"] == "residual"}
    assert set(got) == set(want) == set(range(5))
    assert_paper_cases_match(got, want)
