"""Finite-but-absurd inputs either work correctly or are refused by a ValueError naming the
field (table-driven: a new field is covered by adding a row), and random configurations
either raise a named error or step inside the observation space (Hypothesis)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import seff_gym  # noqa: F401  (registers the ids)
from seff_gym.dynamics.atmosphere import AtmosphereConfig
from seff_gym.dynamics.disturbances import AerodynamicsConfig
from seff_gym.dynamics.flight import FlightConfig
from seff_gym.dynamics.orbit import OrbitConfig
from seff_gym.dynamics.randomization import RandomizationConfig
from seff_gym.dynamics.sensors import SensorConfig
from seff_gym.dynamics.wheels import ReactionWheelConfig
from seff_gym.envs import EnvConfig
from seff_gym.envs.formation.config import FormationConfig

TRACKING, SUN, FORMATION = (
    "seff_gym/SeffTracking-v0",
    "seff_gym/SeffSunTracking-v0",
    "seff_gym/DragFormation-v0",
)
HUGE = [1e308, 1e308, 0.0]

# (field as named in the error, constructor, keyword arguments)
REFUSED = [
    ("reference_max_frequency", EnvConfig, {"reference_max_frequency": 1e300}),
    *[
        (name, EnvConfig, {name: value})
        for name in ("control_substeps", "reference_components", "reference_steps")
        for value in (math.nan, math.inf, "abc", 2.5, True, 10**12)
    ],
    ("reference_components", EnvConfig, {"reference_components": 10**7}),
    ("initial_state", EnvConfig, {"initial_state": ([0.0, 0.0, 0.0, 0.0], [0, 0, 0])}),
    ("sun_inertial", EnvConfig, {"sun_inertial": [0.0, 0.0, 0.0]}),
    ("velocity_inertial", EnvConfig, {"velocity_inertial": [math.nan, 1.0, 0.0]}),
    ("altitude", OrbitConfig, {"altitude": 1e200}),
    ("wheel_inertia", ReactionWheelConfig, {"wheel_inertia": 1e-300}),
    ("viscous_friction", ReactionWheelConfig, {"viscous_friction": 1e300}),
    ("coulomb_friction", ReactionWheelConfig, {"coulomb_friction": 1e300}),
    ("max_momentum", ReactionWheelConfig, {"max_momentum": 1e300}),
    ("density_scale", RandomizationConfig, {"density_scale": (0.5, 1e300)}),
    ("drag_coefficient", RandomizationConfig, {"drag_coefficient": (2.0, 1e300)}),
    ("center_of_mass_offset", RandomizationConfig, {"center_of_mass_offset": 1e300}),
    ("inertia_scale", RandomizationConfig, {"inertia_scale": (0.9, 1e300)}),
    ("drag_coefficient", AerodynamicsConfig, {"drag_coefficient": 1e300}),
    ("center_of_mass_offset", AerodynamicsConfig, {"center_of_mass_offset": [1e300, 0, 0]}),
    ("density_scale", AtmosphereConfig, {"density_scale": 1e300}),
    ("ap", AtmosphereConfig, {"ap": 1e6}),
    ("altitude_m", FormationConfig, {"altitude_m": 1e200}),
    ("episode_seconds", FormationConfig, {"episode_seconds": 1e10}),
    ("episode_seconds", EnvConfig, {"episode_seconds": 1e10}),
]


@pytest.mark.parametrize(
    ("field", "cls", "kwargs"),
    REFUSED,
    ids=[f"{c.__name__}.{f}={list(k.values())[0]!r}"[:60] for f, c, k in REFUSED],
)
def test_absurd_value_is_refused_by_name(field, cls, kwargs) -> None:
    with pytest.raises(ValueError, match=field):
        cls(**kwargs)


def test_flight_extremes_are_refused_inside_the_env_config() -> None:
    """The same bounds reached through the env's ``flight`` dict, as ``gym.make`` gets it."""
    for flight, field in (
        ({"wheels": {"viscous_friction": 1e300}}, "viscous_friction"),
        ({"orbit": {"altitude": 1e200}}, "altitude"),
        ({"randomization": {"density_scale": (1.0, 1e300)}}, "density_scale"),
    ):
        with pytest.raises(ValueError, match=field):
            EnvConfig(flight=flight)


# fields that take any finite non-zero vector: they must be normalised without overflow
WORKS = [
    (SUN, {"sun_inertial": HUGE}),
    (SUN, {"panel_normal": HUGE}),
    (TRACKING, {"velocity_inertial": HUGE}),
    (TRACKING, {"initial_state": ([1e308, 1e308, 0.0, 0.0], [0.0, 0.0, 0.0])}),
    (TRACKING, {"sun_inertial": [1e-320, 0.0, 0.0]}),  # subnormal: scaled up first
]


@pytest.mark.parametrize(("env_id", "kwargs"), WORKS, ids=[str(k)[:50] for _, k in WORKS])
def test_extreme_vectors_are_normalised_and_the_env_steps_inside_its_space(env_id, kwargs):
    env = gym.make(env_id, **kwargs)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    for _ in range(20):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs) and np.isfinite(r)
        assert not info["non_finite"]
    cfg = env.unwrapped.config
    for name in ("velocity_inertial", "sun_inertial"):
        assert abs(np.linalg.norm(getattr(cfg, name)) - 1.0) < 1e-12
    np.testing.assert_allclose(np.linalg.norm(cfg.panel_normal_body()), 1.0, atol=1e-12)


BAD_ACTIONS = ["abc", {"a": 1}, np.array([1, 2, 3], dtype=object), np.array([1j, 0, 0]), None]


@pytest.mark.parametrize("action", BAD_ACTIONS, ids=[repr(a)[:30] for a in BAD_ACTIONS])
def test_non_numeric_actions_are_refused_by_name(action) -> None:
    env = gym.make(TRACKING).unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action must be 3 real number"):
        env.step(action)
    venv = gym.make_vec(TRACKING, num_envs=2, vectorization_mode="vector_entry_point")
    venv.reset(seed=0)
    batch = np.array([action, action], dtype=object) if not isinstance(action, str) else action
    with pytest.raises(ValueError, match="actions must be a"):
        venv.step(batch)
    with pytest.raises(ValueError, match="actions must be a"):
        venv.step(np.full((2, 3), 1j))  # numpy alone would drop the imaginary part


# ---------------------------------------------------------------- property test
_VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-1e3, max_value=1e3),
    st.floats(min_value=1e-3, max_value=10.0),  # mostly accepted values
    st.integers(min_value=1, max_value=20),
    st.integers(min_value=-(10**13), max_value=10**13),
    st.sampled_from(["abc", None, True, (), [1.0, 2.0]]),
)
_FIELDS = (
    "torque_limit",
    "dt",
    "control_substeps",
    "episode_seconds",
    "reference_margin",
    "reference_components",
    "reference_min_frequency",
    "reference_max_frequency",
    "reference_steps",
    "reference_rise_time",
    "initial_rate",
    "max_rate",
    "paper_reference_probability",
)
_VECTORS = st.lists(
    st.floats(allow_nan=False, allow_infinity=False, width=64), min_size=3, max_size=3
)


@st.composite
def _configs(draw: st.DrawFn) -> dict:
    kwargs = {
        name: draw(_VALUES)
        for name in draw(st.lists(st.sampled_from(_FIELDS), unique=True, max_size=3))
    }
    if draw(st.booleans()):
        kwargs["sun_inertial"] = draw(_VECTORS)
    if draw(st.booleans()):
        kwargs["reference"] = draw(st.sampled_from(["paper", "random", "steps", "mixed"]))
    kwargs.setdefault("episode_seconds", 4.0)  # keep stepped episodes short
    return kwargs


@settings(
    max_examples=100,
    deadline=None,
    derandomize=True,  # the same examples on every run and machine
    suppress_health_check=[HealthCheck.too_slow],
)
@given(_configs())
def test_random_configs_raise_a_named_error_or_step_inside_the_space(kwargs) -> None:
    try:
        env = gym.make(TRACKING, **kwargs)
    except ValueError as exc:
        assert any(name in str(exc) for name in kwargs), (kwargs, str(exc))
        return
    obs, _ = env.reset(seed=0)
    space = env.observation_space
    assert space.contains(obs)
    rng = np.random.default_rng(0)
    for _ in range(100):
        obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
        assert space.contains(obs) and np.isfinite(r), kwargs
        if term or trunc:
            obs, _ = env.reset()


def test_random_flight_plant_extremes_step_inside_the_space() -> None:
    """Accepted flight values at the edges of their ranges: every step in the space, any
    non-finite quantity flagged (the terminal observation is inside the space too)."""
    flight = FlightConfig(
        wheels=ReactionWheelConfig(wheel_inertia=1e-9, viscous_friction=1.0, coulomb_friction=1.0),
        sensors=SensorConfig(),
        randomization=RandomizationConfig(density_scale=(1.0, 100.0), center_of_mass_offset=10),
    )
    env = gym.make("seff_gym/SeffTrackingFlight-v0", flight=flight)
    obs, _ = env.reset(seed=0)
    for _ in range(50):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs) and np.isfinite(r)
        if term or trunc:
            break
