"""Named layouts of the flat arrays that the compiled step works on.

The kernels take flat ``float64`` vectors (cheap to dispatch in numba) for the packed
parameters, the state of one satellite and the step's outputs. Each layout is generated
from one ordered list of ``(name, width)`` pairs, so adding a field is one line and cannot
shift another by hand. A layout is a namedtuple of start offsets (numba reads a global
namedtuple as compile-time constants) with the total length in ``size``::

    STATE.w          # 4: w occupies state[4:7]
    STATE.size       # 9

:data:`OBSERVATION` is the observation vector's layout (its feature order is part of the
public API: the backstepping baselines decode it).
"""

from __future__ import annotations

from collections import namedtuple
from typing import Any

__all__ = ["make_layout", "widths", "STATE", "PARAMS", "OUTPUTS", "OBSERVATION"]


def make_layout(name: str, fields: tuple[tuple[str, int], ...]) -> Any:
    """A namedtuple of the start offsets of ``fields`` (in order) plus ``size``."""
    names, offsets, offset = [], [], 0
    for field, width in fields:
        if width < 1:
            raise ValueError(f"{name}.{field}: width must be >= 1, got {width}")
        names.append(field)
        offsets.append(offset)
        offset += width
    cls = namedtuple(name, [*names, "size"])
    cls.widths = dict(fields)  # type: ignore[attr-defined]
    return cls(*offsets, offset)


def widths(layout: Any) -> dict[str, int]:
    """``{field: width}`` of a layout made by :func:`make_layout`."""
    return dict(type(layout).widths)


STATE = make_layout(
    "State",
    (
        ("q", 4),  # attitude quaternion [eta, eps] as integrated
        ("w", 3),  # body rate [rad/s]
        ("t", 1),  # time [s]
        ("step", 1),  # control steps taken in this episode
    ),
)
"""State of one satellite."""

OBSERVATION = make_layout(
    "Observation",
    (
        ("q", 4),  # quaternion, sign chosen so that eta >= 0
        ("w", 3),  # w / W_SCALE
        ("e_e", 1),  # (S_d - S_eff) / AREA_SCALE
        ("e_s", 1),  # Sun error in [0, 2]
        ("S_d", 1),  # S_d / AREA_SCALE (with include_reference)
        ("S_d_dot", 1),  # S_d' / AREA_RATE_SCALE
        ("S_d_ddot", 1),  # S_d'' / AREA_ACC_SCALE
    ),
)
"""The observation vector (the last three only with ``include_reference``)."""

PARAMS = make_layout(
    "Params",
    (
        ("dt", 1),  # RK4 step [s]
        ("substeps", 1),  # RK4 steps per control period
        ("torque_limit", 1),  # per-axis torque of a full action [N m]
        ("inertia", 9),  # I, row-major [kg m^2]
        ("inertia_inv", 9),  # I^-1, row-major
        ("velocity", 3),  # v^i (unit)
        ("sun", 3),  # k^i (unit)
        ("panel_normal", 3),  # n^b (unit)
        ("max_rate", 1),  # tumble bound on |w| [rad/s]
        ("sigma_e", 1),  # reward width of e_e [m^2]
        ("track_weight", 1),
        ("sun_weight", 1),
        ("effort_weight", 1),
        ("max_steps", 1),  # control steps per episode
        ("obs_dim", 1),
        ("obs_low", OBSERVATION.size),  # observation box
        ("obs_high", OBSERVATION.size),
        ("area_tol", 1),  # the area engine's distance tolerance
    ),
)
"""Packed parameters of one model (:func:`seff_gym.envs.kernel.pack_parameters`)."""

OUTPUTS = make_layout(
    "Outputs",
    (
        ("reward", 1),
        ("S_eff", 1),  # [m^2]
        ("S_d", 1),  # [m^2]
        ("e_e", 1),  # S_d - S_eff [m^2]
        ("e_s", 1),
        ("sun_projection", 1),  # n^b . k^b
        ("torque", 3),  # applied body torque [N m]
        ("mode", 1),  # face-visibility mode id
        ("saturated", 1),  # action components clipped (0-3)
        ("tumbled", 1),  # |w| > max_rate
        ("truncated", 1),  # time limit reached
        ("t", 1),  # [s]
        ("S_d_dot", 1),  # [m^2/s]
        ("S_d_ddot", 1),  # [m^2/s^2]
        ("non_finite", 1),  # the state became NaN or inf (the episode ends)
        ("reward_track", 1),  # the reward's terms: they add up to reward
        ("reward_sun", 1),
        ("reward_effort", 1),
    ),
)
"""Outputs of one step or observation (decoded into ``info`` by the model)."""
