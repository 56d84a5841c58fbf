"""Tests of seff_gym.dynamics.atmosphere: Vallado's exponential table and NRLMSIS via pymsis."""

from __future__ import annotations

import numba as nb
import numpy as np
import pytest

from seff_gym.dynamics.atmosphere import (
    EXPONENTIAL_TABLE,
    AtmosphereConfig,
    exponential_density,
    exponential_density_array,
    msis_density,
)


@nb.njit
def _density_in_kernel(h):
    return exponential_density(h)


def test_density_equals_the_table_at_its_nodes():
    h0, rho0 = EXPONENTIAL_TABLE[:, 0], EXPONENTIAL_TABLE[:, 1]
    np.testing.assert_allclose(exponential_density_array(h0), rho0, rtol=1e-14)
    for h, rho in zip(h0, rho0, strict=True):
        assert _density_in_kernel(float(h)) == pytest.approx(rho, rel=1e-14)
    # independent spot values of Vallado's Table 8-4 (400 km, 1000 km)
    assert exponential_density_array(400e3) == pytest.approx(3.725e-12, rel=1e-12)
    assert exponential_density_array(1000e3) == pytest.approx(3.019e-15, rel=1e-12)


def test_scale_height_within_a_band():
    # 400 -> 450 km follows rho0 exp(-dh / H) with H = 58.515 km
    assert exponential_density_array(425e3) == pytest.approx(
        3.725e-12 * np.exp(-25.0 / 58.515), rel=1e-12
    )


def test_nearly_continuous_and_decreasing_above_100_km():
    h0 = EXPONENTIAL_TABLE[9:, 0]  # nodes from 100 km
    below = np.array([_density_in_kernel(float(h) - 1e-6) for h in h0[1:]])
    at = exponential_density_array(h0[1:])
    assert np.max(np.abs(below / at - 1.0)) < 0.06  # bands fitted separately: small jumps
    h = np.linspace(100e3, 1000e3, 9001)
    rho = exponential_density_array(h)
    assert np.all(np.diff(rho) < 0)  # strictly decreasing on a 100 m grid
    scalar = np.array([_density_in_kernel(x) for x in h[::97]])
    np.testing.assert_allclose(scalar, rho[::97], rtol=1e-13)


def test_config_validation():
    with pytest.raises(ValueError, match="model"):
        AtmosphereConfig(model="jacchia")
    with pytest.raises(ValueError, match="altitude"):
        AtmosphereConfig().density(90e3)
    with pytest.raises(ValueError, match="density_scale"):
        AtmosphereConfig(density_scale=0.0)
    with pytest.raises(ValueError, match="f107"):
        AtmosphereConfig(f107=float("nan"))
    with pytest.raises(ValueError, match="ap"):
        AtmosphereConfig(ap=-1)
    with pytest.raises(TypeError):
        AtmosphereConfig(foo=1)  # type: ignore[call-arg]
    cfg = AtmosphereConfig(density_scale=2.0)
    assert cfg.density(400e3) == pytest.approx(2 * 3.725e-12)


def test_msis_pinned_values():
    pytest.importorskip("pymsis")
    # NRLMSIS 2.1 (pymsis 0.13), 2020-03-20 12:00 UTC, 0 N 0 E, F10.7 = F10.7a = 150, Ap = 4
    rho = msis_density(np.array([200e3, 400e3, 600e3]), 150.0, 150.0, 4.0)
    np.testing.assert_allclose(rho, [2.8817135e-10, 5.8430713e-12, 3.2636269e-13], rtol=1e-5)
    # more solar flux heats and lifts the thermosphere: denser at 400 km
    assert msis_density(400e3, 250.0, 250.0, 4.0) > 2 * rho[1]
    cfg = AtmosphereConfig(model="msis")
    assert cfg.density(400e3) == pytest.approx(rho[1], rel=1e-6)
    # same order of magnitude as the exponential table (which is a mean model)
    assert 0.3 < rho[1] / exponential_density_array(400e3) < 3.0


def test_msis_missing_names_the_extra(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "pymsis", None)  # makes `import pymsis` fail
    with pytest.raises(ImportError, match=r"seff-gym\[atmosphere\]"):
        msis_density(400e3)
