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

__all__ = ["make_layout", "widths", "MAX_WHEELS", "STATE", "PARAMS", "OUTPUTS", "OBSERVATION"]

MAX_WHEELS: int = 4
"""Reaction wheels an environment supports (the 4-wheel pyramid)."""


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
        # flight tier (zero and unused in the ideal tier)
        ("wheel_momentum", MAX_WHEELS),  # spin-axis momenta h [N m s]
        ("gyro_bias", 3),  # [rad/s]
        ("pending_action", 3),  # commanded torque applied next period (actuation delay)
        ("aero_torque", 3),  # drag torque held over the next period [N m]
        ("noise_seed", 1),  # this episode's sensor-noise seed
        ("inertia", 9),  # this episode's (randomised) inertia, row-major [kg m^2]
        ("inertia_inv", 9),
        ("center_of_mass", 3),  # body axes [m]
        ("drag_coefficient", 1),  # C_D
        ("density", 1),  # [kg/m^3]
        ("wheel_max_torque", 1),  # [N m]
        ("wheel_max_momentum", 1),  # [N m s]
        ("noise_scale", 1),  # factor on the sensor noise levels
        ("srp_torque", 3),  # solar-pressure torque held over the next period [N m]
    ),
)
"""State of one satellite (in the flight tier also this episode's drawn plant)."""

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
        ("eclipse", 1),  # 1 in the Earth's shadow (flight tier with an orbit)
        ("wheel_momentum", MAX_WHEELS),  # h / capacity (flight tier with wheels)
    ),
)
"""The features of the observation vector, in order: ``S_d``, ``S_d'``, ``S_d''`` only
with ``include_reference``; ``eclipse`` and one ``wheel_momentum`` per wheel only in the
flight tier (``PARAMS.obs_index`` maps each observation entry to its feature)."""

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
        ("obs_index", OBSERVATION.size),  # feature of each observation entry
        # flight tier
        ("flight", 1),  # 1: the flight tier's step
        ("n_wheels", 1),  # 0: the ideal torque box
        ("wheel_axes", 3 * MAX_WHEELS),  # A (3 x MAX_WHEELS, row-major, unit columns)
        ("wheel_command", 3 * MAX_WHEELS),  # A^+ (MAX_WHEELS x 3, row-major)
        ("wheel_friction", 3),  # J_s, c_v, c_c (seff_gym.dynamics.flight.WHEEL_PACK)
        ("orbit_on", 1),
        ("orbit", 8),  # seff_gym.dynamics.flight.ORBIT_PACK
        ("shadow_ratio", 1),  # R_E / r
        ("orbit_speed", 1),  # [m/s]
        ("gravity_gradient", 1),
        ("eclipse", 1),
        ("aero", 1),
        ("sensors", 1),
        ("star_sigma", 3),  # star-tracker noise per axis [rad]
        ("gyro_arw", 1),  # [rad/s^(1/2)]
        ("gyro_rrw", 1),  # [rad/s^(3/2)]
        ("delay", 1),  # one control period of actuation delay
        ("srp", 1),  # P C_R [N/m^2] of the solar pressure (0: off)
    ),
)
"""Packed parameters of one model (:func:`seff_gym.envs.attitude.kernel.pack_parameters`)."""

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
        # flight tier
        ("wheel_momentum", MAX_WHEELS),  # h [N m s]
        ("wheel_clipped", 1),  # wheel torques clipped to the limit
        ("wheel_saturated", 1),  # wheel torques limited by the momentum capacity
        ("density", 1),  # [kg/m^3]
        ("eclipse", 1),  # in the Earth's shadow
        ("aero_torque", 3),  # drag torque held over the period [N m]
        ("gravity_torque", 3),  # gravity gradient at the observed state [N m]
        ("drag_force", 3),  # [N], body axes
        ("q_true", 4),  # true attitude (the observation holds the measured one)
        ("w_true", 3),  # true body rate [rad/s]
        ("srp_force", 3),  # solar radiation pressure force [N], body axes
        ("srp_torque", 3),  # its torque, held over the period [N m]
    ),
)
"""Outputs of one step or observation (decoded into ``info`` by the model)."""
