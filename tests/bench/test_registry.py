"""The bench registry (``seff_gym.bench``): one table of every part, read from the entry
points, each part measured in a fresh process; a part that cannot be loaded is reported,
not a crash. No timing is checked here."""

from __future__ import annotations

import importlib.metadata
import importlib.util
import inspect
import json
import os
from pathlib import Path

import pytest

import seff_gym.bench as bench

ROOT = Path(__file__).resolve().parents[2]
PYPROJECT = ROOT / "pyproject.toml"
TABLE = bench.pyproject_parts(PYPROJECT)  # empty on Python 3.10 (no tomllib)
PENDING = {"seff_gym.bench.compile": "compile_figures comes with the kernels' branch"}
"""Registered modules that another branch adds; skipped only while they do not exist."""


def _entry_points(parts: dict[str, str]):
    """A stand-in for ``importlib.metadata.entry_points`` that holds ``parts``."""
    eps = [importlib.metadata.EntryPoint(n, t, bench.GROUP) for n, t in parts.items()]

    def entry_points(**selection):
        assert selection == {"group": bench.GROUP}
        return eps

    return entry_points


@pytest.mark.parametrize("name", list(TABLE))
def test_every_registered_part_is_a_function_of_quick(name):
    module = TABLE[name].partition(":")[0]
    if module in PENDING and importlib.util.find_spec(module) is None:
        pytest.skip(f"{module}: {PENDING[module]}")
    fn = bench.load_part(TABLE[name])
    inspect.signature(fn).bind(quick=True)  # TypeError if the part takes no ``quick``


def test_every_bench_module_of_every_layer_is_registered():
    if not TABLE:
        pytest.skip("no tomllib (Python 3.10)")
    files = [p for p in (ROOT / "seff_gym" / "bench").glob("*.py") if not p.stem.startswith("__")]
    files += [*(ROOT / "baselines").glob("bench*.py"), *(ROOT / "training").glob("bench*.py")]
    modules = {".".join(p.relative_to(ROOT).with_suffix("").parts) for p in files}
    registered = {target.partition(":")[0] for target in TABLE.values()}
    assert {"baselines.bench_mppi", "training.bench_training"} <= modules
    assert modules <= registered, f"not registered: {sorted(modules - registered)}"


def test_registry_reads_the_entry_point_group_sorted_by_name(monkeypatch):
    parts = {"zeta": "m:zeta", "alpha": "m:alpha"}
    monkeypatch.setattr(importlib.metadata, "entry_points", _entry_points(parts))
    assert list(bench.registry().items()) == [("alpha", "m:alpha"), ("zeta", "m:zeta")]


def test_registry_falls_back_to_the_checkouts_pyproject_only_when_the_group_is_empty(
    monkeypatch, tmp_path
):
    pytest.importorskip("tomllib")
    toml = tmp_path / "pyproject.toml"
    toml.write_text(
        '[project]\nname = "seff-gym"\n[project.entry-points."seff_gym.bench"]\n'
        'x = "m:f"\nb = "m:b"\n'
    )
    monkeypatch.setattr(bench, "SOURCE_PYPROJECT", toml)
    monkeypatch.setattr(importlib.metadata, "entry_points", _entry_points({}))
    assert list(bench.registry().items()) == [("b", "m:b"), ("x", "m:f")]
    monkeypatch.setattr(importlib.metadata, "entry_points", _entry_points({"y": "m:g"}))
    assert bench.registry() == {"y": "m:g"}
    toml.write_text('[project]\nname = "other"\n[project.entry-points."seff_gym.bench"]\nx="m:f"\n')
    assert bench.pyproject_parts(toml) == {}
    assert bench.pyproject_parts(tmp_path / "missing.toml") == {}


def test_main_runs_each_part_in_its_own_process_and_reports_a_missing_one(
    monkeypatch, tmp_path, capfd
):
    (tmp_path / "fake_bench_part.py").write_text(
        "import os\n"
        "from seff_gym.bench.core import figure_row\n\n\n"
        "def figures(quick=False):\n"
        "    return [figure_row(str(os.getpid()), float(quick), 'u', 'r', 1.0, 1.0, '-')]\n"
    )
    package_root = Path(bench.__file__).resolve().parents[2]  # the seff_gym imported here
    path = [str(tmp_path), str(package_root), os.environ.get("PYTHONPATH", "")]
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(path))
    parts = {"good": "fake_bench_part:figures", "gone": "no_such_module_for_seff_bench:figures"}
    monkeypatch.setattr(importlib.metadata, "entry_points", _entry_points(parts))
    out = tmp_path / "rows.json"

    assert bench.main(["--quick", "--json", str(out)]) == 1  # the good part still ran
    rows = json.loads(out.read_text())
    assert [r["value"] for r in rows] == [1.0]  # --quick reached the part
    assert rows[0]["figure"] != str(os.getpid())  # measured in another process
    err = capfd.readouterr().err
    assert "part 'gone'" in err and "no_such_module_for_seff_bench" in err
    assert "failed parts: gone" in err

    assert bench.main(["--only", "good"]) == 0
    captured = capfd.readouterr()
    assert "0.000" in captured.out and "failed" not in captured.err


def test_target_that_cannot_be_loaded_is_reported(capsys):
    assert bench.main(["--target", "seff_gym.bench.core:no_such_figures"]) == 3
    assert "no_such_figures" in capsys.readouterr().err
    with pytest.raises(bench.PartError, match="module:function"):
        bench.load_part("seff_gym.bench.core")


def test_no_registered_part_says_how_to_register_them(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(importlib.metadata, "entry_points", _entry_points({}))
    monkeypatch.setattr(bench, "SOURCE_PYPROJECT", tmp_path / "none.toml")
    assert bench.main([]) == 2
    assert "pip install -e ." in capsys.readouterr().err
    with pytest.raises(bench.PartError, match="no bench part 'area'"):
        bench.run(["area"])


def test_the_seff_gym_command_benches_this_registry(capsys):
    from training.cli import main

    assert main(["bench", "--list"]) == 0
    listed = [line.split()[0] for line in capsys.readouterr().out.splitlines()]
    assert listed == list(bench.registry())
    assert {"area", "formation", "mppi", "training"} <= set(listed)
