"""A short run of the paper's Section-5 reproduction (baselines.reproduce)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from baselines.reproduce import main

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
    assert main(argv) == 0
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
