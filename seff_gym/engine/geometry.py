"""Satellite geometry: planar polygons, mass properties and the paper's CubeSat.

A :class:`Satellite` is a set of planar polygons (each a ``(k, 3)`` array of vertices
in metres, body axes, convex or not) plus its mass properties.  Polygons come in two
flavours:

* **faces of closed convex bodies** (``body[p] = k >= 0``): their vertex order is
  counter-clockwise about the *outward* normal.  A convex body's silhouette is the
  polygon bounded by its edges between faces turned towards the flow and faces turned
  away, so the area engine handles each such body as one polygon.  :class:`Box`
  produces these.
* **thin plates** (``body[p] = -1``): seen from both sides (solar panels, drag
  sails).  :class:`Plate` produces these, and :meth:`Satellite.from_polygons` treats
  every polygon as a plate by default, which is always exact (docs/physics.md "S_eff and its
  derivatives": the silhouette is the union of all faces' projections).

The paper's CubeSat (docs/physics.md "The CubeSat") is :func:`paper_cubesat`: a
10 x 10 x 15 cm hull of 2 kg with two 15 x 15 cm panels of 0.5 kg in the plane of the
hull's +x face.  Its inertia about the centre of mass reproduces the paper's Table 1,
diag(2.48, 0.90, 2.25)e-2 kg m^2.

The body origin is the geometric centre of the hull; the inertia is taken about the
centre of mass (S_eff does not depend on the origin).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from seff_gym.engine import area as _area
from seff_gym.engine import mesh_area
from seff_gym.engine.area_range import DEFAULT_N_DIRECTIONS, search_area_range
from seff_gym.engine.polygons import polygon_moments, polygon_normal_area
from seff_gym.io import load_data_file

__all__ = [
    "ENTRY_KINDS",
    "MAX_COORDINATE",
    "Box",
    "EngineEntry",
    "Plate",
    "Satellite",
    "paper_cubesat",
    "polygon_normal_area",
]

#: Relative tolerance on planarity: max distance to the polygon's plane / its size.
PLANARITY_TOL = 1e-6
#: Relative tolerance of the simplicity test: a vertex closer than this times the
#: polygon's size to a non-adjacent edge makes the polygon non-simple.
SIMPLICITY_TOL = 1e-9
#: Largest distance of a vertex from the body origin along any axis [m]. A kilometre
#: holds the largest structure in orbit (the ISS spans 109 m) with room to spare, and keeps
#: the engine's products of coordinates (areas, moments) far inside the float range: at
#: 1e100 m they overflow and S_eff came out as 0.
MAX_COORDINATE = 1e3
#: The compiled single-direction entries of the engines (:class:`EngineEntry`): the polygon
#: engine's :func:`~seff_gym.engine.area.eval_one` (with its region grid), its
#: :func:`~seff_gym.engine.area.eval_one_scan` (without: the same results for a satellite
#: that never shows more than ``grid_min`` regions) and the mesh engine's
#: :func:`~seff_gym.engine.mesh_area.mesh_eval_one`.
ENTRY_KINDS = ("grid", "scan", "mesh")
#: Largest satellite file read [bytes].
MAX_FILE_BYTES = 16 * 2**20
#: Most numbers a satellite description may hold once YAML aliases are expanded.
MAX_VALUES = 2_000_000
#: File suffixes read as triangle meshes (through trimesh) by :meth:`Satellite.from_file`.
MESH_SUFFIXES = (".stl", ".obj", ".ply", ".glb", ".gltf", ".off")
#: Most mesh faces :meth:`Satellite.from_mesh` turns into polygons (by default).
MESH_POLYGON_LIMIT = 20_000
#: The S_eff engines a satellite evaluates with (:attr:`Satellite.engine`): the polygon
#: engine (:mod:`seff_gym.engine.area`) or, for a satellite built from a mesh, the mesh
#: engine (:mod:`seff_gym.engine.mesh_area`), whose cost grows with the silhouette's
#: outline rather than with the face count.
ENGINES = ("polygon", "mesh")
#: ``engine="auto"`` takes the mesh engine for meshes of more faces than this. Measured on
#: the gallery (S, G, G' for one direction, from Python): 6u-wings (16 faces) 11 us with the
#: polygon engine against 16 us with the mesh engine, 3u-drag-sail (64) 35 against 40 us,
#: 12u-dish (288, deep self-shadowing) 1,110 against 32 us.
MESH_ENGINE_MIN_FACES = 64


def _real_array(value: Any, name: str) -> np.ndarray:
    """``value`` as a float array, if it is a number or nested lists of numbers.

    Strings (even numeric ones) and booleans are refused: in a file they are typos.
    """
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in "iuf":
            raise ValueError(f"{name}: must be numeric, got an array of dtype {value.dtype}")
        return value.astype(float)
    stack = [value]
    while stack:
        item = stack.pop()
        if isinstance(item, (list, tuple)):
            stack.extend(item)
        elif isinstance(item, np.ndarray):
            stack.append(item.tolist())
        elif isinstance(item, (bool, np.bool_)) or not isinstance(item, (int, float, np.number)):
            raise ValueError(f"{name}: expected numbers, got {item!r} ({type(item).__name__})")
    try:
        return np.array(value, dtype=float)
    except ValueError as exc:  # ragged nesting
        raise ValueError(f"{name}: not a regular array of numbers ({exc})") from None


def _real(value: Any, name: str) -> float:
    """A single real number (not a string or a bool)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.number)):
        raise ValueError(f"{name}: expected a number, got {value!r} ({type(value).__name__})")
    return float(value)


def _self_intersection(v: np.ndarray, n: np.ndarray, size: float) -> tuple[int, int] | None:
    """A pair of non-adjacent edges of the planar polygon ``v`` (normal ``n``) that meet.

    Edges i (v[i] -> v[i+1]) and j meet if each one's end points are not strictly on the
    same side of the other's line (a dead band of SIMPLICITY_TOL * size) and, for collinear
    edges, their extents overlap. Returns None for a simple polygon.
    """
    k = v.shape[0]
    if k < 4:
        return None
    helper = np.eye(3)[int(np.argmin(np.abs(n)))]
    e1 = np.cross(n, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    p = np.stack([(v - v[0]) @ e1, (v - v[0]) @ e2], axis=1)
    a, b = p, np.roll(p, -1, axis=0)
    d = b - a
    tol = SIMPLICITY_TOL * size

    def side(o, dvec, q):  # signed distance of points q from the line o + t dvec
        length = np.linalg.norm(dvec, axis=-1)
        cr = dvec[..., 0] * (q[..., 1] - o[..., 1]) - dvec[..., 1] * (q[..., 0] - o[..., 0])
        return np.where(np.abs(cr) <= tol * length, 0.0, np.sign(cr))

    for i in range(k - 2):
        j = np.arange(i + 2, k if i > 0 else k - 1)  # skip i-1, i, i+1 (cyclic)
        if j.size == 0:
            continue
        s1 = side(a[i], d[i], a[j]) * side(a[i], d[i], b[j])
        s2 = side(a[j], d[j], a[i]) * side(a[j], d[j], b[i])
        lo_i, hi_i = np.minimum(a[i], b[i]) - tol, np.maximum(a[i], b[i]) + tol
        lo_j, hi_j = np.minimum(a[j], b[j]), np.maximum(a[j], b[j])
        boxes = np.all((lo_j <= hi_i) & (hi_j >= lo_i), axis=1)
        hit = np.flatnonzero((s1 <= 0) & (s2 <= 0) & boxes)
        if hit.size:
            return i, int(j[hit[0]])
    return None


def _check_polygon(vertices: Any, name: str) -> np.ndarray:
    """Validate one polygon and return it as a float (k, 3) array."""
    v = _real_array(vertices, f"{name}: vertices")
    if v.ndim != 2 or v.shape[1] != 3:
        raise ValueError(f"{name}: vertices must have shape (k, 3), got {v.shape}")
    if v.shape[0] < 3:
        raise ValueError(f"{name}: needs at least 3 vertices, got {v.shape[0]}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name}: vertices contain NaN or inf")
    reach = float(np.max(np.abs(v)))
    if reach > MAX_COORDINATE:
        raise ValueError(
            f"{name}: a vertex coordinate is {reach:.3g} m, beyond MAX_COORDINATE = "
            f"{MAX_COORDINATE:g} m (are the units metres?)"
        )
    n, area = polygon_normal_area(v)
    size = float(np.max(np.linalg.norm(v - v.mean(axis=0), axis=1)))
    if area <= (1e-12 * size) ** 2 or size == 0.0:
        raise ValueError(f"{name}: zero area (degenerate or collinear vertices)")
    dist = np.abs((v - v.mean(axis=0)) @ n)
    if dist.max() > PLANARITY_TOL * size:
        raise ValueError(
            f"{name}: not planar (a vertex lies {dist.max():.3g} m off the polygon's plane, "
            f"tolerance {PLANARITY_TOL * size:.3g} m)"
        )
    pair = _self_intersection(v, n, size)
    if pair is not None:
        raise ValueError(
            f"{name}: not simple (edges {pair[0]} and {pair[1]} meet); a self-intersecting "
            "polygon has no well-defined area: split it into simple polygons"
        )
    return v


def _check_mass(mass: float, name: str) -> float:
    m = _real(mass, name)
    if not np.isfinite(m) or m < 0.0:
        raise ValueError(f"{name}: mass must be finite and >= 0, got {mass!r}")
    return m


@dataclass(frozen=True)
class Box:
    """Uniform solid box, axis-aligned in body axes: a closed body of six faces.

    Parameters
    ----------
    size : (3,) edge lengths along body x, y, z [m].
    mass : kg (uniform density).
    center : (3,) centre [m].
    """

    size: Sequence[float]
    mass: float = 0.0
    center: Sequence[float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        size = _real_array(self.size, "Box.size")
        if size.shape != (3,) or not np.all(np.isfinite(size)) or np.any(size <= 0):
            raise ValueError(f"Box.size must be three positive lengths, got {self.size!r}")
        center = _real_array(self.center, "Box.center")
        if center.shape != (3,) or not np.all(np.isfinite(center)):
            raise ValueError(f"Box.center must be a finite 3-vector, got {self.center!r}")
        _check_mass(self.mass, "Box.mass")

    def polygons(self) -> list[np.ndarray]:
        """The six faces, counter-clockwise about their outward normals."""
        h = 0.5 * np.asarray(self.size, dtype=float)
        c = np.asarray(self.center, dtype=float)
        faces = []
        for axis in range(3):
            a, b = (axis + 1) % 3, (axis + 2) % 3
            for sign in (1.0, -1.0):
                quad = []
                # corners in the (a, b) plane, CCW about +axis for sign=+1
                for sa, sb in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                    p = np.zeros(3)
                    p[axis] = sign * h[axis]
                    p[a] = sa * h[a]
                    p[b] = sb * h[b] * sign  # mirror the winding for the -axis face
                    quad.append(c + p)
                faces.append(np.array(quad))
        return faces

    def inertia_about(self, point: np.ndarray) -> np.ndarray:
        """Inertia tensor about ``point`` [kg m^2] (parallel-axis theorem)."""
        a, b, c = np.asarray(self.size, dtype=float)
        i_c = self.mass / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
        return i_c + _parallel_axis(self.mass, np.asarray(self.center, float) - point)


@dataclass(frozen=True)
class Plate:
    """Uniform thin planar plate (any simple polygon), seen from both sides.

    Parameters
    ----------
    vertices : (k, 3) corners [m], in order around the boundary.
    mass : kg (uniform areal density).
    """

    vertices: Any
    mass: float = 0.0

    def __post_init__(self) -> None:
        _check_polygon(self.vertices, "Plate.vertices")
        _check_mass(self.mass, "Plate.mass")

    def polygons(self) -> list[np.ndarray]:
        return [np.asarray(self.vertices, dtype=float)]

    def centroid(self) -> np.ndarray:
        m0, m1, _ = polygon_moments(np.asarray(self.vertices, dtype=float))
        return m1 / m0

    def inertia_about(self, point: np.ndarray) -> np.ndarray:
        v = np.asarray(self.vertices, dtype=float) - point
        m0, _, m2 = polygon_moments(v)
        if self.mass == 0.0:
            return np.zeros((3, 3))
        second = m2 * (self.mass / m0)  # integral of r r^T dm
        return np.trace(second) * np.eye(3) - second


def _parallel_axis(mass: float, d: np.ndarray) -> np.ndarray:
    return mass * (float(d @ d) * np.eye(3) - np.outer(d, d))


@dataclass(frozen=True, eq=False)
class Satellite:
    """A polyhedral satellite: planar polygons in body axes plus mass properties.

    Build one with :meth:`from_polygons`, :meth:`from_parts`, :meth:`from_file` or
    :func:`paper_cubesat`; S_eff and its derivatives are methods added by
    :mod:`seff_gym.engine.area` (``effective_area``, ``area_jacobian``, ...).

    Attributes
    ----------
    polygons : tuple of (k, 3) arrays [m].
    body : (P,) int, the closed convex body polygon p is a face of (outward vertex
        order), or -1 for a two-sided plate.
    inertia : (3, 3) inertia about the centre of mass [kg m^2], or None if unknown.
    mass : total mass [kg] (0 when the inertia was given directly).
    center_of_mass : (3,) [m].
    panel_normal : (3,) unit solar-panel normal in body axes (docs/physics.md: default +x_b).
    mesh : the triangle mesh the polygons were made from
        (:class:`~seff_gym.engine.mesh.MeshGeometry`, :meth:`from_mesh`), or None.
    engine : ``"polygon"`` or ``"mesh"`` (:data:`ENGINES`): which exact engine evaluates
        S_eff, its derivatives and centroid, here and in the environments' compiled step.
        Both give the same figures to rounding (1e-15 relative on the gallery); ``"mesh"``
        needs ``mesh``.
    """

    polygons: tuple[np.ndarray, ...]
    body: np.ndarray
    inertia: np.ndarray | None = None
    mass: float = 0.0
    center_of_mass: np.ndarray = field(default_factory=lambda: np.zeros(3))
    panel_normal: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))
    mesh: Any = None
    engine: str = "polygon"

    def __post_init__(self) -> None:
        if len(self.polygons) == 0:
            raise ValueError("polygons: a satellite needs at least one polygon")
        polys = tuple(_check_polygon(p, f"polygons[{i}]") for i, p in enumerate(self.polygons))
        object.__setattr__(self, "polygons", polys)
        body = np.asarray(self.body, dtype=np.int64).reshape(-1)
        if body.shape != (len(polys),):
            raise ValueError(f"body: needs one id per polygon ({len(polys)}), got {body.shape}")
        object.__setattr__(self, "body", body)
        for k in np.unique(body[body >= 0]):
            _check_convex_body([polys[i] for i in np.flatnonzero(body == k)], int(k))
        if self.inertia is not None:
            object.__setattr__(self, "inertia", check_inertia(self.inertia))
        pn = _real_array(self.panel_normal, "panel_normal")
        if pn.shape != (3,) or not np.all(np.isfinite(pn)) or np.linalg.norm(pn) == 0:
            raise ValueError(f"panel_normal must be a non-zero finite 3-vector, got {pn!r}")
        object.__setattr__(self, "panel_normal", pn / np.linalg.norm(pn))
        object.__setattr__(self, "center_of_mass", np.asarray(self.center_of_mass, float))
        if self.engine not in ENGINES:
            raise ValueError(f"engine must be one of {ENGINES}, got {self.engine!r}")
        if self.engine == "mesh" and self.mesh is None:
            raise ValueError("engine='mesh' needs the satellite's mesh (build it with from_mesh)")

    # ------------------------------------------------------------------ cached
    # functools.cached_property stores into the instance __dict__ directly, so it works on
    # this frozen dataclass; every derived value of the (immutable) shape is cached so.
    @cached_property
    def area_range(self) -> tuple[float, float]:
        """``(S_min, S_max)`` [m^2] over all flow directions, computed once.

        See :func:`seff_gym.engine.area_range.achievable_area_range`; paper CubeSat:
        (1.000e-2, 6.0833e-2) m^2.
        """
        return search_area_range(self, DEFAULT_N_DIRECTIONS)

    @cached_property
    def engine_entry(self) -> EngineEntry:
        """Which compiled entry of its engine evaluates this satellite, and the packed
        geometry and scratch sizes that entry takes (:class:`EngineEntry`)."""
        if self.engine == "mesh":
            k = self.mesh.kernel_arrays
            return EngineEntry("mesh", k.fbuf, k.ibuf, 0.0, _area.RESULT_SIZE, k.scratch.size)
        fgeo, igeo, tol, fwork, iwork = _area.packed(self)
        kind = "grid" if _area.may_use_grid(igeo) else "scan"
        return EngineEntry(kind, fgeo, igeo, tol, fwork.shape[0], iwork.shape[0])

    @cached_property
    def kernel_buffers(self) -> _area.KernelBuffers:
        """The packed geometry and scratch of the area kernels
        (:func:`seff_gym.engine.area.packed`)."""
        return _area.pack_buffers(self)

    # ------------------------------------------------------------------ S_eff
    def effective_area(self, v_body: Any) -> float | np.ndarray:
        """S_eff [m^2] seen along ``v_body`` ((3,) or (N, 3)); see :mod:`seff_gym.engine.area`."""
        if self.engine == "mesh":
            return mesh_area.mesh_effective_area(self.mesh, v_body)
        return _area.effective_area(self, v_body)

    def area_jacobian(self, v_body: Any) -> np.ndarray:
        """G with S' = G w (docs/physics.md); see :func:`seff_gym.engine.area.area_jacobian`."""
        if self.engine == "mesh":
            return mesh_area.mesh_area_jacobian(self.mesh, v_body)
        return _area.area_jacobian(self, v_body)

    def area_jacobian_rate(self, v_body: Any, w: Any) -> np.ndarray:
        """G' along body rate ``w``; see :func:`seff_gym.engine.area.area_jacobian_rate`."""
        if self.engine == "mesh":
            return mesh_area.mesh_area_jacobian_rate(self.mesh, v_body, w)
        return _area.area_jacobian_rate(self, v_body, w)

    def area_derivatives(self, v_body: Any, w: Any) -> tuple[Any, np.ndarray, np.ndarray]:
        """(S, G, G') in one pass; see :func:`seff_gym.engine.area.area_derivatives`."""
        if self.engine == "mesh":
            return mesh_area.mesh_area_derivatives(self.mesh, v_body, w)
        return _area.area_derivatives(self, v_body, w)

    def silhouette_centroid(self, v_body: Any) -> np.ndarray:
        """Silhouette centroid [m], body axes; see
        :func:`seff_gym.engine.area.silhouette_centroid`."""
        if self.engine == "mesh":
            return mesh_area.mesh_silhouette_centroid(self.mesh, v_body)
        return _area.silhouette_centroid(self, v_body)

    def visibility_mode(self, v_body: Any) -> int | np.ndarray:
        """Face-visibility mode id; see :func:`seff_gym.engine.area.visibility_mode` (the
        mesh engine's: :func:`seff_gym.engine.mesh_area.mesh_visibility_mode`)."""
        if self.engine == "mesh":
            return mesh_area.mesh_visibility_mode(self.mesh, v_body)
        return _area.visibility_mode(self, v_body)

    # ------------------------------------------------------------------ builders
    @classmethod
    def from_polygons(
        cls,
        polygons: Iterable[Any],
        inertia: Any = None,
        *,
        body: Sequence[int] | None = None,
        panel_normal: Sequence[float] = (1.0, 0.0, 0.0),
    ) -> Satellite:
        """A satellite from raw polygons.

        Every polygon is a two-sided plate unless ``body[p] = k >= 0`` marks it as a
        face of closed convex body k (vertex order counter-clockwise about the outward
        normal; the faces of each body must close up and be convex, or ValueError).
        ``inertia`` (3, 3) about the centre of mass is optional: without it the
        satellite supports S_eff but not attitude dynamics.
        """
        polys = tuple(polygons)
        ids = np.full(len(polys), -1) if body is None else np.asarray(body)
        return cls(polys, ids, inertia=inertia, panel_normal=np.asarray(panel_normal, float))

    @classmethod
    def from_parts(
        cls,
        parts: Sequence[Box | Plate],
        *,
        extra_polygons: Sequence[Any] = (),
        inertia: Any = None,
        panel_normal: Sequence[float] = (1.0, 0.0, 0.0),
    ) -> Satellite:
        """A satellite from uniform boxes and plates; inertia computed unless given."""
        if len(parts) == 0 and len(extra_polygons) == 0:
            raise ValueError("parts: need at least one Box or Plate (or extra_polygons)")
        polys: list[np.ndarray] = []
        ids: list[int] = []
        n_bodies = 0
        for part in parts:
            if not isinstance(part, (Box, Plate)):
                raise ValueError(f"parts: expected Box or Plate, got {type(part).__name__}")
            p = part.polygons()
            polys += p
            if isinstance(part, Box):
                ids += [n_bodies] * len(p)
                n_bodies += 1
            else:
                ids += [-1] * len(p)
        polys += [np.asarray(p, float) for p in extra_polygons]
        ids += [-1] * len(extra_polygons)
        mass = float(sum(p.mass for p in parts))
        com = np.zeros(3)
        if mass > 0:
            centers = [
                np.asarray(p.center, float) if isinstance(p, Box) else p.centroid() for p in parts
            ]
            com = sum(p.mass * c for p, c in zip(parts, centers, strict=True)) / mass
            if inertia is None:
                inertia = sum(p.inertia_about(com) for p in parts)
        return cls(
            tuple(polys),
            np.array(ids),
            inertia=inertia,
            mass=mass,
            center_of_mass=com,
            panel_normal=np.asarray(panel_normal, float),
        )

    @classmethod
    def from_mesh(
        cls,
        path_or_mesh: Any,
        *,
        mass: float | None = None,
        inertia: Any = None,
        center_of_mass: Sequence[float] | None = None,
        density: float | None = None,
        units: str = "m",
        panel_normal: Sequence[float] = (1.0, 0.0, 0.0),
        max_faces: int = MESH_POLYGON_LIMIT,
        engine: str = "auto",
    ) -> Satellite:
        """A satellite from a triangle mesh: an OBJ, STL, PLY or glTF file, a trimesh
        object or a :class:`~seff_gym.engine.mesh.MeshGeometry` (needs the ``[mesh]``
        extra for files).

        Closed components are bodies (convex ones as closed convex bodies, the others as
        their faces), open components (panels, sails) two-sided sheets; the S_eff is
        exact, as the polygon engine's always is. Mass properties: ``mass``, ``inertia``
        and ``center_of_mass`` (CAD figures, about the centre of mass, body axes) or
        ``density`` [kg/m^3] for trimesh's mass properties of the closed parts; a partial
        set is a ValueError naming what is missing; none gives S_eff only. Meshes of up to
        ``max_faces`` faces. ``engine`` (:attr:`engine`): ``"polygon"``, ``"mesh"``, or
        ``"auto"``, the mesh engine beyond :data:`MESH_ENGINE_MIN_FACES` faces; the
        environments step with the satellite's engine.
        """
        from seff_gym.engine.mesh import satellite_mesh

        mesh_sat = satellite_mesh(
            path_or_mesh,
            mass=mass,
            inertia=inertia,
            center_of_mass=center_of_mass,
            density=density,
            units=units,
            panel_normal=panel_normal,
        )
        return mesh_sat.to_satellite(max_faces, engine)

    @classmethod
    def from_dict(cls, data: dict[str, Any], base: str | Path | None = None) -> Satellite:
        """A satellite from plain data (the schema of :meth:`from_file`); a ``mesh`` file
        is found relative to ``base`` (the geometry file's folder)."""
        if not isinstance(data, dict):
            raise ValueError("satellite file: top level must be a mapping")
        unknown = set(data) - {"parts", "polygons", "inertia", "panel_normal", "mesh"}
        if unknown:
            raise ValueError(f"satellite file: unknown keys {sorted(unknown)}")
        if "mesh" in data:
            return cls._from_mesh_entry(data, base)
        n_values = _count_values(data)
        if n_values > MAX_VALUES:
            raise ValueError(
                f"satellite file: {n_values} values once aliases are expanded, more than "
                f"MAX_VALUES = {MAX_VALUES}"
            )
        for key in ("parts", "polygons"):
            if not isinstance(data.get(key, []) or [], list):
                raise ValueError(f"{key}: expected a list, got {data[key]!r}")
        parts: list[Box | Plate] = []
        for i, item in enumerate(data.get("parts", []) or []):
            if not isinstance(item, dict) or len(item) != 1:
                raise ValueError(f"parts[{i}]: expected a mapping like {{box: {{...}}}}")
            ((kind, spec),) = item.items()
            if not isinstance(spec, dict):
                raise ValueError(f"parts[{i}] ({kind}): expected a mapping of fields, got {spec!r}")
            if kind not in ("box", "plate"):
                raise ValueError(f"parts[{i}]: unknown part kind {kind!r} (box, plate)")
            try:
                parts.append(Box(**spec) if kind == "box" else Plate(**spec))
            except (TypeError, ValueError) as exc:
                raise ValueError(f"parts[{i}] ({kind}): {exc}") from None
        return cls.from_parts(
            parts,
            extra_polygons=data.get("polygons", []) or [],
            inertia=data.get("inertia"),
            panel_normal=data.get("panel_normal", (1.0, 0.0, 0.0)),
        )

    @classmethod
    def _from_mesh_entry(cls, data: dict[str, Any], base: str | Path | None) -> Satellite:
        """The ``mesh:`` form of a geometry file (alone, or with ``panel_normal``)."""
        others = set(data) - {"mesh", "panel_normal"}
        if others:
            raise ValueError(
                f"satellite file: 'mesh' describes the whole satellite; remove {sorted(others)}"
            )
        spec = data["mesh"]
        if isinstance(spec, str):
            spec = {"file": spec}
        if not isinstance(spec, dict) or not isinstance(spec.get("file"), str):
            raise ValueError(
                "mesh: expected a file name or a mapping like {file: sat.stl, density: 2700}"
            )
        keys = {
            "file",
            "units",
            "mass",
            "inertia",
            "center_of_mass",
            "density",
            "max_faces",
            "engine",
        }
        unknown = set(spec) - keys
        if unknown:
            raise ValueError(f"mesh: unknown keys {sorted(unknown)} (known: {sorted(keys)})")
        file = Path(spec["file"])
        if not file.is_absolute() and base is not None:
            file = Path(base) / file
        kwargs = {k: spec[k] for k in keys - {"file"} if k in spec}
        try:
            return cls.from_mesh(
                file, panel_normal=data.get("panel_normal", (1.0, 0.0, 0.0)), **kwargs
            )
        except (TypeError, ValueError) as exc:
            raise ValueError(f"mesh: {exc}") from None

    @classmethod
    def from_file(cls, path: str | Path) -> Satellite:
        """Load a satellite from a YAML or JSON file.

        Schema (lengths in metres, masses in kg)::

            parts:                       # uniform solids and plates (mass model)
              - box: {size: [0.1, 0.1, 0.15], mass: 2.0, center: [0, 0, 0]}
              - plate: {vertices: [[0.05, 0.05, -0.075], ...], mass: 0.5}
            polygons: [[[x, y, z], ...], ...]   # optional massless two-sided polygons
            inertia: [[Ixx, Ixy, Ixz], ...]     # optional override about the CoM
            panel_normal: [1, 0, 0]             # optional, solar-panel normal

        or, for a CAD mesh (:meth:`from_mesh`; the file relative to this one)::

            mesh: {file: sat.stl, units: mm, mass: 12.0, center_of_mass: [0, 0, 0],
                   inertia: [[...], ...]}       # or density: 2700 instead of the three
            panel_normal: [1, 0, 0]

        A mesh file itself (``.stl``, ``.obj``, ``.ply``, ``.glb``, ``.gltf``) loads as
        :meth:`from_mesh` with no mass properties (S_eff only).
        """
        path = Path(path)
        if path.suffix.lower() in MESH_SUFFIXES:
            return cls.from_mesh(path)
        data = load_data_file(path, MAX_FILE_BYTES, "MAX_FILE_BYTES")
        try:
            return cls.from_dict(data, base=path.parent)
        except ValueError as exc:
            raise ValueError(f"{path}: {exc}") from None

    # ------------------------------------------------------------------ helpers
    @property
    def n_polygons(self) -> int:
        return len(self.polygons)

    @property
    def size(self) -> float:
        """Diameter of the vertex cloud [m] (the length scale of tolerances)."""
        v = np.concatenate(self.polygons)
        return float(np.max(np.linalg.norm(v - v.mean(axis=0), axis=1)) * 2.0)

    def scaled(self, factor: float) -> Satellite:
        """The same shape scaled by ``factor`` (inertia scales by factor^2 at equal mass)."""
        inertia = None if self.inertia is None else self.inertia * factor**2
        return Satellite(
            tuple(p * factor for p in self.polygons),
            self.body.copy(),
            inertia=inertia,
            mass=self.mass,
            center_of_mass=self.center_of_mass * factor,
            panel_normal=self.panel_normal.copy(),
            mesh=None if self.mesh is None else self.mesh.scaled(factor),
            engine=self.engine,
        )

    def require_inertia(self) -> np.ndarray:
        """The inertia tensor, or a ValueError naming what is missing."""
        if self.inertia is None:
            raise ValueError(
                "satellite.inertia is None: give inertia= or build from parts with masses"
            )
        return self.inertia


class EngineEntry(NamedTuple):
    """A satellite's compiled single-direction engine entry (:data:`ENTRY_KINDS`) and its
    arguments: every entry is called as ``entry(v, w, need, fgeo, igeo, tol, fwork,
    iwork)`` with scratch ``fwork = zeros(n_fwork)``, ``iwork = zeros(n_iwork, int64)``
    and writes the same results (:func:`seff_gym.engine.area.eval_one`)."""

    kind: str
    fgeo: np.ndarray
    igeo: np.ndarray
    tol: float
    n_fwork: int
    n_iwork: int

    def scratch(self) -> tuple[np.ndarray, np.ndarray]:
        """Fresh ``(fwork, iwork)`` for one caller."""
        return np.zeros(self.n_fwork), np.zeros(self.n_iwork, np.int64)


def _count_values(data: Any) -> int:
    """Leaves (numbers, strings, ...) of nested lists and mappings, each alias counted in full.

    YAML aliases make shared objects: counting each object once (memoised by identity)
    keeps this linear in the document even when its expansion is exponential.
    """
    memo: dict[int, int] = {}

    def count(obj: Any, depth: int) -> int:
        if depth > 64:
            raise ValueError("satellite file: nested more than 64 levels deep")
        if not isinstance(obj, (list, dict)):
            return 1
        key = id(obj)
        if key not in memo:
            items = obj.values() if isinstance(obj, dict) else obj
            memo[key] = sum(count(x, depth + 1) for x in items)
        return memo[key]

    return count(data, 0)


def _check_convex_body(faces: list[np.ndarray], k: int) -> None:
    """Faces of body k must close up (every edge met once each way) and be convex."""
    pts = np.concatenate(faces)
    scale = float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))
    tol = 1e-9 * scale
    edges: dict[tuple[tuple[float, ...], tuple[float, ...]], int] = {}
    for f in faces:
        for a, b in zip(f, np.roll(f, -1, axis=0), strict=True):
            key = (tuple(np.round(a / tol)), tuple(np.round(b / tol)))
            edges[key] = edges.get(key, 0) + 1
    for (a, b), count in edges.items():
        if count != 1 or edges.get((b, a), 0) != 1:
            raise ValueError(
                f"body {k}: faces do not close up (an edge is not shared by exactly two "
                "faces with opposite directions); is the vertex order outward-CCW?"
            )
    for i, f in enumerate(faces):
        n, _ = polygon_normal_area(f)
        if np.max((pts - f[0]) @ n) > tol:
            raise ValueError(f"body {k}: not convex (a vertex lies outside face {i}'s plane)")


def check_inertia(inertia: Any) -> np.ndarray:
    i = _real_array(inertia, "inertia")
    if i.shape == (3,):
        i = np.diag(i)
    if i.shape != (3, 3) or not np.all(np.isfinite(i)):
        raise ValueError(f"inertia must be a finite (3, 3) matrix or 3 diagonal values: {i!r}")
    if not np.allclose(i, i.T, rtol=1e-9, atol=1e-15):
        raise ValueError("inertia must be symmetric")
    eig = np.linalg.eigvalsh(i)
    if eig.min() <= 0:
        raise ValueError(f"inertia must be positive definite (eigenvalues {eig})")
    a, b, c = np.sort(eig)
    if c > a + b + 1e-12 * c:
        raise ValueError(f"inertia violates the triangle inequality (eigenvalues {eig})")
    return i


def paper_cubesat(panel_normal: Sequence[float] = (1.0, 0.0, 0.0)) -> Satellite:
    """The paper's CubeSat as derived in docs/physics.md ("The CubeSat").

    Hull 10 x 10 x 15 cm (long axis body z), 2 kg; two 15 x 15 cm panels of 0.5 kg in
    the plane x = +5 cm, spanning y in [5, 20] cm and [-20, -5] cm, z in [-7.5, 7.5] cm.
    Inertia about the centre of mass: diag(2.479, 0.896, 2.250)e-2 kg m^2.

    ``panel_normal`` is the solar cells' normal; the paper does not state it, and with
    this geometry it is +x_b (default, cells on the face pointing away from the hull)
    or -x_b.
    """
    x = 0.05
    z = 0.075
    panels = [
        Plate([[x, y0, -z], [x, y1, -z], [x, y1, z], [x, y0, z]], mass=0.5)
        for y0, y1 in ((0.05, 0.20), (-0.20, -0.05))
    ]
    return Satellite.from_parts(
        [Box(size=(0.10, 0.10, 0.15), mass=2.0), *panels], panel_normal=panel_normal
    )
