"""The paper's Section-5 reproduction (baselines.reproduce): a short run, the committed
metrics against a re-run (within what another CPU's rounding explains), bit-identity on
one machine, and the sensitivity that marks chaotic runs."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from baselines.reproduce import (
    CHAOTIC_REL,
    REL_FLOOR,
    compare_metrics,
    main,
    perturbed_starts,
    sensitivity,
    tolerance,
)

COMMITTED = Path(__file__).resolve().parents[2] / "results" / "reproduce" / "metrics.json"

REQUIRED = (
    "rms_e_e_cm2",
    "max_abs_e_e_cm2",
    "max_abs_torque_Nm",
    "torque_tv_per_s",
    "torque_hf_ratio",
    "mode_switches_per_s",
)


def test_short_reproduce_writes_metrics_and_figures(tmp_path: Path) -> None:
    out = tmp_path / "repro"
    argv = ["--out", str(out), "--t-final", "2", "--fig2-resolution", "41", "--quiet"]
    assert main([*argv, "--members", "1"]) == 0
    for name in ("fig2.png", "fig3.png", "fig4.png", "metrics.json"):
        assert (out / name).stat().st_size > 0
    assert not list(out.glob(".*tmp"))  # atomic writes leave no temporaries
    m = json.loads((out / "metrics.json").read_text())
    for case in ("case1", "case2"):
        for key in REQUIRED:
            assert np.isfinite(m[case][key]), (case, key)
        assert set(m[case]["variants"]) >= {
            "exact-unlimited",
            "exact-limited",
            "finite_difference-unlimited",
            "finite_difference-limited",
        }
        assert m[case]["variants"]["exact-limited"]["max_abs_torque_Nm"] <= 5e-3 * (1 + 1e-12)
    assert 0 <= m["case2"]["rms_e_s"] <= 2
    assert -1 <= m["case2"]["mean_sun_projection"] <= 1
    # first 2 s: the initial 24 cm^2 offset plus the transient, no divergence
    assert m["case2"]["rms_e_e_cm2"] < 50
    assert m["case1"]["rms_e_e_cm2"] < 50
    # no timing in the file (it would change on every run); every run's sensitivity
    assert "wall_s" not in (out / "metrics.json").read_text()
    for case in ("case1", "case2"):
        for name, entry in m[case]["variants"].items():
            sens = entry["sensitivity"]
            assert sens["members"] == 1 and sens["perturbation"] == 1e-12, name
            assert sens["chaotic"] is False and sens["max_rel_change"] < 1e-6, name  # 2 s: calm
    # same machine, same command: the same bytes, figures included
    again = tmp_path / "again"
    assert main([*argv[:1], str(again), *argv[2:], "--members", "1"]) == 0
    for name in ("fig2.png", "fig3.png", "fig4.png", "metrics.json"):
        assert (again / name).read_bytes() == (out / name).read_bytes(), name


def _rms_per_10_s(tr):
    ee = tr.e_e * 1e4
    n = int(round(10.0 / (tr.t[1] - tr.t[0])))
    return [float(np.sqrt(np.mean(ee[k * n : (k + 1) * n] ** 2))) for k in range(4)]


def test_case2_headline_normal_converges_and_the_other_settles() -> None:
    """Case 2 with the headline panel normal (-x_b): the area error decays over the run
    (measured 23.4, 14.1, 12.1, 9.9 cm^2 RMS per 10 s, final 9.0 cm^2); with +x_b it
    settles at 39 cm^2. Pinned so that a later change cannot silently lose it."""
    from baselines.reproduce import CASE2_PANEL_NORMAL, simulate_variant, variants

    runs = {v.name: v for v in variants(2, ("exact",))}
    head = runs["exact-unlimited"]
    assert head.panel_normal == CASE2_PANEL_NORMAL == (-1.0, 0.0, 0.0)
    tr = simulate_variant(2, head)
    rms = _rms_per_10_s(tr)
    assert all(b < a for a, b in zip(rms, rms[1:], strict=False)), rms
    assert rms[-1] < 11.0 and abs(tr.e_e[-1]) * 1e4 < 10.0
    other = simulate_variant(2, runs["exact-unlimited-n+x"])
    rms_other = _rms_per_10_s(other)
    assert min(rms_other[1:]) > 35.0 and abs(other.e_e[-1]) * 1e4 > 35.0


def _committed() -> dict[str, Any]:
    if not COMMITTED.is_file():
        pytest.skip("no committed results/reproduce/metrics.json")
    return json.loads(COMMITTED.read_text())


def test_committed_metrics_reproduce(tmp_path: Path) -> None:
    """The README's command, re-run (nominal starts, every run): each non-chaotic run's
    figures within its tolerance of the committed file (baselines.reproduce.tolerance:
    1e-9, or 10 x its change under the 1e-12 perturbations), on any CPU. Chaotic runs'
    nominal figures are one draw and are compared as ensembles below."""
    committed = _committed()
    assert main(["--out", str(tmp_path), "--members", "0", "--no-figures", "--quiet"]) == 0
    fresh = json.loads((tmp_path / "metrics.json").read_text())
    assert compare_metrics(committed, fresh) == []
    runs = [e for c in ("case1", "case2") for e in committed[c]["variants"].values()]
    compared = [e for e in runs if tolerance(e) is not None]
    assert len(runs) == 16 and len(compared) >= 12  # most runs are compared figure by figure


def test_chaotic_runs_reproduce_as_ensembles(tmp_path: Path) -> None:
    """Case 1's finite-difference runs are chaotic: re-run from the first 4 of the committed
    perturbed starts, they are flagged chaotic again and their ensemble means agree with the
    committed ones within ENSEMBLE_SIGMAS standard errors (on this machine: exactly the
    committed members)."""
    committed = _committed()
    argv = ["--out", str(tmp_path), "--case", "1", "--routes", "finite_difference"]
    assert main([*argv, "--no-policies", "--no-figures", "--members", "4", "--quiet"]) == 0
    fresh = json.loads((tmp_path / "metrics.json").read_text())
    for name in ("finite_difference-unlimited", "finite_difference-limited"):
        sens = fresh["case1"]["variants"][name]["sensitivity"]
        assert sens["chaotic"] and sens["max_rel_change"] > CHAOTIC_REL, name
        assert committed["case1"]["variants"][name]["sensitivity"]["chaotic"], name
    assert compare_metrics(committed, fresh) == []


def test_compare_metrics_catches_what_rounding_cannot_explain() -> None:
    """The comparison can fail: a figure of a smooth run moved by 1e-6, a chaotic run's
    ensemble mean moved by far more than its spread, a run that turns chaotic."""
    committed = _committed()
    runs = committed["case1"]["variants"]
    calm = "exact-limited"
    chaotic = "finite_difference-unlimited"
    assert tolerance(runs[calm]) is not None and tolerance(runs[chaotic]) is None
    assert compare_metrics(committed, committed) == []
    moved = copy.deepcopy(committed)
    moved["case1"]["variants"][calm]["rms_e_e_cm2"] *= 1 + 1e-6
    assert [line.split(":")[0] for line in compare_metrics(committed, moved)] == [f"case1 {calm}"]
    drawn = copy.deepcopy(committed)
    drawn["case1"]["variants"][chaotic]["rms_e_e_cm2"] *= 1.2  # another draw: not compared
    assert compare_metrics(committed, drawn) == []
    ens = drawn["case1"]["variants"][chaotic]["sensitivity"]["ensemble"]["rms_e_e_cm2"]
    ens["mean"] += 10 * ens["sd"] + 1.0
    assert any("ensemble mean rms_e_e_cm2" in line for line in compare_metrics(committed, drawn))
    flipped = copy.deepcopy(committed)
    flipped["case1"]["variants"][calm]["sensitivity"]["chaotic"] = True
    assert any("chaotic True" in line for line in compare_metrics(committed, flipped))
    shorter = copy.deepcopy(committed)
    shorter["setup"]["t_final_s"] = 2.0
    assert compare_metrics(committed, shorter)[0] == "setup differs in ['t_final_s']"


def test_sensitivity_and_starts() -> None:
    starts = perturbed_starts(3, 1e-12, seed=0)
    np.testing.assert_allclose(np.linalg.norm(starts, axis=1), 1.0, rtol=0, atol=1e-15)
    from baselines.reproduce import PAPER_Q0

    assert 0 < np.max(np.abs(starts - PAPER_Q0)) < 1e-11
    np.testing.assert_array_equal(perturbed_starts(2, 1e-12, seed=0), starts[:2])  # prefixes
    nominal = {"rms_e_e_cm2": 100.0, "tumbles": False, "law": "x", "missing": None}
    calm = sensitivity(nominal, [{**nominal, "rms_e_e_cm2": 100.0 + 1e-8}], 1e-12, 0)
    assert calm["chaotic"] is False and calm["max_rel_change"] == pytest.approx(1e-10)
    assert tolerance({"sensitivity": calm}) == REL_FLOOR
    wild = [{**nominal, "rms_e_e_cm2": v, "tumbles": t} for v, t in ((80.0, True), (120.0, False))]
    out = sensitivity(nominal, wild, 1e-12, 0)
    assert out["chaotic"] is True and out["max_rel_change"] == 1.0  # a tumble appears
    assert out["ensemble"]["rms_e_e_cm2"] == {
        "n": 2,
        "mean": 100.0,
        "sd": pytest.approx(np.std([80.0, 120.0], ddof=1)),
        "min": 80.0,
        "median": 100.0,
        "max": 120.0,
    }
    assert out["ensemble"]["tumble_fraction"]["mean"] == 0.5
    diverged = [{**nominal, "rms_e_e_cm2": v} for v in (80.0, float("inf"))]
    out = sensitivity(nominal, diverged, 1e-12, 0)
    assert out["max_rel_change"] == 2.0 and out["ensemble"]["rms_e_e_cm2"]["n"] == 1
