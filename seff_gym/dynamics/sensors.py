"""Attitude sensors of the flight tier: star tracker and rate gyro (discrete-time models).

Star tracker: the measured attitude is the true one turned by a small random rotation in
body axes, ``q_m = q (x) dq`` with ``dq = [1, d/2] / |[1, d/2]|`` and ``d ~ N(0,
diag(sigma^2))`` (per-axis white noise, rad). ``dq`` is the rotation by
``2 atan(|d|/2) = |d| (1 - |d|^2/12 + ...)`` about ``d``, exact to O(|d|^3) (1e-13
relative at arcsecond level), and branch-free, so the kernel also runs on arrays.

Gyro (Farrenkopf's model, in the discrete form of Crassidis and Junkins, *Optimal
Estimation of Dynamic Systems*): the rate is corrupted by a bias ``beta`` that performs a
random walk (rate random walk ``sigma_u`` [rad/s^(3/2)]) and by white noise whose
integral is an angle random walk (``sigma_v`` [rad/s^(1/2)]). Sampled every ``dt``::

    beta_{k+1} = beta_k + sigma_u sqrt(dt) N_u
    w_m,{k+1}  = w_{k+1} + (beta_{k+1} + beta_k) / 2 + sqrt(sigma_v^2/dt + sigma_u^2 dt/12) N_v

so the integrated rate error grows like ``sigma_v sqrt(t)`` and the bias like
``sigma_u sqrt(t)``. The initial bias is drawn per episode, ``N(0, initial_bias^2)``.

The kernels take standard normals as inputs (:data:`NOISE_SIZE` per measurement, laid out
as :data:`NOISE_LAYOUT`). :func:`measure_sequence` draws them from a NumPy generator; the
environments' compiled step derives them from an episode seed drawn from ``np_random`` at
reset with :func:`counter_normals` (SplitMix64 on ``(seed, step)`` and Box-Muller), so
that every row of a parallel batch is reproducible from its seed and no random state
lives in the compiled code.

Default figures (hardware class, per axis, 1 sigma): a CubeSat star tracker of the
arcsecond class (10 arcsec cross-boresight; the roll about the boresight is typically
several times worse: pass a 3-vector to model it) and a MEMS gyro of the tactical class
(ARW 0.15 deg/sqrt(h), rate random walk giving a 5 deg/h bias drift in one hour, a turn-on
bias of 5 deg/h after calibration). The figures are representative of the class, not of
one product.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from seff_gym.validation import finite_array, non_negative

__all__ = [
    "ARCSEC",
    "DEFAULT_STAR_TRACKER_SIGMA",
    "DEFAULT_GYRO_ARW",
    "DEFAULT_GYRO_RRW",
    "DEFAULT_GYRO_INITIAL_BIAS",
    "NOISE_LAYOUT",
    "NOISE_SIZE",
    "SensorConfig",
    "star_tracker_sample",
    "gyro_sample",
    "measure_sequence",
    "counter_normals",
    "MAX_COUNTER_SEED",
]

ARCSEC: float = math.pi / (180.0 * 3600.0)
"""One arcsecond [rad]."""

DEFAULT_STAR_TRACKER_SIGMA: float = 10.0 * ARCSEC
"""Star-tracker noise per axis, 1 sigma [rad] (10 arcsec)."""

DEFAULT_GYRO_ARW: float = 0.15 * math.pi / 180.0 / 60.0
"""Gyro angle random walk ``sigma_v`` [rad/s^(1/2)] (0.15 deg/sqrt(h))."""

DEFAULT_GYRO_RRW: float = (5.0 * math.pi / 180.0 / 3600.0) / 60.0
"""Gyro rate random walk ``sigma_u`` [rad/s^(3/2)]: the bias wanders by 5 deg/h in 1 h."""

DEFAULT_GYRO_INITIAL_BIAS: float = 5.0 * math.pi / 180.0 / 3600.0
"""Gyro bias at the start of an episode, 1 sigma per axis [rad/s] (5 deg/h)."""

NOISE_LAYOUT: dict[str, slice] = {
    "star_tracker": slice(0, 3),
    "gyro_white": slice(3, 6),
    "gyro_bias_walk": slice(6, 9),
}
"""Where each standard-normal draw of one measurement sits."""

NOISE_SIZE: int = 9
"""Standard normals per measurement (star tracker 3, gyro white 3, gyro bias walk 3)."""

_JIT = {"cache": True, "fastmath": False, "error_model": "numpy"}

MAX_COUNTER_SEED: int = 2**53
"""Episode seeds of :func:`counter_normals` are integers below this (exact in a float64)."""


@dataclass(frozen=True)
class SensorConfig:
    """Sensor noise and timing (validated, immutable). Zero disables a noise term.

    Parameters
    ----------
    star_tracker_sigma : float or 3-vector
        Attitude noise per body axis, 1 sigma [rad].
    gyro_arw : float
        Angle random walk ``sigma_v`` [rad/s^(1/2)].
    gyro_rrw : float
        Rate random walk ``sigma_u`` [rad/s^(3/2)].
    gyro_initial_bias : float
        1-sigma bias per axis at the start of an episode [rad/s].
    actuation_delay : bool
        Apply each action one control period late (the first period applies zero torque).
    """

    star_tracker_sigma: Any = DEFAULT_STAR_TRACKER_SIGMA
    gyro_arw: float = DEFAULT_GYRO_ARW
    gyro_rrw: float = DEFAULT_GYRO_RRW
    gyro_initial_bias: float = DEFAULT_GYRO_INITIAL_BIAS
    actuation_delay: bool = False

    def __post_init__(self) -> None:
        s = finite_array("star_tracker_sigma", self.star_tracker_sigma)
        if s.shape == ():
            s = np.full(3, float(s))
        if s.shape != (3,) or np.any(s < 0):
            raise ValueError(
                f"star_tracker_sigma must be >= 0, a number or a 3-vector, got {s.tolist()}"
            )
        object.__setattr__(self, "star_tracker_sigma", tuple(s.tolist()))
        for name in ("gyro_arw", "gyro_rrw", "gyro_initial_bias"):
            object.__setattr__(self, name, non_negative(name, getattr(self, name)))
        if not isinstance(self.actuation_delay, (bool, np.bool_)):
            raise ValueError(f"actuation_delay must be a bool, got {self.actuation_delay!r}")
        object.__setattr__(self, "actuation_delay", bool(self.actuation_delay))

    def scaled(self, noise_scale: float):
        """A copy with every noise level multiplied by ``noise_scale`` (randomisation)."""
        k = non_negative("noise_scale", noise_scale)
        return SensorConfig(
            star_tracker_sigma=tuple(k * s for s in self.star_tracker_sigma),
            gyro_arw=k * self.gyro_arw,
            gyro_rrw=k * self.gyro_rrw,
            gyro_initial_bias=k * self.gyro_initial_bias,
            actuation_delay=self.actuation_delay,
        )


# --------------------------------------------------------------------------- kernels
@nb.njit(inline="always", **_JIT)
def star_tracker_sample(q0, q1, q2, q3, s0, s1, s2, n0, n1, n2):
    """Measured quaternion ``q (x) dq`` (four scalars) for sigmas ``s`` and normals ``n``."""
    d0 = 0.5 * s0 * n0
    d1 = 0.5 * s1 * n1
    d2 = 0.5 * s2 * n2
    m0 = q0 - q1 * d0 - q2 * d1 - q3 * d2
    m1 = q0 * d0 + q1 + q2 * d2 - q3 * d1
    m2 = q0 * d1 - q1 * d2 + q2 + q3 * d0
    m3 = q0 * d2 + q1 * d1 - q2 * d0 + q3
    k = 1.0 / np.sqrt(m0 * m0 + m1 * m1 + m2 * m2 + m3 * m3)
    return m0 * k, m1 * k, m2 * k, m3 * k


@nb.njit(inline="always", **_JIT)
def gyro_sample(w, bias, n_white, n_walk, arw, rrw, dt):
    """One axis of the gyro: ``(w_measured, bias_next)`` (Farrenkopf, discrete)."""
    bias_next = bias + rrw * np.sqrt(dt) * n_walk
    w_m = w + 0.5 * (bias_next + bias) + np.sqrt(arw * arw / dt + rrw * rrw * dt / 12.0) * n_white
    return w_m, bias_next


def measure_sequence(
    config: SensorConfig,
    q_true: ArrayLike,
    w_true: ArrayLike,
    dt: float,
    rng: np.random.Generator,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Measurements of a sampled trajectory (plain Python over the kernels).

    ``q_true`` (K, 4) and ``w_true`` (K, 3) are the true states at ``t_k = k dt``; any
    leading batch shape ``(..., K, .)`` is measured independently. Returns ``q_meas``,
    ``w_meas`` and the bias ``beta_k`` of every sample (same shapes as the rates).
    """
    q = np.asarray(q_true, float)
    w = np.asarray(w_true, float)
    k = w.shape[-2]
    noise = rng.standard_normal((k, *w.shape[:-2], NOISE_SIZE))
    st = noise[..., NOISE_LAYOUT["star_tracker"]]
    white = noise[..., NOISE_LAYOUT["gyro_white"]]
    walk = noise[..., NOISE_LAYOUT["gyro_bias_walk"]]
    s = config.star_tracker_sigma
    q_m = np.empty_like(q)
    w_m = np.empty_like(w)
    beta = np.empty_like(w)
    b = config.gyro_initial_bias * rng.standard_normal(w.shape[:-2] + (3,))
    for i in range(k):
        qi, ni = q[..., i, :], st[i]
        q_m[..., i, :] = np.stack(
            star_tracker_sample(
                qi[..., 0],
                qi[..., 1],
                qi[..., 2],
                qi[..., 3],
                s[0],
                s[1],
                s[2],
                ni[..., 0],
                ni[..., 1],
                ni[..., 2],
            ),
            axis=-1,
        )
        for a in range(3):
            wm, bn = gyro_sample(
                w[..., i, a],
                b[..., a],
                white[i][..., a],
                walk[i][..., a],
                config.gyro_arw,
                config.gyro_rrw,
                dt,
            )
            beta[..., i, a] = b[..., a]
            w_m[..., i, a] = wm
            b[..., a] = bn
    return q_m, w_m, beta


@nb.njit(inline="always", **_JIT)
def _splitmix64(x):
    """SplitMix64 finaliser (Steele, Lea and Flood 2014) of a uint64."""
    z = x + np.uint64(0x9E3779B97F4A7C15)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@nb.njit(inline="always", **_JIT)
def counter_normals(seed, counter, out):
    """Fill ``out`` with standard normals that depend only on ``(seed, counter)``.

    ``seed`` is an integer-valued float in ``[0, 2^53)`` and ``counter`` a non-negative
    integer (the step). Uniforms in (0, 1) are the top 53 bits of SplitMix64 hashes of
    ``(seed, counter, index)``; pairs become normals by Box-Muller.
    """
    key = _splitmix64(np.uint64(seed)) ^ _splitmix64(np.uint64(counter) + np.uint64(1 << 40))
    n = out.shape[0]
    for k in range(0, n, 2):
        a = _splitmix64(key + np.uint64(2 * k))
        b = _splitmix64(key + np.uint64(2 * k + 1))
        u1 = (np.float64(a >> np.uint64(11)) + 0.5) * (1.0 / 9007199254740992.0)
        u2 = (np.float64(b >> np.uint64(11)) + 0.5) * (1.0 / 9007199254740992.0)
        r = math.sqrt(-2.0 * math.log(u1))
        out[k] = r * math.cos(2.0 * math.pi * u2)
        if k + 1 < n:
            out[k + 1] = r * math.sin(2.0 * math.pi * u2)
