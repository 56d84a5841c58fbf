"""Tests of seff_gym.envs.formation.metrics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seff_gym.envs.formation.metrics import (
    FORMATION_METRIC_KEYS,
    formation_metrics,
    time_to_converge,
)


def test_time_to_converge():
    t = np.arange(10.0) * 60.0
    pos = np.array([900, 400, 40, 30, 60, 20, 10, 5, 4, 3.0])
    drift = np.zeros(10)
    assert time_to_converge(t, pos, drift, 50.0, 1e-3) == 300.0  # after the 60 m excursion
    drift[8] = 2e-3
    assert time_to_converge(t, pos, drift, 50.0, 1e-3) == 540.0
    assert math.isnan(time_to_converge(t, pos + 100, drift, 50.0, 1e-3))
    assert time_to_converge(t, pos * 0, drift * 0, 50.0, 1e-3) == 0.0


def test_formation_metrics_values():
    t = np.arange(4.0) * 3600.0
    m = formation_metrics(
        t, [100.0, 30, 20, 10], [0.0, -2e-4, 1e-4, -5e-5], [0.01, 0.03, 0.03, 0.02], 12.0, 13.5
    )
    assert tuple(m) == FORMATION_METRIC_KEYS
    assert m["final_position_error_m"] == 10.0
    assert m["final_drift_rate_m_s"] == 5e-5
    assert m["time_to_converge_h"] == 1.0
    assert m["command_tv_cm2"] == pytest.approx(300.0)
    assert (m["altitude_loss_leader_m"], m["altitude_loss_follower_m"]) == (12.0, 13.5)
    with pytest.raises(ValueError, match="equal-length"):
        formation_metrics(t, [1.0], [0.0], [0.0], 0.0, 0.0)
