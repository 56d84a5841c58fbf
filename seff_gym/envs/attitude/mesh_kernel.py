"""The mesh tiers: both tiers' compiled step with the mesh engine in place of the polygon one.

A satellite built from a CAD mesh with ``engine="mesh"``
(:attr:`seff_gym.engine.geometry.Satellite.engine`) is stepped by these tiers. Each is the
same code as its polygon tier (:data:`seff_gym.envs.attitude.kernel.IDEAL`,
:data:`seff_gym.envs.attitude.flight_kernel.FLIGHT`), compiled again
(:func:`~seff_gym.envs.attitude.kernel.retarget`) with the area engine's
:func:`~seff_gym.engine.area.eval_one` bound to
:func:`~seff_gym.engine.mesh_area.mesh_eval_one`, which takes the same arguments (the
packed mesh as ``fgeo``, ``igeo``; its scratch as ``iwork``) and writes the same results.
So the dynamics, the observation, the reward and the flags are those of the polygon tiers
line for line; only S_eff, its mode id and the silhouette centroid come from the mesh
engine, whose cost per step grows with the silhouette's outline rather than with the
number of faces. Like every tier, each compiles at its first step, and only for a model
that uses it.
"""

from __future__ import annotations

from seff_gym.engine.mesh_area import mesh_eval_one
from seff_gym.envs.attitude import flight_kernel, kernel
from seff_gym.envs.attitude.kernel import make_tier, retarget

__all__ = ["MESH_FLIGHT", "MESH_IDEAL"]

_ENGINE = {"eval_one": mesh_eval_one}

_ideal = retarget("ideal-mesh", (kernel.observe, kernel.step_one), _ENGINE)
MESH_IDEAL = make_tier(
    "ideal-mesh", f"{__name__}:MESH_IDEAL", _ideal["observe"], _ideal["step_one"]
)
"""The ideal tier on the mesh engine."""

_flight = retarget(
    "flight-mesh",
    (flight_kernel.area_and_centroid, flight_kernel.observe_flight, flight_kernel.step_flight),
    _ENGINE,
)
MESH_FLIGHT = make_tier(
    "flight-mesh", f"{__name__}:MESH_FLIGHT", _flight["observe_flight"], _flight["step_flight"]
)
"""The flight tier on the mesh engine."""
