"""Planar polygon utilities shared by the geometry and the area engine.

A polygon is a ``(k, 3)`` array of vertices in order around its boundary, planar,
convex or not.  Nothing here knows about satellites.
"""

from __future__ import annotations

import numpy as np

__all__ = ["polygon_moments", "polygon_normal_area"]


def polygon_normal_area(vertices: np.ndarray) -> tuple[np.ndarray, float]:
    """Unit normal (right-hand rule on the vertex order) and area of a planar polygon.

    Newell's method: exact for any simple planar polygon, convex or not.
    """
    v = np.asarray(vertices, dtype=float)
    nxt = np.roll(v, -1, axis=0)
    n = 0.5 * np.cross(v, nxt).sum(axis=0)
    area = float(np.linalg.norm(n))
    if area == 0.0:
        return np.zeros(3), 0.0
    return n / area, area


def polygon_moments(v: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Area, first moment and second-moment tensor (integral of r r^T dA) of a planar polygon.

    Signed triangle fan from vertex 0: exact for simple polygons, convex or not.
    """
    n, _ = polygon_normal_area(v)
    m0, m1, m2 = 0.0, np.zeros(3), np.zeros((3, 3))
    a = v[0]
    for b, c in zip(v[1:-1], v[2:], strict=True):
        area = 0.5 * float(np.cross(b - a, c - a) @ n)  # signed
        s = a + b + c
        m0 += area
        m1 += area * s / 3.0
        m2 += area / 12.0 * (np.outer(a, a) + np.outer(b, b) + np.outer(c, c) + np.outer(s, s))
    return m0, m1, m2
