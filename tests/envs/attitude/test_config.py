"""EnvConfig / RewardConfig validation, derived values and the satellite's area range."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from seff_gym import paper_cubesat
from seff_gym.envs.attitude.config import (
    AREA_SCALE,
    OBS_INDEX,
    OBS_SCALES,
    PAPER_Q0,
    EnvConfig,
    RewardConfig,
    achievable_area_range,
    decode_observation,
)
from seff_gym.envs.attitude.references import SinusoidReference


def test_defaults_follow_the_paper():
    cfg = EnvConfig()
    assert cfg.dt == 0.01 and cfg.control_substeps == 10
    assert math.isclose(cfg.control_period, 0.1)
    assert cfg.episode_seconds == 40.0 and cfg.max_episode_steps == 400
    assert cfg.velocity_inertial == (1.0, 0.0, 0.0)
    assert np.allclose(cfg.sun_inertial, np.array([0, 1, 1]) / np.sqrt(2))
    assert cfg.torque_limit == 5e-3
    assert cfg.obs_dim == 12 and dataclasses.replace(cfg, include_reference=False).obs_dim == 9
    assert np.isclose(np.linalg.norm(PAPER_Q0), 1.0)
    assert np.allclose(
        np.array(PAPER_Q0) * np.linalg.norm([0.96, 0.14, 0.2, 0.14]), [0.96, 0.14, 0.2, 0.14]
    )
    assert cfg.paper_case == 1 and EnvConfig(sun_pointing=True).paper_case == 2
    assert EnvConfig(control_substeps=1).max_episode_steps == 4000


def test_reward_default_follows_the_variant_even_after_replace():
    cfg = EnvConfig()
    assert cfg.reward_config == RewardConfig.tracking()
    sun = dataclasses.replace(cfg, sun_pointing=True)
    assert sun.reward_config == RewardConfig.sun_tracking()
    assert sun.reward_config.sun_weight > 0
    custom = EnvConfig(sun_pointing=True, reward={"track_weight": 0.5, "sun_weight": 0.5})
    assert custom.reward_config == RewardConfig(0.5, 0.5)


def test_directions_are_normalised_and_frozen():
    cfg = EnvConfig(velocity_inertial=(2.0, 0.0, 0.0), panel_normal=(0, 0, -3))
    assert cfg.velocity_inertial == (1.0, 0.0, 0.0)
    assert cfg.panel_normal == (0.0, 0.0, -1.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.dt = 0.1  # type: ignore[misc]


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"dt": 0.0}, "dt"),
        ({"dt": float("nan")}, "dt"),
        ({"torque_limit": -1.0}, "torque_limit"),
        ({"control_substeps": 0}, "control_substeps"),
        ({"control_substeps": 2.5}, "control_substeps"),
        ({"episode_seconds": float("inf")}, "episode_seconds"),
        ({"max_rate": 0.0}, "max_rate"),
        ({"reference": "sine"}, "reference"),
        ({"reference": 3}, "reference"),
        ({"initial_state": "upright"}, "initial_state"),
        ({"initial_state": ([0, 0, 0, 0], [0, 0, 0])}, "initial_state"),
        ({"initial_state": ([1, 0, 0, 0], [0, np.nan, 0])}, "initial_state"),
        ({"initial_rate": 1.5}, "initial_rate"),
        ({"initial_rate": -0.1}, "initial_rate"),
        ({"velocity_inertial": (0, 0, 0)}, "velocity_inertial"),
        ({"sun_inertial": (1, 0)}, "sun_inertial"),
        ({"panel_normal": (np.inf, 0, 0)}, "panel_normal"),
        ({"sun_pointing": 1}, "sun_pointing"),
        ({"include_reference": "yes"}, "include_reference"),
        ({"satellite": 42}, "satellite"),
        ({"paper_reference_probability": 1.5}, "paper_reference_probability"),
        ({"reference_margin": 0.5}, "reference_margin"),
        ({"reference_min_frequency": 0.5}, "reference_min_frequency"),
        ({"reference": "steps", "reference_rise_time": 20.0}, "reference_rise_time"),
        ({"reward": {"track_weight": 0.5}}, "track_weight"),
        ({"reward": {"bogus": 1}}, "reward"),
        ({"reward": RewardConfig(0.5, 0.5)}, "sun_weight"),
        ({"reward": "dense"}, "reward"),
    ],
)
def test_invalid_fields_raise_value_error_naming_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        EnvConfig(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"track_weight": -0.1, "sun_weight": 1.1}, "track_weight"),
        ({"track_weight": 0.6, "sun_weight": 0.6}, "sun_weight"),
        ({"effort_weight": -1.0}, "effort_weight"),
        ({"effort_weight": 1.0}, "effort_weight"),
        ({"sigma_e": 0.0}, "sigma_e"),
        ({"sigma_e": float("nan")}, "sigma_e"),
    ],
)
def test_reward_config_validation(kwargs, field):
    with pytest.raises(ValueError, match=field):
        RewardConfig(**kwargs)


def test_explicit_initial_state_and_reference_are_accepted():
    cfg = EnvConfig(initial_state={"q": [2, 0, 0, 0], "w": [0.01, 0, 0]})
    assert cfg.initial_state == ((1.0, 0.0, 0.0, 0.0), (0.01, 0.0, 0.0))
    ref = SinusoidReference(mean=0.03, amplitude=0.01, period=10.0)
    assert EnvConfig(reference=ref).reference is ref


def test_paper_cubesat_area_range():
    sat = paper_cubesat()
    s_min, s_max = achievable_area_range(sat)
    assert s_min == pytest.approx(100e-4, abs=1e-9)
    assert s_max == pytest.approx(608.33e-4, abs=0.01e-4)
    assert achievable_area_range(sat) is achievable_area_range(sat)  # cached
    dirs = np.random.default_rng(0).normal(size=(2000, 3))
    s = sat.effective_area(dirs)
    assert s.min() >= s_min - 1e-12 and s.max() <= s_max + 1e-12


def test_satellite_from_file(tmp_path):
    x, z = 0.05, 0.075
    data = {
        "parts": [{"box": {"size": [0.1, 0.1, 0.15], "mass": 2.0}}]
        + [
            {
                "plate": {
                    "vertices": [[x, y0, -z], [x, y1, -z], [x, y1, z], [x, y0, z]],
                    "mass": 0.5,
                }
            }
            for y0, y1 in ((0.05, 0.2), (-0.2, -0.05))
        ],
        "panel_normal": [1, 0, 0],
    }
    path = tmp_path / "sat.json"
    path.write_text(json.dumps(data))
    cfg = EnvConfig(satellite=str(path))
    sat = cfg.build_satellite()
    assert sat is cfg.build_satellite()
    assert np.allclose(sat.inertia, paper_cubesat().inertia)
    assert cfg.panel_normal_body() == (1.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="satellite"):
        EnvConfig(satellite=str(tmp_path / "missing.yaml")).build_satellite()


def test_observation_layout_constants_and_decoding():
    assert OBS_INDEX["q"] == slice(0, 4) and OBS_INDEX["w"] == slice(4, 7)
    assert [OBS_INDEX[k] for k in ("e_e", "e_s", "S_d", "S_d_dot", "S_d_ddot")] == [
        7,
        8,
        9,
        10,
        11,
    ]
    assert OBS_SCALES["e_e"] == AREA_SCALE == 1e-2 and OBS_SCALES["w"] == 0.1
    obs = np.arange(12, dtype=np.float32)
    d = decode_observation(obs)
    assert d["e_e"] == pytest.approx(7 * AREA_SCALE)
    assert np.allclose(d["w"], np.array([4, 5, 6]) * 0.1)
    assert "S_d" not in decode_observation(obs[:9])
    assert decode_observation(np.zeros((5, 12)))["q"].shape == (5, 4)


def test_an_env_flies_a_mesh_named_by_its_geometry_file(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    import gymnasium as gym

    scene = trimesh.Scene()
    scene.add_geometry(trimesh.creation.box(extents=(0.10, 0.10, 0.15)), geom_name="hull")
    for name, (y0, y1) in (("wing_plus", (0.05, 0.20)), ("wing_minus", (-0.20, -0.05))):
        q = [[0.05, y0, -0.075], [0.05, y1, -0.075], [0.05, y1, 0.075], [0.05, y0, 0.075]]
        scene.add_geometry(
            trimesh.Trimesh(q, [[0, 1, 2], [0, 2, 3]], process=False), geom_name=name
        )
    scene.export(str(tmp_path / "cubesat.obj"))
    inertia = paper_cubesat().inertia.tolist()
    (tmp_path / "sat.yaml").write_text(
        f"mesh: {{file: cubesat.obj, mass: 3.0, center_of_mass: [0, 0, 0], inertia: {inertia}}}\n"
    )
    runs = []
    for satellite in (None, str(tmp_path / "sat.yaml")):
        env = gym.make("seff_gym/SeffTracking-v0", satellite=satellite)
        obs, _ = env.reset(seed=3)
        trace = [obs]
        for _ in range(20):
            obs, *_ = env.step(np.array([0.3, -0.2, 0.1], np.float32))
            trace.append(obs)
        runs.append(np.array(trace))
    # the same shape (hull triangles a convex body, the wings plates): the same flight
    np.testing.assert_allclose(runs[1], runs[0], rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize(
    "env_id", ["seff_gym/SeffSunTracking-v0", "seff_gym/SeffSunTrackingFlight-v0"]
)
def test_the_reward_field_changes_only_the_reward(env_id):
    """``reward`` is marked a training signal (evaluation scores an agent trained on other
    weights on the benchmark's env): with other weights the observations, the episode's end
    and the scored errors are the same to the bit along the same actions; the reward is not."""
    import gymnasium as gym

    import seff_gym  # noqa: F401  (registers the ids)

    marked = {f.name for f in dataclasses.fields(EnvConfig) if f.metadata.get("training_signal")}
    assert marked == {"reward"}
    other = RewardConfig(track_weight=0.5, sun_weight=0.5, sigma_e=0.01)
    envs = [gym.make(env_id), gym.make(env_id, reward=other)]
    firsts = [env.reset(seed=3)[0] for env in envs]
    np.testing.assert_array_equal(firsts[0], firsts[1])
    rng = np.random.default_rng(0)
    rewards = []
    for _ in range(60):
        action = rng.uniform(-1, 1, 3).astype(np.float32)
        (o0, r0, t0, u0, i0), (o1, r1, t1, u1, i1) = (env.step(action) for env in envs)
        np.testing.assert_array_equal(o0, o1)
        assert (t0, u0) == (t1, u1)
        assert (i0["e_e"], i0["e_s"]) == (i1["e_e"], i1["e_s"])
        rewards.append((r0, r1))
        if t0 or u0:
            break
    assert any(r0 != r1 for r0, r1 in rewards)
