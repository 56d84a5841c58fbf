"""The paper's backstepping controllers as baselines with the Stable-Baselines3 interface.

:class:`BacksteppingTracking` is the tracking law (paper Proposition, Section 4.2) and
:class:`BacksteppingSunTracking` the tracking + Sun-pointing law (paper Theorem,
Section 4.3), both with docs/physics.md's corrections; the laws, their Lyapunov functions and the
derivation of every sign are in :mod:`baselines.laws`.

**Model-based.** These controllers are not learned: they know the satellite model
(geometry, inertia), the flow and Sun directions and the panel normal (taken from the
environment's :class:`~seff_gym.envs.attitude.config.EnvConfig`), and they decode the *true* state
from the observation. :meth:`predict` therefore requires

* the reference features (``include_reference=True``, the default: ``obs[9:12]`` =
  ``S_d, S_d', S_d''`` scaled), and
* un-normalised observations (no ``VecNormalize`` in front of the controller; the fixed
  scaling of :data:`seff_gym.envs.attitude.config.OBS_SCALES` is undone here).

The observation is float32, so the decoded state carries ~1e-7 relative rounding; ``S_eff``,
``G`` and ``G'`` are recomputed from the decoded ``q`` and ``w`` (``obs[7]``, ``e_e``, is not
used). :meth:`predict` returns the environment's normalised action
``clip(tau / torque_limit, -1, 1)`` (the environment clips too and counts saturation),
for one observation ``(12,)`` or a batch ``(n, 12)`` from a vectorised environment.
The controllers are stateless: ``state`` and ``episode_start`` pass through.

Note the environment's default control period is ``dt * control_substeps`` = 0.1 s
(zero-order hold over 10 RK4 steps); the paper recomputes the torque every 0.01 s
(``control_substeps=1``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from baselines.laws import (
    DEFAULT_NULL_EPS,
    DEFAULT_PINV_EPS,
    Derivatives,
    LawTerms,
    SunJacobian,
    SunTrackingGains,
    TrackingGains,
    sun_tracking_terms,
    tracking_terms,
)
from seff_gym.dynamics.finite_difference import DEFAULT_STEP
from seff_gym.engine.geometry import Satellite, paper_cubesat
from seff_gym.envs.attitude.config import DEFAULT_TORQUE_LIMIT, OBS_INDEX, OBS_SCALES
from seff_gym.paper import SUN_INERTIAL, VELOCITY_INERTIAL

__all__ = [
    "BacksteppingTracking",
    "BacksteppingSunTracking",
    "DEFAULT_TORQUE_LIMIT",
    "check_reference_features",
]

_OBS_Q = OBS_INDEX["q"]
_OBS_W = OBS_INDEX["w"]
_OBS_REF = (OBS_INDEX["S_d"], OBS_INDEX["S_d_dot"], OBS_INDEX["S_d_ddot"])
_W_SCALE = OBS_SCALES["w"]
_REF_SCALE = np.array([OBS_SCALES["S_d"], OBS_SCALES["S_d_dot"], OBS_SCALES["S_d_ddot"]])
_OBS_MIN_LENGTH = max(_OBS_REF) + 1

_B = TypeVar("_B", bound="_Backstepping")


def check_reference_features(obs: NDArray[np.float64]) -> None:
    """``ValueError`` unless the observations (..., n) hold the reference features
    ``S_d, S_d', S_d''`` (``include_reference=True``), which the model-based laws decode."""
    if obs.ndim == 0 or obs.shape[-1] < _OBS_MIN_LENGTH:
        raise ValueError(
            "the backstepping baselines need the reference features S_d, S_d', S_d'' "
            f"(include_reference=True); got observations of shape {obs.shape}"
        )


def env_config_of(env: Any) -> Any:
    """The EnvConfig of a gymnasium env, a wrapper of one, or a vector env."""
    for obj in (getattr(env, "unwrapped", None), env):
        cfg = getattr(obj, "config", None)
        if cfg is not None:
            return cfg
    if hasattr(env, "get_attr"):  # SB3 VecEnv / gymnasium vector env of SeffEnv
        return env.get_attr("config")[0]
    raise ValueError(f"cannot find an EnvConfig on {env!r}")


@dataclass
class _Backstepping:
    """Shared plumbing: model, state decoding, SB3 ``predict``."""

    satellite: Satellite = field(default_factory=paper_cubesat)
    velocity_inertial: tuple[float, float, float] = VELOCITY_INERTIAL
    torque_limit: float = DEFAULT_TORQUE_LIMIT
    derivatives: Derivatives = "exact"
    pinv_eps: float = DEFAULT_PINV_EPS
    fd_step: float = DEFAULT_STEP

    def __post_init__(self) -> None:
        self.satellite.require_inertia()
        if not (np.isfinite(self.torque_limit) and self.torque_limit > 0):
            raise ValueError(f"torque_limit must be > 0, got {self.torque_limit!r}")
        if self.derivatives not in ("exact", "finite_difference"):
            raise ValueError(
                f"derivatives must be 'exact' or 'finite_difference', got {self.derivatives!r}"
            )

    # ------------------------------------------------------------------ law
    def terms(
        self, q: ArrayLike, w: ArrayLike, s_d: float, s_d_dot: float, s_d_ddot: float
    ) -> LawTerms:
        """All terms of the law at state ``(q, w)`` and reference values (SI)."""
        raise NotImplementedError

    def torque(
        self, q: ArrayLike, w: ArrayLike, s_d: float, s_d_dot: float, s_d_ddot: float
    ) -> NDArray[np.float64]:
        """Commanded torque [N m] (unlimited, as in the paper)."""
        return self.terms(q, w, s_d, s_d_dot, s_d_ddot).tau

    def law(
        self, t: float, q: ArrayLike, w: ArrayLike, s_d: float, s_d_dot: float, s_d_ddot: float
    ) -> LawTerms:
        """``terms`` with a leading time argument, for :func:`baselines.simulate`."""
        return self.terms(q, w, s_d, s_d_dot, s_d_ddot)

    # ------------------------------------------------------------------ SB3 interface
    def decode(self, obs: ArrayLike) -> tuple[NDArray[np.float64], ...]:
        """``(q, w, s_d, s_d', s_d'')`` in SI from observations (..., 12)."""
        o = np.asarray(obs, dtype=np.float64)
        check_reference_features(o)
        ref = o[..., list(_OBS_REF)] * _REF_SCALE
        return o[..., _OBS_Q], o[..., _OBS_W] * _W_SCALE, ref[..., 0], ref[..., 1], ref[..., 2]

    def predict(
        self,
        observation: ArrayLike,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.float32], Any]:
        """SB3 policy interface: normalised action ``clip(tau / torque_limit, -1, 1)``.

        Parameters
        ----------
        observation : array_like, shape (12,) or (n, 12)
            Un-normalised environment observations with reference features.
        state, episode_start, deterministic
            Ignored (the controller is stateless and deterministic); ``state`` is returned.

        Returns
        -------
        action : ndarray of float32, shape (3,) or (n, 3)
            Normalised torque command.
        state
            The ``state`` argument, unchanged.
        """
        o = np.asarray(observation, dtype=np.float64)
        single = o.ndim == 1
        batch = o.reshape(1, -1) if single else o.reshape(-1, o.shape[-1])
        q, w, s_d, s_dd, s_ddd = self.decode(batch)
        out = np.zeros((batch.shape[0], 3))
        for i in range(batch.shape[0]):
            tau = self.torque(q[i], w[i], float(s_d[i]), float(s_dd[i]), float(s_ddd[i]))
            out[i] = np.where(np.isfinite(tau), tau, 0.0) / self.torque_limit
        act = np.clip(out, -1.0, 1.0).astype(np.float32)
        return (act[0] if single else act.reshape(*o.shape[:-1], 3)), state

    def __call__(self, observation: ArrayLike) -> NDArray[np.float32]:
        """``predict(observation)[0]``."""
        return self.predict(observation)[0]

    # ------------------------------------------------------------------ construction
    @classmethod
    def _config_kwargs(cls, config: Any) -> dict[str, Any]:
        """Constructor arguments taken from an EnvConfig (model, directions, torque scale)."""
        return {
            "satellite": config.satellite_model,
            "velocity_inertial": tuple(config.velocity_inertial),
            "torque_limit": float(config.torque_limit),
        }

    @classmethod
    def from_config(cls: type[_B], config: Any, **kwargs: Any) -> _B:
        """Build from an :class:`~seff_gym.envs.attitude.config.EnvConfig`; ``kwargs`` override."""
        base = cls._config_kwargs(config)
        base.update(kwargs)
        return cls(**base)

    @classmethod
    def from_env(cls: type[_B], env: Any, **kwargs: Any) -> _B:
        """Build from a (wrapped or vectorised) seff-gym environment."""
        return cls.from_config(env_config_of(env), **kwargs)


@dataclass
class BacksteppingTracking(_Backstepping):
    """Tracking law of the paper's Proposition (Sec. 4.2), docs/physics.md's corrections.

    ``tau = I xi' - S(I w) w - K_z z1 + G^T e_e`` with ``xi = G^+ (S_d' + k_e e_e)``;
    Lyapunov function ``V2 = 1/2 e_e^2 + 1/2 z1^T I z1`` (:func:`baselines.laws.tracking_terms`).
    Model-based (see the module docstring).

    Parameters
    ----------
    satellite : Satellite
        Model (default: the paper's CubeSat).
    velocity_inertial : 3-tuple
        Flow direction ``v^i``.
    torque_limit : float
        Torque of the normalised action 1 [N m] (only used by :meth:`predict`).
    derivatives : {"exact", "finite_difference"}
        ``G, G'`` from the exact engine or by the paper's finite-difference route.
    pinv_eps : float
        Damping of ``G^+`` [m^2/rad].
    fd_step : float
        Quaternion step of the finite-difference route.
    gains : TrackingGains
        Default: the paper's case 1 (``k_e = 1e-6``, ``K_z = 0.05 I3``).
    """

    gains: TrackingGains = field(default_factory=TrackingGains)

    def terms(
        self, q: ArrayLike, w: ArrayLike, s_d: float, s_d_dot: float, s_d_ddot: float
    ) -> LawTerms:
        """All terms of the tracking law (SI)."""
        return tracking_terms(
            q,
            w,
            s_d,
            s_d_dot,
            s_d_ddot,
            self.satellite,
            self.velocity_inertial,
            self.gains,
            derivatives=self.derivatives,
            pinv_eps=self.pinv_eps,
            fd_step=self.fd_step,
        )


@dataclass
class BacksteppingSunTracking(_Backstepping):
    """Tracking + Sun-pointing law of the paper's Theorem (Sec. 4.3), docs/physics.md's corrections.

    ``sun_jacobian="paper"`` (default, the reproduction):
    ``xi = -k_s e_s H^T + G^+ (S_d' + k_e e_e)``,
    ``tau = I xi' - S(I w) w - K_z z1 + (k_e e_e G - k_s e_s H)^T``.
    ``sun_jacobian="exact"``: the exact ``J`` (``e_s' = J w``), ``xi = G^+ a - beta N J^T``
    so that ``e_s' <= 0`` when ``w = xi``. Lyapunov function
    ``V2 = 1/2 k_s e_s^2 + 1/2 k_e e_e^2 + 1/2 z1^T I z1``
    (:func:`baselines.laws.sun_tracking_terms`). Model-based (see the module docstring).

    Parameters
    ----------
    satellite, velocity_inertial, torque_limit, derivatives, pinv_eps, fd_step
        As for :class:`BacksteppingTracking`.
    sun_inertial : 3-tuple
        Sun direction ``k^i`` (paper: [0, 1, 1]/sqrt 2).
    panel_normal : 3-tuple, optional
        Panel normal ``n^b``; None: the satellite's (+x_b for the paper's CubeSat).
    gains : SunTrackingGains
        Default: the paper's case 2 (``k_e = 1e-6``, ``k_s = 0.1``, ``K_z = 0.03 I3``).
    sun_jacobian : {"paper", "exact"}
        Which Sun Jacobian the law is built on.
    null_eps : float
        Fade-out scale of the exact variant's cancellation.
    cross_term : bool
        Keep the Lyapunov cross-term ``(k_e e_e G - k_s e_s H)^T`` in the torque (the
        paper's law: True). False gives the cascade design ``I z1' = -K_z z1``.
    """

    sun_inertial: tuple[float, float, float] = SUN_INERTIAL
    panel_normal: tuple[float, float, float] | None = None
    gains: SunTrackingGains = field(default_factory=SunTrackingGains)
    sun_jacobian: SunJacobian = "paper"
    null_eps: float = DEFAULT_NULL_EPS
    cross_term: bool = True

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.sun_jacobian not in ("paper", "exact"):
            raise ValueError(f"sun_jacobian must be 'paper' or 'exact', got {self.sun_jacobian!r}")
        pn = self.satellite.panel_normal if self.panel_normal is None else self.panel_normal
        self._n_body = np.asarray(pn, dtype=np.float64)

    def terms(
        self, q: ArrayLike, w: ArrayLike, s_d: float, s_d_dot: float, s_d_ddot: float
    ) -> LawTerms:
        """All terms of the tracking + Sun law (SI)."""
        return sun_tracking_terms(
            q,
            w,
            s_d,
            s_d_dot,
            s_d_ddot,
            self.satellite,
            self.velocity_inertial,
            self.sun_inertial,
            self._n_body,
            self.gains,
            sun_jacobian=self.sun_jacobian,
            derivatives=self.derivatives,
            pinv_eps=self.pinv_eps,
            null_eps=self.null_eps,
            fd_step=self.fd_step,
            cross_term=self.cross_term,
        )

    @classmethod
    def _config_kwargs(cls, config: Any) -> dict[str, Any]:
        """The base arguments plus the Sun direction and the panel normal."""
        return {
            **super()._config_kwargs(config),
            "sun_inertial": tuple(config.sun_inertial),
            "panel_normal": tuple(config.panel_normal_body()),
        }
