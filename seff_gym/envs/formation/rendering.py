"""Pictures of a formation episode: the relative trajectory and the area command.

:func:`plot_formation` draws on two matplotlib axes (used by the environment's
``render`` and by the evaluation figures); :func:`render_frame` returns an RGB array.
Areas are shown in cm^2, distances in km, time in hours.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["plot_formation", "render_frame"]


def plot_formation(
    ax_traj: Any,
    ax_area: Any,
    t: ArrayLike,
    x: ArrayLike,
    y: ArrayLike,
    area: ArrayLike,
    command: ArrayLike,
    target: float,
    area_range: tuple[float, float],
    label: str | None = None,
) -> None:
    """Trajectory ``(y, x)`` in km on ``ax_traj``; S_eff and command in cm^2 on ``ax_area``
    (``area_range``, dotted: the command range)."""
    t_h = np.asarray(t) / 3600.0
    x_km, y_km = np.asarray(x) / 1e3, np.asarray(y) / 1e3
    (line,) = ax_traj.plot(y_km, x_km, lw=1.2, label=label)
    ax_traj.plot(y_km[:1], x_km[:1], "o", color=line.get_color(), ms=4)
    ax_traj.plot([0.0], [0.0], "k*", ms=9)
    ax_traj.plot([target / 1e3], [0.0], "rx", ms=8)
    ax_traj.set_xlabel("along-track y [km]")
    ax_traj.set_ylabel("radial x [km]")
    ax_traj.set_title("relative trajectory (LVLH; * leader, x target)")
    ax_traj.grid(True, alpha=0.3)
    ax_area.plot(t_h, np.asarray(area) * 1e4, lw=1.0, color=line.get_color(), label=label)
    ax_area.plot(t_h, np.asarray(command) * 1e4, lw=0.6, ls="--", color=line.get_color())
    for s in area_range:
        ax_area.axhline(s * 1e4, color="0.6", lw=0.6, ls=":")
    ax_area.set_xlabel("time [h]")
    ax_area.set_ylabel("S_eff (solid), command (dashed) [cm$^2$]")
    ax_area.grid(True, alpha=0.3)


def render_frame(
    history: NDArray[np.float64],
    target: float,
    area_range: tuple[float, float],
    title: str = "DragFormation-v0",
    size: tuple[int, int] = (960, 420),
) -> NDArray[np.uint8]:
    """RGB frame ``(height, width, 3)`` of a history with rows ``(t, x, y, S_eff, cmd)``."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(size[0] / 100, size[1] / 100), dpi=100)
    canvas = FigureCanvasAgg(fig)
    ax1, ax2 = fig.subplots(1, 2)
    h = np.asarray(history)
    plot_formation(ax1, ax2, h[:, 0], h[:, 1], h[:, 2], h[:, 3], h[:, 4], target, area_range)
    fig.suptitle(f"{title}  t = {h[-1, 0] / 3600:.2f} h")
    fig.tight_layout()
    canvas.draw()
    frame = np.asarray(canvas.buffer_rgba())[..., :3].copy()
    return frame
