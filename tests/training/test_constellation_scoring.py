"""The constellation part of ``seff-gym evaluate``: the rows are the laws' own flights on
the seeded releases, summarised as the module says; and evaluate writes them."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

from baselines.constellation import MinimumTimeBangBang, PlanetPhasing, fly
from seff_gym.envs.registration import CONSTELLATION_ID
from training.constellation_scoring import EPISODE_SEED_BASE, results_table, score_constellation
from training.evaluate import EvalConfig, evaluate


@pytest.fixture(scope="module")
def scored(tmp_path_factory):
    out = tmp_path_factory.mktemp("constellation")
    notes: list[str] = []
    return out, score_constellation(out, [], 3, notes, n_boot=200), notes


def test_the_rows_are_the_laws_flights_on_the_seeded_releases(scored) -> None:
    out, result, notes = scored
    env = gym.make(CONSTELLATION_ID)
    rows = {r["policy"]: r for r in result["rows"]}
    assert list(rows) == ["MinimumTimeBangBang", "PlanetPhasing"] and notes == []
    for name, law in (
        ("MinimumTimeBangBang", MinimumTimeBangBang(env)),
        ("PlanetPhasing", PlanetPhasing(env)),
    ):
        flights = [fly(env, law, seed=EPISODE_SEED_BASE + k) for k in range(3)]
        days = np.array([f["days"] for f in flights])
        assert all(f["captured"] for f in flights)
        row = rows[name]
        # three episodes: the interquartile mean keeps them all
        assert row["iqm_days"] == pytest.approx(days.mean(), rel=1e-12)
        assert row["iqm_days_ci"][0] <= row["iqm_days"] <= row["iqm_days_ci"][1]
        assert row["worst_days"] == days.max() and row["captured"] == 3
        ratio = np.mean([f["days"] / f["bound_days"] for f in flights])
        assert row["mean_ratio_to_bound"] == pytest.approx(ratio, rel=1e-12)
        assert row["min_separation_m"] == min(f["min_separation_m"] for f in flights)
    # the minimum-time law beats Planet's scheme on every release
    assert rows["MinimumTimeBangBang"]["p_improvement_over_planet"] == 1.0
    assert "p_improvement_over_planet" not in rows["PlanetPhasing"]
    saved = json.loads((out / "constellation_eval.json").read_text())
    assert saved["rows"] == json.loads(json.dumps(result["rows"]))
    assert (out / "constellation_eval.md").read_text() == results_table(result)


def test_evaluate_scores_the_constellation_beside_the_other_ids(tmp_path) -> None:
    out = tmp_path / "eval"
    config = EvalConfig(
        out=out,
        envs=(CONSTELLATION_ID,),
        policies=("zero",),
        formation_seeds=2,
        n_boot=100,
        quiet=True,
    )
    result = evaluate(config)
    assert [r["policy"] for r in result["constellation"]["rows"]] == [
        "MinimumTimeBangBang",
        "PlanetPhasing",
    ]
    assert "### DragConstellation-v0" in (out / "results.md").read_text()
    assert (out / "constellation" / "constellation_eval.json").is_file()


def test_each_shipped_agent_flies_its_committed_first_release_again() -> None:
    """The committed figures of every shipped constellation agent (``results/
    constellation_eval``) re-run on release 0. Tolerance 2e-3 relative, as for every learned
    figure: torch's CPU kernels round differently across machines, and a level picked
    differently in a near-tie shifts the capture by hours (on this machine: equal)."""
    from training.artifacts import discover_agents
    from training.evaluate import COMMITTED_RESULTS, DEFAULT_AGENTS_DIR
    from training.fleet_agents import FleetPolicy

    committed = json.loads(
        (
            COMMITTED_RESULTS / "constellation_eval" / "constellation" / "constellation_eval.json"
        ).read_text()
    )
    agents = discover_agents(DEFAULT_AGENTS_DIR, (CONSTELLATION_ID,))
    assert len(agents) >= 3  # the committed table pools three seeds
    env = gym.make(CONSTELLATION_ID)
    for agent in agents:
        want = next(
            r
            for r in committed["records"]
            if r["policy"] == f"ppo seed{agent.seed}" and r["episode"] == 0
        )
        got = fly(env, FleetPolicy(agent.model_path), seed=committed["episode_seeds"][0])
        assert got["captured"] == want["captured"] and not got["collision"]
        assert got["days"] == pytest.approx(want["days"], rel=2e-3)
        assert got["min_charge"] == pytest.approx(want["min_charge"], rel=2e-3)
