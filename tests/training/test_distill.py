"""Distillation (training.distill): the fit lowers the expert's negative log-likelihood,
DAgger aggregates the student's own states, and the run folder loads as an agent."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

ENV = "seff_gym/SeffTracking-v0"


def test_config_names_the_bad_field():
    from training.distill import DistillConfig

    for kwargs, field in (
        ({"env_id": "seff_gym/DragFormation-v0"}, "env"),
        ({"env_id": ENV, "expert": "ppo"}, "expert"),
        ({"env_id": ENV, "rounds": 0}, "rounds"),
        ({"env_id": ENV, "envs": True}, "envs"),
        ({"env_id": ENV, "learning_rate": 2.0}, "learning_rate"),
        ({"env_id": ENV, "net_arch": (64, 0)}, "net_arch"),
    ):
        with pytest.raises(ValueError, match=field):
            DistillConfig(**kwargs)


def test_dagger_run_writes_an_agent_that_imitates_the_expert(tmp_path):
    from training.distill import DistillConfig, distill
    from training.policies import AgentPolicy

    cfg = DistillConfig(
        ENV, "backstepping-smooth", rounds=2, envs=2, epochs=60, batch_size=64, seed=0
    )
    run = distill(cfg, tmp_path / "run", log=lambda line: None)
    history = run["history"]
    assert [h["beta"] for h in history] == [1.0, 0.5]
    assert history[1]["samples"] == 2 * history[0]["samples"] == 2 * 2 * 400
    saved = json.loads((tmp_path / "run" / "config.json").read_text())
    assert saved["kind"] == "dagger" and saved["algo"] == "ppo"
    env = gym.make(ENV)
    agent = AgentPolicy(
        "ppo",
        tmp_path / "run" / "model.zip",
        tmp_path / "run" / "vecnormalize.npz",
        spaces=(env.observation_space, env.action_space),
    )
    # the expert's first-round states again (seeded), labelled by the expert: the saved
    # agent fits them far better than an untrained network of the same shape
    from training.distill import fly_round, student_model

    obs, labels = fly_round(cfg, None, None, 1.0, 0)[:2]
    mine, _ = agent.predict(obs)
    raw, _ = student_model(ENV, seed=1).predict(obs, deterministic=True)
    gap, untrained = np.abs(mine - labels).mean(), np.abs(raw - labels).mean()
    assert gap < 0.7 * untrained, (gap, untrained)


@pytest.mark.parametrize(
    ("folder", "env_id", "algo"),
    [
        ("agents", ENV, "ppo"),
        ("agents", ENV, "sac"),
        ("residual_agents", "seff_gym/SeffTrackingFlight-v0", "tqc"),
    ],
)
def test_the_compiled_actor_gives_the_agents_actions(folder, env_id, algo):
    """The cost-per-decision figure times the compiled export of the actor: it must act as
    the SB3 policy does (to float32 rounding), here on shipped PPO, SAC and TQC agents (the
    last two: tanh of the squashed Gaussian's mode)."""
    from pathlib import Path

    import seff_gym  # noqa: F401
    from training.policies import AgentPolicy, CompiledMlpPolicy

    if algo == "tqc":
        pytest.importorskip("sb3_contrib")
    root = Path(__file__).resolve().parents[2] / "training" / folder
    run = root / env_id.split("/")[1] / algo
    env = gym.make(env_id)
    agent = AgentPolicy(
        algo,
        run / "seed0" / "model.zip",
        run / "seed0" / "vecnormalize.npz",
        spaces=(env.observation_space, env.action_space),
    )
    export = CompiledMlpPolicy(agent)
    obs, _ = env.reset(seed=3)
    for _ in range(50):
        want, _ = agent.predict(obs)
        got, _ = export.predict(obs)
        np.testing.assert_allclose(got, want, atol=5e-6)  # float32: summation order, tanh
        obs, *_ = env.step(want)
    batch = np.stack([env.observation_space.sample() for _ in range(4)])
    np.testing.assert_allclose(export.predict(batch)[0], agent.predict(batch)[0], atol=5e-6)
    with pytest.raises(ValueError, match="features"):
        export.predict(batch[:, :-1])


def test_discounted_returns_match_the_geometric_sum():
    from training.distill import discounted_returns

    gamma, n = 0.99, 250
    got = discounted_returns(np.full(n, 0.5), gamma)
    t = np.arange(n)
    np.testing.assert_allclose(got, 0.5 * (1 - gamma ** (n - t)) / (1 - gamma), rtol=1e-12)
    rewards = np.array([1.0, -2.0, 3.0])
    np.testing.assert_allclose(
        discounted_returns(rewards, 0.5), [1.0 - 1.0 + 0.75, -2.0 + 1.5, 3.0]
    )


def test_the_critic_is_fitted_to_the_flown_returns_and_leaves_the_actor(tmp_path):
    """fly_round's returns obey G_t = r_t + gamma G_t+1 along each episode, the last
    1 / (1 - gamma) states before a time limit are kept from the critic, and fit_critic
    lowers the critic's error on them without moving a single actor weight."""
    import torch

    from training.distill import DistillConfig, fit_critic, fly_round, student_model

    cfg = DistillConfig(ENV, "backstepping-smooth", envs=2, seed=0)
    gamma = 0.99
    flown = fly_round(cfg, None, None, 1.0, 0, gamma)
    steps = gym.make(ENV).unwrapped.config.max_episode_steps
    assert len(flown.returns) == 2 * steps  # both episodes ran to their time limit
    for i in range(2):
        g = flown.returns[i * steps : (i + 1) * steps]
        mask = flown.value_mask[i * steps : (i + 1) * steps]
        assert mask[: steps - 100].all() and not mask[steps - 100 :].any()
        # rewards in [-0.01, 1]: G_t - gamma G_t+1 is the step's reward
        step_rewards = g[:-1] - gamma * g[1:]
        assert np.all(step_rewards >= -0.01 - 1e-9) and np.all(step_rewards <= 1 + 1e-9)
    model = student_model(ENV, seed=0)
    stats_mean, stats_std = flown.observations.mean(0), flown.observations.std(0) + 1e-8
    obs = ((flown.observations - stats_mean) / stats_std)[flown.value_mask]
    target = flown.returns[flown.value_mask]
    actor = {k: v.clone() for k, v in model.policy.state_dict().items() if "value" not in k}

    def error() -> float:
        with torch.no_grad():
            values = model.policy.predict_values(torch.as_tensor(obs, dtype=torch.float32))
        return float(np.mean((values.numpy()[:, 0] - target) ** 2))

    before = error()
    fit_critic(model, obs, target, epochs=40, batch_size=64, learning_rate=1e-3, seed=0)
    # better than the untrained critic, and than the best constant (the returns' mean,
    # where the fit starts its output bias): the value layers learned the states
    assert error() < 0.5 * np.var(target) < before, (error(), np.var(target), before)
    for k, v in model.policy.state_dict().items():
        if k in actor:
            assert torch.equal(v, actor[k]), k


def test_behaviour_cloning_from_the_shipped_dataset_fits_actor_and_critic(tmp_path, monkeypatch):
    """``distill(..., dataset)`` with one round: behaviour cloning on the dataset's states
    (all 800 of the shipped two episodes), and the critic fitted on the states whose
    returns a time limit did not cut short (the last 100 of each episode left out)."""
    from pathlib import Path

    minari = pytest.importorskip("minari")
    from training.distill import DistillConfig, distill

    shipped = Path(__file__).resolve().parents[1] / "data" / "minari"
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(shipped))
    dataset = minari.load_dataset("seff_gym/SeffTracking/backstepping-smooth-v0")
    cfg = DistillConfig(ENV, "backstepping-smooth", rounds=1, epochs=5, value_epochs=5)
    lines = []
    run = distill(cfg, tmp_path / "run", dataset, log=lines.append)
    assert [h["samples"] for h in run["history"]] == [800]
    critic = json.loads(lines[-1])
    assert critic["critic_samples"] == 800 - 2 * 100
    assert np.isfinite(run["value_mse"]) and run["value_mse"] == critic["value_mse"]


def test_the_command_line_passes_the_batch_size_and_names_a_bad_one(tmp_path, monkeypatch, capsys):
    """``--batch-size`` reaches the fits (recorded in the run's config.json); 0 is refused
    by name with the usage error code."""
    from pathlib import Path

    pytest.importorskip("minari")
    from training.distill import main

    shipped = Path(__file__).resolve().parents[1] / "data" / "minari"
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(shipped))
    common = ["--env", ENV, "--expert", "backstepping-smooth", "--rounds", "1", "--epochs", "1"]
    with pytest.raises(SystemExit) as exc:
        main([*common, "--batch-size", "0", "--out", str(tmp_path / "bad")])
    assert exc.value.code == 2 and "batch_size" in capsys.readouterr().err
    dataset = ["--dataset", "seff_gym/SeffTracking/backstepping-smooth-v0"]
    assert main([*common, *dataset, "--batch-size", "400", "--out", str(tmp_path / "run")]) == 0
    record = json.loads((tmp_path / "run" / "config.json").read_text())
    assert record["distill"]["batch_size"] == 400
    assert [h["samples"] for h in record["history"]] == [800]


def test_the_compiled_actor_exports_relu_layers_and_raw_observations(tmp_path):
    """A ReLU network of other widths, trained on raw observations (no VecNormalize):
    the compiled actor acts as SB3's policy does."""
    import torch
    from stable_baselines3 import PPO

    import seff_gym  # noqa: F401
    from training.policies import AgentPolicy, CompiledMlpPolicy
    from training.serialization import save_model

    env = gym.make(ENV)
    kwargs = {"net_arch": [16, 8, 24], "activation_fn": torch.nn.ReLU}
    model = PPO("MlpPolicy", env, policy_kwargs=kwargs, seed=1, device="cpu")
    save_model(model, tmp_path / "model.zip")
    agent = AgentPolicy(
        "ppo", tmp_path / "model.zip", spaces=(env.observation_space, env.action_space)
    )
    export = CompiledMlpPolicy(agent)
    batch = np.stack([env.observation_space.sample() * 0.1 for _ in range(16)])
    np.testing.assert_allclose(export.predict(batch)[0], agent.predict(batch)[0], atol=2e-6)
    assert export.predict(batch[0])[0].shape == (3,)


def test_a_residual_student_is_fitted_to_the_corrections_and_scored_on_its_law(tmp_path):
    """``residual_scale``: the labels are the corrections on the smooth law that fly the
    expert (here the paper's tracking law), the record says what the student is a residual
    of, and the saved student, put back on its law as evaluation does, flies the expert's
    actions far more closely than the law alone does."""
    from baselines import POLICY_REGISTRY
    from training.distill import DistillConfig, distill, fly_round
    from training.policies import AgentPolicy
    from training.residual import ResidualPolicy, residual_of, residual_target

    with pytest.raises(ValueError, match="residual_scale"):
        DistillConfig(ENV, "backstepping-tracking", residual_scale=0.0)
    cfg = DistillConfig(
        ENV, "backstepping-tracking", rounds=1, envs=2, epochs=60, residual_scale=1.0
    )
    assert cfg.residual() == ("backstepping-smooth", 1.0)
    env = gym.make(ENV)
    obs, labels = fly_round(cfg, None, None, 1.0, 0)[:2]
    law, expert = (
        POLICY_REGISTRY[n](env) for n in ("backstepping-smooth", "backstepping-tracking")
    )
    want = residual_target(law.predict(obs)[0], expert.predict(obs)[0], 1.0)
    np.testing.assert_array_equal(labels, want)
    assert np.abs(labels).max() > 0.1  # the two laws differ: there is something to learn
    distill(cfg, tmp_path / "run", log=lambda line: None)
    record = json.loads((tmp_path / "run" / "config.json").read_text())
    assert residual_of(record) == ("backstepping-smooth", 1.0)  # what evaluate reads
    student = AgentPolicy(
        "ppo",
        tmp_path / "run" / "model.zip",
        tmp_path / "run" / "vecnormalize.npz",
        spaces=(env.observation_space, env.action_space),
    )
    flown, _ = ResidualPolicy(student, law, 1.0).predict(obs)
    target, _ = expert.predict(obs)
    gap, alone = np.abs(flown - target).mean(), np.abs(law.predict(obs)[0] - target).mean()
    assert gap < 0.5 * alone, (gap, alone)


def test_a_residual_student_of_the_laws_own_dataset_has_nothing_to_correct(tmp_path, monkeypatch):
    """The shipped dataset was flown by the smooth law itself, so the corrections that fly
    its actions on top of that law are exactly zero: a residual student fits them almost
    perfectly, where a plain student fitting the same actions does not."""
    from pathlib import Path

    minari = pytest.importorskip("minari")
    from baselines import POLICY_REGISTRY
    from training.distill import DistillConfig, distill
    from training.residual import residual_target

    shipped = Path(__file__).resolve().parents[1] / "data" / "minari"
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(shipped))
    dataset = minari.load_dataset("seff_gym/SeffTracking/backstepping-smooth-v0")
    law = POLICY_REGISTRY["backstepping-smooth"](gym.make(ENV))
    for e in dataset.iterate_episodes():
        obs = np.asarray(e.observations[:-1], np.float32)
        assert not residual_target(law.predict(obs)[0], e.actions, 0.3).any()
    fits = {}
    for scale in (None, 0.3):
        cfg = DistillConfig(ENV, "backstepping-smooth", rounds=1, epochs=5, residual_scale=scale)
        run = distill(cfg, tmp_path / f"run{scale}", dataset, log=lambda line: None)
        fits[scale] = run["history"][0]
    assert fits[0.3]["saturated"] == 0.0 and fits[None]["saturated"] > 0.01
    assert fits[0.3]["mse"] < 0.1 * fits[None]["mse"], fits
