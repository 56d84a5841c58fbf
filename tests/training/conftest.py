"""Shared by the training tests: the learned agents' tolerance across CPUs, and the check
of a re-run paper case against committed figures."""

from __future__ import annotations

from collections.abc import Callable

import pytest

# Learned agents run torch CPU kernels, whose rounding differs between CPUs (vector width,
# FMA, threading): re-running the committed paper case elsewhere moved figures by up to
# 8.6e-5 relative in results.json and 4e-4 in episodes.json (per episode; torque TV, a sum
# of differences, is the most sensitive). 2e-3 is five times the largest spread seen; a real
# change of agent or evaluation moves these figures by far more (seed to seed: ~10 %).
# Bit-determinism on one machine is checked separately, exactly.
LEARNED_REL = 2e-3

PAPER_CASE_FIGURES = ("return", "rms_e_e_cm2", "torque_tv_per_s", "max_abs_e_e_cm2")


@pytest.fixture
def learned_rel() -> float:
    """LEARNED_REL: the relative tolerance of a learned agent's figures across CPUs."""
    return LEARNED_REL


@pytest.fixture
def assert_paper_cases_match() -> Callable[[dict, dict], None]:
    """``check(got, want)``: every re-run episode of ``got`` (a key -> episode row) matches
    the committed row of ``want`` under the same key on PAPER_CASE_FIGURES, within
    LEARNED_REL."""

    def check(got: dict, want: dict) -> None:
        for key, episode in got.items():
            for name in PAPER_CASE_FIGURES:
                assert episode[name] == pytest.approx(want[key][name], rel=LEARNED_REL), (key, name)

    return check
