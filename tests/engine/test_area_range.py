"""Achievable area range: closed-form end points, caching, the serial kernel, one home."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from seff_gym import Plate, Satellite, paper_cubesat
from seff_gym.engine.area_range import DEFAULT_N_DIRECTIONS, achievable_area_range

PACKAGE = Path(__file__).resolve().parents[2] / "seff_gym"
ENGINE = PACKAGE / "engine"


def test_paper_cubesat_range():
    sat = paper_cubesat()
    s_min, s_max = sat.area_range
    # minimum: the hull's 10 x 10 cm end face seen along z (the panels are edge-on)
    assert s_min == pytest.approx(100e-4, abs=1e-12)
    assert s_max == pytest.approx(608.33e-4, abs=0.01e-4)
    s = sat.effective_area(np.random.default_rng(0).normal(size=(3000, 3)))
    assert s.min() >= s_min - 1e-12 and s.max() <= s_max + 1e-12


def test_range_is_cached_once_per_satellite():
    sat = paper_cubesat()
    first = sat.area_range
    assert sat.area_range is first
    assert achievable_area_range(sat) is first
    assert achievable_area_range(sat, DEFAULT_N_DIRECTIONS) is first
    coarse = achievable_area_range(sat, 2000)  # a different search, not cached
    assert coarse is not first
    assert coarse == pytest.approx(first, abs=1e-9)
    assert paper_cubesat().area_range == first  # a new satellite searches again, same result


def test_single_plate_closed_form():
    # a square plate: S ranges over [0, its area]; the search finds both end points
    sat = Satellite.from_polygons([[[0, 0, 0], [0.3, 0, 0], [0.3, 0.3, 0], [0, 0.3, 0]]])
    s_min, s_max = sat.area_range
    assert s_min == pytest.approx(0.0, abs=1e-12)
    assert s_max == pytest.approx(0.09, rel=1e-12)


@pytest.mark.parametrize("bad", [0, -3, 2.5, True, "100"])
def test_bad_n_directions(bad):
    with pytest.raises(ValueError, match="n_directions"):
        achievable_area_range(paper_cubesat(), bad)


def test_search_does_not_start_the_thread_pool():
    code = (
        "import numba.np.ufunc.parallel as par\n"
        "import seff_gym\n"
        "sat = seff_gym.paper_cubesat()\n"
        "sat.area_range\n"
        "from seff_gym.envs.attitude.rendering import Renderer\n"
        "print(par._is_initialized)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=PACKAGE.parent
    )
    assert out.stdout.strip() == "False"


def test_renderer_uses_the_satellite_range():
    pytest.importorskip("matplotlib")
    from seff_gym.envs.attitude.rendering import Renderer

    sat = Satellite.from_parts([Plate([[0, 0, 0], [0.2, 0, 0], [0.2, 0.1, 0], [0, 0.1, 0]])])
    r = Renderer()
    r._build(sat)
    assert r._s_max == sat.area_range[1]


def _module_imports(path: Path) -> set[str]:
    """seff_gym modules imported at module level (not under ``if TYPE_CHECKING``)."""
    tree = ast.parse(path.read_text())
    found: set[str] = set()
    pkg = path.relative_to(PACKAGE.parent).with_suffix("").parts[:-1]

    def visit(nodes):
        for node in nodes:
            if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
                continue
            if isinstance(node, ast.ImportFrom):
                base = list(pkg[: len(pkg) - node.level + 1]) if node.level else []
                module = ".".join(base + node.module.split(".")) if node.module else ""
                if module and not (PACKAGE.parent / module.replace(".", "/")).is_dir():
                    names = [module]  # from .x import name: module x
                else:  # from . import x, from package import x: module x
                    names = [
                        ".".join([*(module.split(".") if module else base), a.name])
                        for a in node.names
                    ]
                found.update(n for n in names if n.startswith("seff_gym"))
            elif isinstance(node, ast.Import):
                found.update(a.name for a in node.names if a.name.startswith("seff_gym"))
            elif isinstance(node, (ast.If, ast.Try)):
                visit(node.body)
                visit(getattr(node, "orelse", []))

    visit(tree.body)
    return found


def test_engine_imports_go_one_way():
    """polygons <- area <- mesh_area <- area_range <- geometry: no module-level import
    cycle (the shared file and field utilities below them all)."""
    engine = ["polygons", "area", "mesh_area", "area_range", "geometry"]
    shared = {"seff_gym.io", "seff_gym.validation"}
    graph = {m: _module_imports(ENGINE / f"{m}.py") for m in engine}
    for i, m in enumerate(engine):
        below = {f"seff_gym.engine.{n}" for n in engine[:i]} | shared
        assert graph[m] <= below, f"{m} imports {graph[m] - below}"


def test_the_paper_cubesats_search_is_the_full_one():
    from seff_gym.engine.area_range import DEFAULT_N_DIRECTIONS, search_plan

    plan = search_plan(len(paper_cubesat().polygons))
    assert plan.lattice == DEFAULT_N_DIRECTIONS and plan.normals is None
    assert (plan.refined, plan.final_step, plan.threaded, plan.pattern) == (6, 1e-9, False, 8)


def test_a_large_plate_sets_search_is_inside_the_full_one_and_thread_independent(
    monkeypatch,
):
    """70 random plates: the planned search (512 directions, threads) finds a range inside
    the full search's (every found value is a real direction's S_eff) and close to it,
    and the same bits with one thread or two."""
    import seff_gym.engine.area_range as ar
    from seff_gym.bench.core import random_plates

    sat = Satellite.from_polygons(random_plates(70))
    assert ar.search_plan(70).threaded and ar.search_plan(70).lattice < 20_000
    monkeypatch.setattr(ar, "_threads", lambda: 2)
    lo, hi = ar.search_area_range(sat, 20_000)
    monkeypatch.setattr(ar, "_threads", lambda: 1)
    assert ar.search_area_range(sat, 20_000) == (lo, hi)
    monkeypatch.setattr(ar, "FULL_SEARCH_POLYGONS", 1000)
    full_lo, full_hi = ar.search_area_range(sat, 20_000)
    assert full_lo <= lo <= hi <= full_hi
    assert lo - full_lo < 1e-3 * full_hi and full_hi - hi < 1e-3 * full_hi
