"""Desired effective-area references ``S_d(t)`` with exact first and second derivatives.

The tracking laws of the paper (Section 4, docs/physics.md "Control laws") need ``S_d``,
``S_d'`` and ``S_d''`` (the last one through ``xi'``). The paper's simulations (Section 5,
docs/physics.md "The paper's cases") use ``S_d(t) = mid + amp cos(2 pi t / 20)`` so that the
reference peaks at ``t = 0, 20, 40`` s; case 1 spans [100, 600] cm^2 and case 2 spans
[200, 600] cm^2 (:func:`paper_reference`). All values are SI: m^2, m^2/s, m^2/s^2.

Sinusoid-based references (:class:`SinusoidReference`, :class:`RandomSmoothReference`,
:class:`SumOfSinusoidsReference`) share one representation,
``S_d(t) = offset + sum_k a_k cos(omega_k t + phi_k)``, exposed by
:meth:`SumOfSinusoidsReference.coefficients` and evaluated by the compiled kernel
:func:`eval_sinusoids` (about a microsecond per call, callable from other ``numba`` kernels).
:class:`SmoothStepReference` joins constant levels by quintic (C2) smoothsteps and has its
own compiled kernel :func:`eval_smooth_steps`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from seff_gym.paper import PAPER_CASES, REFERENCE_PERIOD_S

__all__ = [
    "Reference",
    "SumOfSinusoidsReference",
    "SinusoidReference",
    "SmoothStepReference",
    "RandomSmoothReference",
    "draw_sinusoids",
    "paper_reference",
    "eval_sinusoids",
    "eval_smooth_steps",
    "PAPER_PERIOD_S",
]

PAPER_PERIOD_S: float = REFERENCE_PERIOD_S
"""Period of the paper's sinusoidal references [s] (:mod:`seff_gym.paper`)."""


Value = float | NDArray[np.float64]


@nb.njit(cache=True, fastmath=False)
def eval_sinusoids(
    t: float,
    offset: float,
    amplitudes: NDArray[np.float64],
    omegas: NDArray[np.float64],
    phases: NDArray[np.float64],
) -> tuple[float, float, float]:
    """Evaluate ``offset + sum_k a_k cos(omega_k t + phi_k)`` and two derivatives.

    Parameters
    ----------
    t : float
        Time [s].
    offset : float
        Constant term [m^2].
    amplitudes, omegas, phases : ndarray, shape (K,)
        Amplitudes [m^2], angular frequencies [rad/s] and phases [rad].

    Returns
    -------
    s, ds, dds : float
        ``S_d(t)`` [m^2], ``S_d'(t)`` [m^2/s], ``S_d''(t)`` [m^2/s^2].
    """
    s = offset
    ds = 0.0
    dds = 0.0
    for k in range(amplitudes.shape[0]):
        arg = omegas[k] * t + phases[k]
        c = math.cos(arg)
        sn = math.sin(arg)
        a = amplitudes[k]
        om = omegas[k]
        s += a * c
        ds -= a * om * sn
        dds -= a * om * om * c
    return s, ds, dds


@nb.njit(cache=True, fastmath=False)
def eval_smooth_steps(
    t: float,
    levels: NDArray[np.float64],
    times: NDArray[np.float64],
    rise_time: float,
) -> tuple[float, float, float]:
    """Evaluate a chain of quintic smoothsteps and its two derivatives.

    ``S_d(t) = levels[0] + sum_i (levels[i+1] - levels[i]) p((t - times[i]) / rise_time)``
    with ``p(x) = 10 x^3 - 15 x^4 + 6 x^5`` on [0, 1] (0 before, 1 after), so ``p``, ``p'``
    and ``p''`` are continuous.

    Parameters
    ----------
    t : float
        Time [s].
    levels : ndarray, shape (M + 1,)
        Plateau values [m^2].
    times : ndarray, shape (M,)
        Start time of each transition [s].
    rise_time : float
        Duration of each transition [s].

    Returns
    -------
    s, ds, dds : float
        ``S_d(t)``, ``S_d'(t)``, ``S_d''(t)``.
    """
    s = levels[0]
    ds = 0.0
    dds = 0.0
    inv = 1.0 / rise_time
    for i in range(times.shape[0]):
        x = (t - times[i]) * inv
        jump = levels[i + 1] - levels[i]
        if x >= 1.0:
            s += jump
        elif x > 0.0:
            x2 = x * x
            s += jump * x2 * x * (10.0 - 15.0 * x + 6.0 * x2)
            ds += jump * inv * 30.0 * x2 * (1.0 - 2.0 * x + x2)
            dds += jump * inv * inv * 60.0 * x * (1.0 - 3.0 * x + 2.0 * x2)
    return s, ds, dds


def _check_finite(name: str, value: float) -> float:
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def _check_array(name: str, values: ArrayLike) -> NDArray[np.float64]:
    arr = np.atleast_1d(np.asarray(values, dtype=np.float64))
    if arr.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    return arr


class Reference:
    """Base class of desired-``S_eff`` references.

    Subclasses implement :meth:`_eval_scalar` (and optionally :meth:`_eval_array`) and
    :meth:`bounds`. Attribute ``_range_params`` names the parameters to adjust when the
    reference leaves an achievable range (used in :meth:`check_within` messages).
    """

    _range_params: ClassVar[str] = "the reference parameters"

    def _eval_scalar(self, t: float) -> tuple[float, float, float]:
        raise NotImplementedError

    def _eval_array(
        self, t: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        out = np.array([self._eval_scalar(float(x)) for x in t.ravel()]).reshape(-1, 3)
        return tuple(out[:, i].reshape(t.shape) for i in range(3))  # type: ignore[return-value]

    def evaluate(self, t: float | ArrayLike) -> tuple[Value, Value, Value]:
        """Reference value and its first two time derivatives.

        Parameters
        ----------
        t : float or array_like
            Time(s) [s].

        Returns
        -------
        s, ds, dds : float or ndarray
            ``S_d`` [m^2], ``S_d'`` [m^2/s], ``S_d''`` [m^2/s^2]; floats for scalar ``t``,
            arrays of ``t``'s shape otherwise.
        """
        if np.ndim(t) == 0:
            return self._eval_scalar(float(t))  # type: ignore[arg-type]
        return self._eval_array(np.asarray(t, dtype=np.float64))

    def __call__(self, t: float | ArrayLike) -> tuple[Value, Value, Value]:
        """Alias of :meth:`evaluate`."""
        return self.evaluate(t)

    def bounds(self) -> tuple[float, float]:
        """Lower and upper bound of ``S_d`` over all time [m^2] (exact or safe)."""
        raise NotImplementedError

    def check_within(self, s_min: float, s_max: float) -> None:
        """Raise if the reference can leave the achievable range ``[s_min, s_max]``.

        Parameters
        ----------
        s_min, s_max : float
            Achievable ``S_eff`` range [m^2].

        Raises
        ------
        ValueError
            If ``bounds()`` is not inside ``[s_min, s_max]``; the message names the
            offending bound and the parameters to change.
        """
        lo, hi = self.bounds()
        if lo < s_min:
            raise ValueError(
                f"{type(self).__name__}: minimum {lo:.6g} m^2 is below s_min={s_min:.6g} m^2;"
                f" adjust {self._range_params}"
            )
        if hi > s_max:
            raise ValueError(
                f"{type(self).__name__}: maximum {hi:.6g} m^2 is above s_max={s_max:.6g} m^2;"
                f" adjust {self._range_params}"
            )


class SumOfSinusoidsReference(Reference):
    """Mixin/base for ``offset + sum_k a_k cos(omega_k t + phi_k)`` references.

    Subclasses must set the attributes ``_offset`` (float) and ``_amp``, ``_omega``,
    ``_phase`` (``float64`` arrays of equal length, ``_amp >= 0``) in ``__post_init__``.
    """

    _offset: float
    _amp: NDArray[np.float64]
    _omega: NDArray[np.float64]
    _phase: NDArray[np.float64]

    def coefficients(
        self,
    ) -> tuple[float, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Return ``(offset, amplitudes, omegas, phases)`` for :func:`eval_sinusoids`."""
        return self._offset, self._amp, self._omega, self._phase

    def _eval_scalar(self, t: float) -> tuple[float, float, float]:
        return eval_sinusoids(t, self._offset, self._amp, self._omega, self._phase)

    def _eval_array(
        self, t: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        arg = t[..., None] * self._omega + self._phase
        c, sn = np.cos(arg), np.sin(arg)
        s = self._offset + c @ self._amp
        ds = -(sn @ (self._amp * self._omega))
        dds = -(c @ (self._amp * self._omega**2))
        return s, ds, dds

    def bounds(self) -> tuple[float, float]:
        """``offset -/+ sum_k |a_k|`` [m^2] (exact for a single sinusoid, safe otherwise)."""
        a = float(np.sum(np.abs(self._amp)))
        return self._offset - a, self._offset + a

    def rate_bounds(self) -> tuple[float, float]:
        """Safe bounds on ``|S_d'|`` [m^2/s] and ``|S_d''|`` [m^2/s^2]."""
        a = np.abs(self._amp)
        return float(np.sum(a * np.abs(self._omega))), float(np.sum(a * self._omega**2))


@dataclass(frozen=True)
class SinusoidReference(SumOfSinusoidsReference):
    """``S_d(t) = mean + amplitude cos(2 pi t / period + phase)``.

    Parameters
    ----------
    mean : float
        Mid value [m^2].
    amplitude : float
        Amplitude [m^2] (>= 0).
    period : float
        Period [s] (> 0).
    phase : float, optional
        Phase [rad]; 0 puts the peak at ``t = 0`` as in the paper.
    """

    mean: float
    amplitude: float
    period: float
    phase: float = 0.0
    _range_params: ClassVar[str] = "'mean' or 'amplitude'"

    def __post_init__(self) -> None:
        for name in ("mean", "amplitude", "period", "phase"):
            _check_finite(name, getattr(self, name))
        if self.amplitude < 0:
            raise ValueError(f"amplitude must be >= 0, got {self.amplitude!r}")
        if self.period <= 0:
            raise ValueError(f"period must be > 0, got {self.period!r}")
        object.__setattr__(self, "_offset", float(self.mean))
        object.__setattr__(self, "_amp", np.array([float(self.amplitude)]))
        object.__setattr__(self, "_omega", np.array([2.0 * math.pi / float(self.period)]))
        object.__setattr__(self, "_phase", np.array([float(self.phase)]))


@dataclass(frozen=True)
class RandomSmoothReference(SumOfSinusoidsReference):
    """Band-limited random reference ``offset + sum_k a_k cos(2 pi f_k t + phi_k)``.

    Build it reproducibly with :meth:`sample`. Its safe range is ``offset -/+ sum_k a_k``,
    which :meth:`sample` places inside ``[s_min + margin, s_max - margin]``.

    Parameters
    ----------
    offset : float
        Constant term [m^2].
    amplitudes : tuple of float
        Component amplitudes [m^2] (>= 0).
    frequencies_hz : tuple of float
        Component frequencies [Hz] (>= 0).
    phases : tuple of float
        Component phases [rad].
    """

    offset: float
    amplitudes: tuple[float, ...]
    frequencies_hz: tuple[float, ...]
    phases: tuple[float, ...]
    _range_params: ClassVar[str] = "'offset' or 'amplitudes' (or sample(..., margin=...))"

    def __post_init__(self) -> None:
        _check_finite("offset", self.offset)
        amp = _check_array("amplitudes", self.amplitudes)
        freq = _check_array("frequencies_hz", self.frequencies_hz)
        ph = _check_array("phases", self.phases)
        if not (amp.shape == freq.shape == ph.shape) or amp.size == 0:
            raise ValueError(
                "amplitudes, frequencies_hz and phases must be non-empty and of equal length, "
                f"got {amp.size}, {freq.size}, {ph.size}"
            )
        if np.any(amp < 0):
            raise ValueError(f"amplitudes must be >= 0, got {amp.tolist()}")
        if np.any(freq < 0):
            raise ValueError(f"frequencies_hz must be >= 0, got {freq.tolist()}")
        object.__setattr__(self, "amplitudes", tuple(amp.tolist()))
        object.__setattr__(self, "frequencies_hz", tuple(freq.tolist()))
        object.__setattr__(self, "phases", tuple(ph.tolist()))
        object.__setattr__(self, "_offset", float(self.offset))
        object.__setattr__(self, "_amp", amp)
        object.__setattr__(self, "_omega", 2.0 * math.pi * freq)
        object.__setattr__(self, "_phase", ph)

    @classmethod
    def sample(
        cls,
        rng: np.random.Generator,
        s_min: float,
        s_max: float,
        *,
        n_components: int = 3,
        max_frequency: float = 0.1,
        min_frequency: float = 0.01,
        margin: float = 0.0,
        amplitude_fraction: tuple[float, float] = (0.5, 1.0),
    ) -> RandomSmoothReference:
        """Draw a random reference that stays inside ``[s_min + margin, s_max - margin]``.

        Frequencies are uniform in ``[min_frequency, max_frequency]`` Hz, raw amplitudes
        uniform in (0, 1] and phases uniform in [0, 2 pi). The amplitudes are then scaled so
        that ``sum_k a_k = f * h`` with ``h`` half the width of the allowed band and ``f``
        uniform in ``amplitude_fraction``; the offset is uniform over the positions that keep
        ``offset -/+ sum_k a_k`` inside the band. The same generator state gives the same
        reference.

        Parameters
        ----------
        rng : numpy.random.Generator
            Random source.
        s_min, s_max : float
            Achievable range [m^2].
        n_components : int, optional
            Number of sinusoids ``K`` (>= 1).
        max_frequency, min_frequency : float, optional
            Frequency band [Hz], ``0 <= min_frequency <= max_frequency``, ``max > 0``.
        margin : float, optional
            Distance kept from both ends of the range [m^2] (>= 0).
        amplitude_fraction : tuple of float, optional
            Range of ``f`` within (0, 1].

        Returns
        -------
        RandomSmoothReference
            The sampled reference.

        Raises
        ------
        ValueError
            For an empty band, bad frequencies, ``n_components < 1`` or bad fractions.
        """
        s_min = _check_finite("s_min", s_min)
        s_max = _check_finite("s_max", s_max)
        margin = _check_finite("margin", margin)
        max_frequency = _check_finite("max_frequency", max_frequency)
        min_frequency = _check_finite("min_frequency", min_frequency)
        if margin < 0:
            raise ValueError(f"margin must be >= 0, got {margin!r}")
        lo, hi = s_min + margin, s_max - margin
        if not hi > lo:
            raise ValueError(
                f"s_max - s_min must exceed 2*margin, got s_min={s_min}, s_max={s_max}, "
                f"margin={margin}"
            )
        if int(n_components) != n_components or n_components < 1:
            raise ValueError(f"n_components must be a positive integer, got {n_components!r}")
        if max_frequency <= 0:
            raise ValueError(f"max_frequency must be > 0, got {max_frequency!r}")
        if not 0 <= min_frequency <= max_frequency:
            raise ValueError(f"min_frequency must be in [0, max_frequency], got {min_frequency!r}")
        f_lo, f_hi = (float(x) for x in amplitude_fraction)
        if not 0 < f_lo <= f_hi <= 1:
            raise ValueError(
                f"amplitude_fraction must satisfy 0 < lo <= hi <= 1, got {amplitude_fraction!r}"
            )
        offset, amp, freq, phases = draw_sinusoids(
            rng, lo, hi, int(n_components), min_frequency, max_frequency, (f_lo, f_hi)
        )
        return cls(float(offset), tuple(amp.tolist()), tuple(freq.tolist()), tuple(phases.tolist()))


def draw_sinusoids(
    rng: np.random.Generator,
    lo: float,
    hi: float,
    n_components: int,
    min_frequency: float,
    max_frequency: float,
    amplitude_fraction: tuple[float, float] = (0.5, 1.0),
) -> tuple[float, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The draws of :meth:`RandomSmoothReference.sample` (unvalidated): ``(offset,
    amplitudes, frequencies [Hz], phases)`` of a sum of sinusoids inside ``[lo, hi]``.

    The environments call it directly (it costs ~5 us, building the dataclass ~50 us).
    """
    freq = rng.uniform(min_frequency, max_frequency, size=n_components)
    raw = 1.0 - rng.random(size=n_components)  # in (0, 1]
    phases = rng.uniform(0.0, 2.0 * math.pi, size=n_components)
    half = 0.5 * (hi - lo)
    total = rng.uniform(*amplitude_fraction) * half
    amp = raw * (total / raw.sum())
    slack = half - total
    offset = 0.5 * (lo + hi) + rng.uniform(-slack, slack)
    return offset, amp, freq, phases


@dataclass(frozen=True)
class SmoothStepReference(Reference):
    """Piecewise-constant levels joined by quintic (C2) smoothsteps.

    ``S_d`` holds ``levels[0]`` until ``times[0]``, moves monotonically to ``levels[1]`` over
    ``rise_time`` seconds, holds it until ``times[1]``, and so on. Transitions may not
    overlap, so ``S_d`` always lies between ``min(levels)`` and ``max(levels)`` (exact bounds).

    Parameters
    ----------
    levels : tuple of float
        Plateau values [m^2], ``len(times) + 1`` of them.
    times : tuple of float
        Transition start times [s], with ``times[i+1] >= times[i] + rise_time``.
    rise_time : float
        Transition duration [s] (> 0).
    """

    levels: tuple[float, ...]
    times: tuple[float, ...]
    rise_time: float
    _levels_arr: NDArray[np.float64] = field(init=False, repr=False, compare=False)
    _times_arr: NDArray[np.float64] = field(init=False, repr=False, compare=False)
    _range_params: ClassVar[str] = "'levels'"

    def __post_init__(self) -> None:
        levels = _check_array("levels", self.levels)
        times = np.atleast_1d(np.asarray(self.times, dtype=np.float64))
        if times.size:
            times = _check_array("times", times)
        rise = _check_finite("rise_time", self.rise_time)
        if rise <= 0:
            raise ValueError(f"rise_time must be > 0, got {self.rise_time!r}")
        if levels.size != times.size + 1:
            raise ValueError(
                f"levels must have len(times) + 1 = {times.size + 1} entries, got {levels.size}"
            )
        if times.size > 1 and np.any(np.diff(times) < rise):
            raise ValueError(
                f"times must be spaced by at least rise_time={rise} (no overlapping "
                f"transitions), got {times.tolist()}"
            )
        object.__setattr__(self, "levels", tuple(levels.tolist()))
        object.__setattr__(self, "times", tuple(times.tolist()))
        object.__setattr__(self, "rise_time", rise)
        object.__setattr__(self, "_levels_arr", levels)
        object.__setattr__(self, "_times_arr", times.astype(np.float64))

    def _eval_scalar(self, t: float) -> tuple[float, float, float]:
        return eval_smooth_steps(t, self._levels_arr, self._times_arr, self.rise_time)

    def _eval_array(
        self, t: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        x = np.clip((t[..., None] - self._times_arr) / self.rise_time, 0.0, 1.0)
        jump = np.diff(self._levels_arr)
        inv = 1.0 / self.rise_time
        p = x**3 * (10.0 - 15.0 * x + 6.0 * x**2)
        dp = 30.0 * x**2 * (1.0 - x) ** 2 * inv
        ddp = 60.0 * x * (1.0 - 3.0 * x + 2.0 * x**2) * inv**2
        s = self._levels_arr[0] + p @ jump
        return s, dp @ jump, ddp @ jump

    def bounds(self) -> tuple[float, float]:
        """``(min(levels), max(levels))`` [m^2] (exact)."""
        return float(np.min(self._levels_arr)), float(np.max(self._levels_arr))


def paper_reference(case: int) -> SinusoidReference:
    """The paper's reference ``S_d(t) = mid + amp cos(2 pi t / 20)``.

    Parameters
    ----------
    case : int
        1: tracking only, [100, 600] cm^2 (mid 350e-4, amp 250e-4 m^2);
        2: tracking + Sun pointing, [200, 600] cm^2 (mid 400e-4, amp 200e-4 m^2).

    Returns
    -------
    SinusoidReference
        Reference in m^2 with a 20 s period and its peak at ``t = 0``.

    Raises
    ------
    ValueError
        If ``case`` is not 1 or 2.
    """
    if case not in PAPER_CASES:
        raise ValueError(f"case must be 1 or 2, got {case!r}")
    c = PAPER_CASES[case]
    return SinusoidReference(mean=c.mean, amplitude=c.amplitude, period=PAPER_PERIOD_S, phase=0.0)
