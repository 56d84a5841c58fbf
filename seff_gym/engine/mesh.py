"""Triangle meshes (CAD exports) as satellite geometry for the exact mesh S_eff engine.

:class:`MeshGeometry` holds a validated triangle mesh: vertices (V, 3) [m], faces (F, 3)
(vertex ids), unit face normals, connected components (faces joined by shared edges)
with a closed/open flag each, and the edge table the area kernels read
(:mod:`seff_gym.engine.mesh_area`): one row per undirected edge, its two vertices, the
face that runs along it from the first vertex to the second, and the other face (if any)
with the sign of its run.

:func:`load_mesh` reads OBJ, STL, PLY and glTF/GLB files (or takes a ``trimesh`` object)
through `trimesh <https://trimesh.org>`_, the only module of the package that imports it
(lazily: ``pip install "seff-gym[mesh]"``). :func:`satellite_mesh` adds mass properties
and gives a :class:`MeshSatellite`, which has the S_eff interface of
:class:`~seff_gym.engine.geometry.Satellite`.

Conventions
-----------
* A face's normal follows the right-hand rule on its vertex order. A *closed* component
  (every edge shared by exactly two of its faces) must be consistently wound (each edge
  run once each way), normals outward for the mass properties; the area does not depend
  on the side they point to.
* An *open* component (a component with a boundary edge: solar panels, sails) is a
  double-sided sheet; its winding may be inconsistent.
* Vertices with identical coordinates are merged within each part of a file (STL stores
  each triangle's corners separately), never across parts: parts that touch (a panel flush
  with the hull) stay separate components.

The area engine treats every face as double-sided, which is exact for closed bodies too
(a closed surface covers its own silhouette twice): see :mod:`seff_gym.engine.mesh_area`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit

from seff_gym.engine import mesh_area
from seff_gym.engine.geometry import (
    ENGINES,
    MAX_COORDINATE,
    MESH_ENGINE_MIN_FACES,
    Satellite,
    check_inertia,
)
from seff_gym.engine.intersection import first_self_intersection
from seff_gym.engine.mesh_area import (
    EDGE_A,
    EDGE_B,
    EDGE_FACE1,
    EDGE_FACE2,
    EDGE_FACE2_SIGN,
    EDGE_SIZE,
)

__all__ = [
    "DEGENERATE_TOL",
    "EDGE_A",
    "EDGE_B",
    "EDGE_FACE1",
    "EDGE_FACE2",
    "EDGE_FACE2_SIGN",
    "EDGE_SIZE",
    "MAX_FACES",
    "MAX_FILE_BYTES",
    "UNITS",
    "MeshGeometry",
    "MeshSatellite",
    "box_mesh",
    "load_mesh",
    "paper_cubesat_mesh",
    "satellite_mesh",
]

#: Most faces a mesh may have (``max_faces=`` raises or lowers it per call).
MAX_FACES = 5_000_000
#: Largest mesh file read [bytes] (``max_bytes=`` per call).
MAX_FILE_BYTES = 512 * 2**20
#: A face is degenerate when twice its area is at most this times its longest edge squared
#: (repeated or collinear corners: a sliver of aspect ratio 1e12 or worse).
DEGENERATE_TOL = 1e-12
#: Length units of a file: metres per unit.
UNITS: dict[str, float] = {
    "m": 1.0,
    "cm": 1e-2,
    "mm": 1e-3,
    "um": 1e-6,
    "km": 1e3,
    "in": 0.0254,
    "ft": 0.3048,
}

#: Faces named in an error message at most.
_SHOWN = 5


def _shown(ids: np.ndarray) -> str:
    """The first few ids of ``ids``, for an error message."""
    head = ", ".join(str(int(i)) for i in ids[:_SHOWN])
    return head + (f", ... ({ids.size} in all)" if ids.size > _SHOWN else "")


@njit(cache=True)
def _face_components(n_faces, face1, face2):
    """Component id (0, 1, ...) of each face: faces joined by the edges (face1[i], face2[i])."""
    parent = np.arange(n_faces)
    for i in range(face1.shape[0]):
        a, b = face1[i], face2[i]
        while parent[a] != a:  # find with path halving
            parent[a] = parent[parent[a]]
            a = parent[a]
        while parent[b] != b:
            parent[b] = parent[parent[b]]
            b = parent[b]
        if a != b:
            parent[max(a, b)] = min(a, b)
    label = np.full(n_faces, -1)
    n = 0
    for f in range(n_faces):
        r = f
        while parent[r] != r:
            r = parent[r]
        if label[r] < 0:
            label[r] = n
            n += 1
        label[f] = label[r]
    return label


@dataclass(frozen=True, eq=False)
class MeshGeometry:
    """A validated triangle mesh [m] in body axes; build it with :meth:`from_arrays` or
    :func:`load_mesh`.

    Attributes
    ----------
    vertices : (V, 3) float64 [m].
    faces : (F, 3) int64 vertex ids, normal by the right-hand rule.
    name : where the mesh came from (file name), used in error messages.
    normals : (F, 3) unit face normals.
    areas : (F,) face areas [m^2].
    component : (F,) component id of each face (faces joined by shared edges).
    closed : (C,) True for a closed component (every edge shared by two of its faces).
    edges : (E, :data:`EDGE_SIZE`) int32 edge table (columns :data:`EDGE_A`, ...).
    non_manifold : number of edges shared by more than two faces (0 unless allowed; such an
        edge has several rows, each of at most two of its faces).
    """

    vertices: np.ndarray
    faces: np.ndarray
    name: str = "mesh"
    normals: np.ndarray = field(init=False, repr=False)
    areas: np.ndarray = field(init=False, repr=False)
    component: np.ndarray = field(init=False, repr=False)
    closed: np.ndarray = field(init=False, repr=False)
    edges: np.ndarray = field(init=False, repr=False)
    non_manifold: int = field(init=False, default=0)
    allow_non_manifold: bool = field(default=False, repr=False)
    max_faces: int = field(default=MAX_FACES, repr=False)

    def __post_init__(self) -> None:
        v, f = _check_arrays(self.vertices, self.faces, self.name, self.max_faces)
        normals, areas = _face_normals(v, f, self.name)
        edges, face1, face2, n_bad = _edge_table(f, v.shape[0], self.name, self.allow_non_manifold)
        component = _face_components(f.shape[0], face1, face2)
        n_comp = int(component.max()) + 1
        open_edge = edges[:, EDGE_FACE2] < 0
        closed = np.ones(n_comp, bool)
        closed[component[edges[open_edge, EDGE_FACE1]]] = False
        if n_bad:  # a component with a non-manifold edge is no closed surface
            closed[np.unique(component[_non_manifold_faces(f, v.shape[0])])] = False
        same_way = edges[:, EDGE_FACE2_SIGN] > 0
        bad = np.flatnonzero(same_way & closed[component[edges[:, EDGE_FACE1]]])
        if bad.size:
            e = edges[bad[0]]
            raise ValueError(
                f"{self.name}: inconsistent winding in closed component "
                f"{int(component[e[EDGE_FACE1]])}: faces {int(e[EDGE_FACE1])} and "
                f"{int(e[EDGE_FACE2])} both run along edge ({int(e[EDGE_A])}, {int(e[EDGE_B])}) "
                f"from vertex {int(e[EDGE_A])} to {int(e[EDGE_B])} ({bad.size} such edges); "
                "a closed surface needs every edge run once each way (normals all outward: "
                "trimesh.repair.fix_winding can repair it)"
            )
        for name, value in (
            ("vertices", v),
            ("faces", f),
            ("normals", normals),
            ("areas", areas),
            ("component", component),
            ("closed", closed),
            ("edges", edges),
            ("non_manifold", n_bad),
        ):
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
            object.__setattr__(self, name, value)

    # ------------------------------------------------------------------ builders
    @classmethod
    def from_arrays(
        cls,
        vertices: Any,
        faces: Any,
        *,
        name: str = "mesh",
        allow_non_manifold: bool = False,
        max_faces: int = MAX_FACES,
    ) -> MeshGeometry:
        """A mesh from vertices (V, 3) [m] and faces (F, 3) (vertex ids), as given: vertices
        are not merged (faces share a vertex only through its id).

        ``allow_non_manifold``: accept edges shared by more than two faces (S_eff is exact
        for any triangle soup; only the mass properties need closed, manifold bodies).
        Raises ValueError naming ``name`` and the problem (see :func:`load_mesh`).
        """
        return cls(
            vertices, faces, name, allow_non_manifold=allow_non_manifold, max_faces=max_faces
        )

    # ------------------------------------------------------------------ derived
    @property
    def n_faces(self) -> int:
        return int(self.faces.shape[0])

    @property
    def n_vertices(self) -> int:
        return int(self.vertices.shape[0])

    @property
    def n_components(self) -> int:
        return int(self.closed.shape[0])

    @property
    def is_closed(self) -> bool:
        """True when every component is closed (a watertight mesh)."""
        return bool(np.all(self.closed))

    @property
    def size(self) -> float:
        """Diagonal of the bounding box [m]."""
        return float(np.linalg.norm(self.vertices.max(axis=0) - self.vertices.min(axis=0)))

    @cached_property
    def kernel_arrays(self) -> mesh_area.MeshArrays:
        """The arrays and scratch of the area kernels (:func:`mesh_area.pack_mesh`)."""
        return mesh_area.pack_mesh(self.vertices, self.faces, self.normals, self.edges)

    def component_faces(self, k: int) -> np.ndarray:
        """Faces (m, 3) of component k."""
        return self.faces[self.component == k]

    def scaled(self, factor: float) -> MeshGeometry:
        """The same mesh scaled by ``factor``."""
        return MeshGeometry(
            self.vertices * factor,
            self.faces,
            self.name,
            allow_non_manifold=self.allow_non_manifold,
            max_faces=self.max_faces,
        )

    # ------------------------------------------------------------------ S_eff
    def effective_area(self, v_body: Any) -> float | np.ndarray:
        """S_eff [m^2] along ``v_body`` ((3,) or (N, 3)): :func:`mesh_area.mesh_effective_area`."""
        return mesh_area.mesh_effective_area(self, v_body)

    def silhouette_centroid(self, v_body: Any) -> np.ndarray:
        """Silhouette centroid [m], body axes: :func:`mesh_area.mesh_silhouette_centroid`."""
        return mesh_area.mesh_silhouette_centroid(self, v_body)

    def area_jacobian(self, v_body: Any) -> np.ndarray:
        """G = dS/dw [m^2/rad]: :func:`mesh_area.mesh_area_jacobian`."""
        return mesh_area.mesh_area_jacobian(self, v_body)

    def area_jacobian_rate(self, v_body: Any, w: Any) -> np.ndarray:
        """G' along body rate ``w``: :func:`mesh_area.mesh_area_jacobian_rate`."""
        return mesh_area.mesh_area_jacobian_rate(self, v_body, w)

    def area_derivatives(self, v_body: Any, w: Any) -> tuple[Any, np.ndarray, np.ndarray]:
        """(S, G, G') in one pass: :func:`mesh_area.mesh_area_derivatives`."""
        return mesh_area.mesh_area_derivatives(self, v_body, w)


def _check_arrays(vertices: Any, faces: Any, name: str, max_faces: int):
    """Vertices as a finite float (V, 3) array and faces as int64 (F, 3) ids into them."""
    if isinstance(vertices, np.ndarray) and vertices.dtype.kind not in "iuf":
        raise ValueError(f"{name}: vertices must be numeric, got dtype {vertices.dtype}")
    try:  # copies: the mesh's arrays are made read-only, the caller's stay as they were
        v = np.array(vertices, dtype=np.float64, order="C", copy=True)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: vertices are not an array of numbers ({exc})") from None
    if v.ndim != 2 or v.shape[1] != 3:
        raise ValueError(f"{name}: vertices must have shape (V, 3), got {v.shape}")
    f = np.asarray(faces)
    if f.size == 0 or v.shape[0] == 0:
        raise ValueError(f"{name}: empty mesh (no faces)")
    if f.dtype.kind not in "iu":
        raise ValueError(f"{name}: faces must be integer vertex ids, got dtype {f.dtype}")
    if f.ndim != 2 or f.shape[1] != 3:
        raise ValueError(f"{name}: faces must have shape (F, 3) (triangles), got {f.shape}")
    if f.shape[0] > max_faces:
        raise ValueError(
            f"{name}: {f.shape[0]} faces, more than the limit max_faces = {max_faces} "
            "(decimate the mesh, or raise max_faces)"
        )
    f = np.array(f, dtype=np.int64, order="C", copy=True)
    out = np.flatnonzero((f < 0).any(axis=1) | (f >= v.shape[0]).any(axis=1))
    if out.size:
        raise ValueError(f"{name}: faces {_shown(out)} use vertex ids outside 0..{v.shape[0] - 1}")
    bad = np.flatnonzero(~np.isfinite(v).all(axis=1))
    if bad.size:
        raise ValueError(f"{name}: vertices {_shown(bad)} are NaN or inf")
    far = np.flatnonzero((np.abs(v) > MAX_COORDINATE).any(axis=1))
    if far.size:
        raise ValueError(
            f"{name}: vertices {_shown(far)} lie beyond MAX_COORDINATE = {MAX_COORDINATE:g} m "
            "(are the units right?)"
        )
    return v, f


def _face_normals(v: np.ndarray, f: np.ndarray, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Unit normals and areas of the faces; ValueError naming the degenerate ones."""
    p0, p1, p2 = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    cross = np.cross(p1 - p0, p2 - p0)
    twice = np.linalg.norm(cross, axis=1)
    longest = np.max(
        [np.sum((p1 - p0) ** 2, axis=1), np.sum((p2 - p1) ** 2, axis=1), np.sum((p0 - p2) ** 2, 1)],
        axis=0,
    )
    bad = np.flatnonzero(
        (f[:, 0] == f[:, 1])
        | (f[:, 1] == f[:, 2])
        | (f[:, 2] == f[:, 0])
        | ~(twice > 0.0)
        | (twice <= DEGENERATE_TOL * longest)
    )
    if bad.size:
        raise ValueError(
            f"{name}: degenerate faces {_shown(bad)} (zero area: repeated or collinear "
            "corners); remove them, e.g. with trimesh: "
            "mesh.update_faces(mesh.nondegenerate_faces())"
        )
    return cross / twice[:, None], 0.5 * twice


def _half_edges(f: np.ndarray, n_vertices: int):
    """(start, end, face, undirected key) of the 3F half-edges of the faces."""
    start = f.reshape(-1)
    end = f[:, [1, 2, 0]].reshape(-1)
    face = np.repeat(np.arange(f.shape[0]), 3)
    key = np.minimum(start, end) * n_vertices + np.maximum(start, end)
    return start, end, face, key


def _non_manifold_faces(f: np.ndarray, n_vertices: int) -> np.ndarray:
    """Faces on an edge shared by more than two faces."""
    _, _, face, key = _half_edges(f, n_vertices)
    _, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
    return face[counts[inverse] > 2]


def _edge_table(f: np.ndarray, n_vertices: int, name: str, allow_non_manifold: bool):
    """The edge table (see the EDGE_* columns) and the face pairs that join components.

    Returns (edges, face1, face2, number of non-manifold edges); face1[i], face2[i] are the
    faces of each shared edge row.
    """
    start, end, face, key = _half_edges(f, n_vertices)
    order = np.argsort(key, kind="stable")
    key_sorted = key[order]
    first = np.flatnonzero(np.r_[True, key_sorted[1:] != key_sorted[:-1]])
    counts = np.diff(np.r_[first, key_sorted.size])
    if np.any(counts > 2):
        many = first[counts > 2]
        h = order[many[0]]
        if not allow_non_manifold:
            raise ValueError(
                f"{name}: non-manifold mesh: {many.size} edges are shared by more than two "
                f"faces (edge ({int(start[h])}, {int(end[h])}) by {int(counts[counts > 2][0])}); "
                "keep touching parts as separate parts (objects) of the file, or pass "
                "allow_non_manifold=True (S_eff stays exact; give mass properties yourself)"
            )
    # rows: a pair of consecutive half-edges of one key, or a lone one (boundary)
    rows_h1: list[np.ndarray] = []
    rows_h2: list[np.ndarray] = []
    for c in np.unique(counts):
        base = first[counts == c]
        for j in range(0, int(c) - 1, 2):
            rows_h1.append(order[base + j])
            rows_h2.append(order[base + j + 1])
        if c % 2:
            rows_h1.append(order[base + c - 1])
            rows_h2.append(np.full(base.size, -1))
    h1 = np.concatenate(rows_h1)
    h2 = np.concatenate(rows_h2)
    paired = h2 >= 0
    h2c = np.where(paired, h2, 0)
    sign2 = np.where(paired, np.where(start[h2c] == start[h1], 1, -1), 0)
    edges = np.stack([start[h1], end[h1], face[h1], np.where(paired, face[h2c], -1), sign2], axis=1)
    # rows ordered by their first face: neighbouring rows read neighbouring faces
    edges = edges[np.argsort(edges[:, EDGE_FACE1], kind="stable")]
    n_bad = int(np.sum(counts > 2))
    return (
        np.ascontiguousarray(edges, dtype=np.int32),
        face[h1[paired]],
        face[h2[paired]],
        n_bad,
    )


# --------------------------------------------------------------------------- loading
def _import_trimesh():
    try:
        import trimesh
    except ImportError as exc:
        raise ImportError(
            'reading meshes needs trimesh: pip install "seff-gym[mesh]" (or pip install trimesh)'
        ) from exc
    return trimesh


def _parts_of(obj: Any, name: str) -> list[tuple[np.ndarray, np.ndarray]]:
    """(vertices, faces) of each triangle-mesh part of a trimesh Trimesh or Scene."""
    trimesh = _import_trimesh()
    if isinstance(obj, trimesh.Scene):
        geoms = obj.dump()  # every instance, its transform applied
    else:
        geoms = [obj]
    parts = []
    for g in geoms:
        if isinstance(g, trimesh.Trimesh):
            parts.append((np.asarray(g.vertices), np.asarray(g.faces)))
    if not parts or all(len(fc) == 0 for _, fc in parts):
        kinds = sorted({type(g).__name__ for g in geoms})
        raise ValueError(
            f"{name}: not a triangle mesh, or an empty one (found {kinds or 'nothing'})"
        )
    return parts


def _merge_exact(v: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Merge vertices with identical coordinates and drop unused ones (one part)."""
    if len(f) == 0:
        return np.zeros((0, 3)), np.zeros((0, 3), np.int64)
    f = np.asarray(f, dtype=np.int64)
    if f.ndim != 2 or f.shape[1] != 3 or f.min() < 0 or f.max() >= len(v):
        return v, f  # left to the checks of MeshGeometry
    used = np.unique(f)
    uniq, inverse = np.unique(np.asarray(v, float)[used], axis=0, return_inverse=True)
    remap = np.empty(len(v), np.int64)
    remap[used] = inverse.reshape(-1)
    return uniq, remap[f]


def load_mesh(
    path_or_trimesh: Any,
    *,
    units: str = "m",
    max_faces: int = MAX_FACES,
    max_bytes: int = MAX_FILE_BYTES,
    allow_non_manifold: bool = False,
) -> MeshGeometry:
    """Read a triangle mesh (OBJ, STL, PLY, glTF/GLB, ... via trimesh) as a :class:`MeshGeometry`.

    Parameters
    ----------
    path_or_trimesh : a file path, or a ``trimesh.Trimesh`` / ``trimesh.Scene``.
    units : the file's length unit, a key of :data:`UNITS` ("m", "cm", "mm", ...).
    max_faces, max_bytes : size limits (faces, file bytes).
    allow_non_manifold : accept edges shared by more than two faces (see
        :meth:`MeshGeometry.from_arrays`).

    Notes
    -----
    Each part of the file (an OBJ object, a glTF mesh node; an STL or PLY file is one
    part) keeps its own vertices: coincident vertices are merged within a part, never
    across parts, so that parts touching along an edge (a panel flush with the hull) do not
    make the mesh non-manifold. ValueError, naming the file and the problem,
    for: a file that is not a mesh or an empty one, NaN/inf vertices, degenerate faces,
    non-manifold edges, inconsistent winding of a closed component, a file or a mesh over
    the size limits, an unknown unit. ImportError if trimesh is not installed.
    """
    if not isinstance(units, str) or units not in UNITS:
        raise ValueError(f"units: unknown length unit {units!r} (one of {sorted(UNITS)})")
    scale = UNITS[units]
    if isinstance(path_or_trimesh, (str, Path)):
        path = Path(path_or_trimesh)
        name = str(path)
        if not path.exists():
            raise ValueError(f"{name}: no such file")
        if not path.is_file():  # a FIFO would block the reader forever
            raise ValueError(f"{name}: not a regular file (a folder, FIFO or device)")
        n_bytes = path.stat().st_size
        if n_bytes > max_bytes:
            raise ValueError(
                f"{name}: {n_bytes} bytes, more than the limit max_bytes = {max_bytes}"
            )
        if n_bytes == 0:
            raise ValueError(f"{name}: empty file, not a mesh")
        trimesh = _import_trimesh()
        # an OBJ file's objects ("o" lines) are its parts
        options = {"split_objects": True} if path.suffix.lower() == ".obj" else {}
        try:
            obj = trimesh.load(str(path), process=False, force="scene", **options)
        except Exception as exc:  # trimesh raises many kinds for unreadable files
            raise ValueError(f"{name}: not a mesh file trimesh can read ({exc})") from None
    else:
        name = type(path_or_trimesh).__name__
        trimesh = _import_trimesh()
        if not isinstance(path_or_trimesh, (trimesh.Trimesh, trimesh.Scene)):
            raise ValueError(
                f"load_mesh: expected a file path or a trimesh Trimesh/Scene, got {name}"
            )
        obj = path_or_trimesh
    raw = _parts_of(obj, name)
    finite = np.concatenate([np.isfinite(np.asarray(v, float)).all(axis=1) for v, _ in raw])
    if not finite.all():  # before merging: the ids are the file's
        raise ValueError(f"{name}: vertices {_shown(np.flatnonzero(~finite))} are NaN or inf")
    parts = [_merge_exact(v, f) for v, f in raw]
    n_faces = sum(len(f) for _, f in parts)
    if n_faces > max_faces:
        raise ValueError(
            f"{name}: {n_faces} faces, more than the limit max_faces = {max_faces} "
            "(decimate the mesh, or raise max_faces)"
        )
    offsets = np.cumsum([0] + [len(v) for v, _ in parts])
    vertices = np.concatenate([v for v, _ in parts]) * scale
    faces = np.concatenate([f + o for (_, f), o in zip(parts, offsets, strict=False)])
    return MeshGeometry(
        vertices, faces, name, allow_non_manifold=allow_non_manifold, max_faces=max_faces
    )


def box_mesh(size: Sequence[float], center: Sequence[float] = (0.0, 0.0, 0.0)):
    """(vertices (8, 3), faces (12, 3)) of an axis-aligned box, normals outward."""
    h = 0.5 * np.asarray(size, dtype=float)
    corners = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], float)
    faces = np.array(
        [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5],  # -x, +x
         [0, 4, 5], [0, 5, 1], [2, 3, 7], [2, 7, 6],  # -y, +y
         [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]],  # -z, +z
    )  # fmt: skip
    return corners * h + np.asarray(center, dtype=float), faces


def paper_cubesat_mesh() -> MeshGeometry:
    """The paper's CubeSat (:func:`seff_gym.engine.geometry.paper_cubesat`) as a mesh: the
    10 x 10 x 15 cm hull (a closed box of 12 triangles) and the two 15 x 15 cm panels in
    the plane x = +5 cm (open sheets of 2 triangles each, flush with the hull's +x face),
    each part with its own vertices."""
    parts = [box_mesh((0.10, 0.10, 0.15))]
    for y0, y1 in ((0.05, 0.20), (-0.20, -0.05)):
        quad = [[0.05, y0, -0.075], [0.05, y1, -0.075], [0.05, y1, 0.075], [0.05, y0, 0.075]]
        parts.append((np.array(quad), np.array([[0, 1, 2], [0, 2, 3]])))
    offsets = np.cumsum([0] + [len(v) for v, _ in parts])
    return MeshGeometry.from_arrays(
        np.concatenate([v for v, _ in parts]),
        np.concatenate([f + o for (_, f), o in zip(parts, offsets, strict=False)]),
        name="paper CubeSat",
    )


# --------------------------------------------------------------------------- satellite
@dataclass(frozen=True, eq=False)
class MeshSatellite:
    """A satellite given as a triangle mesh, with the S_eff interface of
    :class:`~seff_gym.engine.geometry.Satellite` (exact mesh engine) and its mass properties.

    Attributes
    ----------
    geometry : the mesh.
    inertia : (3, 3) about the centre of mass [kg m^2], or None (S_eff only).
    mass : kg (0 when unknown).
    center_of_mass : (3,) [m].
    panel_normal : (3,) unit solar-panel normal in body axes.
    """

    geometry: MeshGeometry
    inertia: np.ndarray | None = None
    mass: float = 0.0
    center_of_mass: np.ndarray = field(default_factory=lambda: np.zeros(3))
    panel_normal: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))

    def effective_area(self, v_body: Any) -> float | np.ndarray:
        """S_eff [m^2] seen along ``v_body`` ((3,) or (N, 3))."""
        return mesh_area.mesh_effective_area(self.geometry, v_body)

    def silhouette_centroid(self, v_body: Any) -> np.ndarray:
        """Silhouette centroid [m], body axes, on the plane through the origin normal to v."""
        return mesh_area.mesh_silhouette_centroid(self.geometry, v_body)

    def area_jacobian(self, v_body: Any) -> np.ndarray:
        """G with S' = G w (body rate w, inertially fixed flow)."""
        return mesh_area.mesh_area_jacobian(self.geometry, v_body)

    def area_jacobian_rate(self, v_body: Any, w: Any) -> np.ndarray:
        """G' = dG/dt along body rate ``w``."""
        return mesh_area.mesh_area_jacobian_rate(self.geometry, v_body, w)

    def area_derivatives(self, v_body: Any, w: Any) -> tuple[Any, np.ndarray, np.ndarray]:
        """(S, G, G') in one pass: what the backstepping controllers need each step."""
        return mesh_area.mesh_area_derivatives(self.geometry, v_body, w)

    @property
    def size(self) -> float:
        return self.geometry.size

    def require_inertia(self) -> np.ndarray:
        """The inertia tensor, or a ValueError naming what is missing."""
        if self.inertia is None:
            raise ValueError(
                f"{self.geometry.name}: no inertia: give inertia= (with mass=, "
                "center_of_mass=) or density="
            )
        return self.inertia

    def to_satellite(self, max_faces: int = 20_000, engine: str = "auto") -> Satellite:
        """The same shape as a :class:`Satellite` (exact) that keeps this mesh, for code
        that needs one (the environments); up to ``max_faces`` faces. ``engine``: the
        satellite's S_eff engine, ``"polygon"``, ``"mesh"`` or ``"auto"`` (the mesh engine
        beyond :data:`~seff_gym.engine.geometry.MESH_ENGINE_MIN_FACES` faces).

        A closed convex component becomes a closed convex body of the polygon engine (its
        triangles wound outward); every other face is a two-sided plate, which is exact for
        concave closed parts too (a closed surface covers its silhouette twice).
        """
        g = self.geometry
        if engine == "auto":
            engine = "mesh" if g.n_faces > MESH_ENGINE_MIN_FACES else "polygon"
        if engine not in ENGINES:
            raise ValueError(f"engine must be 'auto' or one of {ENGINES}, got {engine!r}")
        if g.n_faces > max_faces:
            raise ValueError(
                f"{g.name}: {g.n_faces} faces, more than max_faces = {max_faces} for a "
                "polygon Satellite (the polygon engine is not built for large meshes)"
            )
        triangles = g.vertices[g.faces]
        body = np.full(g.n_faces, -1, np.int64)
        n_bodies = 0
        for k in np.flatnonzero(g.closed):
            ids = np.flatnonzero(g.component == k)
            outward = _convex_orientation(triangles[ids], g.size)
            if outward == 0:
                continue
            if outward < 0:
                triangles[ids] = triangles[ids][:, ::-1]
            body[ids] = n_bodies
            n_bodies += 1
        return Satellite(
            tuple(triangles),
            body,
            inertia=self.inertia,
            mass=float(self.mass),
            center_of_mass=np.array(self.center_of_mass, float),
            panel_normal=np.array(self.panel_normal, float),
            mesh=g,
            engine=engine,
        )


#: Largest closed component (faces) that :meth:`MeshSatellite.to_satellite` tests for
#: convexity (a test over faces x vertices); larger ones stay two-sided plates (exact).
CONVEX_TEST_MAX_FACES = 2_000


def _convex_orientation(triangles: np.ndarray, size: float) -> int:
    """+1 if the closed surface ``triangles`` (T, 3, 3) bounds a convex solid with its
    normals outward, -1 if convex with them inward, 0 if not convex (to ``1e-9 size``) or
    larger than :data:`CONVEX_TEST_MAX_FACES`."""
    if len(triangles) > CONVEX_TEST_MAX_FACES:
        return 0
    n = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    n /= np.linalg.norm(n, axis=1)[:, None]
    pts = np.unique(triangles.reshape(-1, 3), axis=0)
    height = pts @ n.T - np.einsum("tk,tk->t", triangles[:, 0], n)  # (P, T)
    tol = 1e-9 * size
    if np.all(height <= tol):
        return 1
    if np.all(height >= -tol):
        return -1
    return 0


def _density_mass_properties(geom: MeshGeometry, density: float):
    """(mass, centre of mass, inertia about it) of the closed components at ``density``.

    Open components (sheets) have no volume and no mass here; a closed component wound
    inside out (negative volume) is turned outward.
    """
    trimesh = _import_trimesh()
    closed = np.flatnonzero(geom.closed)
    if closed.size == 0:
        raise ValueError(
            f"{geom.name}: density= needs a closed component (a volume); this mesh has only "
            "open sheets: give mass=, inertia= and center_of_mass="
        )
    # volumes are integrals over the closed surfaces: faces that cross (one part through
    # itself or through another) would count a region twice
    solid = np.flatnonzero(geom.closed[geom.component])
    crossing = first_self_intersection(geom.vertices, geom.faces[solid])
    if crossing is not None:
        f, g = (int(solid[i]) for i in crossing)
        parts = sorted({int(geom.component[f]), int(geom.component[g])})
        raise ValueError(
            f"{geom.name}: faces {f} and {g} of closed component(s) {parts} cross each other "
            "(a self-intersecting or interpenetrating solid), so density= cannot give its "
            "mass properties: repair the mesh or give mass=, inertia= and center_of_mass="
        )
    mass, first, second = 0.0, np.zeros(3), np.zeros((3, 3))
    for k in closed:
        tm = trimesh.Trimesh(geom.vertices, geom.component_faces(int(k)), process=False)
        if tm.volume < 0:
            tm.invert()
        tm.density = density
        mp = tm.mass_properties
        c = np.asarray(mp.center_mass, float)
        mass += float(mp.mass)
        first += float(mp.mass) * c
        # about the body origin: inertia about the component's centre plus the shift
        second += np.asarray(mp.inertia, float) + mp.mass * (c @ c * np.eye(3) - np.outer(c, c))
    com = first / mass
    inertia = second - mass * (com @ com * np.eye(3) - np.outer(com, com))
    return mass, com, inertia


def satellite_mesh(
    path_or_mesh: Any,
    *,
    mass: float | None = None,
    inertia: Any = None,
    center_of_mass: Sequence[float] | None = None,
    density: float | None = None,
    units: str = "m",
    panel_normal: Sequence[float] = (1.0, 0.0, 0.0),
    max_faces: int = MAX_FACES,
    allow_non_manifold: bool = False,
) -> MeshSatellite:
    """A :class:`MeshSatellite` from a mesh file, a trimesh object or a :class:`MeshGeometry`.

    Mass properties: given (``mass`` [kg], ``inertia`` (3, 3) or 3 diagonal values about the
    centre of mass [kg m^2], ``center_of_mass`` (3,) [m], body axes), or computed from the
    closed components of the mesh at ``density`` [kg/m^3] (trimesh's mass properties;
    the given ones override the computed ones). With neither, the satellite has S_eff
    only (no inertia). A partial set without ``density`` is a ValueError naming the
    missing ones.
    """
    if isinstance(path_or_mesh, MeshGeometry):
        geom = path_or_mesh
    else:
        geom = load_mesh(
            path_or_mesh, units=units, max_faces=max_faces, allow_non_manifold=allow_non_manifold
        )
    given = {"mass": mass, "inertia": inertia, "center_of_mass": center_of_mass}
    if density is not None:
        if isinstance(density, bool) or not isinstance(density, (int, float, np.number)):
            raise ValueError(f"density: expected a number [kg/m^3], got {density!r}")
        if not (np.isfinite(density) and density > 0):
            raise ValueError(f"density must be finite and > 0 [kg/m^3], got {density!r}")
        m_d, com_d, inertia_d = _density_mass_properties(geom, float(density))
        mass = m_d if mass is None else mass
        center_of_mass = com_d if center_of_mass is None else center_of_mass
        inertia = inertia_d if inertia is None else inertia
    elif any(x is not None for x in given.values()):
        missing = [k for k, x in given.items() if x is None]
        if missing:
            raise ValueError(
                f"{geom.name}: mass properties incomplete: missing {', '.join(missing)} "
                "(give them, or density= to compute them from the mesh)"
            )
    m = 0.0 if mass is None else float(mass)
    if not (np.isfinite(m) and m >= 0.0):
        raise ValueError(f"mass must be finite and >= 0 [kg], got {mass!r}")
    com = np.zeros(3) if center_of_mass is None else np.asarray(center_of_mass, float)
    if com.shape != (3,) or not np.all(np.isfinite(com)):
        raise ValueError(f"center_of_mass must be a finite 3-vector, got {center_of_mass!r}")
    pn = np.asarray(panel_normal, float)
    if pn.shape != (3,) or not np.all(np.isfinite(pn)) or not np.linalg.norm(pn) > 0:
        raise ValueError(f"panel_normal must be a non-zero finite 3-vector, got {panel_normal!r}")
    return MeshSatellite(
        geom,
        None if inertia is None else check_inertia(inertia),
        m,
        com,
        pn / np.linalg.norm(pn),
    )
