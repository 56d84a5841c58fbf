"""Mean-element drag phasing: the compiled RK4 against an independent adaptive integration,
the constant-density closed form, the phase double integrator (1) and its minimum time."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seff_gym.dynamics.atmosphere import exponential_density_array
from seff_gym.dynamics.earth import MU_EARTH, R_EARTH
from seff_gym.dynamics.mean_elements import (
    FLAT_PROFILE,
    DensityProfile,
    constant_density_solution,
    even_slots,
    min_time_double_integrator,
    min_time_double_integrator_array,
    phase_acceleration_bound,
    phase_gain,
    profile_factor,
    propagate_mean_elements,
    wrap_angle,
)

A0 = R_EARTH + 510e3
DAY = 86400.0


def _dopri(rates, y0, t_end, rtol=1e-12):
    """Dormand-Prince 5(4) with step control: an integrator of its own, in numpy."""
    c = [0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1, 1]
    a = [
        [],
        [1 / 5],
        [3 / 40, 9 / 40],
        [44 / 45, -56 / 15, 32 / 9],
        [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729],
        [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
        [35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84],
    ]
    b5 = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0])
    b4 = np.array([5179 / 57600, 0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40])
    t, y, h = 0.0, np.array(y0, float), 60.0
    while t < t_end:
        h = min(h, t_end - t)
        k = []
        for i in range(7):
            yi = y + h * sum(a[i][j] * k[j] for j in range(i)) if i else y
            k.append(np.asarray(rates(t + c[i] * h, yi)))
        y5 = y + h * sum(b5[i] * k[i] for i in range(7))
        y4 = y + h * sum(b4[i] * k[i] for i in range(7))
        err = np.max(np.abs(y5 - y4) / (rtol * np.maximum(np.abs(y5), 1.0)))
        if err <= 1.0:
            t, y = t + h, y5
        h *= min(5.0, max(0.2, 0.9 * err ** (-0.2))) if err > 0 else 5.0
    return y


def test_compiled_rk4_matches_an_independent_integration_over_30_days() -> None:
    b = 2.2 * 0.06 / 4.0  # a 3U at its largest area [m^2/kg]
    scale = 1.7

    def rates(t, y):
        rho = scale * float(exponential_density_array(y[0] - R_EARTH))
        return [-rho * b * math.sqrt(MU_EARTH * y[0]), math.sqrt(MU_EARTH / y[0] ** 3)]

    ref = _dopri(rates, [A0, 0.3], 30 * DAY)
    a, u = np.array([A0]), np.array([0.3])
    propagate_mean_elements(a, u, np.array([b]), np.array([scale]), 300.0, int(30 * DAY / 300.0))
    assert A0 - ref[0] > 1e3  # the orbit decays by kilometres: a real test of the drag term
    assert abs(a[0] - ref[0]) < 1e-6 * (A0 - ref[0])
    assert abs(u[0] - ref[1]) < 1e-9 * ref[1]


def test_constant_density_closed_form_against_the_integration() -> None:
    rho, b = 3e-12, 0.02
    ref = _dopri(
        lambda t, y: [-rho * b * math.sqrt(MU_EARTH * y[0]), math.sqrt(MU_EARTH / y[0] ** 3)],
        [A0, 0.0],
        20 * DAY,
    )
    a, u = constant_density_solution(A0, 0.0, b, rho, 20 * DAY)
    assert float(a) == pytest.approx(ref[0], rel=1e-13)
    assert float(u) == pytest.approx(ref[1], rel=1e-11)
    a0, u0 = constant_density_solution(A0, 0.5, b, 0.0, DAY)  # no drag: Kepler
    assert float(a0) == A0 and float(u0) == pytest.approx(0.5 + math.sqrt(MU_EARTH / A0**3) * DAY)


def test_relative_phase_is_the_double_integrator_of_eq_1() -> None:
    """Two satellites released together at the extremes of a 3U's area: their phase
    difference grows as k (B_hi - B_lo) t^2 / 2 while the orbits barely change."""
    b = np.array([2.2 * 0.01 / 4.0, 2.2 * 0.06 / 4.0])
    a, u = np.full(2, A0), np.zeros(2)
    t = 2 * DAY
    propagate_mean_elements(a, u, b, np.ones(2), 60.0, int(t / 60.0))
    rho = float(exponential_density_array(A0 - R_EARTH))
    alpha = phase_acceleration_bound(A0, rho, b[0], b[1])
    assert alpha == pytest.approx(phase_gain(A0, rho) * (b[1] - b[0]))
    assert u[1] - u[0] == pytest.approx(0.5 * alpha * t * t, rel=2e-3)


@pytest.mark.parametrize("seed", range(20))
def test_the_bang_bang_reaches_rest_at_the_minimum_time(seed: int) -> None:
    """One switch at t1 = (T + s v / alpha) / 2 brings (x, v) to rest at the origin at T."""
    rng = np.random.default_rng(seed)
    x, v, alpha = rng.normal(), rng.normal(), rng.uniform(0.1, 3.0)
    time = min_time_double_integrator(x, v, alpha)
    s = math.copysign(1.0, x + v * abs(v) / (2.0 * alpha))
    t1 = 0.5 * (time + s * v / alpha)
    t2 = time - t1
    assert t1 >= -1e-12 and t2 >= -1e-12
    x1 = x + v * t1 - 0.5 * s * alpha * t1 * t1
    v1 = v - s * alpha * t1
    assert v1 + s * alpha * t2 == pytest.approx(0.0, abs=1e-12)
    assert x1 + v1 * t2 + 0.5 * s * alpha * t2 * t2 == pytest.approx(0.0, abs=1e-10)


def test_minimum_time_closed_forms() -> None:
    assert min_time_double_integrator(4.0, 0.0, 1.0) == pytest.approx(4.0)  # 2 sqrt(x/a)
    assert min_time_double_integrator(-9.0, 0.0, 4.0) == pytest.approx(3.0)
    assert min_time_double_integrator(-0.5, 1.0, 1.0) == pytest.approx(1.0)  # on the curve
    assert min_time_double_integrator(0.0, 0.0, 1.0) == 0.0
    with pytest.raises(ValueError, match="alpha"):
        min_time_double_integrator(1.0, 0.0, 0.0)


def test_slots_and_wrapping() -> None:
    np.testing.assert_allclose(even_slots(4), [0, math.pi / 2, math.pi, 3 * math.pi / 2])
    np.testing.assert_allclose(
        wrap_angle([math.pi, -math.pi, 3 * math.pi, 0.1]), [-math.pi, -math.pi, -math.pi, 0.1]
    )


def test_a_density_profile_is_log_linear_between_its_nodes_and_held_beyond() -> None:
    h0, dh = 400e3, 50e3
    log_ratio = np.array([[0.0, 0.4, 1.2, 1.5], [-0.7, -0.5, -0.5, 0.1]])
    profile = DensityProfile(h0, dh, log_ratio)
    h = np.array([300e3, 400e3, 437.5e3, 450e3, 512.3e3, 550e3, 700e3])
    for d in (0, 1):
        want = np.exp(np.interp(h, h0 + dh * np.arange(4), log_ratio[d]))
        np.testing.assert_allclose(profile_factor(profile, d, h), want, rtol=1e-14)
    both = profile_factor(profile, np.array([0, 1]), 437.5e3)  # arrays broadcast
    assert both[0] == pytest.approx(math.exp(0.3)) and both[1] == pytest.approx(math.exp(-0.55))
    assert np.all(profile_factor(FLAT_PROFILE, 0, h) == 1.0)  # the exponential model itself
    assert profile_factor(DensityProfile(0.0, 1.0, np.array([[0.3]])), 0, h) == pytest.approx(
        np.full(h.shape, math.exp(0.3)), rel=1e-15
    )


def test_min_time_array_is_the_scalar_element_by_element() -> None:
    rng = np.random.default_rng(3)
    x, v = rng.normal(0, 1, 200), rng.normal(0, 0.5, 200)
    alpha = rng.uniform(0.1, 2.0, 200)
    got = min_time_double_integrator_array(x, v, alpha)
    want = [min_time_double_integrator(*args) for args in zip(x, v, alpha, strict=True)]
    np.testing.assert_array_equal(got, want)
    with pytest.raises(ValueError, match="alpha"):
        min_time_double_integrator_array(x, v, 0.0)
