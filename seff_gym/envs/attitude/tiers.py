"""The attitude model's tiers over each area engine, and the one a model steps with.

A tier (:class:`~seff_gym.envs.attitude.kernel.Tier`) is one set of compiled entry points.
The ideal and the flight tier are written once, against the polygon engine's
:func:`~seff_gym.engine.area.eval_one` (:data:`seff_gym.envs.attitude.kernel.IDEAL`,
:data:`seff_gym.envs.attitude.flight_kernel.FLIGHT`). The tiers here are the same code,
compiled again (:func:`~seff_gym.envs.attitude.kernel.retarget`) with ``eval_one`` bound
to another engine entry that takes the same arguments and writes the same results, so
the dynamics, the observation, the reward and the flags are those of the polygon tiers
line for line:

- the **scan tiers** (:data:`SCAN_IDEAL`, :data:`SCAN_FLIGHT`), on
  :func:`~seff_gym.engine.area.eval_one_scan`: the polygon engine without its region grid,
  bit for bit the same for a satellite that never shows more than ``grid_min`` regions
  (the paper's CubeSat, so every registered id), and half the compile;
- the **mesh tiers** (:data:`MESH_IDEAL`, :data:`MESH_FLIGHT`), on
  :func:`~seff_gym.engine.mesh_area.mesh_eval_one`, for a satellite built from a CAD mesh
  with ``engine="mesh"`` (:attr:`seff_gym.engine.geometry.Satellite.engine`; the packed
  mesh as ``fgeo``, ``igeo``, its scratch as ``iwork``), whose cost per step grows with
  the silhouette's outline rather than with the number of faces.

:func:`tier_for` picks a model's tier when it is built. Like every tier, each compiles at
its first step, and only for a model that uses it.
"""

from __future__ import annotations

from typing import Any

from seff_gym.engine.area import eval_one_scan
from seff_gym.engine.mesh_area import mesh_eval_one
from seff_gym.envs.attitude import flight_kernel, kernel
from seff_gym.envs.attitude.kernel import Tier, make_tier, retarget

__all__ = ["MESH_FLIGHT", "MESH_IDEAL", "SCAN_FLIGHT", "SCAN_IDEAL", "tier_for"]


def _over(engine: Any, tag: str) -> tuple[Tier, Tier]:
    """The ideal and the flight tier with ``eval_one`` bound to ``engine``: the tiers
    ``ideal-<tag>`` and ``flight-<tag>``, at ``<TAG>_IDEAL`` and ``<TAG>_FLIGHT`` here."""
    bind = {"eval_one": engine}
    ideal = retarget(f"ideal-{tag}", (kernel.observe, kernel.step_one), bind)
    flight = retarget(
        f"flight-{tag}",
        (flight_kernel.area_and_centroid, flight_kernel.observe_flight, flight_kernel.step_flight),
        bind,
    )
    home = f"{__name__}:{tag.upper()}"
    return (
        make_tier(f"ideal-{tag}", f"{home}_IDEAL", ideal["observe"], ideal["step_one"]),
        make_tier(
            f"flight-{tag}", f"{home}_FLIGHT", flight["observe_flight"], flight["step_flight"]
        ),
    )


SCAN_IDEAL, SCAN_FLIGHT = _over(eval_one_scan, "scan")
"""The ideal and the flight tier on the polygon engine's scan entry."""

MESH_IDEAL, MESH_FLIGHT = _over(mesh_eval_one, "mesh")
"""The ideal and the flight tier on the mesh engine."""


def tier_for(entry_kind: str, flight: bool) -> Tier:
    """The tier a model steps with, for its satellite's engine entry
    (:attr:`seff_gym.engine.geometry.Satellite.engine_entry`): the mesh tiers on the mesh
    engine, the scan tiers for a polygon satellite that never takes the region grid
    (:func:`~seff_gym.engine.area.may_use_grid`), else the polygon tiers."""
    pair = {
        "mesh": (MESH_IDEAL, MESH_FLIGHT),
        "scan": (SCAN_IDEAL, SCAN_FLIGHT),
        "grid": (kernel.IDEAL, flight_kernel.FLIGHT),
    }[entry_kind]
    return pair[1] if flight else pair[0]
