"""A short run of the paper's Section-5 reproduction (baselines.reproduce)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from baselines.reproduce import main

REQUIRED = ("rms_e_e_cm2", "max_abs_e_e_cm2", "max_abs_torque_Nm", "torque_tv_per_s",
            "torque_hf_ratio", "mode_switches_per_s")  # fmt: skip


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
            "exact-unlimited", "exact-limited", "finite_difference-unlimited",
            "finite_difference-limited",
        }  # fmt: skip
        assert m[case]["variants"]["exact-limited"]["max_abs_torque_Nm"] <= 5e-3 * (1 + 1e-12)
    assert 0 <= m["case2"]["rms_e_s"] <= 2
    assert -1 <= m["case2"]["mean_sun_projection"] <= 1
    # first 2 s: the initial 24 cm^2 offset plus the transient, no divergence
    assert m["case2"]["rms_e_e_cm2"] < 50
    assert m["case1"]["rms_e_e_cm2"] < 50
