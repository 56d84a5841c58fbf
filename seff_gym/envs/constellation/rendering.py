"""A picture of a constellation at one decision: the fleet on its ring and its errors.

:func:`render_frame` draws, for one fleet, each satellite's phase relative to the fleet's
mean on a ring (its slot as a tick of the same colour; a red edge in safe mode), the phase
errors to the slots, and the batteries' states of charge; it returns an RGB array
(``ConstellationEnv.render``).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["render_frame"]


def render_frame(
    relative_phase: ArrayLike,
    slots: ArrayLike,
    phase_error: ArrayLike,
    charge: ArrayLike,
    safe: ArrayLike,
    t_days: float,
    title: str = "DragConstellation-v0",
    size: tuple[int, int] = (960, 440),
) -> NDArray[np.uint8]:
    """RGB frame ``(height, width, 3)``; angles in rad, ``charge`` in [0, 1]."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    rel, slot = np.asarray(relative_phase), np.asarray(slots)
    err, soc, safe_mode = np.asarray(phase_error), np.asarray(charge), np.asarray(safe, bool)
    n = rel.size
    colours = [f"C{k % 10}" for k in range(n)]
    fig = Figure(figsize=(size[0] / 100, size[1] / 100), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(2, 2, width_ratios=(1.0, 1.4))
    ring = fig.add_subplot(grid[:, 0], projection="polar")
    ring.set_theta_zero_location("N")
    ring.set_theta_direction(-1)
    ring.plot(np.linspace(0, 2 * math.pi, 181), np.ones(181), color="0.8", lw=1.0)
    for k in range(n):
        ring.plot([slot[k]] * 2, [0.85, 1.15], color=colours[k], lw=2.0)
    ring.scatter(
        rel,
        np.ones(n),
        s=60,
        c=colours,
        edgecolors=["red" if s else "black" for s in safe_mode],
        linewidths=[2.0 if s else 0.5 for s in safe_mode],
        zorder=3,
    )
    ring.set_ylim(0.0, 1.3)
    ring.set_yticks([])
    ring.set_title("phase about the fleet's mean (ticks: slots)", fontsize=9)
    ax_err = fig.add_subplot(grid[0, 1])
    ax_err.bar(np.arange(n), np.degrees(err), color=colours)
    ax_err.axhline(0.0, color="0.3", lw=0.6)
    ax_err.set_ylim(-180.0, 180.0)
    ax_err.set_ylabel("phase error [deg]")
    ax_err.set_xticks([])
    ax_soc = fig.add_subplot(grid[1, 1])
    ax_soc.bar(np.arange(n), soc, color=colours)
    ax_soc.set_ylim(0.0, 1.0)
    ax_soc.set_ylabel("state of charge")
    ax_soc.set_xlabel("satellite (release order)")
    ax_soc.set_xticks(np.arange(n))
    fig.suptitle(
        f"{title}  t = {t_days:.1f} days, {int(safe_mode.sum())} in safe mode", fontsize=10
    )
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
