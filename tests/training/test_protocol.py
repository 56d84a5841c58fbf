"""Protocol v2 figures (training.protocol) against hand-computed values."""

from __future__ import annotations

import numpy as np
import pytest

from training.protocol import PROFILE_TAUS, SCORE, protocol_summary, stream_seed, verdict_lines

ENV = "seff_gym/SeffTracking-v0"


def _records(policy, seed, scores):
    return [
        {"env": ENV, "policy": policy, "seed": seed, "episode": j, SCORE: v}
        for j, v in enumerate(scores)
    ]


def _summary():
    eps = _records("base", None, [1.0, 2.0, 3.0, 4.0])
    eps += _records("agent", 0, [0.5, 3.0, 2.0, 5.0])
    eps += _records("agent", 1, [1.5, 1.0, 2.0, 3.0])
    return protocol_summary(eps, ("base",), n_boot=300, seed=3)


def test_iqm_worst_profile_poi_and_verdict_by_hand() -> None:
    s = _summary()["envs"][ENV]
    base, agent = s["policies"]["base"], s["policies"]["agent"]
    # IQM of 4 scores drops 1 at each end: (2 + 3) / 2; of the 8 pooled agent scores,
    # 2 at each end: [0.5 1 1.5 | 2 2 3 | 3 5] -> (1.5 + 2 + 2 + 3) / 4
    assert base["iqm"] == pytest.approx(2.5) and agent["iqm"] == pytest.approx(2.125)
    assert base["iqm_ci95"][0] <= 2.5 <= base["iqm_ci95"][1]
    assert (base["worst_episode"], agent["worst_episode"]) == (4.0, 4.0)  # seeds: 5 and 3
    assert agent["worst_episode_max_over_seeds"] == 5.0
    assert PROFILE_TAUS[0] == 2.0
    assert base["profile"][0] == pytest.approx(0.5)  # 1, 2 of 4 at <= 2
    assert agent["profile"][0] == pytest.approx((1.0 + 0.5 + 1.0 + 0.0) / 4)
    # per episode P(agent < base) + ties / 2: 1/2, 1/2, 1, 1/2
    poi = s["probability_of_improvement"]["agent"]["base"]
    assert poi["p"] == pytest.approx(0.625) and poi["ci95"][0] <= 0.625 <= poi["ci95"][1]
    v = s["verdict"]
    assert v["best_model_based"] == "base"
    assert v["learned"]["agent"]["beats_best_iqm"] and v["learned"]["agent"]["worst_no_larger"]
    assert v["learned"]["agent"]["iqm_gap"] == pytest.approx(-0.375)


def test_deterministic_and_rendered() -> None:
    assert _summary() == _summary()
    text = "\n".join(verdict_lines(_summary()))
    assert "| agent | 2 | 2.1 [" in text and "IQM below by 0.4" in text


def test_a_single_seed_agent_is_bootstrapped_over_episodes() -> None:
    eps = _records("base", None, [1.0, 2.0, 3.0, 4.0]) + _records("one", 0, [4.0, 1.0, 3.0, 2.0])
    one = protocol_summary(eps, ("base",), n_boot=300)["envs"][ENV]["policies"]["one"]
    assert one["learned"] and one["iqm"] == pytest.approx(2.5)
    assert one["iqm_ci95"][0] < 2.5 < one["iqm_ci95"][1]  # not a zero-width interval


def test_a_row_does_not_depend_on_the_other_rows() -> None:
    """Each interval has its own seeded stream: scoring one more policy (a user's model)
    leaves every other row's figures as they were."""
    rng = np.random.default_rng(0)
    eps = _records("base", None, list(rng.uniform(1.0, 9.0, 20)))
    eps += _records("agent", 0, list(rng.uniform(1.0, 9.0, 20)))
    more = _records("extra", 0, list(rng.uniform(1.0, 9.0, 20))) + eps  # listed first
    a = protocol_summary(eps, ("base",), n_boot=300, seed=3)["envs"][ENV]
    b = protocol_summary(more, ("base",), n_boot=300, seed=3)["envs"][ENV]
    assert b["policies"]["base"] == a["policies"]["base"]
    assert b["policies"]["agent"] == a["policies"]["agent"]
    poi = b["probability_of_improvement"]["agent"]["base"]
    assert poi == a["probability_of_improvement"]["agent"]["base"]
    other = protocol_summary(eps, ("base",), n_boot=300, seed=4)["envs"][ENV]
    assert other["policies"]["base"]["iqm_ci95"] != a["policies"]["base"]["iqm_ci95"]
    assert stream_seed(3, ENV, "base") != stream_seed(3, ENV, "agent")
