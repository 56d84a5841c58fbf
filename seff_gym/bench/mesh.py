"""Speed figures of the mesh S_eff engine (``python -m seff_gym.bench.mesh [--quick]``, or
the part ``mesh`` of ``seff-gym bench`` once registered).

Rows in the format of :mod:`seff_gym.bench.core`, each against a reference measured in
the same run (ratio = reference time / engine time, so > 1 means faster):

* S_eff for one direction per call on icospheres of 1,280, 20,480 and 81,920 faces and on
  tori of 1,024, 10,000 and 99,856 faces (non-convex: self-shadowing, crossing contour
  edges), against the floor ``normals @ u`` (numpy, into a preallocated output: the
  facing test alone, which any method that looks at every face pays), and at 1k-10k
  faces against a shapely union of the front-facing triangles;
* S, G and G' of the paper's CubeSat as a mesh (14 triangles) against the polygon engine;
* a batch of directions (parallel over directions);
* a scaling table, icospheres of 80 to 1,310,720 faces, with the exponents of time ~ N^p
  fitted to the engine and to the floor (from 1,280 faces up).

:func:`mesh_env_figures` (the part ``mesh-env``) times the environments' step on a mesh:
the gallery's 12U with a dish (288 faces) on the mesh tiers against the polygon tiers, in
both tiers, and tori of 1,024 and 10,000 faces on the mesh tier against the mesh engine
alone on the flow directions of such an episode (the ratio is the engine's share of the
step).

Targets (the issue's): 100k faces <= 0.5 ms per direction on one core and within 10x the
floor; 1,000 faces <= 10 us; >= 1,000x shapely at 10k faces. The meshes are built here
with numpy (the package reads files through trimesh only in :mod:`seff_gym.engine.mesh`).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from seff_gym.bench.core import best_time, figure_row

__all__ = ["icosphere", "mesh_env_figures", "mesh_figures", "main", "torus"]


def icosphere(subdivisions: int) -> tuple[np.ndarray, np.ndarray]:
    """A unit icosphere: (vertices, faces) with 20 * 4**subdivisions outward faces."""
    t = (1.0 + 5.0**0.5) / 2.0
    v = np.array(
        [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
         [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]],
        float,
    )  # fmt: skip
    f = np.array(
        [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
         [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8],
         [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]],
    )  # fmt: skip
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    for _ in range(subdivisions):
        edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
        unique, inverse = np.unique(edges, axis=0, return_inverse=True)
        mid = v[unique[:, 0]] + v[unique[:, 1]]
        mid /= np.linalg.norm(mid, axis=1, keepdims=True)
        m = inverse.reshape(3, -1) + len(v)  # midpoints of edges 01, 12, 20 of each face
        v = np.concatenate([v, mid])
        a, b, c = f[:, 0], f[:, 1], f[:, 2]
        f = np.concatenate(
            [np.stack(x, axis=1) for x in ((a, m[0], m[2]), (b, m[1], m[0]),
                                           (c, m[2], m[1]), (m[0], m[1], m[2]))]
        )  # fmt: skip
    return v, f


def torus(
    n_major: int, n_minor: int, major: float = 1.0, minor: float = 0.35
) -> tuple[np.ndarray, np.ndarray]:
    """A torus about z: (vertices, faces), 2 * n_major * n_minor outward faces."""
    i, j = np.meshgrid(np.arange(n_major), np.arange(n_minor), indexing="ij")
    phi, theta = 2 * np.pi * i / n_major, 2 * np.pi * j / n_minor
    r = major + minor * np.cos(theta)
    v = np.stack([r * np.cos(phi), r * np.sin(phi), minor * np.sin(theta)], -1).reshape(-1, 3)
    a = (i * n_minor + j).ravel()
    b = (((i + 1) % n_major) * n_minor + j).ravel()
    c = (((i + 1) % n_major) * n_minor + (j + 1) % n_minor).ravel()
    d = (i * n_minor + (j + 1) % n_minor).ravel()
    return v, np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])


def _shapely_union(geom, u: np.ndarray) -> float:
    """Reference: a shapely union of the projected front-facing triangles (closed meshes)."""
    from shapely import union_all
    from shapely.geometry import Polygon

    a = np.array([1.0, 0, 0]) if abs(u[0]) < 0.9 else np.array([0, 1.0, 0])
    e1 = np.cross(u, a)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(u, e1)
    tri = geom.vertices[geom.faces[geom.normals @ u > 0]]
    return union_all([Polygon(np.stack([t @ e1, t @ e2], axis=1)) for t in tri]).area


def _per_call(fn: Callable[[], Any], budget_s: float, repeat: int) -> float:
    """best_time with as many calls per repeat as fit in about budget_s / repeat."""
    t0 = time.perf_counter()
    fn()
    once = max(time.perf_counter() - t0, 1e-7)
    number = int(max(1, min(20_000, budget_s / repeat / once)))
    return best_time(fn, number, repeat)


def _floor(geom, u: np.ndarray, budget_s: float, repeat: int) -> float:
    """Seconds of the floor, ``normals @ u`` into a preallocated output: the facing test
    of every face, without the allocation of its result. numpy's BLAS product, or its
    einsum (one thread) where that is faster: a threaded BLAS can stall on a loaded
    machine (see :func:`main`)."""
    normals = np.ascontiguousarray(geom.normals)
    out = np.empty(len(normals))
    t_blas = _per_call(lambda: np.matmul(normals, u, out=out), budget_s, repeat)
    t_einsum = _per_call(lambda: np.einsum("ij,j->i", normals, u, out=out), budget_s, repeat)
    return min(t_blas, t_einsum)


def _direction(seed: int) -> np.ndarray:
    u = np.random.default_rng(seed).normal(size=3)
    return u / np.linalg.norm(u)


def mesh_figures(quick: bool = False) -> list[dict[str, Any]]:
    """The figures of the mesh engine (module docstring); ``quick``: fewer repeats."""
    from seff_gym.engine.mesh import MeshGeometry

    repeat = 3 if quick else 5
    budget = 0.3 if quick else 1.5
    u = _direction(0)
    rows: list[dict[str, Any]] = []
    meshes = [
        ("icosphere", icosphere(3)),
        ("torus", torus(32, 16)),
        ("icosphere", icosphere(5)),
        ("torus", torus(100, 50)),
        ("icosphere", icosphere(6)),
        ("torus", torus(316, 158)),
    ]
    shapely_rows = []
    for kind, (v, f) in meshes:
        geom = MeshGeometry.from_arrays(v, f, name=kind)
        t_mesh = _per_call(lambda geom=geom: geom.effective_area(u), budget, repeat)
        t_floor = _floor(geom, u, budget, repeat)
        n = geom.n_faces
        if n <= 2_000:
            target, met = "<= 10 us", t_mesh <= 10e-6
        elif n >= 50_000:
            target, met = "<= 500 us, >= 0.1x floor", t_mesh <= 5e-4 and t_floor / t_mesh >= 0.1
        else:
            target, met = ">= 0.1x floor", t_floor / t_mesh >= 0.1
        rows.append(
            figure_row(
                f"S_eff, {kind} of {n:,} faces",
                t_mesh * 1e6,
                "us/direction",
                "floor: normals @ u",
                t_floor * 1e6,
                t_floor / t_mesh,
                target,
                met=met,
            )
        )
        if n <= 25_000:
            shapely_rows.append((kind, geom, t_mesh))
    # S, G, G' of the paper's CubeSat as a mesh, against the polygon engine
    from seff_gym import paper_cubesat
    from seff_gym.engine.mesh import paper_cubesat_mesh

    cubesat, polygons = paper_cubesat_mesh(), paper_cubesat()
    w = np.array([0.01, 0.02, -0.03])
    t_mesh = _per_call(lambda: cubesat.area_derivatives(u, w), budget, repeat)
    t_poly = _per_call(lambda: polygons.area_derivatives(u, w), budget, repeat)
    rows.append(
        figure_row(
            "S, G, G' of the paper CubeSat mesh",
            t_mesh * 1e6,
            "us/call",
            "polygon engine",
            t_poly * 1e6,
            t_poly / t_mesh,
            "-",
        )
    )
    # the batch, parallel over directions
    v, f = icosphere(6)
    geom = MeshGeometry.from_arrays(v, f, name="icosphere")
    dirs = np.random.default_rng(1).normal(size=(2_000, 3))
    t_batch = _per_call(lambda: geom.effective_area(dirs), 3 * budget, repeat) / len(dirs)
    t_one = _per_call(lambda: geom.effective_area(u), budget, repeat)
    rows.append(
        figure_row(
            f"S_eff, batch of {len(dirs):,}, {geom.n_faces:,} faces",
            t_batch * 1e6,
            "us/direction",
            "one direction per call",
            t_one * 1e6,
            t_one / t_batch,
            "(threads)",
        )
    )
    # the scaling table
    sizes, t_engine, t_numpy = [], [], []
    for sub in range(1, 9):
        v, f = icosphere(sub)
        geom = MeshGeometry.from_arrays(v, f, name="icosphere")
        t_mesh = _per_call(lambda geom=geom: geom.effective_area(u), budget, repeat)
        t_floor = _floor(geom, u, budget, repeat)
        sizes.append(geom.n_faces)
        t_engine.append(t_mesh)
        t_numpy.append(t_floor)
        rows.append(
            figure_row(
                f"scaling: icosphere of {geom.n_faces:,} faces",
                t_mesh * 1e6,
                "us/direction",
                "floor: normals @ u",
                t_floor * 1e6,
                t_floor / t_mesh,
                "-",
            )
        )
    big = np.array(sizes) >= 1_000
    p_mesh = np.polyfit(np.log(np.array(sizes)[big]), np.log(np.array(t_engine)[big]), 1)[0]
    p_floor = np.polyfit(np.log(np.array(sizes)[big]), np.log(np.array(t_numpy)[big]), 1)[0]
    rows.append(
        figure_row(
            "scaling exponent p (time ~ N^p)",
            p_mesh,
            "",
            "floor's exponent",
            p_floor,
            p_floor / p_mesh,
            "< 1 (sublinear)",
            met=p_mesh < 1.0,
        )
    )
    # shapely last (a heap of GEOS unions slows what runs after it: bench.core)
    try:
        for kind, geom, t_mesh in shapely_rows:
            assert abs(_shapely_union(geom, u) / geom.effective_area(u) - 1) < 1e-9
            t_ref = _per_call(lambda geom=geom: _shapely_union(geom, u), budget, repeat)
            rows.append(
                figure_row(
                    f"S_eff vs shapely, {kind} of {geom.n_faces:,}",
                    t_mesh * 1e6,
                    "us/direction",
                    "shapely union_all",
                    t_ref * 1e6,
                    t_ref / t_mesh,
                    ">= 1000x at 10k",
                    met=(t_ref / t_mesh >= 1000) if geom.n_faces >= 5_000 else None,
                )
            )
    except ImportError:
        pass
    return rows


def _torus_satellite(n_major: int, n_minor: int):
    """A torus (non-convex: it shadows itself) as a mesh-engine satellite of 10 kg."""
    from seff_gym.engine.mesh import MeshGeometry, satellite_mesh

    geom = MeshGeometry.from_arrays(*torus(n_major, n_minor), name="torus")
    inertia = [0.5, 0.5, 0.8]
    sat = satellite_mesh(geom, mass=10.0, inertia=inertia, center_of_mass=[0.0, 0.0, 0.0])
    return sat.to_satellite(engine="mesh")


def mesh_env_figures(quick: bool = False) -> list[dict[str, Any]]:
    """The environments' step on a mesh (module docstring); ``quick``: fewer steps."""
    from dataclasses import replace

    import gymnasium as gym

    from seff_gym.bench.core import steps_per_second

    n_steps = 300 if quick else 2_000
    rows: list[dict[str, Any]] = []
    try:
        from seff_gym.gallery import gallery_satellite

        dish = gallery_satellite("12u-dish")  # needs trimesh to read the file
    except ImportError:
        dish = None
    if dish is not None:
        for env_id in ("seff_gym/SeffTracking-v0", "seff_gym/SeffTrackingFlight-v0"):
            on_mesh = steps_per_second(gym.make(env_id, satellite=dish), n_steps)
            polygons = replace(dish, engine="polygon")
            on_polygons = steps_per_second(gym.make(env_id, satellite=polygons), n_steps // 10)
            rows.append(
                figure_row(
                    f"{env_id.split('/')[1]} step, 12u-dish (288 faces)",
                    1e6 / on_mesh,
                    "us/step",
                    "polygon engine's tier",
                    1e6 / on_polygons,
                    on_mesh / on_polygons,
                    "-",
                )
            )
    from seff_gym.dynamics.attitude import rotation_matrix

    for n_major, n_minor in ((32, 16), (100, 50)):
        sat = _torus_satellite(n_major, n_minor)
        env = gym.make("seff_gym/SeffTracking-v0", satellite=sat, initial_state="random")
        rate = steps_per_second(env, n_steps)
        # the engine alone on the flow directions of one such episode (serial calls)
        obs, _ = env.reset(seed=0)
        v_inertial = np.asarray(env.unwrapped.config.velocity_inertial)
        dirs = [rotation_matrix(np.asarray(obs[:4], float)).T @ v_inertial]
        for _ in range(199):
            obs, *_ = env.step(np.zeros(3, np.float32))
            dirs.append(rotation_matrix(np.asarray(obs[:4], float)).T @ v_inertial)
        v = np.array(dirs)

        def engine_only(sat=sat, v=v):
            for i in range(0, len(v), 50):  # batches below the threaded size
                sat.effective_area(v[i : i + 50])

        t_area = _per_call(engine_only, 0.3 if quick else 1.0, 3) / len(v)
        rows.append(
            figure_row(
                f"SeffTracking-v0 step, torus of {sat.mesh.n_faces:,} faces",
                1e6 / rate,
                "us/step",
                "the engine alone, same flow",
                t_area * 1e6,
                t_area * rate,
                "-",
            )
        )
    return rows


def _print_rows(rows: list[dict[str, Any]]) -> None:
    """The rows as a table."""
    print(f"{'figure':44s} {'value':>10s} {'unit':13s} {'reference':24s} {'ref value':>11s} "
          f"{'ratio':>9s}  {'met':7s} target")  # fmt: skip
    for r in rows:
        met = {True: "met", False: "NOT met", None: "-"}[r.get("met")]
        print(
            f"{r['figure']:44s} {r['value']:10.3f} {r['unit']:13s} {r['reference']:24s} "
            f"{r['reference_value']:11.3f} {r['ratio']:9.2f}  {met:7s} {r['target']}"
        )


def main(argv: list[str] | None = None) -> int:
    """Print the mesh figures (``python -m seff_gym.bench.mesh [--quick] [--json FILE]``).

    Without ``OPENBLAS_NUM_THREADS`` in the environment, it runs itself again in a fresh
    process with one BLAS thread: the floor is a one-core figure like the engine's (on a
    loaded machine OpenBLAS's threaded matrix-vector product, from a few 1e5 rows up, ran up
    to 80 times slower than its single-threaded one here; :func:`_floor` also takes
    numpy's einsum, single-threaded, when it is faster).
    """
    import json
    import os
    import subprocess
    import sys

    argv = sys.argv[1:] if argv is None else list(argv)
    parser = argparse.ArgumentParser(prog="python -m seff_gym.bench.mesh")
    parser.add_argument("--quick", action="store_true", help="fewer repeats (noisier)")
    parser.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = parser.parse_args(argv)
    if "OPENBLAS_NUM_THREADS" not in os.environ:
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
        return subprocess.call([sys.executable, "-m", "seff_gym.bench.mesh", *argv], env=env)
    rows = mesh_figures(quick=args.quick)
    _print_rows(rows)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
