"""Pictures of a formation episode: the relative trajectory and the area command.

:func:`plot_formation` draws on two matplotlib axes (used by the environment's
``render`` and by the evaluation figures); :func:`render_frame` returns an RGB array.
Areas are shown in cm^2, along-track distances in km, radial ones in m, time in hours.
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
    """Trajectory on ``ax_traj`` (along-track ``y`` in km, radial ``x`` in m: the radial
    motion is tens of metres); S_eff and the command in cm^2 on ``ax_area``, with the
    command range ``area_range``. Every mark is in a legend placed outside the data."""
    t_h = np.asarray(t) / 3600.0
    x_m, y_km = np.asarray(x), np.asarray(y) / 1e3
    (line,) = ax_traj.plot(y_km, x_m, lw=1.2, label=label or "follower")
    ax_traj.plot(y_km[:1], x_m[:1], "o", color=line.get_color(), ms=5, label="start")
    ax_traj.plot([0.0], [0.0], "k*", ms=9, label="leader")
    ax_traj.plot([target / 1e3], [0.0], "rx", ms=8, label="target")
    ax_traj.set_xlabel("along-track y [km]")
    ax_traj.set_ylabel("radial x [m]")
    ax_traj.set_title("relative trajectory (LVLH)", fontsize=10)
    ax_traj.grid(True, alpha=0.3)
    ax_traj.legend(loc="upper left", bbox_to_anchor=(0.0, -0.18), ncol=4, fontsize=8, frameon=False)
    ax_area.step(
        t_h, np.asarray(command) * 1e4, where="post", lw=0.9, color="0.15", label="command"
    )
    ax_area.plot(
        t_h, np.asarray(area) * 1e4, lw=1.6, color=line.get_color(), alpha=0.8, label="S_eff"
    )
    for i, s in enumerate(area_range):
        ax_area.axhline(
            s * 1e4, color="0.5", lw=0.8, ls=":", label="command range" if i == 0 else None
        )
    ax_area.set_xlabel("time [h]")
    ax_area.set_ylabel("area [cm$^2$]")
    ax_area.set_title("drag area", fontsize=10)
    ax_area.grid(True, alpha=0.3)
    ax_area.legend(loc="upper left", bbox_to_anchor=(0.0, -0.18), ncol=3, fontsize=8, frameon=False)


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

    fig = Figure(figsize=(size[0] / 100, size[1] / 100), dpi=100, layout="constrained")
    canvas = FigureCanvasAgg(fig)
    ax1, ax2 = fig.subplots(1, 2)
    h = np.asarray(history)
    plot_formation(ax1, ax2, h[:, 0], h[:, 1], h[:, 2], h[:, 3], h[:, 4], target, area_range)
    fig.suptitle(f"{title}  t = {h[-1, 0] / 3600:.2f} h")
    canvas.draw()
    frame = np.asarray(canvas.buffer_rgba())[..., :3].copy()
    return frame
