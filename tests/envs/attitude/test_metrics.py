"""Tests for :mod:`seff_gym.envs.attitude.metrics` on synthetic signals with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seff_gym.envs.attitude.metrics import (
    METRIC_KEYS,
    control_effort,
    max_abs,
    mode_switches_per_s,
    rms,
    saturation_fraction,
    torque_hf_ratio,
    torque_total_variation_rate,
    trajectory_metrics,
)

DT = 0.01
T = np.arange(4001) * DT  # 40 s at h = 0.01 s, as in the paper


def test_square_wave_total_variation() -> None:
    amp, half_period_steps = 3e-3, 50  # switches every 0.5 s -> 2 switches per second
    k = np.arange(T.size)
    sq = amp * np.where((k // half_period_steps) % 2 == 0, 1.0, -1.0)
    n_switches = np.count_nonzero(np.diff(sq))
    assert n_switches == 80
    expected = n_switches * 2 * amp / 40.0
    assert torque_total_variation_rate(T, sq) == pytest.approx(expected)
    assert expected == pytest.approx(2 * amp * 2.0)  # 2 A f
    # three axes: l1 norm adds the axes
    tau = np.stack([sq, -sq, np.zeros_like(sq)], axis=1)
    assert torque_total_variation_rate(T, tau) == pytest.approx(2 * expected)
    assert torque_total_variation_rate(T, np.full((T.size, 3), 0.2)) == 0.0


def test_smooth_sinusoid_total_variation() -> None:
    # TV of A sin(2 pi f t) over whole periods is 4 A per period
    a, f = 1e-3, 0.25
    tau = a * np.sin(2 * np.pi * f * T)
    assert torque_total_variation_rate(T, tau) == pytest.approx(4 * a * f, rel=1e-4)


@pytest.mark.parametrize(("freq", "expected"), [(5.0, 1.0), (0.5, 0.0), (10.0, 1.0)])
def test_hf_ratio_of_pure_sinusoids(freq: float, expected: float) -> None:
    t = np.arange(4000) * DT  # 40 s: bins every 0.025 Hz, the test tones fall on bins
    tau = np.stack([2e-3 * np.sin(2 * np.pi * freq * t + 0.3), np.full(t.size, 5e-3)], axis=1)
    assert torque_hf_ratio(t, tau, cutoff_hz=2.0) == pytest.approx(expected, abs=1e-10)


def test_hf_ratio_of_mixture_and_constant() -> None:
    t = np.arange(4000) * DT
    lo = 3.0 * np.sin(2 * np.pi * 0.5 * t)
    hi = 1.0 * np.sin(2 * np.pi * 7.0 * t)
    # energy ratio 1^2 / (3^2 + 1^2)
    assert torque_hf_ratio(t, lo + hi) == pytest.approx(0.1, abs=1e-10)
    assert torque_hf_ratio(t, np.full(t.size, 0.3)) == 0.0
    # Nyquist-frequency alternation (odd/even length) is all high frequency
    alt = np.where(np.arange(4000) % 2 == 0, 1.0, -1.0)
    assert torque_hf_ratio(t, alt) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="uniformly"):
        torque_hf_ratio(np.r_[t[:-1], t[-1] + 0.5], lo)


def test_rms_max_and_effort_known_values() -> None:
    x = 2.0 * np.sin(2 * np.pi * 0.5 * T[:-1])
    assert rms(x) == pytest.approx(2.0 / math.sqrt(2), rel=1e-12)
    assert max_abs([-3.0, 1.0, 2.5]) == 3.0
    tau = np.tile([3e-3, -4e-3, 0.0], (T.size, 1))  # |tau| = 5e-3
    assert control_effort(T, tau) == pytest.approx(25e-6 * 40.0)


def test_mode_switch_count() -> None:
    t = np.arange(11) * 0.5  # T = 5 s
    mode = np.array([3, 3, 1, 1, 1, 3, 7, 7, 7, 7, 3])
    assert mode_switches_per_s(t, mode) == pytest.approx(4 / 5.0)
    assert mode_switches_per_s(t, np.zeros(11, dtype=int)) == 0.0


def test_saturation_fraction_of_clipped_signal() -> None:
    t = np.arange(1000) * 1e-3
    raw = np.sin(2 * np.pi * t)  # one period
    lim = 0.5
    clipped = np.clip(raw, -lim, lim)
    # |sin| >= 1/2 for two thirds of a period
    frac = saturation_fraction(clipped, lim)
    assert frac == pytest.approx(2 / 3, abs=2e-3)
    tau = np.stack([clipped, np.zeros_like(clipped), np.zeros_like(clipped)], axis=1)
    assert saturation_fraction(tau, [lim, 1.0, 1.0]) == frac
    assert saturation_fraction(tau, 2.0) == 0.0
    with pytest.raises(ValueError, match="torque_limit"):
        saturation_fraction(tau, 0.0)


def test_trajectory_metrics_keys_and_values() -> None:
    rng = np.random.default_rng(0)
    e_e = 10e-4 * np.cos(2 * np.pi * T / 20.0)  # 10 cm^2 amplitude
    tau = 1e-3 * rng.standard_normal((T.size, 3))
    m = trajectory_metrics(T, e_e, tau)
    assert tuple(m) == METRIC_KEYS
    assert m["rms_e_e_cm2"] == pytest.approx(10 / math.sqrt(2), rel=1e-3)
    assert m["max_abs_e_e_cm2"] == pytest.approx(10.0)
    assert m["max_abs_torque_Nm"] == pytest.approx(np.abs(tau).max())
    assert 0.9 < m["torque_hf_ratio"] <= 1.0  # white noise: 96% of the band is above 2 Hz
    for key in ("rms_e_s", "mean_sun_projection", "mode_switches_per_s", "saturation_fraction"):
        assert math.isnan(m[key])
    m = trajectory_metrics(
        T,
        e_e,
        tau,
        e_s=np.full(T.size, 0.5),
        sun_projection=np.full(T.size, 0.8),
        mode=(T > 20).astype(int),
        torque_limit=10.0,
    )
    assert m["rms_e_s"] == pytest.approx(0.5)
    assert m["mean_sun_projection"] == pytest.approx(0.8)
    assert m["mode_switches_per_s"] == pytest.approx(1 / 40.0)
    assert m["saturation_fraction"] == 0.0
    assert all(isinstance(v, float) for v in m.values())


def test_validation_errors() -> None:
    e_e = np.zeros(T.size)
    tau = np.zeros((T.size, 3))
    with pytest.raises(ValueError, match="e_e"):
        trajectory_metrics(T, e_e[:-1], tau)
    with pytest.raises(ValueError, match="tau"):
        trajectory_metrics(T, e_e, tau[:-1])
    with pytest.raises(ValueError, match="at least 2"):
        trajectory_metrics(T[:1], e_e[:1], tau[:1])
    bad = e_e.copy()
    bad[5] = np.nan
    with pytest.raises(ValueError, match="e_e"):
        trajectory_metrics(T, bad, tau)
    with pytest.raises(ValueError, match="e_s"):
        trajectory_metrics(T, e_e, tau, e_s=bad)
    with pytest.raises(ValueError, match="increasing"):
        trajectory_metrics(T[::-1], e_e, tau)
    with pytest.raises(ValueError, match="mode"):
        trajectory_metrics(T, e_e, tau, mode=np.zeros(3, dtype=int))
