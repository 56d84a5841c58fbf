"""``seff-gym bench-training``: the rows' shape and the interleaved best-of (no timing checks)."""

from __future__ import annotations

import pytest

from training import bench_training as B


def test_interleaved_alternates_sides_and_keeps_the_best():
    calls: list[str] = []
    values = {"native": iter([9.0, 3.0, 2.0, 4.0]), "dummy": iter([9.0, 5.0, 7.0, 6.0])}

    def measure(kind: str) -> tuple[float]:
        calls.append(kind)
        return (next(values[kind]),)

    best = B._interleaved(measure, repeat=3)
    assert calls == ["native", "dummy"] * 4  # warm-up round, then three rounds
    assert best["native"][0] == 2.0 and best["dummy"][0] == 5.0  # warm-up not counted


def test_row_ratio_and_bad_input():
    row = B._row("x", 3.0, "k/s", "ref", 2.0, ">= 1.5x")
    assert row["ratio"] == 1.5 and set(row) >= {"figure", "value", "reference_value"}
    with pytest.raises(ValueError, match="n-envs"):
        B.main(["--n-envs", "0"])
