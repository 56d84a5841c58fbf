"""Every numeric config field states its valid range (``validation.valid``), and the
validators hold to it: a value past a stated end is a ``ValueError`` naming the field, a
closed end is accepted. The env cards print these ranges, so they cannot drift."""

from __future__ import annotations

import dataclasses

import pytest

from seff_gym.envs.attitude.config import EnvConfig, RewardConfig
from seff_gym.envs.constellation.config import ConstellationConfig
from seff_gym.envs.formation.config import FormationConfig
from seff_gym.validation import Range

CONFIGS = (EnvConfig, RewardConfig, FormationConfig, ConstellationConfig)


def _ranged():
    for cls in CONFIGS:
        for f in dataclasses.fields(cls):
            if "valid" in f.metadata:
                yield pytest.param(cls, f.name, f.metadata["valid"], id=f"{cls.__name__}.{f.name}")


def _make(cls, **kwargs):
    if cls is RewardConfig and "sun_weight" in kwargs:  # the weights sum to one
        kwargs.setdefault("track_weight", 1.0 - kwargs["sun_weight"])
    return cls(**kwargs)


@pytest.mark.parametrize("cls", CONFIGS, ids=lambda c: c.__name__)
def test_every_numeric_field_states_its_range(cls):
    default = cls()
    for f in dataclasses.fields(cls):
        value = getattr(default, f.name)
        numeric = isinstance(value, (int, float)) and not isinstance(value, bool)
        if numeric:
            assert "valid" in f.metadata, f"{cls.__name__}.{f.name} states no valid range"


def _outside(rng: Range) -> list[float]:
    step = 1 if rng.integer else None
    out = []
    for bound, is_open, sign in ((rng.low, rng.low_open, -1), (rng.high, rng.high_open, 1)):
        if bound is None:
            continue
        if is_open:
            out.append(bound)
        else:
            out.append(bound + sign * (step or max(1e-9, 1e-6 * abs(bound))))
    return out


@pytest.mark.parametrize("cls,name,rng", list(_ranged()))
def test_values_past_the_stated_ends_are_refused(cls, name, rng):
    for value in _outside(rng):
        with pytest.raises(ValueError, match=name):
            _make(cls, **{name: value})
    if rng.integer and rng.low is not None:
        with pytest.raises(ValueError, match=name):
            _make(cls, **{name: rng.low + 0.5})


@pytest.mark.parametrize("cls,name,rng", [p for p in _ranged() if not p.values[2].note])
def test_closed_ends_are_accepted(cls, name, rng):
    for bound, is_open in ((rng.low, rng.low_open), (rng.high, rng.high_open)):
        if bound is not None and not is_open:
            assert getattr(_make(cls, **{name: bound}), name) == bound


def test_range_text():
    assert str(Range(0, 1, low_open=True, unit="N m")) == "(0, 1] N m"
    assert str(Range(2, 256, integer=True)) == "integer in [2, 256]"
    assert str(Range(0, note="< max_rate")) == "[0, inf); < max_rate"
