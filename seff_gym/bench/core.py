"""The core's benchmark parts and the row format every part shares (``seff-gym bench``).

Never timed tests: every figure is compared with a reference measured in the same run, and
the ratio is printed. Timings are the best of several repeats (the machines are shared and
noisy).

* S_eff, one direction per call, against a straightforward shapely ``union_all`` of
  the projected polygons (target ratio >= 200).
* S_eff batched over 100,000 directions (target >= 2 million evaluations per second).
* S, G and G' together for one state (target < 10 us), against the paper's
  finite-difference route (33 evaluations of S_eff per state).
* Environment step throughput: ``SeffTracking-v0`` against Gymnasium's ``Pendulum-v1``
  (target ratio >= 1), and the native vector environment from 1 to 1,024 environments
  (target >= 500,000 env-steps per second at 1,024).
* The flight tier's step against the ideal tier's (:func:`flight_figures`).
* The achievable-range search on random plate sets of 10, 100 and 1,000 plates
  (:func:`range_figures`; target <= 10 s at 1,000 plates on 2 cores), against the full
  search's estimated time (its ~24,000 evaluations at the per-call time measured here).

A part is a function ``(quick: bool = False) -> list[row]``, a row built by
:func:`figure_row`; :mod:`seff_gym.bench` registers and runs them, :func:`print_rows` and
:func:`write_rows` print and save them.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "area_figures",
    "env_figures",
    "flight_figures",
    "rollout_figures",
    "range_figures",
    "random_plates",
    "best_time",
    "steps_per_second",
    "figure_row",
    "print_rows",
    "write_rows",
]


def best_time(fn: Callable[[], Any], number: int, repeat: int = 5) -> float:
    """Best mean seconds per call of ``fn`` over ``repeat`` runs of ``number`` calls."""
    fn()  # warm up (JIT compilation, caches)
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def _shapely_reference(sat: Any) -> Callable[[np.ndarray], float]:
    """S_eff by a plain shapely union of all projected polygons (the reference)."""
    from shapely import union_all
    from shapely.geometry import Polygon

    polys = [np.asarray(p) for p in sat.polygons]

    def area(u: np.ndarray) -> float:
        u = u / np.linalg.norm(u)
        a = np.array([1.0, 0, 0]) if abs(u[0]) < 0.9 else np.array([0, 1.0, 0])
        e1 = np.cross(u, a)
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(u, e1)
        return union_all([Polygon(np.stack([p @ e1, p @ e2], axis=1)) for p in polys]).area

    return area


def area_figures(quick: bool = False) -> list[dict[str, Any]]:
    """Figures of the S_eff engine on the paper's CubeSat."""
    from seff_gym import paper_cubesat
    from seff_gym.dynamics.attitude import rotation_matrix
    from seff_gym.dynamics.finite_difference import fd_area_derivatives
    from seff_gym.paper import PAPER_Q0, VELOCITY_INERTIAL

    sat = paper_cubesat()
    q = np.array(PAPER_Q0)
    v_i = np.array(VELOCITY_INERTIAL)
    v = rotation_matrix(q).T @ v_i
    w = np.array([0.01, 0.02, -0.03])
    n_single = 2_000 if quick else 20_000
    rows: list[dict[str, Any]] = []

    # The engine's figures first, the shapely reference last: after a few thousand GEOS
    # unions, the threaded batch in the same process ran 40 % slower (seen here: 2.7 ->
    # 1.6 M evals/s), an interference that has nothing to do with either method.
    n_batch = 100_000
    dirs = np.random.default_rng(0).normal(size=(n_batch, 3))
    t_batch = best_time(lambda: sat.effective_area(dirs), 1, 3 if quick else 7)
    t_one = best_time(lambda: sat.effective_area(v), n_single)
    try:
        ref = _shapely_reference(sat)
        assert abs(ref(v) - sat.effective_area(v)) < 1e-9
        t_ref = best_time(lambda: ref(v), 200 if quick else 2_000)
    except ImportError:
        t_ref = float("nan")
    rows.append(
        figure_row(
            "S_eff, one direction per call",
            t_one * 1e6,
            "us/call",
            "shapely union_all",
            t_ref * 1e6,
            t_ref / t_one,
            ">= 200x",
            met=t_ref / t_one >= 200,
        )
    )
    rate = n_batch / t_batch
    rows.append(
        figure_row(
            "S_eff, batch of 100,000 directions",
            rate / 1e6,
            "M evals/s",
            "one-direction calls",
            1e-6 / t_one,
            rate * t_one,
            ">= 2 M/s",
            met=rate >= 2e6,
        )
    )

    t_der = best_time(lambda: sat.area_derivatives(v, w), n_single)
    t_fd = best_time(lambda: fd_area_derivatives(sat, q, w, v_i), 50 if quick else 500)
    rows.append(
        figure_row(
            "S, G, G' for one state (exact)",
            t_der * 1e6,
            "us/call",
            "paper's FD route",
            t_fd * 1e6,
            t_fd / t_der,
            "< 10 us",
            met=t_der < 10e-6,
        )
    )
    return rows


def steps_per_second(env: Any, n_steps: int, repeat: int = 3) -> float:
    """Steps per second of a single ``env`` with zero actions over ``n_steps`` steps (best
    of ``repeat``, resetting where episodes end); closes the env."""
    env.reset(seed=0)
    action = np.zeros(env.action_space.shape, env.action_space.dtype)

    def run_steps() -> None:
        for _ in range(n_steps):
            _, _, term, trunc, _ = env.step(action)
            if term or trunc:
                env.reset()

    t = best_time(run_steps, 1, repeat)
    env.close()
    return n_steps / t


def _vector_rate(config: Any, n: int, quick: bool) -> float:
    """Env-steps per second of a :class:`SeffVectorEnv` of ``n`` rows (zero actions)."""
    from seff_gym.envs.attitude.vector import SeffVectorEnv

    venv = SeffVectorEnv(n, config)
    venv.reset(seed=0)
    actions = np.zeros((n, 3), np.float32)
    reps = max(2, (200_000 if not quick else 20_000) // n // 10)
    t = best_time(lambda: venv.step(actions), reps, 3)
    venv.close()
    return n / t


def flight_figures(quick: bool = False) -> list[dict[str, Any]]:
    """The flight tier's step against the ideal tier's, measured in the same process."""
    import gymnasium as gym

    from seff_gym.envs import ENV_IDS, FLIGHT_OF
    from seff_gym.envs.attitude.config import EnvConfig

    n_steps = 3_000 if quick else 30_000
    rows = []
    for ideal, flight in FLIGHT_OF.items():
        ideal_rate = steps_per_second(gym.make(ideal), n_steps)
        flight_rate = steps_per_second(gym.make(flight), n_steps)
        ratio = flight_rate / ideal_rate
        rows.append(
            figure_row(
                f"{flight.split('/')[1]} single-env step",
                flight_rate / 1e3,
                "k steps/s",
                ideal.split("/")[1],
                ideal_rate / 1e3,
                ratio,
                ">= 0.5x",
                met=ratio >= 0.5,
            )
        )
    n = 1024
    ideal_config = EnvConfig(**ENV_IDS[next(iter(FLIGHT_OF))])
    flight_config = EnvConfig(**ENV_IDS[FLIGHT_OF[next(iter(FLIGHT_OF))]])
    ideal_rate = _vector_rate(ideal_config, n, quick)
    flight_rate = _vector_rate(flight_config, n, quick)
    rows.append(
        figure_row(
            f"SeffVectorEnv flight tier, {n} envs",
            flight_rate / 1e3,
            "k env-steps/s",
            f"ideal tier, {n} envs",
            ideal_rate / 1e3,
            flight_rate / ideal_rate,
            ">= 300 k",
            met=flight_rate >= 3e5,
        )
    )
    return rows


def env_figures(quick: bool = False) -> list[dict[str, Any]]:
    """Step throughput of the environments, against Pendulum-v1 in the same process."""
    import gymnasium as gym

    from seff_gym.envs import FLIGHT_OF

    n_steps = 3_000 if quick else 30_000
    pend = steps_per_second(gym.make("Pendulum-v1"), n_steps)
    rows = []
    for env_id in FLIGHT_OF:  # the ideal ids (the flight tier has its own part)
        sps = steps_per_second(gym.make(env_id), n_steps)
        rows.append(
            figure_row(
                f"{env_id.split('/')[1]} single-env step",
                sps / 1e3,
                "k steps/s",
                "Pendulum-v1",
                pend / 1e3,
                sps / pend,
                ">= 1.0x",
                met=sps / pend >= 1.0,
            )
        )

    from seff_gym.envs.attitude.config import EnvConfig

    base = None
    for n in (1, 16, 256, 1024):
        rate = _vector_rate(EnvConfig(), n, quick)
        base = base or rate
        rows.append(
            figure_row(
                f"SeffVectorEnv, {n} envs",
                rate / 1e3,
                "k env-steps/s",
                "1 env",
                base / 1e3,
                rate / base,
                ">= 500 k at 1,024",
                met=(rate >= 5e5) if n == 1024 else None,
            )
        )
    return rows


def rollout_figures(quick: bool = False) -> list[dict[str, Any]]:
    """Batched rollout (the planners' model) against the vector env stepping as many
    satellites for as many steps, in the same process."""
    from seff_gym.envs.attitude.config import EnvConfig
    from seff_gym.envs.attitude.model import Model
    from seff_gym.envs.attitude.rollout import rollout
    from seff_gym.envs.attitude.vector import SeffVectorEnv

    n_rows, horizon = 256, 20
    model = Model.from_config(EnvConfig())
    venv = SeffVectorEnv(n_rows, EnvConfig())
    venv.reset(seed=0)
    states, refs = venv.rows.states.copy(), venv.rows.refs.copy()
    actions = np.random.default_rng(0).uniform(-1, 1, (n_rows, horizon, 3))
    t_roll = best_time(lambda: rollout(model, states, refs, actions), 1, 3 if quick else 7)

    def step_vector() -> None:
        for k in range(horizon):
            venv.step(actions[:, k].astype(np.float32))

    t_vec = best_time(step_vector, 1, 3 if quick else 7)
    venv.close()
    rate = n_rows * horizon / t_roll
    return [
        figure_row(
            f"rollout, {n_rows} rows x {horizon} steps",
            rate / 1e3,
            "k steps/s",
            "SeffVectorEnv steps",
            n_rows * horizon / t_vec / 1e3,
            t_vec / t_roll,
            ">= 1.0x",
            met=t_vec / t_roll >= 1.0,
        )
    ]


def random_plates(n: int, seed: int = 0, size: float = 0.1) -> list[np.ndarray]:
    """``n`` square plates of side ``size`` [m], centres uniform in a 1 m cube, random
    orientations: a satellite whose polygons overlap in most views (the worst case of the
    S_eff engine, about n^2 per evaluation)."""
    rng = np.random.default_rng(seed)
    plates = []
    for _ in range(n):
        c = rng.uniform(-0.5, 0.5, 3)
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        e1, e2 = q[:, 0] * size / 2, q[:, 1] * size / 2
        plates.append(np.array([c - e1 - e2, c + e1 - e2, c + e1 + e2, c - e1 + e2]))
    return plates


FULL_SEARCH_EVALUATIONS = 24_000
"""Evaluations of the full range search on a plate set (20,000 lattice directions, the
normals, the refinement: 24,300-24,700 counted on 30 and 100 plates)."""


def range_figures(quick: bool = False) -> list[dict[str, Any]]:
    """Achievable-range search time against the full search's (estimated: its evaluation
    count times the per-call time measured in the same run)."""
    from seff_gym.engine.area_range import search_area_range, search_plan
    from seff_gym.engine.geometry import Satellite

    rows = []
    u = np.array([0.36, 0.48, 0.8])
    for n in (10, 100) if quick else (10, 100, 1000):
        sat = Satellite.from_polygons(random_plates(n))
        per_call = best_time(lambda sat=sat: sat.effective_area(u), 20 if n >= 1000 else 200, 3)
        t0 = time.perf_counter()
        search_area_range(sat, 20_000)
        seconds = time.perf_counter() - t0
        full = per_call * FULL_SEARCH_EVALUATIONS
        plan = search_plan(n)
        rows.append(
            figure_row(
                f"range search, {n} random plates ({plan.lattice} lattice dirs)",
                seconds,
                "s",
                "full search (estimated)",
                full,
                full / seconds,
                "<= 10 s at 1,000 plates",
                met=seconds <= 10.0 if n == 1000 else None,
            )
        )
    return rows


def figure_row(
    name: str,
    value: float,
    unit: str,
    ref_name: str,
    ref_value: float,
    ratio: float,
    target: str,
    met: bool | None = None,
) -> dict[str, Any]:
    """One printed figure; ``met`` says whether ``target`` holds (None: not checkable)."""
    return {
        "figure": name,
        "value": float(value),
        "unit": unit,
        "reference": ref_name,
        "reference_value": float(ref_value),
        "ratio": float(ratio),
        "target": target,
        "met": None if met is None else bool(met),
    }


def print_rows(rows: list[dict[str, Any]]) -> None:
    """Print rows of :func:`figure_row` as a table (columns as wide as their entries)."""
    wf = max([42, *(len(r["figure"]) for r in rows)])
    wr = max([22, *(len(r["reference"]) for r in rows)])
    print(
        f"{'figure':{wf}s} {'value':>10s} {'unit':14s} {'reference':{wr}s} "
        f"{'ref value':>10s} {'ratio':>9s}  {'met':7s} target"
    )
    for r in rows:
        met = {True: "met", False: "NOT met", None: "-"}[r.get("met")]
        print(
            f"{r['figure']:{wf}s} {r['value']:10.3f} {r['unit']:14s} {r['reference']:{wr}s} "
            f"{r['reference_value']:10.3f} {r['ratio']:9.2f}  {met:7s} {r['target']}"
        )


def write_rows(path: str | Path, rows: list[dict[str, Any]]) -> None:
    """Write rows of :func:`figure_row` to ``path`` as JSON (atomically)."""
    from seff_gym.io import atomic_write_text

    atomic_write_text(path, json.dumps(rows, indent=2))
