"""Figures of ``seff-gym evaluate``: what each panel shows."""

from __future__ import annotations

import numpy as np
import pytest

from training.recording import Trajectory

matplotlib = pytest.importorskip("matplotlib")


def _traj(seed_shift: float) -> Trajectory:
    t = np.linspace(0.0, 4.0, 41)
    return Trajectory(
        t=t,
        S_eff=(0.04 + 0.001 * seed_shift) + 0 * t,
        S_d=0.04 + 0 * t,
        e_e=0 * t,
        e_s=0.5 + 0 * t,
        sun_projection=0.3 + seed_shift + 0 * t,
        torque=np.full((41, 3), 1e-3),
        mode=np.zeros(41, np.int64),
        saturated=np.zeros(40, np.int64),
        reward=np.zeros(40),
        tumbled=False,
    )


def _capture(monkeypatch):
    import training.plots as plots

    figs = []
    monkeypatch.setattr(plots, "_save", lambda fig, path: figs.append(fig) or path)
    return plots, figs


def test_sun_traces_show_projection_e_s_torque_and_tell_seeds_apart(monkeypatch, tmp_path):
    plots, figs = _capture(monkeypatch)
    traces = {
        "ppo": [(0, _traj(0.0)), (1, _traj(0.1)), (2, _traj(0.2))],
        "zero": [(None, _traj(0))],
    }
    plots.paper_traces(tmp_path / "t.png", "seff_gym/SeffSunTracking-v0", traces, 5e-3)
    axes = np.asarray(figs[0].axes).reshape(2, 4)  # one row per policy
    assert [ax.get_title() for ax in axes[0]] == [
        "area [cm²]",
        "Sun projection",
        "e_s",
        "|τ|∞ [mN m]",
    ]
    assert [ax.get_ylabel() for ax in axes[:, 0]] == ["ppo", "zero"]
    ppo_sun = axes[0, 1].get_lines()
    assert len(ppo_sun) == 3
    assert len({(ln.get_color(), ln.get_linestyle()) for ln in ppo_sun}) == 3
    legend = axes[0, -1].get_legend()
    assert [t.get_text() for t in legend.get_texts()][1:4] == ["seed 0", "seed 1", "seed 2"]
    plots.paper_traces(tmp_path / "t.png", "seff_gym/SeffTracking-v0", traces, 5e-3)
    assert len(figs[1].axes) == 4  # tracking env: area and torque columns only


def test_chattering_plot_marks_the_zero_policy_instead_of_stretching_the_axis(
    monkeypatch, tmp_path
):
    plots, figs = _capture(monkeypatch)
    env = "seff_gym/SeffTracking-v0"
    rows = [
        {"env": env, "policy": p, "seed": s, "rms_e_e_cm2": x, "torque_tv_per_s": y}
        for p, s, x, y in [
            ("zero", None, 220.0, 0.0),
            ("ppo", 0, 60.0, 2e-3),
            ("random", None, 170.0, 0.1),
        ]
    ]
    plots.chattering_scatter(tmp_path / "c.png", rows, (env,))
    ax = figs[0].axes[0]
    lo, hi = ax.get_ylim()
    assert np.log10(hi / lo) < 3  # the span of the nonzero TVs, not 8 decades
    labels = ax.get_legend_handles_labels()[1]
    assert "zero (TV = 0)" in labels
    assert any(t.get_text() == "TV = 0" for t in ax.texts)


def test_formation_only_evaluation_draws_no_attitude_figures(tmp_path):
    """``seff-gym evaluate --envs seff_gym/DragFormation-v0``: the shipped formation agents
    have learning curves, but no attitude id is selected, so there is no panel to draw them
    on (this used to end in matplotlib's "Number of columns must be a positive integer")."""
    from seff_gym.envs.registration import FORMATION_ID
    from training.artifacts import discover_agents
    from training.evaluate import DEFAULT_AGENTS_DIR
    from training.plots import learning_curves, write_plots

    agents = discover_agents(DEFAULT_AGENTS_DIR, (FORMATION_ID,))
    assert any(a.evaluations_path is not None for a in agents)  # what made it draw
    assert write_plots(tmp_path, [], {FORMATION_ID: {}}, agents, (FORMATION_ID,)) == []
    assert learning_curves(tmp_path / "lc.png", [], agents, ()) is None
    assert not list(tmp_path.iterdir())


def test_a_residual_agent_has_its_own_learning_curve(tmp_path, monkeypatch):
    """A residual PPO agent is drawn as its own curve, not averaged into PPO's seeds (both
    have algo ``ppo``): one legend entry per row label."""
    import dataclasses

    from training import plots
    from training.artifacts import discover_agents
    from training.evaluate import DEFAULT_AGENTS_DIR
    from training.options import RESIDUAL_AGENTS_DIR

    env_id = "seff_gym/SeffTracking-v0"
    plain = [a for a in discover_agents(DEFAULT_AGENTS_DIR, (env_id,)) if a.algo == "ppo"]
    residual = [
        dataclasses.replace(a, label="residual")
        for a in discover_agents(RESIDUAL_AGENTS_DIR, (env_id,))
    ]
    assert plain and residual and all(a.evaluations_path for a in plain + residual)
    figures = []
    monkeypatch.setattr(plots, "_save", lambda fig, path: figures.append(fig) or path)
    plots.learning_curves(tmp_path / "lc.png", [], plain + residual, (env_id,))
    (fig,) = figures
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert f"PPO ({len(plain)} seeds)" in labels
    assert f"residual ({len(residual)} seed{'s' if len(residual) > 1 else ''})" in labels
