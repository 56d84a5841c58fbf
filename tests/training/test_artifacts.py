"""training.artifacts: the one check that an agent's training settings match its evaluation."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import pytest

from training.artifacts import ShippedAgent


@dataclass(frozen=True)
class _Config:
    altitude: float = 400e3
    inertia: tuple[float, float, float] = (1.0, 2.0, 3.0)
    reference: str = "paper"


def _agent(tmp_path: Path, env_kwargs: dict | None, text: str | None = None) -> ShippedAgent:
    config = tmp_path / "config.json"
    if text is not None:
        config.write_text(text, encoding="utf-8")
    elif env_kwargs is not None:
        config.write_text(json.dumps({"resolved": {"env_kwargs": env_kwargs}}), encoding="utf-8")
    return ShippedAgent(
        env_id="seff_gym/SeffTracking-v0",
        algo="ppo",
        seed=0,
        model_path=tmp_path / "model.zip",
        vecnormalize_path=None,
        evaluations_path=None,
        config_path=config if config.exists() else None,
    )


def test_a_json_list_equals_the_tuple_and_floats_compare_within_allclose(tmp_path):
    agent = _agent(tmp_path, {"inertia": [1.0, 2.0, 3.0 + 1e-12], "altitude": 400e3})
    assert agent.config_mismatch(_Config(), skip=()) is None


def test_a_different_physical_setting_is_named(tmp_path):
    agent = _agent(tmp_path, {"altitude": 350e3})
    why = agent.config_mismatch(_Config(), skip=())
    assert why is not None and "altitude=350000.0" in why and "400000.0" in why
    other_shape = _agent(tmp_path, {"inertia": [1.0, 2.0]})
    assert "inertia" in other_shape.config_mismatch(_Config(), skip=())


def test_skipped_keys_may_differ_and_strings_compare_as_strings(tmp_path):
    agent = _agent(tmp_path, {"reference": "mixed"})
    assert agent.config_mismatch(_Config(), skip={"reference"}) is None
    assert "reference='mixed'" in agent.config_mismatch(_Config(), skip=())


def test_no_config_means_nothing_to_check_and_a_broken_one_is_reported(tmp_path):
    assert _agent(tmp_path, None).config_mismatch(_Config(), skip=()) is None
    assert _agent(tmp_path, None).env_kwargs() == {}
    broken = _agent(tmp_path, None, text="{not json")
    assert broken.config_mismatch(_Config(), skip=()).startswith("unreadable config.json")
    with pytest.raises(ValueError):
        broken.env_kwargs()
