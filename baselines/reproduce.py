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
  The file holds no timing (the wall times are printed), so re-running the command on
  the same machine rewrites it byte for byte.

**Sensitivity and chaos.** Every run is repeated from ``--members`` starts whose ``q0`` is
perturbed by ``--perturbation`` (1e-12 per component, then normalised; seeded by
``--ensemble-seed``), and each run's entry gets ``"sensitivity"``: the members, the
perturbation, the seed and ``max_rel_change``, the largest relative change of any of its
figures over the members. A run with ``max_rel_change > CHAOTIC_REL`` (1e-3) is flagged
``"chaotic": true`` and also gets ``"ensemble"``: per figure the number ``n`` of members
with a finite value, their mean, standard deviation, minimum, median and maximum
(``tumbles`` as the fraction that tumbles).
The nominal figures of a chaotic run are one draw, not a number to reproduce: another CPU
(its rounding differs by ~1e-16 per operation) gives another draw; quote the ensemble.
:func:`compare_metrics` says how far two files may differ (:func:`tolerance`).

The nominal runs of both cases take about 20-40 s on one core, the default 8 members per
run about 8 times that.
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
from numpy.typing import NDArray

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
    "CHAOTIC_REL",
    "REL_FLOOR",
    "SPREAD_FACTOR",
    "ENSEMBLE_SIGMAS",
    "Variant",
    "variants",
    "perturbed_starts",
    "simulate_variant",
    "simulate_policy",
    "run_metrics",
    "sensitivity",
    "tolerance",
    "compare_metrics",
    "run",
    "main",
]

PAPER_Q0 = np.array(_PAPER_Q0)
V_INERTIAL = VELOCITY_INERTIAL
K_INERTIAL = SUN_INERTIAL
CM2 = 1e4
#: Headline run of each case.
HEADLINE = "exact-unlimited"

MEMBERS = 8
"""Default ensemble size: perturbed starts per run (``--members``)."""
PERTURBATION = 1e-12
"""Default perturbation of each component of ``q0`` (``--perturbation``)."""

CHAOTIC_REL = 1e-3
"""A run whose figures move by more than this (relative) when ``q0`` moves by 1e-12 is
chaotic: its 3-4 quoted digits are not set by its start. Measured: case 1's unlimited
runs and finite-difference limited run move by 0.39 to 44 (the tumble at the S_eff
maximum, the finite-difference Hessian's chattering); every other run by 2.5e-7 or less."""

REL_FLOOR = 1e-9
"""Smallest relative tolerance between two machines' figures of a non-chaotic run.
Another CPU rounds each operation differently by ~1e-16 (FMA contraction, vector width);
the smooth runs' figures moved by at most 1.3e-12 between two CPUs (40 s, 4,000 RK4
steps), so 1e-9 has a margin of ~1,000 and is still ~1e5 below what a change of law,
gain or integrator does to them."""

SPREAD_FACTOR = 10.0
"""Relative tolerance of a non-chaotic run: ``SPREAD_FACTOR * max_rel_change`` (at least
:data:`REL_FLOOR`). Its change between CPUs is of the size of its change under the 1e-12
perturbation or smaller, since both reshuffle the same rounding and the perturbation is the
larger push; for the finite-difference runs of case 2, whose difference quotients amplify
rounding, the two were 1.9e-8 / 4.1e-7 between CPUs against 1.8e-8 / 2.5e-7 under the
perturbation (ratio up to 1.6)."""

ENSEMBLE_SIGMAS = 4.0
"""Two machines' ensemble means of a chaotic run may differ by this many standard errors
of their difference (``sqrt(sd_a^2 / members_a + sd_b^2 / members_b)``): the members are
independent draws once the chaos has erased their 1e-12 head start (for normal draws a
false alarm has odds of ~1 in 16,000)."""

ENSEMBLE_COMPARED: tuple[str, ...] = (
    "rms_e_e_cm2",
    "max_abs_e_e_cm2",
    "rms_e_s",
    "mean_sun_projection",
)
"""Figures whose ensemble means :func:`compare_metrics` compares: continuous and bounded
(by the S_eff range and by 1), so that no single member can swamp the mean. Discrete
figures (the tumble fraction) flip with one member; torque figures need not be bounded:
one start of case 1's finite-difference unlimited run diverges numerically (3.6e40 N m)."""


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


def perturbed_starts(
    members: int, perturbation: float = PERTURBATION, seed: int = 0
) -> NDArray[np.float64]:
    """``(members, 4)`` unit quaternions: ``PAPER_Q0 + perturbation * z``, ``z`` standard
    normal from ``default_rng(seed)``, normalised. The same starts serve every run."""
    z = np.random.default_rng(seed).standard_normal((members, 4))
    q = PAPER_Q0 + perturbation * z
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def simulate_variant(
    case: int,
    v: Variant,
    t_final: float = 40.0,
    h: float = 0.01,
    q0: NDArray[np.float64] | None = None,
) -> ClosedLoopTrajectory:
    """One closed-loop run of the paper's ``case`` from its initial state (or ``q0``)."""
    sat = paper_cubesat(panel_normal=v.panel_normal)
    ctl = _controller(case, v, sat)
    return simulate_closed_loop(
        ctl.law,
        sat,
        paper_reference(case),
        PAPER_Q0 if q0 is None else q0,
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


def simulate_policy(
    case: int, name: str, t_final: float = 40.0, q0: NDArray[np.float64] | None = None
) -> ClosedLoopTrajectory:
    """One of :data:`POLICY_RUNS` in ``SeffEnv`` on the paper's ``case`` (from the paper's
    start, or ``q0`` at rest), recorded at every control step as a
    :class:`ClosedLoopTrajectory` (the torque is the applied one)."""
    from baselines import POLICY_REGISTRY
    from seff_gym.dynamics.attitude import body_vector
    from seff_gym.envs import EnvConfig, SeffEnv
    from seff_gym.envs.attitude.layout import STATE

    normal = CASE2_PANEL_NORMAL if case == 2 else OTHER_PANEL_NORMAL
    env = SeffEnv(EnvConfig(sun_pointing=case == 2, panel_normal=normal, episode_seconds=t_final))
    policy = POLICY_REGISTRY[name](env)
    start = "paper" if q0 is None else {"q": q0.tolist(), "w": list(PAPER_W0)}
    obs, info = env.reset(seed=0, options={"initial_state": start, "reference": "paper"})
    if hasattr(policy, "reset"):
        policy.reset()
    rows, first = [], True
    while True:
        q = env._state[STATE.q : STATE.q + 4].copy()
        w = env._state[STATE.w : STATE.w + 3].copy()
        rows.append((info, q, w))
        action, _ = policy.predict(obs, episode_start=np.array([first]), deterministic=True)
        first = False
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


def _figures(m: dict[str, Any]) -> dict[str, float]:
    """The numeric figures of a run's metrics (``tumbles`` as 0/1; None left out)."""
    out = {}
    for key, value in m.items():
        if isinstance(value, (bool, np.bool_)):
            out[key] = float(value)
        elif isinstance(value, (int, float, np.integer, np.floating)):
            out[key] = float(value)
    return out


def _relative_change(a: float, b: float) -> float:
    """``|a - b| / max(|a|, |b|)``: 0 when both are 0, 2 (the most for finite values of
    opposite sign) when one is not finite and they differ."""
    if a == b:
        return 0.0
    if not (np.isfinite(a) and np.isfinite(b)):
        return 2.0
    return abs(a - b) / max(abs(a), abs(b))


def sensitivity(
    nominal: dict[str, Any],
    members: list[dict[str, Any]],
    perturbation: float = PERTURBATION,
    seed: int = 0,
) -> dict[str, Any]:
    """The ``"sensitivity"`` entry of a run from its nominal metrics and those of its
    perturbed starts; chaotic runs (see :data:`CHAOTIC_REL`) also get ``"ensemble"``."""
    nom = _figures(nominal)
    mem = [_figures(m) for m in members]
    change = max(
        (_relative_change(m[k], v) for m in mem for k, v in nom.items() if k in m), default=0.0
    )
    out: dict[str, Any] = {
        "members": len(members),
        "perturbation": perturbation,
        "seed": seed,
        "max_rel_change": change,
        "chaotic": bool(change > CHAOTIC_REL),
    }
    if out["chaotic"]:
        ensemble = {}
        for key in nom:
            values = np.array([m[key] for m in mem if key in m])
            values = values[np.isfinite(values)]
            if len(values) == 0:
                continue
            name = "tumble_fraction" if key == "tumbles" else key
            ensemble[name] = {
                "n": len(values),
                "mean": float(values.mean()),
                "sd": float(values.std(ddof=1)) if len(values) > 1 else 0.0,
                "min": float(values.min()),
                "median": float(np.median(values)),
                "max": float(values.max()),
            }
        out["ensemble"] = ensemble
    return out


def tolerance(entry: dict[str, Any]) -> float | None:
    """Relative tolerance of a run's nominal figures between two machines: None for a
    chaotic run (compare its ensemble), else ``max(REL_FLOOR, SPREAD_FACTOR *
    max_rel_change)`` (:data:`REL_FLOOR` when no sensitivity was measured)."""
    sens = entry.get("sensitivity")
    if sens is None:
        return REL_FLOOR
    if sens["chaotic"]:
        return None
    return max(REL_FLOOR, SPREAD_FACTOR * float(sens["max_rel_change"]))


def _runs(metrics: dict[str, Any]) -> dict[str, dict[str, Any]]:
    return {
        f"case{case[-1]} {name}": entry
        for case, value in metrics.items()
        if case.startswith("case")
        for name, entry in value["variants"].items()
    }


def compare_metrics(committed: dict[str, Any], fresh: dict[str, Any]) -> list[str]:
    """Where ``fresh`` (a re-run, maybe on another CPU) departs from ``committed`` by more
    than the rounding of another machine explains; one line per departure.

    For every run of ``fresh`` (a re-run may run fewer): a non-chaotic run's figures
    within :func:`tolerance` of the committed run's (its non-numeric fields equal); a
    chaotic run's nominal figures are one draw and are not compared, but where ``fresh``
    holds an ensemble too, both must call the run chaotic and the means of
    :data:`ENSEMBLE_COMPARED` must agree within :data:`ENSEMBLE_SIGMAS` standard errors.
    The set-up must be the same.
    """
    bad = []
    setup_a, setup_b = dict(committed["setup"]), dict(fresh["setup"])
    if setup_a != setup_b:
        keys = sorted(k for k in set(setup_a) | set(setup_b) if setup_a.get(k) != setup_b.get(k))
        bad.append(f"setup differs in {keys}")
    old = _runs(committed)
    for name, new in _runs(fresh).items():
        if name not in old:
            bad.append(f"{name}: not in the committed file")
            continue
        ref = old[name]
        tol = tolerance(ref)
        sens_a, sens_b = ref.get("sensitivity"), new.get("sensitivity")
        if sens_b is not None and sens_a is not None:
            if sens_a["chaotic"] != sens_b["chaotic"]:
                bad.append(f"{name}: chaotic {sens_b['chaotic']}, committed {sens_a['chaotic']}")
                continue
        if tol is None:
            if sens_b is None or "ensemble" not in sens_b:
                continue
            for key in ENSEMBLE_COMPARED:
                a, b = sens_a["ensemble"].get(key), sens_b["ensemble"].get(key)
                if a is None or b is None:
                    if a is not b:
                        bad.append(f"{name}: ensemble {key} only in one file")
                    continue
                se = float(np.sqrt(a["sd"] ** 2 / a["n"] + b["sd"] ** 2 / b["n"]))
                allowed = ENSEMBLE_SIGMAS * se + REL_FLOOR * abs(a["mean"])
                if abs(a["mean"] - b["mean"]) > allowed:
                    bad.append(
                        f"{name}: ensemble mean {key} {b['mean']!r}, committed {a['mean']!r} "
                        f"(allowed +-{allowed:.3g})"
                    )
            continue
        figs_a, figs_b = _figures(ref), _figures(new)
        for key, value in figs_a.items():
            if key not in figs_b:
                bad.append(f"{name}: {key} missing")
            elif _relative_change(figs_b[key], value) > tol:
                bad.append(
                    f"{name}: {key} {figs_b[key]!r}, committed {value!r} (rel tol {tol:.3g})"
                )
        for key, value in ref.items():
            if key not in figs_a and key != "sensitivity" and new.get(key) != value:
                bad.append(f"{name}: {key} {new.get(key)!r}, committed {value!r}")
    return bad


def _log_line(case: int, name: str, m: dict[str, Any], wall: float, what: str) -> str:
    line = f"case {case} {name:28s} rms e_e {m['rms_e_e_cm2']:8.2f} cm^2  {what} ({wall:.1f} s)"
    sens = m.get("sensitivity")
    if sens is not None:
        if sens["chaotic"]:
            e = sens["ensemble"]["rms_e_e_cm2"]
            line += (
                f"\n    CHAOTIC: rms e_e over {sens['members']} starts perturbed by "
                f"{sens['perturbation']:g}: mean {e['mean']:.2f}, {e['min']:.2f} to {e['max']:.2f}"
            )
        else:
            line += f"\n    max rel change over {sens['members']} perturbed starts "
            line += f"{sens['max_rel_change']:.2g}"
    return line


def run(
    cases: tuple[int, ...] = (1, 2),
    routes: tuple[str, ...] = ("exact", "finite_difference"),
    t_final: float = 40.0,
    h: float = 0.01,
    log: Callable[[str], None] | None = None,
    policies: tuple[str, ...] = POLICY_RUNS,
    members: int = MEMBERS,
    perturbation: float = PERTURBATION,
    ensemble_seed: int = 0,
) -> tuple[dict[str, Any], dict[int, dict[str, ClosedLoopTrajectory]]]:
    """Simulate all variants (and ``policies`` in the env), each also from ``members``
    perturbed starts (:func:`perturbed_starts`, :func:`sensitivity`; 0: none); return
    ``(metrics, {case: {variant: trajectory}})`` (trajectories of the nominal starts)."""
    metrics: dict[str, Any] = {}
    trajs: dict[int, dict[str, ClosedLoopTrajectory]] = {}
    starts = perturbed_starts(members, perturbation, ensemble_seed)
    for case in cases:
        trajs[case] = {}
        entry: dict[str, Any] = {}
        jobs: list[tuple[str, Callable[[Any], ClosedLoopTrajectory], dict[str, Any]]] = []
        for v in variants(case, routes):
            jobs.append(
                (
                    v.name,
                    lambda q0, case=case, v=v: simulate_variant(case, v, t_final, h, q0),
                    dict(
                        derivatives=v.derivatives,
                        torque_limit_Nm=v.torque_limit,
                        sun_jacobian=v.sun_jacobian if case == 2 else None,
                        panel_normal_body=list(v.panel_normal),
                    ),
                )
            )
        for name in policies:
            jobs.append(
                (
                    name,
                    lambda q0, case=case, name=name: simulate_policy(case, name, t_final, q0),
                    dict(
                        policy=name,
                        torque_limit_Nm=DEFAULT_TORQUE_LIMIT,
                        control_period_s=0.1,
                        panel_normal_body=list(
                            CASE2_PANEL_NORMAL if case == 2 else OTHER_PANEL_NORMAL
                        ),
                    ),
                )
            )
        for name, simulate, extra in jobs:
            t0 = time.perf_counter()
            tr = simulate(None)
            m = run_metrics(tr, case)
            m.update(extra)
            if members > 0:
                ensemble = [run_metrics(simulate(q), case) for q in starts]
                m["sensitivity"] = sensitivity(m, ensemble, perturbation, ensemble_seed)
            entry[name] = m
            trajs[case][name] = tr
            if log is not None:
                what = (
                    "(env, 0.1 s period)"
                    if "policy" in extra
                    else f"max|tau| {m['max_abs_torque_Nm']:.3g} N m applied, "
                    f"{m['max_abs_torque_cmd_Nm']:.3g} commanded"
                )
                log(_log_line(case, name, m, time.perf_counter() - t0, what))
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
        "chaotic_rel": CHAOTIC_REL,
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
    fig = Figure(figsize=(8.6, 5.0), layout="constrained")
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
    fig.colorbar(mesh, ax=ax, label=r"$S_\mathrm{eff}$ [cm$^2$]", pad=0.01, fraction=0.05)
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
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, -0.13), ncol=2, frameon=False)
        fig.colorbar(
            sc,
            ax=ax,
            label="t [s] (the path is retraced each half-period)",
            pad=0.01,
            fraction=0.05,
        )
    ax.set_xlabel(r"$\theta$ (about y) [deg]")
    ax.set_ylabel(r"$\psi$ (about z) [deg]")
    ax.set_title(r"$S_\mathrm{eff}(\theta,\psi)$ with the case-2 trajectory")
    ax.set_xlim(-180, 180)
    ax.set_ylim(-90, 90)
    return fig


def _traces(
    case: int, tag: str, runs: dict[str, ClosedLoopTrajectory], chaotic: frozenset[str]
) -> list[tuple[str, str, float, ClosedLoopTrajectory]]:
    """``(label, colour, width, trajectory)`` of the area traces of one column; a chaotic
    run's label says that its trace is one draw."""
    names = [
        ("exact", r"exact $G$", "C0", 1.5),
        ("finite_difference", r"FD $G$", "C1", 0.9),
        ("sunJ-exact", r"exact $J$", "C2", 0.9),
    ]
    out = []
    for prefix, label, colour, lw in names:
        tr = runs.get(f"{prefix}-{tag}")
        if tr is not None:
            note = ", chaotic: one draw" if f"{prefix}-{tag}" in chaotic else ""
            out.append((label + note, colour, lw, tr))
    other = runs.get(f"exact-{tag}-n+x")
    if other is not None:
        out.append((r"exact $G$, $n^b=+x_b$", "C4", 0.7, other))
    if tag == "limited":
        for name, colour in zip(POLICY_RUNS, ("C5", "C6"), strict=True):
            if name in runs:
                out.append((f"{name} (env, 0.1 s)", colour, 1.1, runs[name]))
    return out


def figure_case(
    case: int, runs: dict[str, ClosedLoopTrajectory], chaotic: frozenset[str] = frozenset()
) -> Figure:
    """Figure 3 (case 1) or 4 (case 2): S_eff vs S_d, e_e, torques, rates (+ Sun
    projection). The torque, rate and Sun rows show the headline route (exact G); the runs
    named in ``chaotic`` are labelled as one draw of many."""
    rows = 4 if case == 1 else 5
    fig = Figure(figsize=(15.0, 2.6 * rows), layout="constrained")
    outside = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "fontsize": 7, "frameon": False}
    cols = [
        ("unlimited", "paper's unlimited torque"),
        ("limited", f"torque limit {DEFAULT_TORQUE_LIMIT * 1e3:g} mN m"),
    ]
    normal = "" if case == 1 else r", $n^b = -x_b$"
    for c, (tag, title) in enumerate(cols):
        main_tr = runs.get(f"exact-{tag}")
        if main_tr is None:
            continue
        traces = _traces(case, tag, runs, chaotic)
        ax = fig.add_subplot(rows, 2, 1 + c)
        ax.plot(main_tr.t, main_tr.s_d * CM2, "k--", lw=1.2, label=r"$S_d$")
        for label, colour, lw, tr in traces:
            ax.plot(tr.t, tr.s_eff * CM2, colour, lw=lw, label=rf"$S_\mathrm{{eff}}$ ({label})")
        ax.axhline(200, color="0.6", lw=0.6, ls=":")
        ax.text(0.5, 203, r"200 cm$^2$", fontsize=7, color="0.4", va="bottom")
        ax.set_ylim(0, 860)
        ax.set_ylabel(r"area [cm$^2$]")
        draws = " (chaotic runs: one draw each)" if any("chaotic" in t[0] for t in traces) else ""
        ax.set_title(f"Case {case}{normal}, {title}{draws}")
        ax.legend(**outside)
        ax = fig.add_subplot(rows, 2, 3 + c)
        for label, colour, lw, tr in traces:
            ax.plot(tr.t, tr.e_e * CM2, colour, lw=lw, label=label)
        ax.axhline(0, color="0.6", lw=0.6)
        ax.set_ylabel(r"$e_e = S_d - S_\mathrm{eff}$ [cm$^2$]")
        ax.legend(**outside)
        ax = fig.add_subplot(rows, 2, 5 + c)
        for i, lab in enumerate("xyz"):
            ax.plot(main_tr.t, main_tr.tau[:, i] * 1e3, f"C{i}", lw=0.8, label=rf"$\tau_{lab}$")
        lim = DEFAULT_TORQUE_LIMIT * 1e3
        for sign in (1, -1):
            ax.axhline(
                sign * lim,
                color="0.5",
                lw=0.8,
                ls=":",
                label=rf"$\pm${lim:g} mN m limit" if sign > 0 else None,
            )
        if tag == "unlimited":
            ax.set_yscale("symlog", linthresh=1.0)
        else:
            ax.set_ylim(-1.3 * lim, 1.3 * lim)
        ax.set_ylabel(r"$\tau$ [mN m] (exact $G$)")
        ax.legend(**outside)
        ax = fig.add_subplot(rows, 2, 7 + c)
        for i, lab in enumerate("xyz"):
            ax.plot(main_tr.t, main_tr.w[:, i], f"C{i}", lw=0.8, label=rf"$\omega_{lab}$")
        ax.set_ylabel(r"$\omega$ [rad/s] (exact $G$)")
        ax.legend(**outside)
        if case == 2:
            ax = fig.add_subplot(rows, 2, 9 + c)
            for label, colour, lw, tr in traces:
                ax.plot(tr.t, tr.sun_projection, colour, lw=lw, label=label)
            ax.set_ylim(-1.05, 1.05)
            ax.set_ylabel(r"Sun projection $n^b \cdot k^b$")
            ax.legend(**outside)
        ax.set_xlabel("t [s]")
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
    p.add_argument(
        "--members",
        type=int,
        default=MEMBERS,
        help=f"perturbed starts per run for its sensitivity and, if chaotic, its ensemble "
        f"(default {MEMBERS}; 0: nominal runs only)",
    )
    p.add_argument(
        "--perturbation",
        type=float,
        default=PERTURBATION,
        help=f"perturbation of each q0 component (default {PERTURBATION:g})",
    )
    p.add_argument(
        "--ensemble-seed", type=int, default=0, help="seed of the perturbations (default 0)"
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
    if args.members < 0:
        parser.error(f"--members must be >= 0, got {args.members}")
    if not (np.isfinite(args.perturbation) and 0 < args.perturbation < 1e-3):
        parser.error(f"--perturbation must lie in (0, 1e-3), got {args.perturbation!r}")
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
    metrics, trajs = run(
        cases,
        tuple(args.routes),
        args.t_final,
        args.dt,
        log,
        policies,
        args.members,
        args.perturbation,
        args.ensemble_seed,
    )
    if not args.no_figures:
        sat = paper_cubesat()
        tr2 = trajs.get(2, {}).get(HEADLINE)
        _save_figure(figure2(sat, tr2, args.fig2_resolution), out / "fig2.png")
        for case, name in ((1, "fig3.png"), (2, "fig4.png")):
            if case in trajs:
                runs = metrics[f"case{case}"]["variants"]
                chaotic = frozenset(
                    k for k, e in runs.items() if e.get("sensitivity", {}).get("chaotic")
                )
                _save_figure(figure_case(case, trajs[case], chaotic), out / name)
    text = json.dumps(_jsonable(metrics), indent=2)
    atomic_write_text(out / "metrics.json", text + "\n")
    if log is not None:
        log(f"wrote {out}/ in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
