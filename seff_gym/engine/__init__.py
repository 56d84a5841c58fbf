"""The S_eff engine: satellite geometry and its exact silhouette (no dynamics).

* :mod:`~seff_gym.engine.polygons`: planar polygon utilities;
* :mod:`~seff_gym.engine.geometry`: :class:`Satellite` (closed bodies and plates, mass
  properties), :class:`Box`, :class:`Plate` and the paper's CubeSat;
* :mod:`~seff_gym.engine.area`: the exact S_eff, its centroid, G = dS/dw and G' (the
  paper's Proposition 1), compiled;
* :mod:`~seff_gym.engine.area_range`: the achievable range ``[S_min, S_max]``;
* :mod:`~seff_gym.engine.sun`: the Sun-pointing error e_s and its rate H (Section 4.3);
* :mod:`~seff_gym.engine.mesh`: triangle meshes (CAD files through trimesh, the ``[mesh]``
  extra) as satellites, :class:`~seff_gym.engine.mesh.MeshSatellite`;
* :mod:`~seff_gym.engine.mesh_area`: the exact S_eff of a mesh from its contour edges
  (work growing with the silhouette's outline, not the face count).
"""

from seff_gym.engine.area import (
    area_derivatives,
    area_jacobian,
    area_jacobian_rate,
    effective_area,
    silhouette_centroid,
    visibility_mode,
)
from seff_gym.engine.geometry import Box, Plate, Satellite, paper_cubesat

__all__ = [
    "Box",
    "Plate",
    "Satellite",
    "area_derivatives",
    "area_jacobian",
    "area_jacobian_rate",
    "effective_area",
    "paper_cubesat",
    "silhouette_centroid",
    "visibility_mode",
]
