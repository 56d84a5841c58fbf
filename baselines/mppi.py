"""Model predictive path integral control (MPPI) on the nominal S_eff plant, no RL library.

At every control period the controller

1. decodes ``q, w, S_d, S_d', S_d''`` from the raw observation
   (:func:`seff_gym.envs.attitude.config.decode_observation`; nothing else of the plant's state);
2. predicts the reference over the horizon by a Taylor extrapolation,
   ``S_d(t + tau) ~ S_d + S_d' tau + S_d'' tau^2 / 2 (+ j tau^3 / 6)``, with the jerk ``j``
   estimated from two consecutive observations of ``S_d''`` (``reference_order=3``; the
   observation carries no third derivative), clipped to the satellite's ``[S_min, S_max]``;
3. draws ``K`` normalised torque sequences ``u_k = clip(m + eps_k, -1, 1)`` of ``H`` control
   periods around the current plan ``m`` (sample 0 is the plan itself), the noise
   ``eps`` time-correlated by a first-order autoregression per axis,
   ``eps_h = phi eps_{h-1} + sqrt(1 - phi^2) sigma n_h`` (stationary standard deviation
   ``sigma``, correlation time ``-dt / ln phi``);
4. rolls every sequence through the NOMINAL model, :func:`seff_gym.envs.attitude.rollout.rollout`
   of the
   :class:`~seff_gym.envs.attitude.model.Model` built from the env's
   :class:`~seff_gym.envs.attitude.config.EnvConfig` (its satellite, inertia, directions and torque
   scale; on a randomised plant it does not see the drawn parameters), and scores it with
   the environment's error terms (``e_e = S_d - S_eff`` after each step, and ``e_s``)
   plus a torque-rate term:

   ``J = sum_h [ (e_e,h / area_scale)^2 + sun_weight e_s,h ] + rate_weight sum_h |u_h - u_{h-1}|^2
   + tumble_cost [any |w| > max_rate] + basin_weight J_basin``

   (``u_{-1}`` is the action applied last). The terminal term
   ``J_basin = ((floor - S_min)^2 + (S_max - ceiling)^2) / area_scale^2`` at the final
   flow direction (:mod:`baselines.basins`) keeps the whole area range reachable by a
   monotone rotation: without it the short horizon lets the paper CubeSat settle in the
   153 cm^2 side-face basin while the reference dips to 100 cm^2;
5. updates the plan by the path-integral average ``m = sum_k w_k u_k / sum_k w_k``,
   ``w_k = exp(-(J_k - min J) / lambda)``, ``lambda = temperature * (median J - min J)``
   (the temperature is relative to the batch's cost spread, so one value suits every cost
   scale); applies ``m_0`` and shifts the plan by one period (warm start, the last action
   repeated).

Every sample lies in ``[-1, 1]^3`` and the plan is a convex combination of samples, so the
torque limit holds by construction. Each row of a batch keeps its own plan and generator;
``episode_start`` (or a new batch size) resets a row's plan to zero torque and re-seeds its
generator from ``seed`` and the episode's first observation, so an episode gets the same
noise whichever episodes run beside it.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from baselines.basins import basin_map, cell_indices
from seff_gym.envs.attitude.config import EnvConfig, decode_observation
from seff_gym.envs.attitude.kernel import R_SINUSOIDS
from seff_gym.envs.attitude.layout import PARAMS, STATE
from seff_gym.envs.attitude.model import PARALLEL_MIN_ROWS, Model
from seff_gym.envs.attitude.rollout import rollout

__all__ = ["MPPIConfig", "MPPI", "mppi_weights", "predict_reference"]


def _check(
    name: str,
    value: Any,
    *,
    low: float,
    high: float = math.inf,
    integer: bool = False,
    strict_low: bool = False,
) -> Any:
    if isinstance(value, bool):
        raise ValueError(f"{name} must be a number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v < low or (strict_low and v == low) or v > high:
        bound = f"{'>' if strict_low else '>='} {low}" + (
            "" if high == math.inf else f", <= {high}"
        )
        raise ValueError(f"{name} must be {bound}, got {value!r}")
    if integer:
        if int(v) != v:
            raise ValueError(f"{name} must be an integer, got {value!r}")
        return int(v)
    return v


@dataclass(frozen=True)
class MPPIConfig:
    """Settings of :class:`MPPI` (validated; ``ValueError`` names the field).

    Attributes
    ----------
    samples : int
        Number ``K`` of sampled sequences per control step (sample 0 is the plan).
    horizon : int
        Horizon ``H`` in control periods.
    noise_std : float
        Stationary standard deviation ``sigma`` of the sampling noise, in normalised
        torque units (1 = the torque limit).
    noise_correlation : float
        AR(1) coefficient ``phi`` in [0, 1): 0 white, near 1 smooth sequences.
    temperature : float
        ``lambda / (median J - min J)``; small: follow the best sample.
    area_scale : float
        Area error that costs 1 per step [m^2].
    sun_weight : float
        Weight of ``e_s`` per step (0 ignores the Sun; used by the Sun env).
    rate_weight : float
        Weight of ``|u_h - u_{h-1}|^2`` (normalised torque) per step.
    tumble_cost : float
        Added once to a sequence whose nominal rollout exceeds ``max_rate``.
    basin_weight : float
        Weight of the terminal basin term (0 switches it off).
    basin_cells : int
        Cube-map cells per face edge of the basin table (odd puts a cell on each axis).
    model_substeps : int or None
        RK4 steps per control period of the nominal model (None: the env's own
        ``control_substeps``, i.e. the env's exact step). Fewer is faster, slightly less
        accurate.
    reference_order : int
        2 or 3: order of the Taylor prediction of ``S_d`` (3 estimates the jerk from the
        last two observations).
    start_iterations : int
        MPPI updates at an episode's first step (the plan starts at zero torque; more
        updates let it converge before the first action; that step costs this many
        times a normal one). One update per step afterwards.
    seed : int
        Seed of the sampling noise.
    """

    samples: int = 96
    horizon: int = 20
    noise_std: float = 0.12
    noise_correlation: float = 0.8
    temperature: float = 0.1
    area_scale: float = 25e-4
    sun_weight: float = 0.0
    rate_weight: float = 1.0
    tumble_cost: float = 1e6
    basin_weight: float = 3.0
    basin_cells: int = 25
    model_substeps: int | None = 2
    reference_order: int = 3
    start_iterations: int = 1
    seed: int = 0

    def __post_init__(self) -> None:
        _check("samples", self.samples, low=1, integer=True)
        _check("horizon", self.horizon, low=1, integer=True)
        _check("noise_std", self.noise_std, low=0.0)
        _check("noise_correlation", self.noise_correlation, low=0.0, high=0.999)
        _check("temperature", self.temperature, low=0.0, strict_low=True)
        _check("area_scale", self.area_scale, low=0.0, strict_low=True)
        _check("basin_cells", self.basin_cells, low=2, integer=True)
        for name in ("sun_weight", "rate_weight", "tumble_cost", "basin_weight"):
            _check(name, getattr(self, name), low=0.0)
        if self.model_substeps is not None:
            _check("model_substeps", self.model_substeps, low=1, integer=True)
        if self.reference_order not in (2, 3):
            raise ValueError(f"reference_order must be 2 or 3, got {self.reference_order!r}")
        _check("start_iterations", self.start_iterations, low=1, integer=True)
        _check("seed", self.seed, low=0, integer=True)


def mppi_weights(costs: ArrayLike, temperature: float) -> NDArray[np.float64]:
    """Normalised path-integral weights ``exp(-(J - min J) / lambda)``.

    ``lambda = temperature * (median J - min J)`` (or ``temperature`` itself when all
    costs are equal), so the weights do not depend on the cost's units. Non-finite costs
    get weight 0; at least the best sample keeps weight 1 before normalisation.
    """
    j = np.asarray(costs, dtype=np.float64)
    ok = np.isfinite(j)
    if not ok.any():
        raise ValueError("every sample cost is non-finite")
    jmin = float(j[ok].min())
    spread = float(np.median(j[ok])) - jmin
    lam = float(temperature) * (spread if spread > 0.0 else 1.0)
    w = np.zeros_like(j)
    w[ok] = np.exp(-(j[ok] - jmin) / lam)
    return w / w.sum()


def predict_reference(
    s_d: float,
    s_d_dot: float,
    s_d_ddot: float,
    jerk: float,
    times: ArrayLike,
    s_min: float,
    s_max: float,
) -> NDArray[np.float64]:
    """Taylor prediction ``S_d + S_d' t + S_d'' t^2 / 2 + jerk t^3 / 6``, clipped to the range."""
    t = np.asarray(times, dtype=np.float64)
    pred = s_d + t * (s_d_dot + t * (0.5 * s_d_ddot + t * jerk / 6.0))
    return np.clip(pred, s_min, s_max)


def _body_directions(q: NDArray[np.float64], v_i: NDArray[np.float64]) -> NDArray[np.float64]:
    """``R(q)^T v^i`` for quaternions ``q`` (N, 4) [eta, eps] (the kernel's body direction)."""
    e, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    r = np.empty((q.shape[0], 3, 3))
    r[:, 0, 0] = 1.0 - 2.0 * (y * y + z * z)
    r[:, 0, 1] = 2.0 * (x * y - e * z)
    r[:, 0, 2] = 2.0 * (x * z + e * y)
    r[:, 1, 0] = 2.0 * (x * y + e * z)
    r[:, 1, 1] = 1.0 - 2.0 * (x * x + z * z)
    r[:, 1, 2] = 2.0 * (y * z - e * x)
    r[:, 2, 0] = 2.0 * (x * z - e * y)
    r[:, 2, 1] = 2.0 * (y * z + e * x)
    r[:, 2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return np.einsum("nji,j->ni", r, v_i)


class MPPI:
    """Sampling MPC on the nominal model, SB3-style :meth:`predict` (module docstring).

    Parameters
    ----------
    config : EnvConfig
        The environment's configuration: the nominal model (satellite, inertia, flow and
        Sun directions, panel normal, torque limit, control period, tumble bound).
    mppi : MPPIConfig, optional
        Controller settings (default ``MPPIConfig()``; ``sun_weight`` of the default is
        set to 2 for a Sun-pointing config when ``mppi`` is None).
    """

    def __init__(self, config: EnvConfig, mppi: MPPIConfig | None = None) -> None:
        if not isinstance(config, EnvConfig):
            raise ValueError(f"config must be an EnvConfig, got {config!r}")
        if mppi is None:
            mppi = MPPIConfig(sun_weight=2.0 if config.sun_pointing else 0.0)
        if not isinstance(mppi, MPPIConfig):
            raise ValueError(f"mppi must be an MPPIConfig, got {mppi!r}")
        if not config.include_reference:
            raise ValueError("MPPI needs the reference features (include_reference=True)")
        self.env_config = config
        self.config = mppi
        self.model = Model.from_config(config)  # the nominal plant
        self.area_range = self.model.area_range
        period = config.control_period
        if mppi.model_substeps is not None:
            self.model.params[PARAMS.substeps] = mppi.model_substeps
            self.model.params[PARAMS.dt] = period / mppi.model_substeps
        self.model.params[PARAMS.max_steps] = np.inf  # the nominal rollout never truncates
        self._ref = np.array([R_SINUSOIDS, 0.0, 0.0])  # unused: S_d is predicted here
        self._v_inertial = np.asarray(config.velocity_inertial, dtype=np.float64)
        self.period = period
        sat = self.model.satellite
        s_min, s_max = self.area_range
        bm = basin_map(sat, mppi.basin_cells)
        self._basin_cost = (
            (bm.floor - s_min) ** 2 + (s_max - bm.ceiling) ** 2
        ) / mppi.area_scale**2
        self._times = period * np.arange(1, mppi.horizon + 1)
        self._plans: NDArray[np.float64] | None = None
        self._last: NDArray[np.float64] | None = None
        self._prev_sdd: NDArray[np.float64] | None = None
        self._rngs: list[np.random.Generator] = []

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_config(cls, config: EnvConfig, **kwargs: Any) -> MPPI:
        """From an EnvConfig; ``kwargs`` are :class:`MPPIConfig` fields."""
        names = {f.name for f in fields(MPPIConfig)}
        unknown = set(kwargs) - names
        if unknown:
            raise TypeError(f"unknown MPPIConfig field(s) {sorted(unknown)}")
        if "sun_weight" not in kwargs:
            kwargs["sun_weight"] = 2.0 if config.sun_pointing else 0.0
        return cls(config, MPPIConfig(**kwargs))

    @classmethod
    def from_env(cls, env: Any, **kwargs: Any) -> MPPI:
        """From a (wrapped or vectorised) seff-gym environment."""
        from baselines.backstepping import env_config_of

        return cls.from_config(env_config_of(env), **kwargs)

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Forget every plan (the next :meth:`predict` starts fresh episodes)."""
        self._plans = None

    def _start_rows(self, rows: NDArray[np.int64], obs: NDArray[np.float64]) -> None:
        for i in rows:
            self._plans[i] = 0.0
            self._last[i] = 0.0
            self._prev_sdd[i] = np.nan
            key = zlib.crc32(np.ascontiguousarray(obs[i], np.float32).tobytes())
            self._rngs[i] = np.random.default_rng([self.config.seed, key])

    # ------------------------------------------------------------------ one step
    def sample(self, rng: np.random.Generator, plan: NDArray[np.float64]) -> NDArray[np.float64]:
        """``K`` clipped sequences around ``plan`` (H, 3); row 0 is the plan itself."""
        c = self.config
        n_k, n_h = c.samples, c.horizon
        phi = c.noise_correlation
        white = rng.standard_normal((n_k, n_h, 3)) * c.noise_std
        eps = np.empty_like(white)
        eps[:, 0] = white[:, 0]
        g = math.sqrt(1.0 - phi * phi)
        for h in range(1, n_h):
            eps[:, h] = phi * eps[:, h - 1] + g * white[:, h]
        eps[0] = 0.0
        return np.clip(plan[None] + eps, -1.0, 1.0)

    def _rollout(self, x0: NDArray[np.float64], seqs: NDArray[np.float64]) -> Any:
        """:func:`seff_gym.envs.attitude.rollout.rollout` on the calling thread: in blocks below
        :data:`seff_gym.envs.attitude.model.PARALLEL_MIN_ROWS` rows (a controller runs on one
        core; the
        thread pool slowed it 2-3x on a loaded machine), concatenated."""
        step = PARALLEL_MIN_ROWS - 1
        parts = [
            rollout(self.model, x0[i : i + step], self._ref, seqs[i : i + step])
            for i in range(0, seqs.shape[0], step)
        ]
        if len(parts) == 1:
            return parts[0]
        return type(parts[0])(
            **{
                f: np.concatenate([getattr(p, f) for p in parts])
                for f in parts[0].__dataclass_fields__
            }
        )

    def costs(
        self,
        q: NDArray[np.float64],
        w: NDArray[np.float64],
        s_ref: NDArray[np.float64],
        u_prev: NDArray[np.float64],
        seqs: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """Cost of every sequence (K, H, 3) from state ``(q, w)`` against ``s_ref`` (H,)."""
        c = self.config
        n = seqs.shape[0]
        x0 = self.model.initial_states(np.repeat(q[None], n, axis=0), np.repeat(w[None], n, axis=0))
        r = self._rollout(x0, seqs)
        e = (s_ref[None, :] - r.S_eff) / c.area_scale
        du = np.diff(np.concatenate([np.broadcast_to(u_prev, (n, 1, 3)), seqs], axis=1), axis=1)
        live = ~np.concatenate([np.zeros((n, 1), bool), r.done[:, :-1]], axis=1)
        per_step = e * e + c.sun_weight * r.e_s + c.rate_weight * np.sum(du * du, axis=2)
        cost = np.sum(per_step * live, axis=1) + c.tumble_cost * r.done[:, -1]
        if c.basin_weight > 0.0:
            v_end = _body_directions(r.states[:, -1, STATE.q : STATE.q + 4], self._v_inertial)
            cost = cost + c.basin_weight * self._basin_cost[cell_indices(v_end, c.basin_cells)]
        return cost

    def plan_step(
        self,
        rng: np.random.Generator,
        plan: NDArray[np.float64],
        q: NDArray[np.float64],
        w: NDArray[np.float64],
        s_ref: NDArray[np.float64],
        u_prev: NDArray[np.float64],
        samples: NDArray[np.float64] | None = None,
    ) -> NDArray[np.float64]:
        """One MPPI update of ``plan`` (H, 3); ``samples`` (K, H, 3) replaces the draw."""
        seqs = self.sample(rng, plan) if samples is None else np.asarray(samples, np.float64)
        if seqs.ndim != 3 or seqs.shape[1:] != plan.shape:
            raise ValueError(f"samples must have shape (K, {plan.shape[0]}, 3), got {seqs.shape}")
        wts = mppi_weights(self.costs(q, w, s_ref, u_prev, seqs), self.config.temperature)
        return np.clip(np.tensordot(wts, seqs, axes=1), -1.0, 1.0)

    def predict(
        self,
        observation: ArrayLike,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.float32], Any]:
        """SB3 interface: normalised actions (3,) or (n, 3) for raw observations.

        ``episode_start`` (bool or (n,) bools) resets those rows' plans; ``state`` is
        returned unchanged (the plans live in the controller). ``deterministic`` is
        ignored: the sampling is seeded.

        Raises
        ------
        ValueError
            Observations of the wrong length or with NaN/inf.
        """
        o = np.asarray(observation, dtype=np.float64)
        single = o.ndim == 1
        batch = o.reshape(1, -1) if single else o
        dim = self.env_config.obs_dim
        if batch.ndim != 2 or batch.shape[1] != dim:
            raise ValueError(f"observation must have shape ({dim},) or (n, {dim}), got {o.shape}")
        if not np.all(np.isfinite(batch)):
            raise ValueError("observation contains NaN or inf")
        n = batch.shape[0]
        c = self.config
        if self._plans is None or self._plans.shape[0] != n:
            self._plans = np.zeros((n, c.horizon, 3))
            self._last = np.zeros((n, 3))
            self._prev_sdd = np.full(n, np.nan)
            self._rngs = [np.random.default_rng(c.seed) for _ in range(n)]
            start = np.ones(n, bool)
        elif episode_start is None:
            start = np.zeros(n, bool)
        else:
            start = np.broadcast_to(np.asarray(episode_start, bool).reshape(-1), (n,))
        self._start_rows(np.flatnonzero(start), batch)
        d = decode_observation(batch)
        s_min, s_max = self.area_range
        actions = np.empty((n, 3))
        for i in range(n):
            q = d["q"][i] / np.linalg.norm(d["q"][i])
            sdd = float(d["S_d_ddot"][i])
            jerk = 0.0
            if c.reference_order == 3 and np.isfinite(self._prev_sdd[i]):
                jerk = (sdd - self._prev_sdd[i]) / self.period
            self._prev_sdd[i] = sdd
            s_ref = predict_reference(
                float(d["S_d"][i]), float(d["S_d_dot"][i]), sdd, jerk, self._times, s_min, s_max
            )
            plan = self._plans[i]
            for _ in range(c.start_iterations if start[i] else 1):
                plan = self.plan_step(self._rngs[i], plan, q, d["w"][i], s_ref, self._last[i])
            actions[i] = plan[0]
            self._last[i] = plan[0]
            self._plans[i, :-1] = plan[1:]
            self._plans[i, -1] = plan[-1]
        act = actions.astype(np.float32)
        return (act[0] if single else act), state

    def __call__(self, observation: ArrayLike) -> NDArray[np.float32]:
        """``predict(observation)[0]``."""
        return self.predict(observation)[0]
