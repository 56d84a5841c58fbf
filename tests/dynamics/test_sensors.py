"""Sensor noise statistics against the models' closed-form moments."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seff_gym.dynamics.attitude import quat_conjugate, quat_multiply
from seff_gym.dynamics.sensors import (
    ARCSEC,
    DEFAULT_GYRO_ARW,
    DEFAULT_GYRO_RRW,
    NOISE_LAYOUT,
    NOISE_SIZE,
    SensorConfig,
    measure_sequence,
)

Q = np.array([0.7, 0.1, -0.5, 0.5]) / np.linalg.norm([0.7, 0.1, -0.5, 0.5])


def _rel_tol(n, k=4.0):
    """k standard errors of a sample standard deviation from n draws."""
    return k / math.sqrt(2 * n)


def test_star_tracker_error_is_white_with_the_set_sigmas():
    sig = np.array([10.0, 20.0, 50.0]) * ARCSEC
    cfg = SensorConfig(star_tracker_sigma=sig, gyro_arw=0, gyro_rrw=0, gyro_initial_bias=0)
    n = 20_000
    q = np.broadcast_to(Q, (n, 1, 4))
    q_m, _, _ = measure_sequence(cfg, q, np.zeros((n, 1, 3)), 0.1, np.random.default_rng(1))
    q_m = q_m[:, 0]
    np.testing.assert_allclose(np.linalg.norm(q_m, axis=1), 1.0, rtol=1e-15)
    # error rotation in body axes: dq = q^-1 (x) q_m, angle vector ~ 2 vec(dq) / eta
    dq = np.array([quat_multiply(quat_conjugate(Q), qm) for qm in q_m])
    d = 2.0 * dq[:, 1:] / dq[:, :1]
    assert np.all(np.abs(d.mean(axis=0)) < 4.0 * sig / math.sqrt(n))
    np.testing.assert_allclose(d.std(axis=0), sig, rtol=_rel_tol(n))
    assert abs(np.corrcoef(d[:, 0], d[:, 2])[0, 1]) < 4.0 / math.sqrt(n)


def test_gyro_angle_random_walk_grows_like_sqrt_t():
    cfg = SensorConfig(star_tracker_sigma=0.0, gyro_rrw=0.0, gyro_initial_bias=0.0)
    n, k, dt = 4000, 400, 0.1
    w = np.zeros((n, k, 3))
    w[..., 1] = 0.3  # a constant true rate, removed below
    q = np.broadcast_to(Q, (n, k, 4))
    _, w_m, beta = measure_sequence(cfg, q, w, dt, np.random.default_rng(2))
    assert np.all(beta == 0.0)
    angle = np.cumsum(w_m - w, axis=1) * dt  # integrated rate error [rad]
    for steps in (100, 400):
        t = steps * dt
        s = angle[:, steps - 1].std(axis=0)
        np.testing.assert_allclose(s, DEFAULT_GYRO_ARW * math.sqrt(t), rtol=_rel_tol(n))
        assert np.all(np.abs(angle[:, steps - 1].mean(axis=0)) < 4 * s / math.sqrt(n))
    # per sample: white noise of std sigma_v / sqrt(dt), uncorrelated in time
    e = (w_m - w)[:, :, 0]
    np.testing.assert_allclose(e.std(), DEFAULT_GYRO_ARW / math.sqrt(dt), rtol=_rel_tol(n * k))
    assert abs(np.mean(e[:, 1:] * e[:, :-1]) / e.var()) < 4.0 / math.sqrt(n * k)


def test_gyro_bias_random_walk_grows_like_sqrt_t():
    cfg = SensorConfig(star_tracker_sigma=0.0, gyro_arw=0.0, gyro_initial_bias=0.0)
    n, k, dt = 4000, 401, 1.0
    _, w_m, beta = measure_sequence(
        cfg, np.broadcast_to(Q, (n, k, 4)), np.zeros((n, k, 3)), dt, np.random.default_rng(3)
    )
    for steps in (100, 400):
        np.testing.assert_allclose(
            beta[:, steps].std(axis=0),
            DEFAULT_GYRO_RRW * math.sqrt(steps * dt),
            rtol=_rel_tol(n),
        )
    # the rate error is the bias averaged over the sample plus white sigma_u sqrt(dt/12) noise
    white = w_m[:, :-1] - 0.5 * (beta[:, :-1] + beta[:, 1:])
    np.testing.assert_allclose(
        white.std(axis=(0, 1)), DEFAULT_GYRO_RRW * math.sqrt(dt / 12), rtol=_rel_tol(n * k)
    )


def test_initial_bias_is_drawn_per_run():
    cfg = SensorConfig(star_tracker_sigma=0.0, gyro_arw=0.0, gyro_rrw=0.0)
    n = 20_000
    _, w_m, beta = measure_sequence(
        cfg, np.broadcast_to(Q, (n, 2, 4)), np.zeros((n, 2, 3)), 0.1, np.random.default_rng(4)
    )
    np.testing.assert_allclose(w_m[:, 0], beta[:, 0], rtol=0, atol=0)
    np.testing.assert_allclose(w_m[:, 1], w_m[:, 0])  # constant without a walk
    np.testing.assert_allclose(beta[:, 0].std(axis=0), cfg.gyro_initial_bias, rtol=_rel_tol(n))


def test_seeded_reproducibility_and_zero_noise():
    cfg = SensorConfig(star_tracker_sigma=(5 * ARCSEC, 5 * ARCSEC, 40 * ARCSEC))
    q = np.broadcast_to(Q, (50, 4))
    w = np.tile([0.1, -0.2, 0.05], (50, 1))
    a = measure_sequence(cfg, q, w, 0.1, np.random.default_rng(7))
    b = measure_sequence(cfg, q, w, 0.1, np.random.default_rng(7))
    c = measure_sequence(cfg, q, w, 0.1, np.random.default_rng(8))
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    assert not np.allclose(a[1], c[1], rtol=0, atol=1e-12)
    off = cfg.scaled(0.0)
    q_m, w_m, _ = measure_sequence(off, q, w, 0.1, np.random.default_rng(7))
    np.testing.assert_allclose(q_m, q, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(w_m, w)
    assert NOISE_SIZE == max(s.stop for s in NOISE_LAYOUT.values())


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"star_tracker_sigma": float("nan")}, "star_tracker_sigma"),
        ({"star_tracker_sigma": (1e-5, -1e-5, 0.0)}, "star_tracker_sigma"),
        ({"star_tracker_sigma": (1e-5, 1e-5)}, "star_tracker_sigma"),
        ({"gyro_arw": float("nan")}, "gyro_arw"),
        ({"gyro_rrw": -1.0}, "gyro_rrw"),
        ({"gyro_initial_bias": float("inf")}, "gyro_initial_bias"),
        ({"actuation_delay": 1}, "actuation_delay"),
    ],
)
def test_bad_input_names_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        SensorConfig(**kwargs)


def test_counter_normals_are_standard_and_reproducible():
    from seff_gym.dynamics.sensors import counter_normals

    n_seeds, n_steps = 200, 100
    x = np.zeros((n_seeds, n_steps, NOISE_SIZE))
    for s in range(n_seeds):
        for k in range(n_steps):
            counter_normals(float(12345 + 7919 * s), k, x[s, k])
    flat = x.reshape(-1)
    n = flat.size
    assert abs(flat.mean()) < 4 / math.sqrt(n)
    assert abs(flat.std() - 1.0) < _rel_tol(n)
    assert abs(np.mean(flat**4) - 3.0) < 0.1  # Gaussian kurtosis
    # no correlation across components, steps or neighbouring seeds
    for a, b in [(x[..., 0], x[..., 1]), (x[:, 1:, 2], x[:, :-1, 2]), (x[1:, :, 5], x[:-1, :, 5])]:
        assert abs(np.corrcoef(a.ravel(), b.ravel())[0, 1]) < 4 / math.sqrt(a.size)
    y = np.zeros(NOISE_SIZE)
    counter_normals(float(12345), 3, y)
    np.testing.assert_array_equal(y, x[0, 3])
