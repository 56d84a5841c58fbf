"""Model-based phasing of ``DragConstellation-v0``: Planet's scheme, the minimum-time
bang-bang, and the analytic minimum-time bound.

Each satellite's phase error ``e`` about its slot and its mean motion relative to the
fleet's ``w`` obey the double integrator of eq. (1) of
:mod:`seff_gym.dynamics.mean_elements` (``e' = w``, ``w' = k (B - B_fleet)``). Both laws
command high or low drag only (the bang-bang of Foster et al., 2018):

* :class:`PlanetPhasing` (Foster, Hallam, Mason et al., "Differential drag control scheme
  for large constellation of Planet satellites and on-orbit results", 2018): every
  satellite is given a *target drift rate* that brings it to its slot at one common
  planned time (``margin`` times the slowest satellite's minimum time), and flies high
  drag when its drift rate is below the target, low drag when above, mid drag on target;
* :class:`MinimumTimeBangBang`: the switching curve of the double integrator,
  ``w* = -sign(e) sqrt(2 alpha' |e|)``, with ``alpha'`` = half the satellite's own span of
  acceleration (the pair bound in a uniform fleet: a satellite against a fleet that flies
  mid-range on average).

:func:`minimum_time_bounds` gives, for a fleet's state, the lower bound (the slowest pair's
minimum time at the full relative acceleration ``alpha``) and the per-satellite estimate
(each against the fleet at half its own span, ``alpha / 2`` in a uniform fleet; a
heterogeneous fleet's satellites differ in area range and mass). The laws read the
model's state (they are model-based), not the observation. With a ``solar_activity``
series the authority changes from day to day: the laws use the current day's
(:meth:`~seff_gym.envs.constellation.model.ConstellationModel.authority_on`), Planet's plan
the release day's, and the lower bound the largest ``alpha`` of the series
(``alpha_max``), so that it stays a bound.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from seff_gym.dynamics.mean_elements import min_time_double_integrator

__all__ = ["MinimumTimeBangBang", "PlanetPhasing", "fly", "main", "minimum_time_bounds"]


def _state(env: Any) -> tuple[NDArray[np.float64], NDArray[np.float64], Any]:
    """Phase errors [rad] and relative mean motions [rad/s] of the env's (single) fleet."""
    model = env.unwrapped.model
    rows = env.unwrapped.episode
    return rows.phase_error[0], rows.drift_error[0], model


def minimum_time_bounds(
    phase_error: NDArray[np.float64],
    drift_error: NDArray[np.float64],
    alpha: float,
    authority: Any = None,
) -> tuple[float, float]:
    """``(lower bound, estimate)`` [s] of the time to bring every satellite to rest in its
    slot: the slowest pair's minimum time with the pair bound ``alpha`` (no control can do
    better: a pair's relative acceleration is at most ``alpha``), and the slowest
    satellite's against a mid-drag fleet at half its ``authority`` (each satellite's
    span of acceleration, ``(n,)``; default ``alpha`` for all)."""
    e = np.asarray(phase_error, float)
    w = np.asarray(drift_error, float)
    span = np.full(e.size, alpha) if authority is None else np.asarray(authority, float)
    lower = max(
        min_time_double_integrator(e[i] - e[j], w[i] - w[j], alpha)
        for i in range(e.size)
        for j in range(i + 1, e.size)
    )
    estimate = max(
        min_time_double_integrator(x, v, 0.5 * a) for x, v, a in zip(e, w, span, strict=True)
    )
    return lower, estimate


def _bang_bang(target, drift, deadband, charge, guard, power_action):
    """+1 (high drag: the orbit sinks faster and the satellite speeds up) where the drift
    rate is below its target, -1 above, 0 (mid area) inside the deadband (the laws' own
    ``deadband`` times the capture's ``drift_tolerance``); a satellite whose charge is
    below ``guard`` flies its best-power area instead (``power_action``)."""
    gap = target - drift
    act = np.where(gap > deadband, 1.0, np.where(gap < -deadband, -1.0, 0.0))
    return np.where(charge < guard, power_action, act).astype(np.float32)


def _power_action(model: Any) -> NDArray[np.float64]:
    """Each satellite's command of its best-power area."""
    lo, hi = model.area_lo, model.area_hi
    return 2.0 * (model.power_area - lo) / (hi - lo) - 1.0


class MinimumTimeBangBang:
    """Bang-bang on the double integrator's switching curve (see the module docstring);
    a satellite below ``guard`` charge flies its best-power area until it recovers."""

    def __init__(self, env: Any, deadband: float = 0.5, guard: float = 0.25) -> None:
        self.env = env
        self.deadband = deadband
        self.guard = guard

    def __call__(self, obs: Any = None) -> NDArray[np.float32]:
        e, w, model = _state(self.env)
        alpha = 0.5 * model.authority_on(self.env.unwrapped.episode.step[0])
        target = -np.sign(e) * np.sqrt(2.0 * alpha * np.abs(e))
        target = np.where(np.abs(e) < model.config.slot_tolerance, 0.0, target)
        charge = self.env.unwrapped.episode.charge[0]
        band = self.deadband * model.config.drift_tolerance
        return _bang_bang(target, w, band, charge, self.guard, _power_action(model))


class PlanetPhasing:
    """Planet's scheme: a target drift rate per satellite for one common arrival time,
    bang-bang (high or low drag) on it, the mid area while coasting.

    At the first decision of an episode the arrival time ``T`` is set to ``margin`` times
    the slowest satellite's minimum time (:func:`minimum_time_bounds`' estimate) and each
    satellite's cruise drift ``w_c`` to the trapezoid (accelerate, coast, brake at
    ``alpha'``, half the satellite's span) that covers its phase error ``e0`` in ``T``:
    ``w_c = (alpha' T - sqrt((alpha' T)^2 - 4 alpha' |e0|)) / 2``. The target drift is then
    ``-sign(e) min(w_c, sqrt(2 alpha' |e|))`` (brake on the switching curve), 0 in the slot.
    """

    def __init__(
        self, env: Any, margin: float = 1.2, deadband: float = 0.5, guard: float = 0.25
    ) -> None:
        self.env = env
        self.margin = margin
        self.deadband = deadband
        self.guard = guard
        self._cruise: NDArray[np.float64] | None = None

    def reset(self) -> None:
        """Forget the plan (call at each new episode)."""
        self._cruise = None

    def __call__(self, obs: Any = None) -> NDArray[np.float32]:
        e, w, model = _state(self.env)
        episode = self.env.unwrapped.episode
        step = episode.step[0]
        alpha = 0.5 * model.authority_on(step)
        if self._cruise is None or step == 0:
            _, estimate = minimum_time_bounds(e, w, model.alpha_on(step), model.authority_on(step))
            reach = alpha * self.margin * estimate
            self._cruise = 0.5 * (reach - np.sqrt(np.maximum(reach**2 - 4 * alpha * np.abs(e), 0)))
        target = -np.sign(e) * np.minimum(self._cruise, np.sqrt(2.0 * alpha * np.abs(e)))
        target = np.where(np.abs(e) < model.config.slot_tolerance, 0.0, target)
        band = self.deadband * model.config.drift_tolerance
        return _bang_bang(target, w, band, episode.charge[0], self.guard, _power_action(model))


def fly(env: Any, law: Any, seed: int = 0, trace: bool = False) -> dict[str, Any]:
    """One episode of ``law`` on ``env``: days to capture (NaN if none), the smallest
    separation [m] and charge over the episode, the bounds at release [days]; with
    ``trace``, also ``"trace"``: the days and the phase errors [rad] at every decision."""
    obs, info = env.reset(seed=seed)
    if hasattr(law, "reset"):
        law.reset()
    e, w, model = _state(env)
    lower, _ = minimum_time_bounds(e, w, model.alpha_max)
    _, estimate = minimum_time_bounds(e, w, model.alpha_on(0), model.authority_on(0))
    min_sep, min_charge, done = math.inf, math.inf, False
    days, errors = [0.0], [info["phase_error"].copy()]
    while not done:
        obs, reward, terminated, truncated, info = env.step(law(obs))
        min_sep = min(min_sep, float(info["min_separation_m"]))
        min_charge = min(min_charge, float(info["min_charge"]))
        if trace:
            days.append(float(info["t_days"]))
            errors.append(info["phase_error"].copy())
        done = terminated or truncated
    extra = {"trace": (np.array(days), np.array(errors))} if trace else {}
    return {
        **extra,
        "captured": bool(info["captured"]),
        "days": (float(info["t"]) - model.config.hold_seconds) / 86400.0
        if info["captured"]
        else math.nan,
        "collision": bool(info["collision"]),
        "min_separation_m": min_sep,
        "min_charge": min_charge,
        "bound_days": lower / 86400.0,
        "estimate_days": estimate / 86400.0,
    }


def scenario(n_satellites: int = 12, seeds: int = 3) -> dict[str, Any]:
    """Both laws on the default scenario of ``n_satellites`` for seeds ``0..seeds-1``: one
    :func:`fly` record per episode, and seed 0's phase-error history per law [rad]."""
    import gymnasium as gym

    import seff_gym  # noqa: F401  (registers the ids)

    env = gym.make("seff_gym/DragConstellation-v0", n_satellites=n_satellites)
    records, traces = [], {}
    for law in (MinimumTimeBangBang(env), PlanetPhasing(env)):
        name = type(law).__name__
        for seed in range(seeds):
            record = fly(env, law, seed=seed, trace=seed == 0)
            if seed == 0:
                traces[name] = record.pop("trace")
            records.append({"policy": name, "seed": seed, **record})
    return {"n_satellites": n_satellites, "records": records, "traces": traces}


def table(records: list[dict[str, Any]]) -> str:
    """The scenario's Markdown table (one row per episode)."""
    lines = [
        "| policy | seed | days to capture | bound [days] | ratio | min sep. [m] | min charge |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in records:
        lines.append(
            f"| {r['policy']} | {r['seed']} | {r['days']:.2f} | {r['bound_days']:.2f} | "
            f"{r['days'] / r['bound_days']:.3f} | {r['min_separation_m']:.0f} | "
            f"{r['min_charge']:.3f} |"
        )
    return "\n".join(lines) + "\n"


def plot(traces: dict[str, tuple[Any, Any]], path: Any) -> None:
    """Seed 0's phase errors of each law over the days (one panel per law), as a PNG."""
    import io

    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from seff_gym.io import atomic_write_bytes

    fig = Figure(figsize=(10, 3.8), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(traces), sharey=True)
    for ax, (name, (days, errors)) in zip(np.atleast_1d(axes), traces.items(), strict=True):
        for k in range(errors.shape[1]):
            ax.plot(days, np.degrees(errors[:, k]), lw=0.9, color=f"C{k % 10}")
        ax.axhline(0.0, color="0.3", lw=0.6)
        ax.set_title(f"{name}: one line per satellite", fontsize=10)
        ax.set_xlabel("days since release")
        ax.grid(True, alpha=0.3)
    np.atleast_1d(axes)[0].set_ylabel("phase error to the slot [deg]")
    fig.suptitle("DragConstellation-v0, 12 paper CubeSats at 510 km (episode seed 0)")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100, metadata={"Software": None})
    atomic_write_bytes(path, buf.getvalue())


def main(argv: list[str] | None = None) -> int:
    """``python -m baselines.constellation [--seeds K] [--n N] [--out DIR]``: the scenario
    table (with ``--out``: also ``constellation_results.md``/``.json`` and the phase-error
    figure ``constellation_phasing.png`` in DIR, as committed under ``results/``)."""
    import argparse
    import json
    from pathlib import Path

    from seff_gym.io import atomic_write_text, check_output_folder

    parser = argparse.ArgumentParser(prog="python -m baselines.constellation")
    parser.add_argument("--seeds", type=int, default=3, help="episodes (seeds 0..K-1)")
    parser.add_argument("--n", type=int, default=12, help="satellites")
    parser.add_argument("--out", default=None, help="folder for the table, JSON and figure")
    args = parser.parse_args(argv)
    out = None if args.out is None else Path(args.out)
    if out is not None:
        check_output_folder(out)
    result = scenario(args.n, args.seeds)
    text = table(result["records"])
    print(text, end="")
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        command = f"python -m baselines.constellation --seeds {args.seeds} --n {args.n} --out {out}"
        atomic_write_text(out / "constellation_results.md", f"### DragConstellation-v0\n\n{text}")
        payload = {"command": command, "n_satellites": args.n, "records": result["records"]}
        atomic_write_text(out / "constellation_results.json", json.dumps(payload, indent=1) + "\n")
        plot(result["traces"], out / "constellation_phasing.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
