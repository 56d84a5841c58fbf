"""A gallery of satellites given as CAD-style triangle meshes with their mass properties.

Four shapes, each a mesh file (``<name>.obj``) and a geometry file naming it with its mass
properties (``<name>.yaml``), built by :mod:`seff_gym.gallery.build`:

* ``6u-wings``: a 6U bus with two deployable wings at 30 degrees;
* ``12u-dish``: a 12U bus with a concave parabolic dish (deep self-shadowing);
* ``broadband-flat``: a flat-panel broadband bus with one long wing on a boom;
* ``3u-drag-sail``: a 3U with a four-boom square drag sail.

Every environment takes a gallery name as its satellite (``gym.make(id,
satellite="12u-dish")``); loading a mesh needs the ``[mesh]`` extra (trimesh).
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["GALLERY", "gallery_file", "gallery_satellite"]

_HERE = Path(__file__).resolve().parent

GALLERY: tuple[str, ...] = ("6u-wings", "12u-dish", "broadband-flat", "3u-drag-sail")
"""The gallery's satellite names (those of :data:`seff_gym.gallery.build.SATELLITES`)."""


def gallery_file(name: str) -> Path:
    """The geometry file of gallery satellite ``name`` (ValueError naming the known ones)."""
    if name not in GALLERY:
        raise ValueError(f"satellite: unknown gallery name {name!r} (one of {list(GALLERY)})")
    return _HERE / f"{name}.yaml"


def gallery_satellite(name: str):
    """The :class:`~seff_gym.engine.geometry.Satellite` of gallery satellite ``name``."""
    from seff_gym.engine.geometry import Satellite

    return Satellite.from_file(gallery_file(name))
