"""The row format every bench part shares (``seff_gym.bench.core``); no timing is checked."""

from __future__ import annotations

import json

import numpy as np

from seff_gym.bench.core import best_time, figure_row, print_rows, write_rows


def test_rows_print_aligned_and_round_trip_through_json(tmp_path, capsys):
    rows = [
        figure_row("short", np.float32(2.5), "ms", "ref", 5, 0.5, "<= 1x", met=np.True_),
        figure_row("a figure name longer than the 42-column default", 1, "u", "r", 1, 1, "-"),
    ]
    assert rows[0]["value"] == 2.5 and type(rows[0]["value"]) is float
    assert rows[0]["met"] is True and rows[1]["met"] is None
    print_rows(rows)
    header, *lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 2
    assert "met" in lines[0].split() and lines[1].split()[-2:] == ["-", "-"]
    end = header.index("value") + len("value")  # values right-aligned under their header
    assert [line[end - 5 : end] for line in lines] == ["2.500", "1.000"]
    write_rows(tmp_path / "rows.json", rows)
    assert json.loads((tmp_path / "rows.json").read_text()) == rows


def test_best_time_warms_up_then_keeps_the_best_mean():
    calls = []
    assert best_time(lambda: calls.append(1), number=4, repeat=3) >= 0.0
    assert len(calls) == 1 + 4 * 3
