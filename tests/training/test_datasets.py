"""Expert datasets in Minari format (training.datasets): recorded by Minari's collector,
resumable by parts, loadable with ``minari.load_dataset``; the shipped small dataset."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

minari = pytest.importorskip("minari")

SHIPPED = Path(__file__).resolve().parents[1] / "data" / "minari"
ENV = "seff_gym/SeffTracking-v0"


@pytest.fixture
def store(tmp_path, monkeypatch):
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    return tmp_path


def _replay_matches(dataset, env_kwargs) -> None:
    """Every episode is what the env does under the recorded actions, from its seed."""
    from training.datasets import episode_seed

    env = gym.make(ENV, **env_kwargs)
    for episode in dataset.iterate_episodes():
        obs, info = env.reset(seed=episode_seed(int(episode.id)))
        np.testing.assert_array_equal(episode.observations[0], obs)
        for t, action in enumerate(episode.actions):
            obs, reward, terminated, truncated, info = env.step(action)
            np.testing.assert_allclose(episode.observations[t + 1], obs, rtol=1e-6, atol=1e-6)
            assert episode.rewards[t] == pytest.approx(reward, rel=1e-9, abs=1e-12)
        assert bool(episode.truncations[-1]) == truncated
        assert set(episode.infos) == set(info)


def test_record_resumes_by_parts_and_loads_with_minari(store):
    pytest.importorskip("jax")  # Minari's collector uses JAX's tree utilities
    from training.datasets import dataset_id, episode_env_kwargs, part_id, record, record_part

    record_part(ENV, "backstepping-smooth", 0, episodes=1)  # as if killed after part 0
    lines: list[str] = []
    dataset = record(ENV, "backstepping-smooth", steps=800, episodes_per_part=1, log=lines.append)
    assert lines[0] == f"{part_id(ENV, 'backstepping-smooth', 1)}: recorded (2/2)"
    assert dataset.total_episodes == 2 and dataset.total_steps == 800
    loaded = minari.load_dataset(dataset_id(ENV, "backstepping-smooth"))
    assert [e.id for e in loaded.iterate_episodes()] == [0, 1]
    assert part_id(ENV, "backstepping-smooth", 0) not in minari.list_local_datasets()
    _replay_matches(loaded, episode_env_kwargs(ENV))
    again: list[str] = []
    record(ENV, "backstepping-smooth", steps=800, episodes_per_part=1, log=again.append)
    assert again == [f"{dataset_id(ENV, 'backstepping-smooth')}: complete"]


def test_bad_arguments_name_the_field():
    from training.datasets import record

    with pytest.raises(ValueError, match="env"):
        record("seff_gym/DragFormation-v0", "mppi", 10)
    with pytest.raises(ValueError, match="policy"):
        record(ENV, "ppo", 10)


def test_the_shipped_dataset_loads_from_its_folder(monkeypatch):
    from training.datasets import episode_env_kwargs

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(SHIPPED))
    dataset = minari.load_dataset("seff_gym/SeffTracking/backstepping-smooth-v0")
    assert dataset.total_episodes == 2 and dataset.total_steps == 800
    episode = next(iter(dataset.iterate_episodes()))
    assert episode.observations.shape == (401, 12) and episode.actions.shape == (400, 3)
    assert episode.infos["S_eff"].shape == (401,)
    _replay_matches(dataset, episode_env_kwargs(ENV))
