"""Off-screen rendering of a satellite's attitude, its drag silhouette and S_eff tracking.

:class:`Renderer` draws one RGB frame with three panels:

* **left** -- the satellite in 3D in the inertial frame: its polygons rotated by R(q)
  (hull faces of closed bodies in gold, two-sided plates such as solar panels in blue,
  with short orange arrows on the solar-cell side, i.e. along the panel normal), the
  velocity arrow v (the flow comes from +v towards the satellite), the Sun arrow, the
  inertial axes x_i, y_i, z_i and the body triad x_b, y_b, z_b;
* **middle** -- the silhouette seen by the oncoming flow: every polygon projected onto
  the plane normal to v (viewed from +v looking back at the satellite, painter-sorted
  so the hull/panel colours show what faces the flow), with S_eff in cm^2;
* **right** -- S_eff and the reference S_d versus time in cm^2, the current time and
  the tracking error e_e = S_d - S_eff.

It uses matplotlib's Agg canvas only (no GUI, no pyplot) and creates the figure and
its artists once, updating them in place on each call, so a frame costs a few tens of
milliseconds. Axis limits are fixed from the satellite's size and largest S_eff so that
consecutive frames do not jump. :meth:`Renderer.show` displays frames in an interactive
pyplot window for ``render_mode="human"`` and does nothing on a headless backend.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d import proj3d
from mpl_toolkits.mplot3d.art3d import Line3DCollection

from seff_gym.dynamics.attitude import rotation_matrix
from seff_gym.engine.geometry import Satellite

__all__ = ["Renderer", "silhouette_polygons"]

#: m^2 -> cm^2 and m -> cm.
_CM2 = 1.0e4
_CM = 1.0e2

#: Colours (RGB in [0, 1]).
_HULL_RGB = np.array([0.93, 0.72, 0.30])
_PLATE_RGB = np.array([0.20, 0.40, 0.80])
_CELL_RGB = "tab:orange"
_V_RGB = "tab:red"
_SUN_RGB = "#d4a017"

#: Camera of the 3D view (degrees): from +x_i, -y_i and a little above, so that the
#: ram face is seen when v is along +x_i (the paper's case).
_ELEV, _AZIM = 20.0, -35.0


def _headlight(elev: float, azim: float) -> np.ndarray:
    """Unit vector towards a light slightly above the 3D camera."""
    e, a = math.radians(elev + 10.0), math.radians(azim)
    return np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])


_LIGHT = _headlight(_ELEV, _AZIM)

#: Minimum time span of the history plot [s] (the paper's simulations last 40 s).
_MIN_T_SPAN = 40.0

#: Backends that cannot open a window: :meth:`Renderer.show` is a no-op on them.
_HEADLESS_BACKENDS = {"agg", "cairo", "pdf", "pgf", "ps", "svg", "template"}


def _unit(x: Any, name: str) -> np.ndarray:
    """``x`` as a float (3,) unit vector, or ValueError."""
    v = np.asarray(x, dtype=float).reshape(-1)
    n = float(np.linalg.norm(v)) if v.shape == (3,) else 0.0
    if v.shape != (3,) or not math.isfinite(n) or n == 0.0:
        raise ValueError(f"{name} must be a non-zero finite 3-vector, got {x!r}")
    return v / n


def _view_basis(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Right/up unit vectors (e1, e2) of the image plane normal to ``v``, e1 x e2 = v.

    The viewer sits at +v looking back along -v (the flow's view of the satellite);
    "up" is the inertial z axis projected on the plane (y when v is along z).
    """
    ref = np.array([0.0, 0.0, 1.0]) if abs(v[2]) < 0.95 else np.array([0.0, 1.0, 0.0])
    e2 = ref - (ref @ v) * v
    e2 /= np.linalg.norm(e2)
    e1 = np.cross(e2, v)
    return e1, e2


def silhouette_polygons(
    sat: Satellite, q: Any, v_inertial: Any
) -> tuple[list[np.ndarray], np.ndarray]:
    """The satellite's polygons projected on the plane normal to the velocity.

    Returns ``(polys, depth)``: (k, 2) arrays of image coordinates [m] (right, up as
    seen from +v looking back at the satellite, up = inertial z projected) and each
    polygon's centroid height along v (larger is nearer the oncoming flow).  The union
    of the polygons has area S_eff (docs/physics.md "S_eff and its derivatives").
    """
    qv = np.asarray(q, dtype=np.float64).reshape(4)
    rot = rotation_matrix(np.ascontiguousarray(qv / np.linalg.norm(qv)))
    v = _unit(v_inertial, "v_inertial")
    return _project(sat.polygons, rot, v)


def _project(polys: Any, rot: np.ndarray, v: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
    """Projection behind :func:`silhouette_polygons` (``rot`` = R(q))."""
    e1, e2 = _view_basis(v)
    basis = np.column_stack([e1, e2])
    out, depth = [], np.empty(len(polys))
    for i, p in enumerate(polys):
        p_i = np.asarray(p, dtype=float) @ rot.T
        out.append(p_i @ basis)
        depth[i] = float(p_i.mean(axis=0) @ v)
    return out, depth


def _paint_order(polys: list[np.ndarray], normals: np.ndarray, eye: np.ndarray) -> np.ndarray:
    """Back-to-front drawing order of planar polygons seen along ``-eye`` (orthographic).

    Polygon i must precede j when i lies wholly behind j's plane or j wholly in front
    of i's plane (then i cannot hide j); only pairs whose image bounding boxes overlap
    are constrained.  A topological sort of these constraints, ties and cycles broken
    by centroid depth, is correct whenever every overlapping pair is separated by one
    of the two planes (true for boxes with flush panels such as the paper's CubeSat),
    unlike sorting by mean depth alone, which gets a panel flush with a hull face wrong.
    ``normals`` are (P, 3) unit normals in the same frame as ``polys``.
    """
    n_poly = len(polys)
    depth = np.array([float(p.mean(axis=0) @ eye) for p in polys])
    if n_poly <= 1 or n_poly > 200:
        return np.argsort(depth, kind="stable")
    verts = np.concatenate(polys)
    counts = np.array([len(p) for p in polys])
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    scale = float(np.ptp(verts, axis=0).max()) or 1.0
    tol = 1e-9 * scale
    # signed distance of every vertex to every plane, positive on the eye's side
    side = np.sign(normals @ eye)  # 0 for edge-on planes: no constraint from them
    offsets = np.einsum("pk,pk->p", normals, np.array([p[0] for p in polys]))
    dist = (verts @ normals.T - offsets) * side  # (N, P)
    dmax = np.maximum.reduceat(dist, starts, axis=0)  # (P_i, P_j): over i's vertices
    dmin = np.minimum.reduceat(dist, starts, axis=0)
    behind = (dmax < tol) & (dmin < -tol) & (side != 0)[None, :]  # i behind j's plane
    front = (dmin > -tol) & (dmax > tol) & (side != 0)[None, :]  # i in front of j's plane
    before = behind | front.T  # before[i, j]: draw i before j
    # image-plane bounding boxes (any basis of the plane normal to eye)
    e1, e2 = _view_basis(eye / np.linalg.norm(eye))
    uv = verts @ np.column_stack([e1, e2])
    lo = np.minimum.reduceat(uv, starts, axis=0)
    hi = np.maximum.reduceat(uv, starts, axis=0)
    overlap = np.all(
        (lo[:, None, :] < hi[None, :, :] - tol) & (lo[None, :, :] < hi[:, None, :] - tol), axis=2
    )
    before &= overlap
    np.fill_diagonal(before, False)
    before &= ~before.T  # contradictory pairs (numerical): no constraint
    n_pred = before.sum(axis=0)
    done = np.zeros(n_poly, dtype=bool)
    order = []
    for _ in range(n_poly):
        ready = np.flatnonzero(~done & (n_pred == 0))
        cand = ready if ready.size else np.flatnonzero(~done)  # a cycle: break it by depth
        k = int(cand[np.argmin(depth[cand])])
        order.append(k)
        done[k] = True
        n_pred -= before[k]
        n_pred[k] = -1
    return np.array(order)


def _arrow_segments(tip: np.ndarray, base: np.ndarray, head: float) -> list[np.ndarray]:
    """Line segments of a 3D arrow from ``base`` to ``tip``: shaft plus a 4-line head."""
    d = tip - base
    length = float(np.linalg.norm(d))
    if length == 0.0:
        return [np.array([base, tip])]
    d = d / length
    a = np.cross(d, [1.0, 0.0, 0.0])
    if np.linalg.norm(a) < 0.3:
        a = np.cross(d, [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(d, a)
    back = tip - head * d
    segs = [np.array([base, tip])]
    for w in (a, -a, b, -b):
        segs.append(np.array([tip, back + 0.45 * head * w]))
    return segs


class Renderer:
    """Matplotlib (Agg) renderer for the S_eff environments; reuses one figure.

    Parameters
    ----------
    width, height : frame size in pixels.

    Notes
    -----
    The satellite is bound on the first :meth:`render` call (its polygons fix the
    artists and axis limits, ~0.3 s); a call with a satellite of different geometry
    rebuilds the figure.  Later frames are blitted over a cached background.
    """

    def __init__(self, width: int = 960, height: int = 480) -> None:
        width, height = int(width), int(height)
        if width < 64 or height < 64:
            raise ValueError(f"frame must be at least 64 x 64 pixels, got {width} x {height}")
        self.width = width
        self.height = height
        # The layout is designed at 960 x 480 px and 100 dpi; other sizes scale the dpi
        # so that text and lines keep their proportions.
        self._dpi = 100.0 * min(width / 960.0, height / 480.0)
        self._fig: Figure | None = None
        self._canvas: FigureCanvasAgg | None = None
        self._sat: Satellite | None = None
        self._window: Any = None  # (pyplot figure, AxesImage) once show() opened one

    # ------------------------------------------------------------------ public API
    def render(
        self,
        sat: Satellite,
        q: Any,
        v_inertial: Any,
        sun_inertial: Any,
        t_hist: Any,
        s_eff_hist: Any,
        s_d_hist: Any,
        *,
        panel_normal: Any = None,
        title: str | None = None,
    ) -> np.ndarray:
        """Draw one frame and return it as a ``(height, width, 3)`` uint8 RGB array.

        Parameters
        ----------
        sat : the satellite (polygons in body axes [m]).
        q : (4,) scalar-first attitude quaternion (body to inertial); normalised here.
        v_inertial, sun_inertial : (3,) velocity and Sun directions in the inertial frame.
        t_hist, s_eff_hist, s_d_hist : 1-D histories [s], [m^2], [m^2] of equal length
            (possibly empty, e.g. at reset); plotted in cm^2.
        panel_normal : (3,) solar-cell normal in body axes; default ``sat.panel_normal``.
        title : figure title; default shows the time and S_eff.
        """
        qv = np.asarray(q, dtype=np.float64).reshape(-1)
        if qv.shape != (4,) or not np.all(np.isfinite(qv)) or not np.linalg.norm(qv) > 0:
            raise ValueError(f"q must be a finite non-zero (4,) quaternion, got {q!r}")
        qv = np.ascontiguousarray(qv / np.linalg.norm(qv))
        v = _unit(v_inertial, "v_inertial")
        sun = _unit(sun_inertial, "sun_inertial")
        pn = sat.panel_normal if panel_normal is None else _unit(panel_normal, "panel_normal")
        t = np.asarray(t_hist, dtype=float).reshape(-1)
        s_eff = np.asarray(s_eff_hist, dtype=float).reshape(-1)
        s_d = np.asarray(s_d_hist, dtype=float).reshape(-1)
        if not (t.shape == s_eff.shape == s_d.shape):
            raise ValueError(
                f"histories must have equal lengths, got {t.size}, {s_eff.size}, {s_d.size}"
            )

        if self._fig is None or not self._same_satellite(sat):
            self._build(sat)
        rot = rotation_matrix(qv)
        s_now = float(sat.effective_area(rot.T @ v))
        self._update_3d(sat, rot, v, sun, pn)
        self._update_silhouette(sat, rot, v, s_now)
        self._update_history(t, s_eff, s_d, s_now)
        if title is None:
            title = f"S_eff = {s_now * _CM2:.1f} cm²"
            if t.size:
                title = f"t = {t[-1]:.2f} s   {title}   S_d = {s_d[-1] * _CM2:.1f} cm²"
        self._title.set_text(title)

        assert self._canvas is not None
        self._draw()
        buf = np.asarray(self._canvas.buffer_rgba())
        frame = np.array(buf[:, :, :3], dtype=np.uint8, copy=True)
        if frame.shape != (self.height, self.width, 3):  # rounding of figsize * dpi
            out = np.full((self.height, self.width, 3), 255, dtype=np.uint8)
            h, w = min(self.height, frame.shape[0]), min(self.width, frame.shape[1])
            out[:h, :w] = frame[:h, :w]
            frame = out
        return frame

    def show(self, frame: np.ndarray) -> None:
        """Display ``frame`` in an interactive window (``render_mode="human"``).

        Non-blocking (``plt.pause``); a no-op when matplotlib has no interactive
        backend (headless machines, Agg) or once the window was closed by the user.
        """
        try:
            import matplotlib.pyplot as plt

            if plt.get_backend().lower() in _HEADLESS_BACKENDS:
                return
            if self._window is None or not plt.fignum_exists(self._window[0].number):
                fig = plt.figure(
                    figsize=(self.width / self._dpi, self.height / self._dpi), dpi=self._dpi
                )
                fig.canvas.manager.set_window_title("seff-gym")
                ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
                ax.set_axis_off()
                image = ax.imshow(frame, interpolation="nearest")
                plt.show(block=False)
                self._window = (fig, image)
            else:
                self._window[1].set_data(frame)
            plt.pause(0.001)
        except Exception:  # a display problem must never crash a training loop
            self._window = None

    def close(self) -> None:
        """Release the figure and any window; safe to call more than once."""
        if self._window is not None:
            try:
                import matplotlib.pyplot as plt

                plt.close(self._window[0])
            except Exception:
                pass
            self._window = None
        if self._fig is not None:
            self._fig.clear()
        self._fig = None
        self._canvas = None
        self._sat = None

    def _same_satellite(self, sat: Satellite) -> bool:
        """Whether ``sat`` has the geometry the figure was built for (cheap check)."""
        old = self._sat
        if sat is old:
            return True
        if old is None or len(sat.polygons) != len(old.polygons):
            return False
        return np.array_equal(sat.body, old.body) and all(
            np.array_equal(a, b) for a, b in zip(sat.polygons, old.polygons, strict=True)
        )

    # ------------------------------------------------------------------ drawing
    def _draw(self) -> None:
        """Blit: restore the static background, then draw the per-frame artists.

        The background (axes, ticks, labels, inertial axes) is drawn once and redrawn
        only when the history axes' limits change; the moving artists are ``animated``
        so a full draw skips them.  Every frame goes through this same path, so equal
        inputs give identical pixels.
        """
        assert self._canvas is not None and self._fig is not None
        limits = (self._ax1.get_xlim(), self._ax1.get_ylim())
        if self._background is None or limits != self._bg_limits:
            self._canvas.draw()
            self._background = self._canvas.copy_from_bbox(self._fig.bbox)
            self._bg_limits = limits
        else:
            self._canvas.restore_region(self._background)
        m = self._ax3.M
        self._faces3d.set_verts(
            [np.column_stack(proj3d.proj_transform(*p.T, m)[:2]) for p in self._faces_inertial]
        )
        for artist in self._animated:
            if hasattr(artist, "do_3d_projection"):
                artist.do_3d_projection()  # uses the 3D axes' projection from the full draw
            self._fig.draw_artist(artist)

    # ------------------------------------------------------------------ figure set-up
    def _build(self, sat: Satellite) -> None:
        """Create the figure, axes and artists for ``sat`` (fixed limits)."""
        if self._fig is not None:
            self._fig.clear()
        self._sat = sat
        polys = [np.asarray(p, dtype=float) for p in sat.polygons]
        self._polys = polys
        self._is_plate = np.asarray(sat.body) < 0
        normals, self._areas = [], []
        for p in polys:
            n = 0.5 * np.cross(p, np.roll(p, -1, axis=0)).sum(axis=0)
            a = float(np.linalg.norm(n))
            normals.append(n / a)
            self._areas.append(a)
        self._normals = np.array(normals)
        self._centroids = [p.mean(axis=0) for p in polys]
        r = float(np.max(np.linalg.norm(np.concatenate(polys), axis=1)))  # about the origin
        self._radius = r
        # The satellite's largest S_eff (cached on it, shared with the environment) fixes
        # the area axis.
        self._s_max = sat.area_range[1]

        fig = Figure(figsize=(self.width / self._dpi, self.height / self._dpi), dpi=self._dpi)
        self._fig = fig
        self._canvas = FigureCanvasAgg(fig)
        self._background = None
        self._bg_limits: Any = None
        fig.patch.set_facecolor("white")
        self._title = fig.suptitle("", fontsize=11, y=0.975, animated=True)
        gs = fig.add_gridspec(
            1,
            3,
            width_ratios=[1.2, 0.85, 1.2],
            left=0.0,
            right=0.985,
            bottom=0.11,
            top=0.85,
            wspace=0.22,
        )

        # -- left: 3D view in the inertial frame (no panes: the inertial axes are drawn)
        ax3 = fig.add_subplot(gs[0, 0], projection="3d", computed_zorder=False)
        self._ax3 = ax3
        lim = 1.05 * r
        self._lim = lim
        ax3.set_xlim(-lim, lim)
        ax3.set_ylim(-lim, lim)
        ax3.set_zlim(-lim, lim)
        ax3.set_box_aspect((1.0, 1.0, 1.0), zoom=1.25)
        ax3.view_init(elev=_ELEV, azim=_AZIM)
        ax3.set_proj_type("ortho")  # _paint_order assumes a parallel projection
        e, a = math.radians(_ELEV), math.radians(_AZIM)
        self._eye = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
        ax3.set_axis_off()
        ax3.text2D(
            0.5,
            1.02,
            "attitude (inertial frame)",
            transform=ax3.transAxes,
            fontsize=9,
            ha="center",
            va="bottom",
        )
        axes_segs = []
        for k, name in enumerate("xyz"):
            e = np.zeros(3)
            e[k] = lim
            axes_segs.append(np.array([-e, e]))
            ax3.text(*(1.08 * e), f"${name}_i$", color="0.35", fontsize=8, ha="center")
        ax3.add_collection3d(
            Line3DCollection(axes_segs, colors="0.55", linewidths=0.6, linestyles="--"),
            autolim=False,
        )
        fig.text(
            0.005,
            0.01,
            "3D: hull gold, panels blue, orange arrows on the solar-cell side (panel normal), "
            "body axes $x_b$ $y_b$ $z_b$ red/green/blue, inertial axes dashed.   "
            "Silhouette: view from +v.",
            fontsize=6.5,
            color="0.3",
            va="bottom",
        )
        # The faces are painted by _paint_order (mplot3d's mean-depth sort gets flush
        # panels wrong): a 2D collection in the 3D axes' projected data coordinates,
        # attached to the figure (not the 3D axes, which would try to project it).
        self._faces3d = PolyCollection(
            [np.zeros((3, 2))],
            edgecolors="k",
            linewidths=0.5,
            animated=True,
            transform=ax3.transData,
        )
        fig.add_artist(self._faces3d)
        self._body_axes = Line3DCollection(
            [np.zeros((2, 3))] * 3,
            colors=["tab:red", "tab:green", "tab:blue"],
            linewidths=1.3,
            animated=True,
        )
        self._cells = Line3DCollection([], colors=_CELL_RGB, linewidths=1.3, animated=True)
        self._v_arrow = Line3DCollection([], colors=_V_RGB, linewidths=2.0, animated=True)
        self._sun_arrow = Line3DCollection([], colors=_SUN_RGB, linewidths=2.0, animated=True)
        for col in (self._body_axes, self._cells, self._v_arrow, self._sun_arrow):
            ax3.add_collection3d(col, autolim=False)
        self._v_label = ax3.text(
            0, 0, 0, "v", color=_V_RGB, fontsize=10, weight="bold", animated=True
        )
        self._sun_label = ax3.text(
            0, 0, 0, "Sun", color=_SUN_RGB, fontsize=9, weight="bold", animated=True
        )
        self._info3d = ax3.text2D(
            0.03,
            0.0,
            "",
            transform=ax3.transAxes,
            fontsize=7,
            va="bottom",
            color="0.2",
            family="monospace",
            animated=True,
        )

        # -- middle: silhouette seen by the flow
        ax2 = fig.add_subplot(gs[0, 1])
        self._ax2 = ax2
        half = 1.05 * r * _CM
        ax2.set_xlim(-half, half)
        ax2.set_ylim(-half, half)
        ax2.set_aspect("equal")
        ax2.set_title("silhouette seen by the flow", fontsize=9)
        ax2.set_xlabel("cm, in the plane ⊥ v (up: $z_i$)", fontsize=7.5)
        ax2.tick_params(labelsize=7)
        ax2.grid(True, lw=0.3, alpha=0.5)
        self._sil = PolyCollection(
            [np.zeros((3, 2))], edgecolors="k", linewidths=0.4, animated=True
        )
        ax2.add_collection(self._sil, autolim=False)
        self._sil_text = ax2.text(
            0.5,
            0.03,
            "",
            transform=ax2.transAxes,
            ha="center",
            va="bottom",
            fontsize=10,
            weight="bold",
            animated=True,
            bbox={"boxstyle": "round", "fc": "white", "ec": "0.7", "alpha": 0.85},
        )

        # -- right: S_eff and S_d histories
        ax1 = fig.add_subplot(gs[0, 2])
        self._ax1 = ax1
        ax1.set_xlabel("time [s]", fontsize=8)
        ax1.set_ylabel("area [cm²]", fontsize=8)
        ax1.tick_params(labelsize=7)
        ax1.grid(True, lw=0.3, alpha=0.6)
        (self._l_sd,) = ax1.plot(
            [], [], color="k", ls="--", lw=1.2, label="$S_d$ (reference)", animated=True
        )
        (self._l_seff,) = ax1.plot(
            [], [], color="tab:blue", lw=1.5, label="$S_{eff}$", animated=True
        )
        self._t_line = ax1.axvline(0.0, color="0.5", lw=0.8, ls=":", animated=True)
        (self._dot,) = ax1.plot([], [], "o", color="tab:blue", ms=4, animated=True)
        ax1.legend(
            loc="lower center",
            bbox_to_anchor=(0.5, 1.0),
            ncols=2,
            fontsize=8,
            frameon=False,
            borderaxespad=0.1,
        )
        self._err_text = ax1.text(
            0.02,
            0.02,
            "",
            transform=ax1.transAxes,
            fontsize=7.5,
            va="bottom",
            family="monospace",
            animated=True,
            bbox={"boxstyle": "round", "fc": "white", "ec": "0.7", "alpha": 0.85},
        )
        ax1.set_xlim(0.0, _MIN_T_SPAN)
        ax1.set_ylim(0.0, 1.1 * self._s_max * _CM2)

        # drawing order of the per-frame artists
        self._animated: list[Any] = [
            self._title,
            self._faces3d,
            self._body_axes,
            self._cells,
            self._v_arrow,
            self._sun_arrow,
            self._v_label,
            self._sun_label,
            self._info3d,
            self._sil,
            self._sil_text,
            self._l_sd,
            self._l_seff,
            self._t_line,
            self._dot,
            self._err_text,
        ]

    # ------------------------------------------------------------------ per-frame updates
    def _update_3d(
        self, sat: Satellite, rot: np.ndarray, v: np.ndarray, sun: np.ndarray, pn: np.ndarray
    ) -> None:
        r, lim = self._radius, self._lim
        verts = [p @ rot.T for p in self._polys]
        normals = self._normals @ rot.T
        order = _paint_order(verts, normals, self._eye)
        colors = []
        for i in order:
            base = _PLATE_RGB if self._is_plate[i] else _HULL_RGB
            # plates are two-sided: shade by |n . light|; hull faces by their outward side
            c = normals[i] @ _LIGHT
            c = abs(c) if self._is_plate[i] else max(c, 0.0)
            colors.append(np.append(base * (0.6 + 0.4 * c), 1.0))
        self._faces_inertial = [verts[i] for i in order]  # projected in _draw (needs ax.M)
        self._faces3d.set_facecolor(colors)

        # body triad
        self._body_axes.set_segments(
            [np.array([np.zeros(3), 0.8 * r * rot[:, k]]) for k in range(3)]
        )
        # solar-cell side: short arrows along the panel normal on plates parallel to it
        pn_i = rot @ pn
        cell_segs: list[np.ndarray] = []
        for c_b, n_b, a, plate in zip(
            self._centroids, self._normals, self._areas, self._is_plate, strict=True
        ):
            if plate and abs(n_b @ pn) > 0.99:
                c_i = rot @ c_b
                length = max(0.45 * math.sqrt(a), 0.15 * r)
                cell_segs += _arrow_segments(c_i + length * pn_i, c_i, 0.3 * length)
        self._cells.set_segments(cell_segs)

        self._v_arrow.set_segments(_arrow_segments(1.3 * lim * v, 0.0 * v, 0.15 * lim))
        self._sun_arrow.set_segments(_arrow_segments(1.1 * lim * sun, 0.0 * sun, 0.13 * lim))
        self._v_label.set_position_3d(1.42 * lim * v)
        self._sun_label.set_position_3d(1.2 * lim * sun)
        cos_sun = float(pn_i @ sun)
        self._info3d.set_text(
            f"v^i   = [{v[0]:+.2f} {v[1]:+.2f} {v[2]:+.2f}]\n"
            f"Sun^i = [{sun[0]:+.2f} {sun[1]:+.2f} {sun[2]:+.2f}]\n"
            f"n·Sun = {cos_sun:+.2f}  (panel normal)"
        )

    def _update_silhouette(
        self, sat: Satellite, rot: np.ndarray, v: np.ndarray, s_now: float
    ) -> None:
        polys, _ = _project(self._polys, rot, v)
        verts = [p * _CM for p in polys]
        normals = self._normals @ rot.T
        colors = []
        for n_i, plate in zip(normals, self._is_plate, strict=True):
            base = _PLATE_RGB if plate else _HULL_RGB
            c = abs(n_i @ v)  # faces square to the flow look brighter
            colors.append(np.append(base * (0.6 + 0.4 * c), 1.0))
        order = _paint_order([p @ rot.T for p in self._polys], normals, v)  # far first
        self._sil.set_verts([verts[i] for i in order])
        self._sil.set_facecolor([colors[i] for i in order])
        self._sil_text.set_text(f"S_eff = {s_now * _CM2:.1f} cm²")

    def _update_history(
        self, t: np.ndarray, s_eff: np.ndarray, s_d: np.ndarray, s_now: float
    ) -> None:
        ax = self._ax1
        t_end = float(t[-1]) if t.size else 0.0
        t_span = _MIN_T_SPAN if t_end <= _MIN_T_SPAN else 20.0 * math.ceil(t_end / 20.0)
        t0 = float(min(t[0], 0.0)) if t.size else 0.0
        if ax.get_xlim() != (t0, t_span):
            ax.set_xlim(t0, t_span)
        finite = np.concatenate([s_eff[np.isfinite(s_eff)], s_d[np.isfinite(s_d)]])
        top = max(self._s_max, float(finite.max()) if finite.size else 0.0) * 1.1 * _CM2
        if ax.get_ylim() != (0.0, top):
            ax.set_ylim(0.0, top)
        self._l_seff.set_data(t, s_eff * _CM2)
        self._l_sd.set_data(t, s_d * _CM2)
        if t.size:
            self._t_line.set_xdata([t_end, t_end])
            self._t_line.set_visible(True)
            self._dot.set_data([t_end], [s_eff[-1] * _CM2])
            err = (s_d[-1] - s_eff[-1]) * _CM2
            rms = float(np.sqrt(np.nanmean((s_d - s_eff) ** 2))) * _CM2
            self._err_text.set_text(
                f"t         = {t_end:7.2f} s\n"
                f"S_d-S_eff = {err:+7.1f} cm²\n"
                f"RMS error = {rms:7.1f} cm²"
            )
        else:
            self._t_line.set_visible(False)
            self._dot.set_data([], [])
            self._err_text.set_text(f"no history yet\nS_eff = {s_now * _CM2:.1f} cm²")
