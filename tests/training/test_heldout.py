"""The held-out episode set: data and builder agree, episodes are valid and deterministic."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

from seff_gym.envs import ENV_IDS
from seff_gym.envs.attitude.episode import check_reset_options
from training.heldout import (
    HELDOUT_FILE,
    HELDOUT_SEED_BASE,
    PAPER_EPISODE,
    build_heldout_set,
    heldout_episodes,
    load_heldout_set,
)


def test_committed_file_is_the_builders_output_for_every_registered_id():
    data = json.loads(HELDOUT_FILE.read_text())
    assert data == build_heldout_set(ENV_IDS)  # regenerate: python -m training.heldout --write
    episodes = load_heldout_set()
    assert set(episodes) == set(ENV_IDS)
    for eps in episodes.values():
        assert len(eps) >= 50
        assert eps[0].name == PAPER_EPISODE
        assert eps[0].options == {"reference": "paper", "initial_state": "paper"}
        kinds = [e.options["reference"] for e in eps[1:]]
        assert kinds.count("random") == 20 and kinds.count("steps") == 20
        assert kinds.count("paper") == 9
        for e in eps:
            check_reset_options(e.options)  # valid reset options (ValueError otherwise)
        seeds = [e.seed for e in eps]
        assert len(set(seeds)) == len(seeds) and min(seeds) == HELDOUT_SEED_BASE
    # paired design: the same seeds and options on every id
    lists = [[(e.seed, e.options) for e in eps] for eps in episodes.values()]
    assert all(x == lists[0] for x in lists)


def test_heldout_seeds_are_disjoint_from_training_and_eval_seeds():
    from training.train import EVAL_SEED_OFFSET, MAX_SEED

    largest_eval_env_seed = MAX_SEED + EVAL_SEED_OFFSET  # one eval env
    assert largest_eval_env_seed < HELDOUT_SEED_BASE


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_episodes_are_deterministic_and_distinct(env_id):
    env = gym.make(env_id)
    eps = heldout_episodes(env_id)
    first = [env.reset(**e.reset_kwargs())[0] for e in eps]
    again = [env.reset(**e.reset_kwargs())[0] for e in reversed(eps)][::-1]
    assert all(np.array_equal(a, b) for a, b in zip(first, again, strict=True))
    assert len({a.tobytes() for a in first}) == len(first)  # no two episodes start alike
    # the named paper case is the paper's start, whatever the seed
    paper, _ = env.reset(options={"reference": "paper", "initial_state": "paper"})
    if env.unwrapped.config.flight is None:
        assert np.array_equal(first[0], paper)
    else:  # the flight tier observes through seeded sensor noise: compare the true start
        q, w, _ = env.unwrapped.state
        env.reset(**eps[0].reset_kwargs())
        q0, w0, _ = env.unwrapped.state
        assert np.array_equal(q, q0) and np.array_equal(w, w0)
    env.close()


def test_bad_input(tmp_path):
    with pytest.raises(ValueError, match="n_per_env"):
        build_heldout_set(ENV_IDS, n_per_env=0)
    with pytest.raises(ValueError, match="env_ids"):
        build_heldout_set([])
    with pytest.raises(ValueError, match="not found"):
        load_heldout_set(tmp_path / "none.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    with pytest.raises(ValueError, match="malformed"):
        load_heldout_set(bad)
    data = build_heldout_set(["x"], n_per_env=3)
    data["episodes"]["x"] = data["episodes"]["x"][1:]
    bad.write_text(json.dumps(data))
    with pytest.raises(ValueError, match="paper"):
        load_heldout_set(bad)
    with pytest.raises(ValueError, match="no held-out episodes"):
        heldout_episodes("seff_gym/Nope-v0")
