"""Model-based outer-loop baselines of ``DragFormation-v0`` (no RL library).

All three read the environment's observation (relative state to the target, current
``S_eff``), know the nominal model (mean motion, nominal density, masses, C_D, the area
range and the ideal inner loop's lag) from the :class:`FormationConfig`, compute a
relative along-track acceleration or an area, and return the normalised area command, with
the SB3 interface ``predict(obs, state=None, episode_start=None, deterministic=True) ->
(action, state)`` of :mod:`baselines.backstepping`. They never see the true density.

**Decoupled coordinates** (Leonard, Hollister and Bergmann, "Orbital formationkeeping with
differential drag", J. Guid. Control Dyn. 12(1), 1989). In-plane HCW with an along-track
input ``u``: ``x'' = 2 n y' + 3 n^2 x``, ``y'' = -2 n x' + u``. With

    h = y' + 2 n x,    xi = x - 2 h / n,    eta = x' / n,    ybar = y - 2 eta,

one finds ``h' = u``, ``ybar' = -3 h`` (a double integrator, ``ybar'' = -3 u``, for the mean
along-track position) and ``xi' = n eta - 2 u / n``, ``eta' = -n xi`` (a harmonic
oscillator of the orbital rate, excited only through ``u``). The relative acceleration is
``u = k_d (S_f - S_eq)`` with ``k_d = -1/2 rho v^2 C_D / m_f < 0`` and the drag-free area
``S_eq = S_l m_f / m_l``.

* :class:`LeonardSwitching`: Leonard et al.'s three-level switching idea: minimum-time
  bang-bang on the double integrator outside a dead band, oscillator damping with reduced
  authority inside it, nominal (drag-free) area otherwise.
* :class:`SaturatedLQR`: the discrete LQR of the exact-ZOH in-plane HCW plant
  (:func:`seff_gym.dynamics.relative_orbit.discretize`) with the along-track drag input, clipped to
  the achievable area range.
* :class:`BacksteppingFormation`: backstepping through the effective surface, in the
  spirit of Bocci, Corona-Sanchez and Kristiansen (2026, "Leader-follower formation
  control using differential drag and effective surface regulation"); derivation below.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from seff_gym.dynamics.relative_orbit import discretize
from seff_gym.envs.formation.config import OBS_INDEX, POS_SCALE, VEL_SCALE, FormationConfig

__all__ = ["FormationModel", "LeonardSwitching", "SaturatedLQR", "BacksteppingFormation"]

_C = TypeVar("_C", bound="_FormationController")


@dataclass(frozen=True)
class FormationModel:
    """The nominal model a controller uses (from a :class:`FormationConfig`)."""

    n: float
    k_d: float  # du/dS_f [m/s^2 per m^2], negative
    s_eq: float  # drag-free follower area [m^2]
    s_min: float
    s_max: float
    period: float
    lag: float

    @classmethod
    def from_config(cls, config: FormationConfig) -> FormationModel:
        """Nominal values of ``config`` (nominal density, the ideal loop's lag)."""
        s_min, s_max = config.command_range
        k_d = -0.5 * config.nominal_density * config.orbital_speed**2 * config.drag_coefficient
        k_d /= config.follower_mass_kg
        s_eq = config.leader_area_m2 * config.follower_mass_kg / config.leader_mass
        return cls(
            config.mean_motion,
            k_d,
            s_eq,
            s_min,
            s_max,
            config.control_period,
            config.lag_time_constant,
        )

    @property
    def u_range(self) -> tuple[float, float]:
        """Achievable relative acceleration ``(u_min, u_max)`` [m/s^2]."""
        a, b = self.k_d * (self.s_min - self.s_eq), self.k_d * (self.s_max - self.s_eq)
        return min(a, b), max(a, b)

    def area_of(self, u: float) -> float:
        """The follower area that produces the relative acceleration ``u``."""
        return self.s_eq + u / self.k_d

    def action_of(self, area: float) -> float:
        """Normalised command of an area, clipped to [-1, 1]."""
        half = 0.5 * (self.s_max - self.s_min)
        return float(np.clip((area - (self.s_min + half)) / half, -1.0, 1.0))


def env_config_of(env: Any) -> FormationConfig:
    for obj in (getattr(env, "unwrapped", None), env):
        cfg = getattr(obj, "config", None)
        if isinstance(cfg, FormationConfig):
            return cfg
    if hasattr(env, "get_attr"):
        return env.get_attr("config")[0]
    raise ValueError(f"cannot find a FormationConfig on {env!r}")


@dataclass
class _FormationController:
    """Shared plumbing: the model, decoding and the SB3 ``predict``."""

    model: FormationModel

    def decode(self, obs: ArrayLike) -> dict[str, float]:
        """SI state from one observation: ``x, e_y = y - y*, vx, vy, area``."""
        o = np.asarray(obs, dtype=np.float64)
        pos = o[OBS_INDEX["position"]] * POS_SCALE
        vel = o[OBS_INDEX["velocity"]] * VEL_SCALE
        m = self.model
        half = 0.5 * (m.s_max - m.s_min)
        area = m.s_min + half + half * float(o[OBS_INDEX["area"]])
        return {"x": pos[0], "e_y": pos[1], "vx": vel[0], "vy": vel[1], "area": area}

    def decoupled(self, d: dict[str, float]) -> tuple[float, float, float, float]:
        """``(e = ybar - y*, h, xi, eta)`` of the decoupled coordinates."""
        n = self.model.n
        h = d["vy"] + 2.0 * n * d["x"]
        eta = d["vx"] / n
        return d["e_y"] - 2.0 * eta, h, d["x"] - 2.0 * h / n, eta

    def command(self, d: dict[str, float]) -> float:
        """Normalised area command from a decoded state."""
        raise NotImplementedError

    def predict(
        self,
        observation: ArrayLike,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.float32], Any]:
        """SB3 policy interface: ``(n, 9)`` or ``(9,)`` observations -> ``(n, 1)`` or ``(1,)``
        normalised area commands; stateless (``state`` passes through)."""
        o = np.asarray(observation, dtype=np.float64)
        single = o.ndim == 1
        batch = o.reshape(1, -1) if single else o.reshape(-1, o.shape[-1])
        act = np.array([[self.command(self.decode(row))] for row in batch], np.float32)
        return (act[0] if single else act), state

    @classmethod
    def from_config(cls: type[_C], config: FormationConfig, **kwargs: Any) -> _C:
        """Build from a :class:`FormationConfig`; ``kwargs`` set the gains."""
        return cls(model=FormationModel.from_config(config), **kwargs)

    @classmethod
    def from_env(cls: type[_C], env: Any, **kwargs: Any) -> _C:
        """Build from a (wrapped or vectorised) formation environment."""
        return cls.from_config(env_config_of(env), **kwargs)


@dataclass
class LeonardSwitching(_FormationController):
    """Three-level switching law on the decoupled states, after Leonard et al. (1989).

    ``ybar'' = -3 u`` with ``|u| <= U`` (``U`` the smaller end of the achievable range, so
    the law is symmetric): the minimum-time switching function is
    ``sigma = e + e' |e'| / (6 U)`` with ``e' = -3 h``. Outside the dead band
    ``|sigma| > position_band``: ``u = U sign(sigma)`` (``e > 0`` needs ``ybar'' < 0``, i.e.
    ``u > 0``). Inside it the oscillator is damped: its energy
    ``V = (xi^2 + eta^2) / 2`` obeys ``V' = -2 u xi / n``, so
    ``u = damping_fraction U sign(xi)`` while ``|xi| > oscillation_band``; else ``u = 0``
    (the drag-free area).
    """

    position_band: float = 20.0
    oscillation_band: float = 5.0
    damping_fraction: float = 0.3

    def command(self, d: dict[str, float]) -> float:
        m = self.model
        e, h, xi, _ = self.decoupled(d)
        u_max = min(-m.u_range[0], m.u_range[1])
        e_dot = -3.0 * h
        sigma = e + e_dot * abs(e_dot) / (6.0 * u_max)
        if abs(sigma) > self.position_band:
            u = u_max * math.copysign(1.0, sigma)
        elif abs(xi) > self.oscillation_band:
            u = self.damping_fraction * u_max * math.copysign(1.0, xi)
        else:
            u = 0.0
        return m.action_of(m.area_of(u))


def _dare_doubling(a, b, q, r, iterations: int = 60):
    """Stabilising solution of the discrete algebraic Riccati equation (doubling)."""
    g = b @ np.linalg.solve(r, b.T)
    ak, gk, hk = a.copy(), g, q.copy()
    eye = np.eye(a.shape[0])
    for _ in range(iterations):
        w = np.linalg.inv(eye + gk @ hk)
        a_next = ak @ w @ ak
        g_next = gk + ak @ w @ gk @ ak.T
        h_next = hk + ak.T @ hk @ w @ ak
        done = np.allclose(h_next, hk, rtol=1e-13, atol=0.0)
        ak, gk, hk = a_next, g_next, h_next
        if done:
            break
    return hk


@dataclass
class SaturatedLQR(_FormationController):
    """Saturated discrete LQR on the in-plane HCW plant with the along-track drag input.

    State ``e = [x, y - y*, x', y']``, exact-ZOH ``(A_d, B_d)`` over the control period;
    cost ``sum e^T Q e + r u^2`` with ``Q = diag(1, 1, 1/n^2, 1/n^2) / L^2`` (position and
    the orbit size the velocity would draw, on one scale ``L``) and
    ``r = (weight / U)^2``; ``u = clip(-K e)`` to the achievable range, realised by the area
    ``S_eq + u / k_d``. ``position_scale`` and ``control_weight`` set the bandwidth: the
    defaults give a closed loop of several hours, slow enough that the saturated phase
    of a multi-km rendezvous does not overshoot much.
    """

    position_scale: float = 100.0
    control_weight: float = 5.0
    gain: NDArray[np.float64] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        m = self.model
        ad, bd = discretize(m.n, m.period)
        idx = [0, 1, 3, 4]
        a = ad[np.ix_(idx, idx)]
        b = bd[idx, 1:2]
        n2 = m.n * m.n
        q = np.diag([1.0, 1.0, 1.0 / n2, 1.0 / n2]) / self.position_scale**2
        u_max = min(-m.u_range[0], m.u_range[1])
        r = np.array([[(self.control_weight / u_max) ** 2]])
        p = _dare_doubling(a, b, q, r)
        self.gain = np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a).reshape(4)

    def command(self, d: dict[str, float]) -> float:
        m = self.model
        e = np.array([d["x"], d["e_y"], d["vx"], d["vy"]])
        u = float(np.clip(-self.gain @ e, *m.u_range))
        return m.action_of(m.area_of(u))


@dataclass
class BacksteppingFormation(_FormationController):
    """Backstepping through the effective surface (after Bocci et al. 2026).

    Model: the decoupled mean motion ``e' = -3 h`` (``e = ybar - y*``), ``h' = u =
    k_d (S - S_eq)`` and the inner loop as a first-order lag ``S' = (S_c - S) / tau``; the
    oscillator ``(xi, eta)`` is left to itself (bounded, zero-mean in ``y``).

    1. *Drift.* Virtual ``h_d = phi(e) / 3``, the demanded mean along-track speed ``phi``
       shaped as a braking curve: ``phi(e) = sign(e) (sqrt(c^2 + 2 b |e|) - c)``, with the
       deceleration budget ``b = braking_fraction * 3 U`` (``U`` the drag authority) and
       ``c = b / k1``: linear, ``k1 e``, near the target and ``sqrt(2 b |e|)`` far from it,
       so that the drift it demands can always be braked in the distance left (a
       ``tanh`` cap instead overshoots by the braking distance ``v^2 / (6 U)``).
       ``phi`` is odd, increasing and C1. With ``z2 = h - h_d``:
       ``e' = -phi - 3 z2`` and ``V1 = int_0^e phi(s) ds >= 0`` (radially unbounded) has
       ``V1' = -phi^2 - 3 phi z2``.
    2. *Area as virtual control.* ``z2' = k_d (S - S_eq) + phi'(e) h``. The desired area
       ``S_d = S_eq + (3 phi / c2 - phi' h - k2 z2) / k_d`` gives, with ``z3 = S - S_d``,
       ``z2' = -k2 z2 + 3 phi / c2 + k_d z3`` and, for ``V2 = V1 + c2 z2^2 / 2``,
       ``V2' = -phi^2 - c2 k2 z2^2 + c2 k_d z2 z3`` (the cross terms ``-+3 phi z2`` cancel;
       the weight ``c2`` [s] makes the units agree and keeps the cancelling term a small
       share of the drag authority).
    3. *Area command through the lag.* ``z3' = (S_c - S) / tau - S_d'``; the command
       ``S_c = S + tau (S_d' - k3 z3 - (c2 / c3) k_d z2)`` gives, for
       ``V3 = V2 + c3 z3^2 / 2``,

           V3' = -phi(e)^2 - c2 k2 z2^2 - c3 k3 z3^2 <= 0,

       zero only at ``e = z2 = z3 = 0``: the origin (target reached, no mean drift, area
       at ``S_eq``) is globally asymptotically stable for the unsaturated model
       (``V3'`` is negative definite in ``(e, z2, z3)`` since ``phi(e) = 0`` only at 0).
       ``S_d'`` is evaluated analytically from the measured state (``e' = -3 h``,
       ``h' = k_d (S - S_eq)``).

    Implementation notes: the law is designed in continuous time and applied every control
    period (60 s), an emulation design that is sound because the outer rates (``k1``,
    ``k2`` ~ 1e-3 1/s) are far below the sampling rate; ``k3`` defaults to ``1 / tau``,
    which makes ``S_c = S_d + tau S_d' - ...``, a lead on the lag. With ``S_c`` clipped to
    the range the argument holds where the command is not saturated; the braking curve
    keeps the demanded drift within reach.
    """

    k1: float = 3e-4
    k2: float = 1e-3
    k3: float | None = None
    braking_fraction: float = 0.5
    c2: float = 1e6
    c3: float = 1e5

    def shaping(self, e: float) -> tuple[float, float, float]:
        """``(phi, phi', phi'')`` of the braking-curve virtual drift at ``e``."""
        u = min(-self.model.u_range[0], self.model.u_range[1])
        b = self.braking_fraction * 3.0 * u
        c = b / self.k1
        root = math.sqrt(c * c + 2.0 * b * abs(e))
        sign = math.copysign(1.0, e)
        return sign * (root - c), b / root, -sign * b * b / root**3

    def command(self, d: dict[str, float]) -> float:
        m = self.model
        k3 = 1.0 / m.lag if self.k3 is None else self.k3
        e, h, _, _ = self.decoupled(d)
        phi, dphi, ddphi = self.shaping(e)
        z2 = h - phi / 3.0
        s_d = m.s_eq + (3.0 * phi / self.c2 - dphi * h - self.k2 * z2) / m.k_d
        s = d["area"]
        z3 = s - s_d
        e_dot = -3.0 * h
        h_dot = m.k_d * (s - m.s_eq)
        z2_dot = h_dot - dphi * e_dot / 3.0
        s_d_dot = (
            3.0 * dphi * e_dot / self.c2 - (ddphi * e_dot * h + dphi * h_dot) - self.k2 * z2_dot
        ) / m.k_d
        s_c = s + m.lag * (s_d_dot - k3 * z3 - self.c2 / self.c3 * m.k_d * z2)
        return m.action_of(s_c)
