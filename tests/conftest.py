"""Shared fixtures: ``figure_layout`` checks every matplotlib figure a test saves or draws.

A figure passes when no legend box covers plotted data (line vertices, scatter points,
bars, filled bands) and no text, tick label or legend leaves the figure. Legends outside
their axes, and pictures behind the data (images, colour meshes), are not data.
"""

from __future__ import annotations

import numpy as np
import pytest


def _densified(points: np.ndarray, per_segment: int = 8) -> np.ndarray:
    if len(points) < 2:
        return points
    t = np.linspace(0.0, 1.0, per_segment, endpoint=False)
    seg = points[:-1, None, :] + (points[1:] - points[:-1])[:, None, :] * t[None, :, None]
    return np.vstack([seg.reshape(-1, 2), points[-1:]])


def _inside(points: np.ndarray, box, margin: float = 1.0) -> bool:
    p = points[np.all(np.isfinite(points), axis=1)]
    return bool(
        np.any(
            (p[:, 0] > box.x0 + margin)
            & (p[:, 0] < box.x1 - margin)
            & (p[:, 1] > box.y0 + margin)
            & (p[:, 1] < box.y1 - margin)
        )
    )


def _data_points(ax) -> list[tuple[str, np.ndarray]]:
    """Display coordinates of what ``ax`` plots, limited to the axes' box (clipped)."""
    from matplotlib.collections import PathCollection, PolyCollection

    out = []
    for line in ax.get_lines():
        if line.get_visible() and len(line.get_xydata()):
            pts = _densified(line.get_transform().transform(line.get_xydata()))
            out.append((f"line {line.get_label()!r}", pts))
    for coll in ax.collections:
        if not coll.get_visible():
            continue
        if isinstance(coll, PathCollection) and len(coll.get_offsets()):
            out.append(("points", coll.get_offset_transform().transform(coll.get_offsets())))
        elif isinstance(coll, PolyCollection):
            for path in coll.get_paths():
                verts = coll.get_transform().transform(path.vertices)
                out.append(("band", _densified(verts, 4)))
    for patch in ax.patches:
        if patch.get_visible():
            corners = patch.get_window_extent().corners()
            out.append(("bar", _densified(corners[[0, 1, 3, 2, 0]], 6)))
    box = ax.bbox
    clipped = []
    for name, pts in out:
        keep = (
            (pts[:, 0] >= box.x0)
            & (pts[:, 0] <= box.x1)
            & (pts[:, 1] >= box.y0)
            & (pts[:, 1] <= box.y1)
        )
        if keep.any():
            clipped.append((name, pts[keep]))
    return clipped


def layout_problems(fig) -> list[str]:
    """What is wrong with ``fig``'s layout (empty when nothing is)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    if not hasattr(fig.canvas, "get_renderer"):
        FigureCanvasAgg(fig)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    frame = fig.bbox
    problems = []

    def outside(box) -> bool:
        return (
            box.x0 < frame.x0 - 1
            or box.y0 < frame.y0 - 1
            or box.x1 > frame.x1 + 1
            or box.y1 > frame.y1 + 1
        )

    for ax in fig.axes:
        if ax.get_visible() and outside(ax.get_tightbbox(renderer)):
            problems.append(f"axes {ax.get_title() or ax.get_ylabel()!r}: text leaves the figure")
    for text in fig.texts:
        if text.get_visible() and text.get_text() and outside(text.get_window_extent(renderer)):
            problems.append(f"figure text {text.get_text()!r} leaves the figure")
    legends = [(ax.get_legend(), ax) for ax in fig.axes if ax.get_legend() is not None]
    legends += [(leg, None) for leg in fig.legends]
    for legend, _ in legends:
        box = legend.get_window_extent(renderer)
        if outside(box):
            problems.append("a legend leaves the figure")
        for ax in fig.axes:
            if not ax.get_visible():
                continue
            for name, pts in _data_points(ax):
                if _inside(pts, box):
                    problems.append(f"a legend covers {name} of axes {ax.get_title()!r}")
                    break
    return problems


@pytest.fixture
def figure_layout(monkeypatch):
    """Collect every figure saved (``Figure.savefig``) or drawn into an array
    (``FigureCanvasAgg.draw``) during the test; call the fixture's ``check()`` to get the
    layout problems of all of them."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figures: list = []
    save, draw = Figure.savefig, FigureCanvasAgg.draw

    def savefig(self, *args, **kwargs):
        figures.append(self)
        return save(self, *args, **kwargs)

    def canvas_draw(self, *args, **kwargs):
        if self.figure not in figures:
            figures.append(self.figure)
        return draw(self, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", savefig)
    monkeypatch.setattr(FigureCanvasAgg, "draw", canvas_draw)

    class Checker:
        def __init__(self) -> None:
            self.figures = figures

        def check(self) -> list[str]:
            monkeypatch.setattr(FigureCanvasAgg, "draw", draw)
            out = []
            for fig in figures:
                title = fig.get_suptitle()
                out += [f"{title or 'figure'}: {p}" for p in layout_problems(fig)]
            return out

    return Checker()
