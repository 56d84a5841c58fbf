"""The set-up of the paper's simulations, in one place.

Fosso, Kristiansen, Gravdahl, Ohrem and Bocci, "Tracking the Effective Surface Area of
Non-Convex Satellites", Section 5 (Table 1): a CubeSat starting at rest from
``q0 = [0.96, 0.14, 0.20, 0.14]`` (normalised), flying through a flow along
``v^i = [1, 0, 0]`` with the Sun along ``k^i = [0, 1, 1] / sqrt 2``, simulated with RK4 at
``h = 0.01`` s for 40 s. The area reference is a sinusoid of period 20 s that peaks at
t = 0, 20 and 40 s (the text has the panels' Sun projection at its minimum when S_eff
peaks at 20 s), ``S_d(t) = mid + amp cos(2 pi t / 20)``.

* Case 1, tracking only: ``S_d`` in [100, 600] cm^2, ``k_e = 1e-6``, ``K_z = 0.05 I``.
* Case 2, tracking and Sun pointing: ``S_d`` in [200, 600] cm^2, ``k_e = 1e-6``,
  ``k_s = 0.1``, ``K_z = 0.03 I``.

Everything that needs these figures (the environments' defaults, the baselines' gains,
the reproduction, the benchmark, the command line) imports them from here. The CubeSat's
geometry is :func:`seff_gym.engine.geometry.paper_cubesat`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "PAPER_Q0",
    "PAPER_W0",
    "VELOCITY_INERTIAL",
    "SUN_INERTIAL",
    "STEP_S",
    "DURATION_S",
    "REFERENCE_PERIOD_S",
    "PaperCase",
    "PAPER_CASES",
]

_Q0_RAW = (0.96, 0.14, 0.20, 0.14)
PAPER_Q0: tuple[float, float, float, float] = tuple(
    (np.array(_Q0_RAW) / np.linalg.norm(_Q0_RAW)).tolist()
)
"""Initial attitude ``q0 = [0.96, 0.14, 0.20, 0.14]``, normalised (scalar first)."""

PAPER_W0: tuple[float, float, float] = (0.0, 0.0, 0.0)
"""Initial body rate [rad/s]: at rest."""

VELOCITY_INERTIAL: tuple[float, float, float] = (1.0, 0.0, 0.0)
"""Flow direction ``v^i``."""

SUN_INERTIAL: tuple[float, float, float] = (0.0, 1.0 / math.sqrt(2.0), 1.0 / math.sqrt(2.0))
"""Sun direction ``k^i = [0, 1, 1] / sqrt 2``."""

STEP_S: float = 0.01
"""RK4 step ``h`` [s]."""

DURATION_S: float = 40.0
"""Simulated time [s]."""

REFERENCE_PERIOD_S: float = 20.0
"""Period of the sinusoidal area reference [s]."""


@dataclass(frozen=True)
class PaperCase:
    """One of the paper's two simulation cases (SI units).

    The reference is ``S_d(t) = mean + amplitude cos(2 pi t / REFERENCE_PERIOD_S)``.
    """

    case: int
    mean: float  # [m^2]
    amplitude: float  # [m^2]
    k_e: float  # area-error gain [1/s]
    k_z: float  # K_z = k_z I [N m s]
    k_s: float | None  # Sun-error gain [1/s], None without Sun pointing

    @property
    def s_d_range(self) -> tuple[float, float]:
        """``(min, max)`` of ``S_d`` [m^2]."""
        return self.mean - self.amplitude, self.mean + self.amplitude


PAPER_CASES: dict[int, PaperCase] = {
    1: PaperCase(1, mean=350e-4, amplitude=250e-4, k_e=1e-6, k_z=0.05, k_s=None),
    2: PaperCase(2, mean=400e-4, amplitude=200e-4, k_e=1e-6, k_z=0.03, k_s=0.1),
}
"""Case 1 (tracking, [100, 600] cm^2) and case 2 (tracking + Sun, [200, 600] cm^2)."""
