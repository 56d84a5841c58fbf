"""Domain randomisation: every draw inside its documented range, physical, reproducible."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seff_gym import paper_cubesat
from seff_gym.dynamics.randomization import LOG_UNIFORM, RandomizationConfig

PAPER_INERTIA = paper_cubesat().inertia


def _physical(i):
    eig = np.linalg.eigvalsh(i)
    a, b, c = np.sort(eig)
    return np.allclose(i, i.T) and a > 0 and c <= a + b


@pytest.mark.parametrize(
    "cfg",
    [
        RandomizationConfig(),
        RandomizationConfig(inertia_scale=(0.5, 1.5), inertia_product=0.2),
        RandomizationConfig.off(),
    ],
)
@pytest.mark.parametrize("inertia", [PAPER_INERTIA, np.diag([1.0, 1.0, 1.9])])
def test_draws_stay_in_range_and_physical(cfg, inertia):
    rng = np.random.default_rng(11)
    ranges = cfg.ranges()
    for _ in range(500):
        d = cfg.draw(rng, inertia)
        for name, (lo, hi) in ranges.items():
            v = np.asarray(d[name])
            assert np.all((lo <= v) & (v <= hi)), (name, v)
        assert _physical(d["inertia"])
        s = d["inertia_scale"]
        np.testing.assert_allclose(np.diag(d["inertia"]), s * np.diag(inertia), rtol=1e-14)


def test_off_is_the_nominal_plant():
    d = RandomizationConfig.off().draw(np.random.default_rng(0), PAPER_INERTIA)
    np.testing.assert_array_equal(d["inertia"], PAPER_INERTIA)
    np.testing.assert_array_equal(d["center_of_mass_offset"], np.zeros(3))
    assert d["drag_coefficient"] == 2.2 and d["density_scale"] == 1.0


def test_seeded_reproducibility():
    cfg = RandomizationConfig()
    a = cfg.draw(np.random.default_rng(5), PAPER_INERTIA)
    b = cfg.draw(np.random.default_rng(5), PAPER_INERTIA)
    c = cfg.draw(np.random.default_rng(6), PAPER_INERTIA)
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    assert a["density_scale"] != c["density_scale"]


def test_distributions_are_the_documented_laws():
    cfg = RandomizationConfig()
    rng = np.random.default_rng(9)
    draws = [cfg.draw(rng) for _ in range(8000)]
    assert "inertia" not in draws[0]
    for name in ("density_scale", "drag_coefficient"):
        x = np.array([d[name] for d in draws])
        lo, hi = cfg.ranges()[name]
        if name in LOG_UNIFORM:  # log x uniform: median at the geometric mean
            u = (np.log(x) - math.log(lo)) / (math.log(hi) - math.log(lo))
        else:
            u = (x - lo) / (hi - lo)
        # uniform on [0, 1]: mean 1/2, variance 1/12 (4 standard errors)
        assert abs(u.mean() - 0.5) < 4 * math.sqrt(1 / 12 / len(u))
        assert abs(u.var() - 1 / 12) < 4 * math.sqrt(1 / 180 / len(u))


class _Ascending:
    """A generator stub whose vectors ascend over their range (z scaled most)."""

    def uniform(self, lo, hi, size=None):
        return (lo + hi) / 2 if size is None else np.linspace(lo, hi, size)


def test_inertia_that_cannot_stay_physical_is_refused():
    # a flat plate (I_z = I_x + I_y) breaks the triangle inequality when z grows most
    cfg = RandomizationConfig(inertia_scale=(1.0, 1.01), inertia_product=0.0)
    with pytest.raises(ValueError, match="inertia_scale"):
        cfg.draw(_Ascending(), np.diag([1.0, 1.0, 2.0]))
    d = cfg.draw(np.random.default_rng(0), np.diag([1.0, 1.0, 1.5]))  # room to spare
    assert _physical(d["inertia"])


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"inertia_scale": (1.1, 0.9)}, "inertia_scale"),
        ({"density_scale": (0.0, 2.0)}, "density_scale"),
        ({"drag_coefficient": (2.0, float("nan"))}, "drag_coefficient"),
        ({"sensor_noise_scale": 2.0}, "sensor_noise_scale"),
        ({"inertia_product": 0.6}, "inertia_product"),
        ({"center_of_mass_offset": -1e-3}, "center_of_mass_offset"),
        ({"wheel_torque_scale": (-1.0, 1.0)}, "wheel_torque_scale"),
    ],
)
def test_bad_input_names_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        RandomizationConfig(**kwargs)
