"""Build the gallery's mesh files and geometry files: ``python -m seff_gym.gallery.build``.

Each satellite is assembled from a few parts, every part a triangle mesh in body axes
[m]: closed boxes (uniform solids: the bus, booms), open sheets (uniform laminae: solar
wings, a drag sail, a parabolic dish). The script writes, per satellite,

* ``<name>.obj``: one OBJ object (``o`` line) per part, so that parts stay separate
  components when loaded (:func:`seff_gym.engine.mesh.load_mesh`);
* ``<name>.yaml``: a geometry file naming the mesh with its mass properties (exact for the
  uniform parts: a box's closed form, a triangle lamina's second moment
  ``m/12 (sum_i p_i p_i^T + s s^T)``, ``s = p_1 + p_2 + p_3``) and the solar-panel normal.

The files are committed; this script regenerates them bit for bit (``--check`` compares
instead of writing). It needs numpy only; loading the meshes needs the ``[mesh]`` extra.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from seff_gym.engine.mesh import box_mesh
from seff_gym.io import atomic_write_text

__all__ = ["GALLERY_DIR", "Part", "SATELLITES", "assemble", "build", "main"]

GALLERY_DIR = Path(__file__).resolve().parent
"""Where the gallery's files live (this package's folder)."""


@dataclass(frozen=True)
class Part:
    """One named part: vertices (V, 3) [m], triangles (F, 3), mass [kg], closed or not."""

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    mass: float
    closed: bool


def box(name: str, size, center, mass: float) -> Part:
    """A uniform solid box (axis-aligned), normals outward."""
    v, f = box_mesh(size, center)
    return Part(name, v, f, mass, True)


def quad(name: str, corners, mass: float) -> Part:
    """A flat sheet of four corners (in order around it) as two triangles."""
    return Part(name, np.asarray(corners, float), np.array([[0, 1, 2], [0, 2, 3]]), mass, False)


def dish(
    name: str, radius: float, focal: float, apex, rings: int, sectors: int, mass: float
) -> Part:
    """A parabolic dish ``z = apex_z + r^2 / (4 focal)`` opening towards +z (a sheet)."""
    verts = [np.asarray(apex, float)]
    for i in range(1, rings + 1):
        r = radius * i / rings
        for j in range(sectors):
            a = 2.0 * math.pi * j / sectors
            verts.append(
                np.asarray(apex, float) + [r * math.cos(a), r * math.sin(a), r * r / (4 * focal)]
            )
    faces = []

    def ring(i: int, j: int) -> int:  # vertex id of ring i (1 ..), sector j
        return 1 + (i - 1) * sectors + (j % sectors)

    for j in range(sectors):
        faces.append([0, ring(1, j), ring(1, j + 1)])
    for i in range(1, rings):
        for j in range(sectors):
            a, b = ring(i, j), ring(i, j + 1)
            c, d = ring(i + 1, j), ring(i + 1, j + 1)
            faces += [[a, c, d], [a, d, b]]
    return Part(name, np.array(verts), np.array(faces), mass, False)


# ---------------------------------------------------------------------------- mass properties
def _box_moments(part: Part) -> tuple[np.ndarray, np.ndarray]:
    """(centre, second moment about the origin int x x^T dm) of a uniform box part."""
    lo, hi = part.vertices.min(axis=0), part.vertices.max(axis=0)
    c, a = 0.5 * (lo + hi), hi - lo
    second = np.diag(part.mass * a * a / 12.0) + part.mass * np.outer(c, c)
    return c, second


def _lamina_moments(part: Part) -> tuple[np.ndarray, np.ndarray]:
    """(centroid, second moment about the origin) of a uniform lamina of triangles."""
    tri = part.vertices[part.faces]
    areas = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    masses = part.mass * areas / areas.sum()
    s = tri.sum(axis=1)
    centroid = (masses[:, None] * s / 3.0).sum(axis=0) / part.mass
    second = np.zeros((3, 3))
    for m, t, si in zip(masses, tri, s, strict=True):
        second += m / 12.0 * (t.T @ t + np.outer(si, si))
    return centroid, second


def mass_properties(parts: list[Part]) -> tuple[float, np.ndarray, np.ndarray]:
    """(mass [kg], centre of mass (3,) [m], inertia about it (3, 3) [kg m^2])."""
    mass, first, second = 0.0, np.zeros(3), np.zeros((3, 3))
    for p in parts:
        c, s2 = _box_moments(p) if p.closed else _lamina_moments(p)
        mass += p.mass
        first += p.mass * c
        second += s2
    com = first / mass
    about_com = second - mass * np.outer(com, com)
    inertia = np.trace(about_com) * np.eye(3) - about_com
    return mass, com, inertia


# ---------------------------------------------------------------------------- the satellites
def six_u_wings() -> list[Part]:
    """A 6U (10 x 22.6 x 36.6 cm, 10 kg) with two wings (20 x 36.6 cm, 0.4 kg each)
    hinged on the +x face's long edges and deployed 30 degrees forward of its plane."""
    hx, hy, hz = 0.05, 0.113, 0.183
    tilt = math.radians(30.0)
    w = 0.20
    parts = [box("bus", (2 * hx, 2 * hy, 2 * hz), (0.0, 0.0, 0.0), 10.0)]
    gap = 0.002  # the hinge line 2 mm off the bus edge (no shared edge)
    for side in (1.0, -1.0):
        y0 = side * (hy + gap)
        tip = (hx + w * math.sin(tilt), y0 + side * w * math.cos(tilt))
        corners = [(hx, y0, -hz), (tip[0], tip[1], -hz), (tip[0], tip[1], hz), (hx, y0, hz)]
        parts.append(quad("wing_plus" if side > 0 else "wing_minus", corners, 0.4))
    return parts


def twelve_u_dish() -> list[Part]:
    """A 12U (22.6 x 22.6 x 36.6 cm, 20 kg) with a 50 cm parabolic dish (focal length
    20 cm, 1 kg) on a 6 cm mast over its +z face, opening away from it (+z)."""
    h = (0.113, 0.113, 0.183)
    bus = box("bus", tuple(2 * x for x in h), (0.0, 0.0, 0.0), 20.0)
    mast = box("mast", (0.02, 0.02, 0.06), (0.0, 0.0, h[2] + 0.03), 0.2)
    reflector = dish("dish", 0.25, 0.20, (0.0, 0.0, h[2] + 0.061), 6, 24, 1.0)
    return [bus, mast, reflector]


def broadband_flat() -> list[Part]:
    """A flat-panel broadband satellite: a 2.8 x 1.4 x 0.2 m bus (250 kg) and one long
    wing (8 x 2.8 m, 10 kg) on a 0.4 m boom off its +x end, the wing's normal +y."""
    bus = box("bus", (2.8, 1.4, 0.2), (0.0, 0.0, 0.0), 250.0)
    boom = box("boom", (0.39, 0.05, 0.05), (1.6, 0.0, 0.0), 2.0)  # 5 mm gaps at its ends
    x0, x1, z = 1.8, 9.8, 1.4
    wing = quad("wing", [(x0, 0.0, -z), (x1, 0.0, -z), (x1, 0.0, z), (x0, 0.0, z)], 10.0)
    return [bus, boom, wing]


def three_u_drag_sail() -> list[Part]:
    """A 3U (10 x 10 x 34 cm, 4 kg) with a square drag sail (diagonal 3 m, 0.2 kg) below
    its -z end, spanned by four booms (1 x 1 cm, 1.5 m, 0.05 kg each) along +-x, +-y."""
    hz = 0.17
    parts = [box("bus", (0.1, 0.1, 2 * hz), (0.0, 0.0, 0.0), 4.0)]
    length, z_boom, z_sail = 1.5, -(hz + 0.02), -(hz + 0.03)
    for k, (ax, sign) in enumerate(((0, 1.0), (1, 1.0), (0, -1.0), (1, -1.0))):
        size = [0.01, 0.01, 0.01]
        size[ax] = length - 0.03
        center = [0.0, 0.0, z_boom]
        center[ax] = sign * (0.03 + 0.5 * (length - 0.03))
        parts.append(box(f"boom{k}", tuple(size), tuple(center), 0.05))
    d = length
    sail = Part(
        "sail",
        np.array(
            [(0, 0, z_sail), (d, 0, z_sail), (0, d, z_sail), (-d, 0, z_sail), (0, -d, z_sail)],
            float,
        ),
        np.array([[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 1]]),
        0.2,
        False,
    )
    return parts + [sail]


SATELLITES: dict[str, tuple[Callable[[], list[Part]], tuple[float, float, float]]] = {
    "6u-wings": (six_u_wings, (1.0, 0.0, 0.0)),
    "12u-dish": (twelve_u_dish, (1.0, 0.0, 0.0)),
    "broadband-flat": (broadband_flat, (0.0, 1.0, 0.0)),
    "3u-drag-sail": (three_u_drag_sail, (0.0, 0.0, -1.0)),
}
"""Name -> (parts builder, solar-panel normal in body axes)."""


# ---------------------------------------------------------------------------- files
def _fmt(x: float) -> str:
    return repr(float(x)) if x != 0.0 else "0.0"  # no "-0.0"


def obj_text(name: str, parts: list[Part]) -> str:
    """The OBJ file of ``parts`` (one object each; vertex ids counted from 1)."""
    lines = [f"# seff-gym gallery: {name} (python -m seff_gym.gallery.build); metres"]
    offset = 1
    for p in parts:
        lines.append(f"o {p.name}")
        lines += ["v " + " ".join(_fmt(c) for c in v) for v in p.vertices]
        lines += ["f " + " ".join(str(int(i) + offset) for i in f) for f in p.faces]
        offset += len(p.vertices)
    return "\n".join(lines) + "\n"


def yaml_text(name: str, parts: list[Part], panel_normal) -> str:
    """The geometry file naming ``<name>.obj`` with the parts' mass properties."""
    mass, com, inertia = mass_properties(parts)

    def num(x: float, scale: float) -> str:  # 12 digits; rounding noise of symmetric parts: 0
        return _fmt(0.0 if abs(x) < 1e-12 * scale else float(f"{x:.12g}"))

    size = float(np.abs(np.concatenate([p.vertices for p in parts])).max())
    trace = float(np.trace(inertia))
    rows = ", ".join("[" + ", ".join(num(x, trace) for x in row) + "]" for row in inertia)
    return (
        f"# seff-gym gallery: {name} (python -m seff_gym.gallery.build)\n"
        f"mesh:\n  file: {name}.obj\n  mass: {num(mass, mass)}\n"
        f"  center_of_mass: [{', '.join(num(x, size) for x in com)}]\n"
        f"  inertia: [{rows}]\n"
        f"panel_normal: [{', '.join(_fmt(x) for x in panel_normal)}]\n"
    )


def assemble(name: str) -> dict[str, str]:
    """``{file name: text}`` of one gallery satellite."""
    builder, normal = SATELLITES[name]
    parts = builder()
    return {f"{name}.obj": obj_text(name, parts), f"{name}.yaml": yaml_text(name, parts, normal)}


def build(out: Path = GALLERY_DIR, check: bool = False) -> list[str]:
    """Write (or, with ``check``, compare) every gallery file; returns the differing ones."""
    stale = []
    for name in SATELLITES:
        for file, text in assemble(name).items():
            path = Path(out) / file
            if check:
                if not path.is_file() or path.read_text() != text:
                    stale.append(file)
            else:
                atomic_write_text(path, text)
    return stale


def main(argv: list[str] | None = None) -> int:
    """Command line: write the files, or ``--check`` that the committed ones are current."""
    parser = argparse.ArgumentParser(
        prog="python -m seff_gym.gallery.build", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--check", action="store_true", help="compare, write nothing")
    parser.add_argument(
        "--out", type=Path, default=GALLERY_DIR, help="folder (default: the package's)"
    )
    args = parser.parse_args(argv)
    stale = build(args.out, args.check)
    if stale:
        print("stale gallery files: " + ", ".join(stale), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
