"""Tests for :mod:`seff_gym.envs.attitude.references` (docs/physics.md "The paper's cases")."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seff_gym.envs.attitude.references import (
    RandomSmoothReference,
    SinusoidReference,
    SmoothStepReference,
    eval_sinusoids,
    paper_reference,
)

S_MIN, S_MAX = 100e-4, 608.33e-4


def _references() -> list:
    rng = np.random.default_rng(123)
    return [
        paper_reference(1),
        paper_reference(2),
        SinusoidReference(mean=300e-4, amplitude=50e-4, period=7.0, phase=0.4),
        SmoothStepReference(levels=(150e-4, 500e-4, 300e-4), times=(5.0, 12.0), rise_time=4.0),
        RandomSmoothReference.sample(rng, S_MIN, S_MAX, n_components=5, max_frequency=0.2),
    ]


@pytest.mark.parametrize("ref", _references(), ids=lambda r: type(r).__name__)
def test_derivatives_match_finite_differences(ref) -> None:
    t = np.linspace(0.0, 40.0, 801)
    d = 1e-4
    s, ds, dds = ref.evaluate(t)
    sp, dsp, _ = ref.evaluate(t + d)
    sm, dsm, _ = ref.evaluate(t - d)
    scale = max(np.max(np.abs(ds)), 1e-12)
    np.testing.assert_allclose((sp - sm) / (2 * d), ds, atol=1e-6 * scale)
    scale2 = max(np.max(np.abs(dds)), 1e-12)
    # (smoothstep joins have a third-derivative jump: the FD error there is O(d))
    np.testing.assert_allclose((dsp - dsm) / (2 * d), dds, atol=2e-4 * scale2)


@pytest.mark.parametrize("ref", _references(), ids=lambda r: type(r).__name__)
def test_scalar_and_array_evaluation_agree(ref) -> None:
    t = np.array([0.0, 3.3, 5.0, 7.7, 13.1, 19.9, 33.0])
    arr = ref.evaluate(t)
    for i, ti in enumerate(t):
        sc = ref.evaluate(float(ti))
        assert all(isinstance(x, float) for x in sc)
        np.testing.assert_allclose(sc, [a[i] for a in arr], rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("ref", _references(), ids=lambda r: type(r).__name__)
def test_bounds_respected_on_dense_sampling(ref) -> None:
    s, _, _ = ref.evaluate(np.linspace(-10.0, 200.0, 200_001))
    lo, hi = ref.bounds()
    assert np.all(s >= lo - 1e-15) and np.all(s <= hi + 1e-15)
    ref.check_within(S_MIN, S_MAX)


def test_paper_references() -> None:
    r1, r2 = paper_reference(1), paper_reference(2)
    assert r1.bounds() == pytest.approx((100e-4, 600e-4))
    assert r2.bounds() == pytest.approx((200e-4, 600e-4))
    for r in (r1, r2):
        for t in (0.0, 20.0, 40.0):  # peaks at t = 0, 20, 40 s
            s, ds, dds = r.evaluate(t)
            assert s == pytest.approx(600e-4)
            assert ds == pytest.approx(0.0, abs=1e-15)
            assert dds < 0
        assert r.evaluate(10.0)[0] == pytest.approx(r.bounds()[0])
    s, ds, dds = r1.evaluate(5.0)
    w = 2 * math.pi / 20
    assert ds == pytest.approx(-250e-4 * w)
    assert dds == pytest.approx(0.0, abs=1e-15)
    with pytest.raises(ValueError, match="case"):
        paper_reference(3)


def test_single_sinusoid_bounds_are_exact_and_kernel_matches() -> None:
    ref = SinusoidReference(mean=300e-4, amplitude=50e-4, period=7.0, phase=0.4)
    s, _, _ = ref.evaluate(np.linspace(0, 7.0, 70001))
    assert s.min() == pytest.approx(250e-4, abs=1e-10)
    assert s.max() == pytest.approx(350e-4, abs=1e-10)
    off, a, om, ph = ref.coefficients()
    assert eval_sinusoids(1.234, off, a, om, ph) == ref.evaluate(1.234)


def test_smooth_step_levels_and_c2_joins() -> None:
    ref = SmoothStepReference(levels=(150e-4, 500e-4), times=(5.0,), rise_time=4.0)
    assert ref.evaluate(0.0) == (150e-4, 0.0, 0.0)
    s, ds, dds = ref.evaluate(9.0)
    assert s == pytest.approx(500e-4) and ds == 0.0 and dds == 0.0
    # midpoint: half the jump, peak rate 15/8 jump/rise, zero curvature
    s, ds, dds = ref.evaluate(7.0)
    assert s == pytest.approx(325e-4)
    assert ds == pytest.approx(15 / 8 * 350e-4 / 4.0)
    assert dds == pytest.approx(0.0, abs=1e-12)
    # C2: second derivative is continuous at the joins
    for tj in (5.0, 9.0):
        assert abs(ref.evaluate(tj - 1e-9)[2] - ref.evaluate(tj + 1e-9)[2]) < 1e-9


def test_random_reference_reproducible_and_seed_dependent() -> None:
    a = RandomSmoothReference.sample(np.random.default_rng(7), S_MIN, S_MAX, margin=20e-4)
    b = RandomSmoothReference.sample(np.random.default_rng(7), S_MIN, S_MAX, margin=20e-4)
    c = RandomSmoothReference.sample(np.random.default_rng(8), S_MIN, S_MAX, margin=20e-4)
    assert a == b
    assert a != c
    t = np.linspace(0, 60, 1001)
    np.testing.assert_array_equal(a.evaluate(t)[0], b.evaluate(t)[0])
    assert np.max(np.abs(a.evaluate(t)[0] - c.evaluate(t)[0])) > 1e-4


def test_random_reference_respects_band_over_many_seeds() -> None:
    margin = 30e-4
    t = np.linspace(0, 300, 30001)
    for seed in range(40):
        ref = RandomSmoothReference.sample(
            np.random.default_rng(seed),
            S_MIN,
            S_MAX,
            n_components=4,
            max_frequency=0.15,
            margin=margin,
        )
        lo, hi = ref.bounds()
        assert lo >= S_MIN + margin - 1e-15 and hi <= S_MAX - margin + 1e-15
        assert all(0.01 <= f <= 0.15 for f in ref.frequencies_hz)
        s = ref.evaluate(t)[0]
        assert s.min() >= lo - 1e-15 and s.max() <= hi + 1e-15
        d1, d2 = ref.rate_bounds()
        _, ds, dds = ref.evaluate(t)
        assert np.max(np.abs(ds)) <= d1 + 1e-15 and np.max(np.abs(dds)) <= d2 + 1e-15


def test_check_within_names_parameter() -> None:
    ref = SinusoidReference(mean=350e-4, amplitude=300e-4, period=20.0)
    with pytest.raises(ValueError, match="s_min.*amplitude"):
        ref.check_within(S_MIN, S_MAX)
    ref = SmoothStepReference(levels=(150e-4, 700e-4), times=(1.0,), rise_time=1.0)
    with pytest.raises(ValueError, match="s_max.*levels"):
        ref.check_within(S_MIN, S_MAX)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"mean": 0.03, "amplitude": 0.01, "period": 0.0}, "period"),
        ({"mean": 0.03, "amplitude": 0.01, "period": -2.0}, "period"),
        ({"mean": float("nan"), "amplitude": 0.01, "period": 2.0}, "mean"),
        ({"mean": 0.03, "amplitude": -0.01, "period": 2.0}, "amplitude"),
        ({"mean": 0.03, "amplitude": 0.01, "period": 2.0, "phase": float("inf")}, "phase"),
    ],
)
def test_sinusoid_validation(kwargs: dict, field: str) -> None:
    with pytest.raises(ValueError, match=field):
        SinusoidReference(**kwargs)


def test_other_validation() -> None:
    with pytest.raises(ValueError, match="rise_time"):
        SmoothStepReference(levels=(0.01, 0.02), times=(1.0,), rise_time=0.0)
    with pytest.raises(ValueError, match="levels"):
        SmoothStepReference(levels=(0.01, 0.02), times=(1.0, 5.0), rise_time=1.0)
    with pytest.raises(ValueError, match="times"):
        SmoothStepReference(levels=(0.01, 0.02, 0.03), times=(1.0, 1.5), rise_time=1.0)
    with pytest.raises(ValueError, match="levels"):
        SmoothStepReference(levels=(0.01, float("nan")), times=(1.0,), rise_time=1.0)
    with pytest.raises(ValueError, match="amplitudes"):
        RandomSmoothReference(0.03, (-0.01,), (0.1,), (0.0,))
    with pytest.raises(ValueError, match="equal length"):
        RandomSmoothReference(0.03, (0.01, 0.01), (0.1,), (0.0,))
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="margin"):
        RandomSmoothReference.sample(rng, S_MIN, S_MAX, margin=0.1)
    with pytest.raises(ValueError, match="max_frequency"):
        RandomSmoothReference.sample(rng, S_MIN, S_MAX, max_frequency=0.0)
    with pytest.raises(ValueError, match="n_components"):
        RandomSmoothReference.sample(rng, S_MIN, S_MAX, n_components=0)
