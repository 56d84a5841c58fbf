"""The disturbance budget (smoke-sized): every torque measured, solar pressure present."""

from __future__ import annotations

import dataclasses

import numpy as np

from baselines.disturbance_budget import TORQUES, budget, config_with_solar_pressure, main


def test_budget_measures_every_torque_with_solar_pressure_on():
    config = dataclasses.replace(config_with_solar_pressure(), episode_seconds=1.0)
    assert config.flight.solar_pressure is not None
    out = budget(config, seeds=1)
    assert set(out) == set(TORQUES)
    for rms, peak in out.values():
        assert np.isfinite(rms) and 0.0 < rms <= peak
    # the paper's CubeSat at 400 km: the drag torque outweighs sunlight's
    assert out["srp_torque"][0] < out["aero_torque"][0]


def test_main_prints_a_table(capsys):
    assert main(["--seeds", "1", "--episode-seconds", "0.5"]) == 0
    text = capsys.readouterr().out
    assert "| solar radiation pressure (`srp_torque`) |" in text
