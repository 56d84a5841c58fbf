"""The best Sun projection of the panels that each drag area allows: the power side of a
drag command.

The Sun-tracking task's result (the paper's Section 4): for a body-frame flow direction
``u``, the rotation about the flow leaves S_eff(u) unchanged and turns the panel normal
``n`` about ``u``, so with the Sun at the angle ``gamma`` from the flow the best panel
projection is ``(n . u) cos gamma + |n - (n . u) u| sin gamma``. Over all directions
that give one S_eff, the best of these is what a satellite commanded to that area can
collect. :func:`power_curve` tabulates it once per geometry, on a lattice of the sphere.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from seff_gym.engine.area_range import fibonacci_sphere

if TYPE_CHECKING:
    from seff_gym.engine.geometry import Satellite

__all__ = ["power_curve"]


def power_curve(
    sat: Satellite,
    panel_normal: NDArray[np.float64] | None = None,
    sun_flow_angle: float = 0.5 * math.pi,
    n_bins: int = 64,
    n_directions: int = 20_000,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(areas, projection)``: the best panel Sun projection (clipped at 0: a panel turned
    away collects nothing) at ``n_bins`` drag areas spanning the satellite's range.

    ``sun_flow_angle`` is the angle between the Sun and the flow (default 90 deg, the
    Sun square to the velocity); ``panel_normal`` defaults to the satellite's. A bin no
    lattice direction falls in takes its neighbours' interpolated value.
    """
    n = np.asarray(sat.panel_normal if panel_normal is None else panel_normal, float)
    n = n / np.linalg.norm(n)
    u = fibonacci_sphere(n_directions)
    s = np.asarray(sat.effective_area(u), float)
    along = u @ n
    across = np.sqrt(np.maximum(1.0 - along * along, 0.0))
    best = along * math.cos(sun_flow_angle) + across * math.sin(sun_flow_angle)
    lo, hi = sat.area_range
    edges = np.linspace(lo, hi, n_bins + 1)
    which = np.clip(np.searchsorted(edges, s, side="right") - 1, 0, n_bins - 1)
    curve = np.full(n_bins, -np.inf)
    np.maximum.at(curve, which, best)
    centres = 0.5 * (edges[:-1] + edges[1:])
    seen = np.isfinite(curve)
    curve = np.interp(centres, centres[seen], curve[seen])
    return centres, np.maximum(curve, 0.0)
