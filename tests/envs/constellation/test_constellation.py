"""``DragConstellation-v0``: Gymnasium conventions, vector rows equal to single envs, slot
capture, collision and re-entry on constructed fleets, the battery's energy balance, the
power curve, and the baselines against the analytic minimum-time bound."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import seff_gym  # noqa: F401  (registers the ids)
from seff_gym.dynamics.earth import MU_EARTH, R_EARTH
from seff_gym.engine.power import power_curve
from seff_gym.envs.constellation import ConstellationConfig, ConstellationEnv
from seff_gym.envs.registration import CONSTELLATION_ID

SMALL = {"n_satellites": 4}


def test_the_id_passes_gymnasiums_checker_and_has_the_documented_spaces() -> None:
    env = gym.make(CONSTELLATION_ID)
    check_env(env.unwrapped, skip_render_check=True)
    assert env.observation_space.shape == (12 * 8,) and env.action_space.shape == (12,)
    with pytest.raises(TypeError, match="unexpected keyword argument 'frameskip'"):
        gym.make(CONSTELLATION_ID, frameskip=2)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("n_satellites", 1),
        ("n_satellites", 10**6),
        ("n_satellites", math.nan),
        ("altitude_m", 1e200),
        ("integration_step", 700.0),
        ("episode_seconds", 1e12),
        ("initial_charge", 0.0),
        ("target_phases", [0.0, 1.0]),
        ("reentry_altitude_m", 600e3),
    ],
)
def test_bad_settings_name_the_field(field: str, value) -> None:
    with pytest.raises(ValueError, match=field):
        ConstellationConfig(**{field: value})


def test_vector_rows_equal_single_envs_seeded_alike() -> None:
    venv = gym.make_vec(CONSTELLATION_ID, 3, vectorization_mode="vector_entry_point", **SMALL)
    obs, _ = venv.reset(seed=5)
    envs = [gym.make(CONSTELLATION_ID, **SMALL) for _ in range(3)]
    singles = [e.reset(seed=5 + i)[0] for i, e in enumerate(envs)]
    np.testing.assert_array_equal(obs, np.stack(singles))
    rng = np.random.default_rng(0)
    for _ in range(30):
        act = rng.uniform(-1, 1, (3, 4)).astype(np.float32)
        obs, rew, term, trunc, info = venv.step(act)
        for i, e in enumerate(envs):
            o, r, te, tr, inf = e.step(act[i])
            np.testing.assert_array_equal(obs[i], o)
            assert rew[i] == r and term[i] == te and trunc[i] == tr
            assert info["min_separation_m"][i] == inf["min_separation_m"]


def _fleet_in_slots(env: ConstellationEnv) -> None:
    """Put the fleet exactly in its slots on one orbit (no relative drift)."""
    rows = env.episode
    a0 = R_EARTH + env.config.altitude_m
    rows.a[0] = a0
    rows.u[0] = rows.offsets[0] + 1.0


def test_a_fleet_held_in_its_slots_is_captured_after_hold_seconds() -> None:
    env = ConstellationEnv(**SMALL, hold_seconds=43200.0)
    env.reset(seed=0)
    _fleet_in_slots(env)
    hold = env.config.hold_steps
    for k in range(1, hold + 1):
        obs, reward, term, trunc, info = env.step(np.zeros(4, np.float32))  # one area: no drift
        assert info["max_phase_error"] < 1e-9
        assert term == (k == hold) and bool(info["captured"]) == (k == hold)
    # the capture earns the rest of the episode at full reward
    assert reward == pytest.approx(1.0 + env.config.max_episode_steps - hold, rel=1e-9)


def test_two_satellites_too_close_end_the_episode_as_a_collision() -> None:
    env = ConstellationEnv(**SMALL)
    env.reset(seed=0)
    rows = env.episode
    rows.u[0, 1] = rows.u[0, 0] - 100.0 / rows.a[0, 0]  # 100 m behind satellite 0
    obs, reward, term, trunc, info = env.step(np.zeros(4, np.float32))
    assert term and info["collision"] and info["min_separation_m"] < 500.0
    assert not info["captured"]


def test_a_satellite_below_the_reentry_altitude_ends_the_episode() -> None:
    env = ConstellationEnv(**SMALL)
    env.reset(seed=0)
    env.episode.a[0, 2] = R_EARTH + 190e3
    obs, reward, term, trunc, info = env.step(np.zeros(4, np.float32))
    assert term and info["reentry"] and info["min_altitude_m"] < 200e3


@pytest.mark.parametrize("command", [-1.0, 0.0, 1.0])
def test_battery_energy_balance_of_one_decision(command: float) -> None:
    env = ConstellationEnv(**SMALL)
    env.reset(seed=0)
    cfg, model = env.config, env.model
    before = env.episode.charge[0].copy()
    obs, reward, term, trunc, info = env.step(np.full(4, command, np.float32))
    lo, hi = model.area_range
    area = lo + 0.5 * (command + 1.0) * (hi - lo)
    a = env.episode.a[0]
    sunlit = 1.0 - np.arcsin(R_EARTH / a) / math.pi
    watts = cfg.panel_power_w * np.interp(area, model.areas, model.projection) * sunlit - cfg.load_w
    want = np.clip(before + watts * cfg.decision_period / 3600.0 / cfg.battery_wh, 0.0, 1.0)
    np.testing.assert_allclose(info["charge"], want, rtol=0, atol=1e-15)
    np.testing.assert_allclose(info["area"], area)


def test_an_empty_battery_puts_the_satellite_in_safe_mode_at_its_best_power_area() -> None:
    env = ConstellationEnv(**SMALL, load_w=30.0)  # a load no attitude can feed
    env.reset(seed=0)
    for _ in range(3):
        obs, reward, term, trunc, info = env.step(np.ones(4, np.float32))
    assert info["n_safe"] == 4 and info["min_charge"] == 0.0
    np.testing.assert_allclose(info["area"], env.model.power_area)
    assert reward < 1.0 - 0.5 + 1e-12  # half the reward is lost in safe mode


def test_power_curve_of_the_paper_cubesat() -> None:
    """Flow along the hull's long axis (S_min): the panel normal +x is square to it, so a
    roll about the flow turns the panels full on to a Sun square to the flow."""
    from seff_gym import paper_cubesat

    areas, proj = power_curve(paper_cubesat())
    assert proj[0] == pytest.approx(1.0, abs=1e-6)
    assert np.all((proj >= 0) & (proj <= 1 + 1e-12)) and proj[-1] < proj[0]


def test_mean_motion_in_info_is_keplers() -> None:
    env = ConstellationEnv(**SMALL)
    env.reset(seed=0)
    rows = env.episode
    n = np.sqrt(MU_EARTH / rows.a[0] ** 3)
    np.testing.assert_allclose(rows.drift_error[0], n - n.mean(), rtol=0, atol=1e-18)


def test_the_baselines_phase_12_satellites_within_1_5x_the_bound() -> None:
    """The issue's target on the default scenario (12 paper CubeSats at 510 km): both
    laws capture within 1.5x the minimum-time bound, with no separation violation and no
    battery depletion."""
    from baselines.constellation import MinimumTimeBangBang, PlanetPhasing, fly

    env = gym.make(CONSTELLATION_ID)
    for law in (MinimumTimeBangBang(env), PlanetPhasing(env)):
        res = fly(env, law, seed=0)
        assert res["captured"] and not res["collision"], res
        assert res["bound_days"] <= res["days"] <= 1.5 * res["bound_days"], res
        assert res["min_charge"] > 0.0 and res["min_separation_m"] >= 500.0, res


def test_the_bounds_order_and_the_pair_bound_is_a_closed_form() -> None:
    from baselines.constellation import minimum_time_bounds

    lower, estimate = minimum_time_bounds(np.array([0.5, -0.5]), np.zeros(2), 1e-12)
    assert lower == pytest.approx(2.0 * math.sqrt(1.0 / 1e-12))  # pair: 1 rad at alpha
    assert estimate == pytest.approx(2.0 * math.sqrt(0.5 / 0.5e-12))
    assert lower <= estimate * (1 + 1e-12)


@pytest.mark.parametrize(
    "value",
    [
        {"f107": [150.0]},
        {"f107": [150.0, 160.0], "ap": [4.0]},
        {"f107": [-1.0], "ap": [4.0]},
        {"f107": [150.0], "ap": [4.0], "kp": [1.0]},
        [150.0, 4.0],
    ],
)
def test_bad_solar_activity_series_are_named(value) -> None:
    with pytest.raises(ValueError, match="solar_activity"):
        ConstellationConfig(solar_activity=value)


def test_a_solar_activity_series_scales_each_days_decay_by_nrlmsis() -> None:
    """Day by day, the orbits decay at NRLMSIS's density under that day's activity: over
    one day the semi-major axis loss scales with the day's factor on the exponential
    profile, and the last day's factor holds beyond the series."""
    pytest.importorskip("pymsis")
    from seff_gym.envs.constellation.model import density_profile

    activity = {"f107": [70.0, 250.0], "ap": [4.0, 30.0]}
    _, factors = density_profile(ConstellationConfig(solar_activity=activity))
    assert factors[0] < 0.5 < 2.0 < factors[1]  # solar minimum vs a storm at maximum

    def loss(**kw) -> np.ndarray:
        env = ConstellationEnv(**SMALL, **kw)
        env.reset(seed=0)
        a0 = env.episode.a[0].copy()
        for _ in range(24):
            env.step(np.zeros(4, np.float32))
        day1 = a0 - env.episode.a[0]
        for _ in range(48):
            env.step(np.zeros(4, np.float32))
        return day1, a0 - env.episode.a[0] - day1

    plain_1, plain_23 = loss()
    series_1, series_23 = loss(solar_activity=activity)
    np.testing.assert_allclose(series_1 / plain_1, factors[0], rtol=2e-3)
    # days 2-3 at the last day's factor; the orbits have parted by ~0.3 % of a scale
    # height by then, which the exponential profile turns into ~0.3 % more decay
    np.testing.assert_allclose(series_23 / plain_23, factors[1], rtol=1e-2)
    storm = {"f107": [250.0], "ap": [30.0]}  # its 81-day mean is 250, the series' was 160
    (storm_factor,) = density_profile(ConstellationConfig(solar_activity=storm))[1]
    storm_1, _ = loss(solar_activity=storm)
    # nine times the decay: the orbit sinks ~0.4 % of a scale height within the day
    np.testing.assert_allclose(storm_1 / plain_1, storm_factor, rtol=1e-2)


def test_below_the_release_the_decay_follows_nrlmsis_not_the_exponential_profile() -> None:
    """The factor on the exponential model is NRLMSIS's at every altitude the fleet can
    reach, not only at the release: off the nodes within 0.5 % of NRLMSIS itself; and a
    fleet moved 137 km below its release (where the two models' scale heights differ by
    more than 5 %) decays over a decision at NRLMSIS's density there, each day's."""
    pytest.importorskip("pymsis")
    from seff_gym.dynamics.atmosphere import (
        AtmosphereConfig,
        exponential_density_array,
        msis_density,
    )
    from seff_gym.dynamics.earth import MU_EARTH, R_EARTH
    from seff_gym.dynamics.mean_elements import profile_factor
    from seff_gym.envs.constellation.model import density_profile

    activity = {"f107": [70.0, 250.0], "ap": [4.0, 30.0]}
    config = ConstellationConfig(solar_activity=activity)
    profile, daily = density_profile(config)
    assert profile.h0 <= config.reentry_altitude_m
    assert profile.h0 + profile.dh * (profile.log_ratio.shape[1] - 1) >= config.altitude_m + 20e3
    h = np.array([213.7e3, 333.3e3, 402.5e3, 497.9e3, 522.2e3])
    env = ConstellationEnv(**SMALL, solar_activity=activity)
    env.reset(seed=0)
    low = R_EARTH + 373e3
    for d, (f107, ap) in enumerate(zip(activity["f107"], activity["ap"], strict=True)):
        f107a = np.mean(activity["f107"][: d + 1])  # the series' running mean
        msis = msis_density(h, f107, f107a, ap)
        ours = exponential_density_array(h) * profile_factor(profile, d, h)
        np.testing.assert_allclose(ours, msis, rtol=5e-3)
        at_release = AtmosphereConfig("msis", f107=f107, f107a=f107a, ap=ap).density(510e3)
        assert daily[d] == pytest.approx(at_release / exponential_density_array(510e3), 1e-12)
        # one decision of the fleet at 373 km (satellite 0 at the largest area)
        env.episode.a[0] = low
        env.episode.step[0] = 24 * d
        env.step(np.array([1.0, -1.0, -1.0, -1.0], np.float32))
        b = env.model.config.drag_coefficient * env.model.area_hi[0] / env.model.mass[0]
        rate = msis_density(373e3, f107, f107a, ap) * b * np.sqrt(MU_EARTH * low)
        assert (low - env.episode.a[0, 0]) / 3600.0 == pytest.approx(rate, rel=5e-3)
        plain = exponential_density_array(373e3) * b * np.sqrt(MU_EARTH * low)
        assert abs(rate / plain - daily[d]) > 0.05 * daily[d]  # the profiles differ there


def test_the_baselines_authority_follows_the_days_density() -> None:
    """With a solar-activity series the pair bound is alpha times each day's factor: the
    laws fly the day's, the lower bound takes the largest (so that it stays a bound) and
    the estimate the release day's."""
    pytest.importorskip("pymsis")
    from baselines.constellation import fly, minimum_time_bounds

    activity = {"f107": [70.0, 250.0], "ap": [4.0, 30.0]}
    env = ConstellationEnv(**SMALL, solar_activity=activity, max_episode_steps=5)
    model = env.model
    low, high = model.daily_scale
    steps_per_day = 86400 // model.config.decision_period
    assert model.alpha_on(0) == model.alpha * low
    assert model.alpha_on(steps_per_day) == model.alpha * high
    assert model.alpha_on(100 * steps_per_day) == model.alpha * high  # the last day holds
    assert model.alpha_max == model.alpha * high
    plain = ConstellationEnv(**SMALL).model
    assert plain.alpha_on(5) == plain.alpha == plain.alpha_max
    env.reset(seed=0)
    e, w = env.episode.phase_error[0], env.episode.drift_error[0]
    lower, _ = minimum_time_bounds(e, w, model.alpha * high)
    _, estimate = minimum_time_bounds(e, w, model.alpha * low)
    result = fly(env, lambda obs: np.zeros(env.action_space.shape, np.float32))
    assert result["bound_days"] * 86400 == pytest.approx(lower, rel=1e-14)
    assert result["estimate_days"] * 86400 == pytest.approx(estimate, rel=1e-14)
    assert lower < minimum_time_bounds(e, w, model.alpha * low)[0]


@pytest.mark.parametrize("levels", [2, 3])
def test_discrete_commands_are_the_evenly_spaced_continuous_ones(levels: int) -> None:
    """action_levels=L: MultiDiscrete([L] * n), level i flies exactly the continuous
    command 2 i / (L - 1) - 1 (2: high/low drag), in the single and the vector env."""
    env = gym.make(CONSTELLATION_ID, action_levels=levels, **SMALL)
    assert env.action_space == gym.spaces.MultiDiscrete([levels] * 4)
    check_env(env.unwrapped, skip_render_check=True)
    plain = gym.make(CONSTELLATION_ID, **SMALL)
    rng = np.random.default_rng(levels)
    obs_d, _ = env.reset(seed=1)
    obs_c, _ = plain.reset(seed=1)
    np.testing.assert_array_equal(obs_d, obs_c)
    for _ in range(20):
        level = rng.integers(0, levels, 4)
        out_d = env.step(level)
        out_c = plain.step((2.0 * level / (levels - 1) - 1.0).astype(np.float32))
        np.testing.assert_array_equal(out_d[0], out_c[0])
        assert out_d[1:4] == out_c[1:4]
    venv = gym.make_vec(
        CONSTELLATION_ID, 2, vectorization_mode="vector_entry_point", action_levels=levels, **SMALL
    )
    # Gymnasium's batch of a MultiDiscrete (an integer Box), as SyncVectorEnv's
    assert venv.action_space == gym.vector.utils.batch_space(env.action_space, 2)
    venv.reset(seed=1)
    venv.step(np.zeros((2, 4), np.int64))
    for bad in (np.full(4, levels), np.full(4, 0.5), np.full(4, -1)):
        with pytest.raises(ValueError, match=rf"whole numbers in \[0, {levels - 1}\]"):
            env.step(bad)
    with pytest.raises(ValueError, match="whole numbers"):
        venv.step(np.full((2, 4), levels))
    for value in (1, 2.5, 10**6):
        with pytest.raises(ValueError, match="action_levels"):
            ConstellationConfig(action_levels=value)


def test_a_heterogeneous_fleet_flies_each_satellite_with_its_own_range_and_mass() -> None:
    """One geometry and mass per satellite: each one's command maps into its own area
    range, its drag into its own ballistic coefficient, its power into its own curve; a
    fleet of one geometry given one by one is the uniform fleet exactly."""
    pytest.importorskip("trimesh")
    from baselines.constellation import MinimumTimeBangBang, fly

    uniform = ConstellationEnv(**SMALL)
    listed = ConstellationEnv(n_satellites=4, satellite=[None] * 4, mass=[3.0] * 4)
    assert listed.config.heterogeneous and not uniform.config.heterogeneous
    for env in (uniform, listed):
        env.reset(seed=2)
    act = np.array([-1.0, 1.0, 0.3, -0.2], np.float32)
    for _ in range(5):
        a, b = uniform.step(act), listed.step(act)
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1] == b[1]
    mixed = ConstellationEnv(
        n_satellites=4, satellite=[None, "6u-wings", None, "6u-wings"], mass=[3.0, 10.8, 3.0, 10.8]
    )
    model = mixed.model
    wings = gym.make("seff_gym/SeffTracking-v0", satellite="6u-wings").unwrapped.area_range
    paper = uniform.model.area_range
    np.testing.assert_allclose(model.area_lo, [paper[0], wings[0]] * 2)
    np.testing.assert_allclose(model.area_hi, [paper[1], wings[1]] * 2)
    mixed.reset(seed=0)
    _, _, _, _, info = mixed.step(np.array([1.0, 1.0, -1.0, -1.0], np.float32))
    np.testing.assert_allclose(info["area"], [paper[1], wings[1], paper[0], wings[0]])
    # each satellite's authority is its own span; the pair bound the fleet's widest
    b_lo = 2.2 * model.area_lo / model.mass
    b_hi = 2.2 * model.area_hi / model.mass
    gain = model.alpha / (b_hi.max() - b_lo.min())
    np.testing.assert_allclose(model.authority, gain * (b_hi - b_lo), rtol=1e-12)
    # the baselines fly it (a short episode: no capture asked)
    short = ConstellationEnv(
        n_satellites=4, satellite=[None, "6u-wings", None, "6u-wings"], mass=[3.0, 10.8, 3.0, 10.8],
        max_episode_steps=48,
    )  # fmt: skip
    result = fly(short, MinimumTimeBangBang(short))
    assert np.isfinite(result["bound_days"]) and result["min_charge"] > 0
    with pytest.raises(ValueError, match="one geometry per satellite"):
        ConstellationConfig(n_satellites=4, satellite=[None, None])
    with pytest.raises(ValueError, match=r"mass\[1\]"):
        ConstellationConfig(n_satellites=2, mass=[3.0, -1.0])
