"""Every figure the project draws, checked as a reader would look at it: no legend box
covers plotted data and no text leaves the figure (``conftest.figure_layout``).

The figures are drawn from the committed results where they exist (the evaluation rows,
protocol v2, the shipped agents' learning curves) and from small synthetic episodes
otherwise, so the checks run in seconds and without the simulator."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parent.parent
ATTITUDE = (
    "seff_gym/SeffTracking-v0",
    "seff_gym/SeffSunTracking-v0",
    "seff_gym/SeffTrackingFlight-v0",
    "seff_gym/SeffSunTrackingFlight-v0",
)


def _trajectory(phase: float):
    from training.recording import Trajectory

    t = np.linspace(0.0, 40.0, 401)
    s_d = 0.035 + 0.025 * np.sin(2 * np.pi * t / 20.0)
    return Trajectory(
        t=t,
        S_eff=s_d + 0.004 * np.sin(t + phase),
        S_d=s_d,
        e_e=0.004 * np.sin(t + phase),
        e_s=1.0 + 0.5 * np.cos(t / 7 + phase),
        sun_projection=np.clip(0.4 * np.sin(t / 5 + phase), -1, 1),
        torque=np.full((401, 3), 1e-3) * np.cos(t + phase)[:, None],
        mode=np.zeros(401, np.int64),
        saturated=np.zeros(400, np.int64),
        reward=np.zeros(400),
        tumbled=False,
    )


def _assert_clean(figure_layout):
    assert figure_layout.figures, "no figure was drawn"
    problems = figure_layout.check()
    assert not problems, "\n".join(problems)


def test_the_checker_finds_a_legend_on_the_data_and_a_label_off_the_figure(figure_layout):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(4, 3))
    ax = fig.add_subplot()
    t = np.linspace(0, 1, 50)
    ax.plot(t, 0.5 + 0 * t, label="flat line")
    ax.legend(loc="center")
    ax.set_xlabel("x" * 400)
    fig.savefig(__import__("io").BytesIO(), format="png")
    problems = figure_layout.check()
    assert any("legend covers line 'flat line'" in p for p in problems), problems
    assert any("leaves the figure" in p for p in problems), problems


@pytest.mark.parametrize("env_id", ATTITUDE)
def test_paper_traces(figure_layout, tmp_path, env_id):
    from training.plots import paper_traces

    policies = ["backstepping-tracking", "backstepping-sun", "backstepping-smooth", "mppi"]
    traces = {p: [(None, _trajectory(i))] for i, p in enumerate(policies)}
    traces["ppo"] = [(s, _trajectory(0.3 * s)) for s in range(5)]
    traces["sac"] = [(s, _trajectory(0.2 * s)) for s in range(5)]
    traces["zero"] = [(None, _trajectory(9.0))]
    traces["random"] = [(None, _trajectory(7.0))]
    paper_traces(tmp_path / "t.png", env_id, traces, 5e-3)
    _assert_clean(figure_layout)
    fig = figure_layout.figures[0]
    ppo = [ax for ax in fig.axes if ax.get_ylabel() == "ppo"][0]
    styles = {(tuple(ln.get_color()), str(ln.get_linestyle())) for ln in ppo.get_lines()[1:]}
    assert len(styles) == 5, "every training seed has its own colour and line style"
    width_px = fig.get_figwidth() * 110
    assert width_px < 1800, f"{width_px:.0f} px wide"


def test_evaluation_figures_from_the_committed_results(figure_layout, tmp_path):
    from training.artifacts import discover_agents
    from training.evaluate import DEFAULT_AGENTS_DIR
    from training.plots import chattering_scatter, learning_curves, performance_profiles

    rows = json.loads((ROOT / "results" / "results.json").read_text())
    agents = discover_agents(DEFAULT_AGENTS_DIR, ATTITUDE)
    assert learning_curves(tmp_path / "lc.png", rows, agents, ATTITUDE) is not None
    chattering_scatter(tmp_path / "c.png", rows, ATTITUDE)
    protocol = json.loads((ROOT / "results" / "protocol_v2.json").read_text())
    performance_profiles(tmp_path / "p.png", protocol)
    _assert_clean(figure_layout)
    curves = figure_layout.figures[0].axes[0]
    labels = curves.get_legend_handles_labels()[1]
    assert "95 % CI over seeds" in labels, "the shaded band is named"
    assert any(label.startswith("best baseline: ") for label in labels)


def _closed_loop(phase: float):
    from baselines.simulate import ClosedLoopTrajectory

    t = np.linspace(0.0, 40.0, 801)
    s_d = 0.035 + 0.025 * np.sin(2 * np.pi * t / 20.0)
    v = np.stack([np.cos(t / 9 + phase), np.sin(t / 9 + phase) * 0.9, 0.3 + 0 * t], axis=1)
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    tau = 4e-3 * np.stack([np.sin(t), np.cos(t), np.sin(2 * t)], axis=1)
    return ClosedLoopTrajectory(
        t=t,
        q=np.tile([1.0, 0, 0, 0], (t.size, 1)),
        w=0.1 * tau * 100,
        tau_cmd=tau,
        tau=tau,
        s_eff=s_d + 0.002 * np.sin(t + phase),
        s_d=s_d,
        e_e=0.002 * np.sin(t + phase),
        e_s=1 + 0 * t,
        sun_projection=np.sin(t / 6 + phase),
        v2=0 * t,
        mode=np.zeros(t.size, np.int64),
        v_body=v,
        torque_limit=None,
    )


@pytest.mark.parametrize("case", [1, 2])
def test_reproduction_figures(figure_layout, case):
    import io

    from baselines.reproduce import figure2, figure_case
    from seff_gym.engine.geometry import paper_cubesat

    runs = {
        f"{prefix}-{tag}": _closed_loop(i + 0.5 * j)
        for i, prefix in enumerate(("exact", "finite_difference", "sunJ-exact"))
        for j, tag in enumerate(("unlimited", "limited"))
    }
    figure_case(case, runs, frozenset({"finite_difference-unlimited"})).savefig(io.BytesIO())
    if case == 2:
        figure2(paper_cubesat(), runs["exact-unlimited"], n_theta=73).savefig(io.BytesIO())
    _assert_clean(figure_layout)


def test_formation_and_constellation_figures(figure_layout, tmp_path):
    from baselines.constellation import plot
    from baselines.formation.evaluate import rendezvous_figure as formation_figure
    from seff_gym.envs.constellation.rendering import render_frame as fleet_frame
    from seff_gym.envs.formation.rendering import render_frame

    t = np.linspace(0, 48 * 3600, 300)
    series = np.stack(
        [t, 30 * np.sin(t / 5e3), 6000 * np.exp(-t / 4e4), 0.035 + 0 * t, 0.03 + 0 * t], 1
    )
    formation_figure(
        tmp_path / "f.png", "ppo seed0", {"series": series, "target": 0.0}, (0.0125, 0.058)
    )
    render_frame(series, 0.0, (0.0125, 0.058))
    days = np.linspace(0, 110, 200)
    errors = np.sin(days[:, None] / 20 + np.arange(12)[None, :]) * np.exp(-days / 40)[:, None]
    plot(
        {"MinimumTimeBangBang": (days, errors), "PlanetPhasing": (days, errors)}, tmp_path / "c.png"
    )
    n = 12
    fleet_frame(
        np.linspace(-3, 3, n),
        np.linspace(-2.9, 2.9, n),
        np.zeros(n),
        np.full(n, 0.8),
        np.zeros(n, bool),
        12.5,
    )
    _assert_clean(figure_layout)


@pytest.mark.parametrize("env_id", ["seff_gym/SeffSunTracking-v0", "seff_gym/DragConstellation-v0"])
def test_env_render_frames(figure_layout, env_id):
    import gymnasium as gym

    import seff_gym  # noqa: F401  (registers the ids)

    kwargs = {"n_satellites": 4} if "Constellation" in env_id else {}
    env = gym.make(env_id, render_mode="rgb_array", **kwargs)
    env.reset(seed=0)
    for _ in range(3):
        env.step(env.action_space.sample())
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.std() > 0
    env.close()
    _assert_clean(figure_layout)


def test_gallery_sky_map(figure_layout, tmp_path):
    pytest.importorskip("trimesh")
    from seff_gym.gallery.maps import sky_map

    sky_map("12u-dish", tmp_path / "m.png", n_azimuth=48, n_height=24)
    _assert_clean(figure_layout)
