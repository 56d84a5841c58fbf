"""Re-run the paper's Section 5 and write its Figures 2-4 and a metrics table.

Set-up (paper Table 1, docs/physics.md "The paper's cases"): the paper's CubeSat,
``q0 = [0.96, 0.14, 0.20, 0.14]`` normalised, ``w0 = 0``, ``v^i = [1, 0, 0]``,
``k^i = [0, 1, 1]/sqrt 2``, panel normal +x_b, RK4 with ``h = 0.01`` s, torque recomputed
every step, 40 s, ``S_d(t) = mid + amp cos(2 pi t / 20)``.

* Case 1: tracking law (:class:`~baselines.backstepping.BacksteppingTracking`),
  ``S_d`` in [100, 600] cm^2, ``k_e = 1e-6``, ``K_z = 0.05 I3``.
* Case 2: tracking + Sun law (:class:`~baselines.backstepping.BacksteppingSunTracking`,
  the paper's ``H``), ``S_d`` in [200, 600] cm^2, ``k_e = 1e-6``, ``k_s = 0.1``,
  ``K_z = 0.03 I3``.

Each case runs with both derivative routes (``exact``, ``finite_difference``) and both
with the paper's unlimited torque and with the environment's default limit (5 mN m per
axis, clipped); case 2 also runs the exact-Jacobian Sun variant (``sunJ-exact``).
Outputs in ``--out`` (written atomically: temporary file in the same directory, then
``os.replace``):

* ``fig2.png``: ``S_eff`` over the extrinsic Euler angles ``theta`` (about y) and ``psi``
  (about z), i.e. ``S_eff(R(q)^T v^i)`` with ``q = quat_from_euler_zyx(0, theta, psi)``,
  with the case-2 trajectory (headline run) on it, coloured by time (blue ``t = 0`` to
  red ``t = 40`` s).
* ``fig3.png`` / ``fig4.png``: case 1 / case 2, ``S_eff`` against ``S_d``, torques and
  rates (and, case 2, the Sun projection ``n^b . k^b``); left column the paper's unlimited
  torque, right column the 5 mN m limit.
* ``metrics.json``: ``metrics["case1"]`` and ``metrics["case2"]`` hold the headline run's
  metrics (exact derivatives, unlimited torque) at top level, plus ``"variants"``:
  ``{name: {...metrics, "derivatives", "torque_limit_Nm", ...}}`` for every run, names
  ``"<route>-<unlimited|limited>"`` (and ``"sunJ-exact-..."``). Metric keys are those of
  :func:`seff_gym.envs.attitude.metrics.trajectory_metrics` plus a few extras (see
  :func:`run_metrics`). ``saturation_fraction`` is always relative to the 5 mN m limit:
  for unlimited runs it is the fraction of samples where the paper's law asks for more.

All variants of both cases take about 10-20 s on one core.
"""

from __future__ import annotations

import argparse
import io
import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from baselines.backstepping import BacksteppingSunTracking, BacksteppingTracking
from baselines.simulate import ClosedLoopTrajectory, simulate_closed_loop
from seff_gym.dynamics.attitude import direction_from_euler_yz, euler_yz_from_direction
from seff_gym.engine.geometry import Satellite, paper_cubesat
from seff_gym.envs.attitude.config import DEFAULT_MAX_RATE, DEFAULT_TORQUE_LIMIT
from seff_gym.envs.attitude.metrics import trajectory_metrics
from seff_gym.envs.attitude.references import paper_reference
from seff_gym.io import atomic_write_bytes, atomic_write_text
from seff_gym.paper import PAPER_CASES, PAPER_W0, SUN_INERTIAL, VELOCITY_INERTIAL
from seff_gym.paper import PAPER_Q0 as _PAPER_Q0

__all__ = [
    "PAPER_Q0",
    "CASE2_PANEL_NORMAL",
    "Variant",
    "variants",
    "simulate_variant",
    "run_metrics",
    "run",
    "main",
]

PAPER_Q0 = np.array(_PAPER_Q0)
V_INERTIAL = VELOCITY_INERTIAL
K_INERTIAL = SUN_INERTIAL
CM2 = 1e4
#: Headline run of each case.
HEADLINE = "exact-unlimited"


CASE2_PANEL_NORMAL: tuple[float, float, float] = (-1.0, 0.0, 0.0)
"""Panel normal of case 2's headline runs. The paper does not state ``n^b``; with its
geometry it is +x_b or -x_b. Only with -x_b does the paper's Sun law show what the text
says ("closely tracks"): the area error decays (23, 14, 12, 10 cm^2 RMS per 10 s)
instead of settling at 39 cm^2 as with +x_b (kept as the ``-n+x`` variants). Why: the
Sun-error torque ``-k_s e_s H^T`` is parallel to ``v^b`` and so area-neutral, but the
body answers with ``I^-1 H^T``, which is not parallel to ``v^b`` for the CubeSat's
anisotropic inertia; during the initial ~90 deg slew about the flow, ``z1`` gains a
component across the flow and ``-G z1`` moves S_eff. With +x_b the slew turns one way
and adds +15 cm^2 to the initial 24 cm^2 error, with -x_b it turns the other way and
removes 7 cm^2. With ``k_e = 1e-6`` the law has practically no area-error feedback, so
whatever the slew leaves stays (+x_b); with -x_b the small later Sun corrections keep
spilling in the favourable direction. Neither is an asymptotic property of the law."""

OTHER_PANEL_NORMAL: tuple[float, float, float] = (1.0, 0.0, 0.0)
"""The other reading of the panel normal (+x_b), run as case 2's ``-n+x`` variants."""


@dataclass(frozen=True)
class Variant:
    """One closed-loop run of a case."""

    name: str
    derivatives: str
    torque_limit: float | None
    sun_jacobian: str = "paper"
    panel_normal: tuple[float, float, float] = OTHER_PANEL_NORMAL


def variants(case: int, routes: tuple[str, ...] = ("exact", "finite_difference")) -> list[Variant]:
    """Runs of ``case``: every route, unlimited and limited (+ in case 2 the exact-J Sun
    law and the +x_b panel normal, ``-n+x``)."""
    normal = CASE2_PANEL_NORMAL if case == 2 else OTHER_PANEL_NORMAL
    limits = (("unlimited", None), ("limited", DEFAULT_TORQUE_LIMIT))
    out = []
    for route in routes:
        for tag, lim in limits:
            out.append(Variant(f"{route}-{tag}", route, lim, panel_normal=normal))
    if case == 2 and "exact" in routes:
        for tag, lim in limits:
            out.append(Variant(f"sunJ-exact-{tag}", "exact", lim, "exact", normal))
        for tag, lim in limits:
            out.append(Variant(f"exact-{tag}-n+x", "exact", lim, panel_normal=OTHER_PANEL_NORMAL))
    return out


def _controller(case: int, v: Variant, sat: Satellite) -> Any:
    if case == 1:
        return BacksteppingTracking(
            satellite=sat, velocity_inertial=V_INERTIAL, derivatives=v.derivatives
        )
    return BacksteppingSunTracking(
        satellite=sat,
        velocity_inertial=V_INERTIAL,
        sun_inertial=K_INERTIAL,
        derivatives=v.derivatives,
        sun_jacobian=v.sun_jacobian,
    )


def simulate_variant(
    case: int, v: Variant, t_final: float = 40.0, h: float = 0.01
) -> ClosedLoopTrajectory:
    """One closed-loop run of the paper's ``case`` from its initial state."""
    sat = paper_cubesat(panel_normal=v.panel_normal)
    ctl = _controller(case, v, sat)
    return simulate_closed_loop(
        ctl.law,
        sat,
        paper_reference(case),
        PAPER_Q0,
        PAPER_W0,
        t_final=t_final,
        h=h,
        torque_limit=v.torque_limit,
        v_inertial=V_INERTIAL,
        k_inertial=K_INERTIAL,
    )


POLICY_RUNS: tuple[str, ...] = ("backstepping-smooth", "mppi")
"""Policies run in the environment on the paper's cases beside the paper's laws (5 mN m,
the environments' 0.1 s control period, case 2 with its headline panel normal)."""


def simulate_policy(case: int, name: str, t_final: float = 40.0) -> ClosedLoopTrajectory:
    """One of :data:`POLICY_RUNS` in ``SeffEnv`` on the paper's ``case``, recorded at every
    control step as a :class:`ClosedLoopTrajectory` (the torque is the applied one)."""
    from baselines import POLICY_REGISTRY
    from seff_gym.dynamics.attitude import body_vector
    from seff_gym.envs import EnvConfig, SeffEnv
    from seff_gym.envs.attitude.layout import STATE

    normal = CASE2_PANEL_NORMAL if case == 2 else OTHER_PANEL_NORMAL
    env = SeffEnv(EnvConfig(sun_pointing=case == 2, panel_normal=normal, episode_seconds=t_final))
    policy = POLICY_REGISTRY[name](env)
    obs, info = env.reset(seed=0, options={"initial_state": "paper", "reference": "paper"})
    if hasattr(policy, "reset"):
        policy.reset()
    rows, start = [], True
    while True:
        q = env._state[STATE.q : STATE.q + 4].copy()
        w = env._state[STATE.w : STATE.w + 3].copy()
        rows.append((info, q, w))
        action, _ = policy.predict(obs, episode_start=np.array([start]), deterministic=True)
        start = False
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            rows.append(
                (
                    info,
                    env._state[STATE.q : STATE.q + 4].copy(),
                    env._state[STATE.w : STATE.w + 3].copy(),
                )
            )
            break
    infos = [r[0] for r in rows]
    tau = np.array([i["torque"] for i in infos[1:]] + [np.zeros(3)])
    q = np.array([r[1] for r in rows])
    col = lambda key: np.array([float(i[key]) for i in infos])  # noqa: E731
    return ClosedLoopTrajectory(
        t=col("t"),
        q=q,
        w=np.array([r[2] for r in rows]),
        tau_cmd=tau,
        tau=tau,
        s_eff=col("S_eff"),
        s_d=col("S_d"),
        e_e=col("e_e"),
        e_s=col("e_s"),
        sun_projection=col("sun_projection"),
        v2=np.full(len(rows), np.nan),
        mode=np.array([int(i["mode"]) for i in infos], dtype=np.int64),
        v_body=np.array([body_vector(qk, np.array(V_INERTIAL)) for qk in q]),
        torque_limit=DEFAULT_TORQUE_LIMIT,
    )


def run_metrics(tr: ClosedLoopTrajectory, case: int) -> dict[str, float]:
    """Metrics of one run.

    :func:`seff_gym.envs.attitude.metrics.trajectory_metrics` on the applied torque (``rms_e_s`` and
    ``mean_sun_projection`` for both cases, informative in case 2), with
    ``torque_limit`` = 5 mN m, plus:

    * ``max_abs_torque_cmd_Nm``: largest commanded torque component;
    * ``max_abs_torque_after_5s_Nm``: the same after the initial transient (t >= 5 s);
    * ``max_abs_rate_rad_s`` and ``tumbles`` (``|w|`` ever above the env's 1 rad/s);
    * ``rms_e_e_cm2_sd_below_200`` / ``..._above_200``: RMS area error where
      ``S_d < 200`` cm^2 and where ``S_d >= 200`` cm^2 (the paper's case-1 claim);
    * ``final_abs_e_e_cm2``.
    """
    m = trajectory_metrics(
        tr.t,
        tr.e_e,
        tr.tau,
        e_s=tr.e_s,
        sun_projection=tr.sun_projection,
        mode=tr.mode,
        torque_limit=DEFAULT_TORQUE_LIMIT,
    )
    if tr.torque_limit is None:
        m["saturation_fraction"] = float(
            np.mean(np.any(np.abs(tr.tau_cmd) >= DEFAULT_TORQUE_LIMIT, axis=1))
        )
    ee = tr.e_e * CM2
    low = tr.s_d * CM2 < 200.0
    rate = np.linalg.norm(tr.w, axis=1)
    late = tr.t >= 5.0
    m.update(
        max_abs_torque_cmd_Nm=float(np.max(np.abs(tr.tau_cmd))),
        max_abs_torque_after_5s_Nm=float(np.max(np.abs(tr.tau_cmd[late]))) if late.any() else None,
        max_abs_rate_rad_s=float(np.max(np.abs(tr.w))),
        tumbles=bool(np.any(rate > DEFAULT_MAX_RATE)),
        rms_e_e_cm2_sd_below_200=float(np.sqrt(np.mean(ee[low] ** 2))) if low.any() else None,
        rms_e_e_cm2_sd_above_200=float(np.sqrt(np.mean(ee[~low] ** 2))),
        final_abs_e_e_cm2=float(abs(ee[-1])),
    )
    return m


def run(
    cases: tuple[int, ...] = (1, 2),
    routes: tuple[str, ...] = ("exact", "finite_difference"),
    t_final: float = 40.0,
    h: float = 0.01,
    log: Callable[[str], None] | None = None,
    policies: tuple[str, ...] = POLICY_RUNS,
) -> tuple[dict[str, Any], dict[int, dict[str, ClosedLoopTrajectory]]]:
    """Simulate all variants (and ``policies`` in the env); return
    ``(metrics, {case: {variant: trajectory}})``."""
    metrics: dict[str, Any] = {}
    trajs: dict[int, dict[str, ClosedLoopTrajectory]] = {}
    for case in cases:
        trajs[case] = {}
        entry: dict[str, Any] = {}
        for v in variants(case, routes):
            t0 = time.perf_counter()
            tr = simulate_variant(case, v, t_final, h)
            m = run_metrics(tr, case)
            m.update(
                derivatives=v.derivatives,
                torque_limit_Nm=v.torque_limit,
                sun_jacobian=v.sun_jacobian if case == 2 else None,
                panel_normal_body=list(v.panel_normal),
                wall_s=round(time.perf_counter() - t0, 3),
            )
            entry[v.name] = m
            trajs[case][v.name] = tr
            if log is not None:
                log(
                    f"case {case} {v.name:28s} rms e_e {m['rms_e_e_cm2']:8.2f} cm^2  max|tau| "
                    f"{m['max_abs_torque_Nm']:.3g} N m applied, "
                    f"{m['max_abs_torque_cmd_Nm']:.3g} commanded ({m['wall_s']:.1f} s)"
                )
        for name in policies:
            t0 = time.perf_counter()
            tr = simulate_policy(case, name, t_final)
            m = run_metrics(tr, case)
            m.update(
                policy=name,
                torque_limit_Nm=DEFAULT_TORQUE_LIMIT,
                control_period_s=0.1,
                panel_normal_body=list(CASE2_PANEL_NORMAL if case == 2 else OTHER_PANEL_NORMAL),
                wall_s=round(time.perf_counter() - t0, 3),
            )
            entry[name] = m
            trajs[case][name] = tr
            if log is not None:
                log(
                    f"case {case} {name:28s} rms e_e {m['rms_e_e_cm2']:8.2f} cm^2 "
                    f"(env, 0.1 s period, {m['wall_s']:.1f} s)"
                )
        head = HEADLINE if HEADLINE in entry else next(iter(entry))
        law = "tracking (Proposition)" if case == 1 else "tracking + Sun (Theorem, paper H)"
        metrics[f"case{case}"] = {
            **{k: val for k, val in entry[head].items()},
            "headline_variant": head,
            "law": law,
            "s_d_range_cm2": [100.0, 600.0] if case == 1 else [200.0, 600.0],
            "variants": entry,
        }
    metrics["setup"] = {
        "q0": PAPER_Q0.tolist(),
        "w0": [0.0, 0.0, 0.0],
        "h_s": h,
        "t_final_s": t_final,
        "v_inertial": list(V_INERTIAL),
        "k_inertial": list(K_INERTIAL),
        "panel_normal_body": {"case1": list(OTHER_PANEL_NORMAL), "case2": list(CASE2_PANEL_NORMAL)},
        "inertia_kgm2": np.diag(paper_cubesat().require_inertia()).tolist(),
        "gains": {
            f"case{c.case}": {"k_e": c.k_e, "K_z": c.k_z, **({"k_s": c.k_s} if c.k_s else {})}
            for c in PAPER_CASES.values()
        },
        "torque_limit_Nm": DEFAULT_TORQUE_LIMIT,
        "integrator": "RK4, zero-order-hold torque recomputed every step",
    }
    return metrics, trajs


# --------------------------------------------------------------------------- output
def _save_figure(fig: Figure, path: Path, dpi: int = 110) -> None:
    buf = io.BytesIO()
    FigureCanvasAgg(fig)
    fig.savefig(buf, format="png", dpi=dpi)
    atomic_write_bytes(path, buf.getvalue())


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return float(x) if np.isfinite(x) else None
    if isinstance(x, (np.integer, np.bool_)):
        return x.item()
    return x


def figure2(sat: Satellite, tr: ClosedLoopTrajectory | None, n_theta: int = 361) -> Figure:
    """``S_eff(theta, psi)`` in cm^2 with the trajectory ``tr`` on it, coloured by time."""
    n_psi = n_theta // 2 + 1
    th = np.linspace(-np.pi, np.pi, n_theta)
    ps = np.linspace(-np.pi / 2, np.pi / 2, n_psi)
    tt, pp = np.meshgrid(th, ps)
    s = np.asarray(sat.effective_area(direction_from_euler_yz(tt, pp).reshape(-1, 3)))
    s = s.reshape(tt.shape) * CM2
    fig = Figure(figsize=(8.0, 4.6))
    ax = fig.add_subplot(1, 1, 1)
    mesh = ax.pcolormesh(np.degrees(th), np.degrees(ps), s, cmap="cividis", shading="auto")
    cs = ax.contour(
        np.degrees(th),
        np.degrees(ps),
        s,
        levels=np.arange(100, 650, 100),
        colors="w",
        linewidths=0.5,
        alpha=0.7,
    )
    ax.clabel(cs, fmt="%d", fontsize=6)
    fig.colorbar(mesh, ax=ax, label=r"$S_\mathrm{eff}$ [cm$^2$]")
    if tr is not None:
        theta, psi = euler_yz_from_direction(tr.v_body)
        x, y = np.degrees(theta), np.degrees(psi)
        ax.plot(x, y, color="w", lw=2.2, alpha=0.6)
        sc = ax.scatter(x, y, c=tr.t, cmap="magma", s=4, vmin=tr.t[0], vmax=tr.t[-1], zorder=3)
        ax.plot(x[0], y[0], "o", ms=7, mfc="none", mec="lime", mew=1.5, label="start", zorder=4)
        ax.plot(x[-1], y[-1], "s", ms=7, mfc="none", mec="red", mew=1.5, label="end", zorder=4)
        for t_mark in (10.0, 20.0, 30.0):
            k = int(np.argmin(np.abs(tr.t - t_mark)))
            ax.annotate(
                f"{t_mark:g} s",
                (x[k], y[k]),
                xytext=(6, -10),
                textcoords="offset points",
                fontsize=7,
                color="w",
            )
            ax.plot(x[k], y[k], "^", ms=5, color="w", zorder=4)
        ax.legend(fontsize=7, loc="lower left")
        fig.colorbar(sc, ax=ax, label="t [s] (the path is retraced each half-period)")
    ax.set_xlabel(r"$\theta$ (about y) [deg]")
    ax.set_ylabel(r"$\psi$ (about z) [deg]")
    ax.set_title(r"$S_\mathrm{eff}(\theta,\psi)$ with the case-2 trajectory")
    ax.set_xlim(-180, 180)
    ax.set_ylim(-90, 90)
    fig.tight_layout()
    return fig


def _traces(case: int, tag: str, runs: dict[str, ClosedLoopTrajectory]):
    """``(label, colour, width, trajectory)`` of the area traces of one column."""
    names = [
        ("exact", r"exact $G$", "C0", 1.5),
        ("finite_difference", r"FD $G$", "C1", 0.9),
        ("sunJ-exact", r"exact $J$", "C2", 0.9),
    ]
    out = []
    for prefix, label, colour, lw in names:
        tr = runs.get(f"{prefix}-{tag}")
        if tr is not None:
            out.append((label, colour, lw, tr))
    other = runs.get(f"exact-{tag}-n+x")
    if other is not None:
        out.append((r"exact $G$, $n^b=+x_b$", "C4", 0.7, other))
    if tag == "limited":
        for name, colour in zip(POLICY_RUNS, ("C5", "C6"), strict=True):
            if name in runs:
                out.append((f"{name} (env, 0.1 s)", colour, 1.1, runs[name]))
    return out


def figure_case(case: int, runs: dict[str, ClosedLoopTrajectory]) -> Figure:
    """Figure 3 (case 1) or 4 (case 2): S_eff vs S_d, e_e, torques, rates (+ Sun
    projection). The torque, rate and Sun rows show the headline route (exact G)."""
    rows = 4 if case == 1 else 5
    fig = Figure(figsize=(12.0, 2.5 * rows))
    cols = [
        ("unlimited", "paper's unlimited torque"),
        ("limited", f"torque limit {DEFAULT_TORQUE_LIMIT * 1e3:g} mN m"),
    ]
    normal = "" if case == 1 else r", $n^b = -x_b$"
    for c, (tag, title) in enumerate(cols):
        main_tr = runs.get(f"exact-{tag}")
        if main_tr is None:
            continue
        traces = _traces(case, tag, runs)
        ax = fig.add_subplot(rows, 2, 1 + c)
        ax.plot(main_tr.t, main_tr.s_d * CM2, "k--", lw=1.2, label=r"$S_d$")
        for label, colour, lw, tr in traces:
            ax.plot(tr.t, tr.s_eff * CM2, colour, lw=lw, label=rf"$S_\mathrm{{eff}}$ ({label})")
        ax.axhline(200, color="0.6", lw=0.6, ls=":")
        ax.text(0.5, 203, r"200 cm$^2$", fontsize=7, color="0.4", va="bottom")
        ax.set_ylim(0, 860)
        ax.set_ylabel(r"area [cm$^2$]")
        ax.set_title(f"Case {case}{normal}, {title}")
        ax.legend(fontsize=7, loc="upper center", ncol=3, frameon=False)
        ax = fig.add_subplot(rows, 2, 3 + c)
        for label, colour, lw, tr in traces:
            ax.plot(tr.t, tr.e_e * CM2, colour, lw=lw, label=label)
        ax.axhline(0, color="0.6", lw=0.6)
        ax.set_ylabel(r"$e_e = S_d - S_\mathrm{eff}$ [cm$^2$]")
        ax.legend(fontsize=7, loc="upper right", ncol=2, frameon=False)
        ax = fig.add_subplot(rows, 2, 5 + c)
        for i, lab in enumerate("xyz"):
            ax.plot(main_tr.t, main_tr.tau[:, i], f"C{i}", lw=0.8, label=rf"$\tau_{lab}$")
        lim = DEFAULT_TORQUE_LIMIT
        for sign in (1, -1):
            ax.axhline(sign * lim, color="0.5", lw=0.6, ls=":")
        ax.text(40, lim, r"$\pm$5 mN m limit", fontsize=7, color="0.4", ha="right", va="bottom")
        if tag == "unlimited":
            ax.set_yscale("symlog", linthresh=1e-3)
        ax.set_ylabel(r"$\tau$ [N m] (exact $G$)")
        ax.legend(fontsize=7, loc="lower right", ncol=3, frameon=False)
        ax = fig.add_subplot(rows, 2, 7 + c)
        for i, lab in enumerate("xyz"):
            ax.plot(main_tr.t, main_tr.w[:, i], f"C{i}", lw=0.8, label=rf"$\omega_{lab}$")
        ax.set_ylabel(r"$\omega$ [rad/s] (exact $G$)")
        ax.legend(fontsize=7, loc="lower right", ncol=3, frameon=False)
        if case == 2:
            ax = fig.add_subplot(rows, 2, 9 + c)
            for label, colour, lw, tr in traces:
                ax.plot(tr.t, tr.sun_projection, colour, lw=lw, label=label)
            ax.set_ylim(-1.05, 1.05)
            ax.set_ylabel(r"Sun projection $n^b \cdot k^b$")
            ax.legend(fontsize=7, loc="lower right", ncol=2, frameon=False)
        ax.set_xlabel("t [s]")
    fig.tight_layout()
    return fig


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="seff-gym reproduce",
        description="Re-run the paper's Section 5 (both cases, exact and finite-difference "
        "derivatives, unlimited and 5 mN m torque) and write fig2-4.png and metrics.json.",
    )
    p.add_argument("--out", type=Path, default=Path("out/reproduce"), help="output directory")
    p.add_argument("--t-final", type=float, default=40.0, help="horizon [s] (paper: 40)")
    p.add_argument("--dt", type=float, default=0.01, help="RK4 step [s] (paper: 0.01)")
    p.add_argument(
        "--case",
        type=int,
        choices=(1, 2),
        action="append",
        dest="cases",
        help="run only this case (repeatable; default both)",
    )
    p.add_argument(
        "--routes",
        nargs="+",
        choices=("exact", "finite_difference"),
        default=["exact", "finite_difference"],
        help="derivative routes to run",
    )
    p.add_argument("--no-figures", action="store_true", help="write metrics.json only")
    p.add_argument(
        "--no-policies", action="store_true", help=f"skip the env runs of {', '.join(POLICY_RUNS)}"
    )
    p.add_argument(
        "--fig2-resolution",
        type=int,
        default=361,
        help="theta samples of the Figure-2 map (psi gets half)",
    )
    p.add_argument(
        "--threads", type=int, default=1, help="numba threads (1: tiny batched calls are fastest)"
    )
    p.add_argument("--quiet", action="store_true", help="no progress output")
    return p


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point (``seff-gym reproduce``); returns the exit status."""
    parser = _parser()
    args = parser.parse_args(argv)
    for name in ("dt", "t_final"):
        value = getattr(args, name)
        if not (np.isfinite(value) and value > 0):
            parser.error(f"--{name.replace('_', '-')} must be a positive number, got {value!r}")
    if args.t_final / args.dt > 1e7:
        parser.error(
            f"--t-final / --dt must be at most 1e7 steps, got {args.t_final / args.dt:.3g}"
        )
    if args.threads >= 1:
        import numba

        numba.set_num_threads(min(args.threads, numba.config.NUMBA_NUM_THREADS))
    cases = tuple(sorted(set(args.cases or [1, 2])))
    out: Path = args.out
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".seff-gym-write-test"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        parser.error(f"cannot write to --out {out}: {exc.strerror or exc}")
    log = None if args.quiet else print
    t0 = time.perf_counter()
    policies = () if args.no_policies else POLICY_RUNS
    metrics, trajs = run(cases, tuple(args.routes), args.t_final, args.dt, log, policies)
    if not args.no_figures:
        sat = paper_cubesat()
        tr2 = trajs.get(2, {}).get(HEADLINE)
        _save_figure(figure2(sat, tr2, args.fig2_resolution), out / "fig2.png")
        for case, name in ((1, "fig3.png"), (2, "fig4.png")):
            if case in trajs:
                _save_figure(figure_case(case, trajs[case]), out / name)
    metrics["setup"]["total_wall_s"] = round(time.perf_counter() - t0, 2)
    text = json.dumps(_jsonable(metrics), indent=2)
    atomic_write_text(out / "metrics.json", text + "\n")
    if log is not None:
        log(f"wrote {out}/ in {metrics['setup']['total_wall_s']:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
