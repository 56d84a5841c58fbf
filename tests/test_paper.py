"""The paper's set-up has one home, and everything uses it."""

import math

import numpy as np

from baselines.laws import SunTrackingGains, TrackingGains
from seff_gym.envs import EnvConfig
from seff_gym.envs.attitude.references import paper_reference
from seff_gym.paper import PAPER_CASES, PAPER_Q0, SUN_INERTIAL, VELOCITY_INERTIAL


def test_q0_is_the_normalised_paper_attitude():
    raw = np.array([0.96, 0.14, 0.20, 0.14])
    np.testing.assert_allclose(PAPER_Q0, raw / np.linalg.norm(raw), rtol=0, atol=1e-16)
    assert math.isclose(sum(x * x for x in PAPER_Q0), 1.0, rel_tol=1e-15)


def test_defaults_everywhere_come_from_the_paper_module():
    cfg = EnvConfig()
    assert cfg.velocity_inertial == VELOCITY_INERTIAL
    np.testing.assert_allclose(cfg.sun_inertial, SUN_INERTIAL, atol=1e-16)
    assert TrackingGains().k_e == PAPER_CASES[1].k_e and TrackingGains().k_z == 0.05
    g = SunTrackingGains()
    assert (g.k_e, g.k_s, g.k_z) == (1e-6, 0.1, 0.03)


def test_the_cases_references_span_their_ranges():
    for case, lo_hi in ((1, (100e-4, 600e-4)), (2, (200e-4, 600e-4))):
        ref = paper_reference(case)
        t = np.linspace(0, 40, 4001)
        s = np.asarray(ref.evaluate(t)[0])
        np.testing.assert_allclose((s.min(), s.max()), lo_hi, atol=1e-12)
        np.testing.assert_allclose(PAPER_CASES[case].s_d_range, lo_hi, atol=1e-15)
        assert s[0] == s.max()  # peaks at t = 0, 20, 40 s
