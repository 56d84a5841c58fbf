"""Drawing an episode's start: its reference and initial state, from the episode's generator.

Shared by :class:`~seff_gym.envs.attitude.env.SeffEnv` and
:class:`~seff_gym.envs.attitude.vector.SeffVectorEnv` so that a sub-environment of the vector env
seeded like a single env draws exactly the same episodes. The order of draws is fixed:
the reference first (``'mixed'`` always draws its coin), then the initial state.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np
from numpy.typing import NDArray

from seff_gym.envs.attitude.config import (
    PAPER_Q0,
    EnvConfig,
    check_initial_state,
    check_reference,
)
from seff_gym.envs.attitude.kernel import R_SINUSOIDS, R_STEPS, pack_reference
from seff_gym.envs.attitude.references import (
    RandomSmoothReference,
    Reference,
    SmoothStepReference,
    draw_sinusoids,
    paper_reference,
)
from seff_gym.envs.shell import OptionCheck, check_options

_PAPER: dict[int, tuple[NDArray[np.float64], Callable[[], Reference]]] = {}

__all__ = [
    "RESET_OPTIONS",
    "RESET_OPTION_KEYS",
    "check_reset_options",
    "draw_reference",
    "sample_initial_state",
]

RESET_OPTIONS: dict[str, OptionCheck] = {
    "initial_state": check_initial_state,
    "reference": check_reference,
}
"""Accepted ``reset(options=...)`` keys and their validators; values as the
:class:`EnvConfig` fields of the same names."""

RESET_OPTION_KEYS: tuple[str, ...] = tuple(RESET_OPTIONS)
"""Keys accepted in ``reset(options=...)``."""


def check_reset_options(options: dict[str, Any] | None) -> dict[str, Any]:
    """Validate ``reset`` options; returns a dict of the given keys (ValueError otherwise)."""
    return check_options(RESET_OPTIONS, options)


def _same(ref: Reference) -> Reference:
    return ref


def _band(config: EnvConfig, s_range: tuple[float, float]) -> tuple[float, float]:
    """The band ``[S_min + margin, S_max - margin]`` random references live in."""
    s_min, s_max = s_range
    margin = config.reference_margin * (s_max - s_min)
    return s_min + margin, s_max - margin


def _random_smooth(
    rng: np.random.Generator, config: EnvConfig, s_range: tuple[float, float]
) -> tuple[NDArray[np.float64], Callable[[], Reference]]:
    """The draws of ``RandomSmoothReference.sample``
    (:func:`~seff_gym.envs.attitude.references.draw_sinusoids`),
    packed directly; the dataclass is built only on demand (~50 us, the draws ~5 us).
    The builders are ``functools.partial`` objects so that environments pickle."""
    lo, hi = _band(config, s_range)
    k = config.reference_components
    offset, amp, freq, phases = draw_sinusoids(
        rng, lo, hi, k, config.reference_min_frequency, config.reference_max_frequency
    )
    packed = np.concatenate([[R_SINUSOIDS, k, offset], amp, 2.0 * math.pi * freq, phases])

    build = partial(
        RandomSmoothReference,
        float(offset),
        tuple(amp.tolist()),
        tuple(freq.tolist()),
        tuple(phases.tolist()),
    )
    return packed, build


def _random_steps(
    rng: np.random.Generator, config: EnvConfig, s_range: tuple[float, float]
) -> tuple[NDArray[np.float64], Callable[[], Reference]]:
    """``reference_steps`` quintic transitions, one in each of the last ``M`` segments of
    length ``T / (M + 1)``, to levels uniform in the band."""
    lo, hi = _band(config, s_range)
    m = config.reference_steps
    rise = config.reference_rise_time
    seg = config.episode_seconds / (m + 1)
    if seg <= rise:
        raise ValueError(
            f"reference_rise_time must be shorter than episode_seconds / (reference_steps + 1)"
            f" = {seg:.4g} s for 'steps' references, got {rise!r}"
        )
    times = np.arange(1, m + 1) * seg + rng.uniform(0.0, seg - rise, size=m)
    levels = rng.uniform(lo, hi, size=m + 1)
    packed = np.concatenate([[R_STEPS, m, rise], levels, times])

    return packed, partial(SmoothStepReference, tuple(levels.tolist()), tuple(times.tolist()), rise)


def draw_reference(
    rng: np.random.Generator | None,
    config: EnvConfig,
    s_range: tuple[float, float],
    spec: Any = None,
) -> tuple[NDArray[np.float64], Callable[[], Reference]]:
    """The episode's reference for ``spec`` (default ``config.reference``).

    Returns the packed form the kernels evaluate
    (:func:`~seff_gym.envs.attitude.kernel.pack_reference`)
    and a function that builds the :class:`~seff_gym.envs.attitude.references.Reference` object.
    ``rng`` may be None only for specs that draw nothing ('paper', a Reference).

    Raises
    ------
    ValueError
        If an explicit reference leaves ``s_range`` (``Reference.check_within``).
    """
    spec = config.reference if spec is None else spec
    if isinstance(spec, str) and spec == "mixed":
        spec = "paper" if rng.random() < config.paper_reference_probability else "random"
    if isinstance(spec, str) and spec == "random":
        return _random_smooth(rng, config, s_range)
    if isinstance(spec, str) and spec == "steps":
        return _random_steps(rng, config, s_range)
    if isinstance(spec, str):  # "paper": the same object and array every episode
        case = config.paper_case
        if case not in _PAPER:
            ref = paper_reference(case)
            _PAPER[case] = (pack_reference(ref), partial(_same, ref))
        return _PAPER[case]
    ref = spec
    s_min, s_max = s_range
    tol = 1e-9 * (s_max - s_min)
    ref.check_within(s_min - tol, s_max + tol)
    return pack_reference(ref), partial(_same, ref)


def sample_initial_state(
    rng: np.random.Generator, config: EnvConfig, spec: Any = None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(q0, w0)`` for ``spec`` (default ``config.initial_state``).

    ``'paper'``: the paper's q0 and w0 = 0; ``'random'``: a uniformly distributed attitude
    (normalised Gaussian 4-vector) and rates uniform in ``[-initial_rate, initial_rate]``;
    explicit states are used as given (q normalised).
    """
    spec = config.initial_state if spec is None else spec
    if isinstance(spec, str) and spec == "paper":
        return np.array(PAPER_Q0), np.zeros(3)
    if isinstance(spec, str):  # "random"
        q = rng.normal(size=4)
        while float(q @ q) < 1e-12:  # probability ~0
            q = rng.normal(size=4)
        w = rng.uniform(-config.initial_rate, config.initial_rate, size=3)
        return q / math.sqrt(float(q @ q)), w
    q, w = spec
    w = np.array(w, dtype=np.float64)
    if np.linalg.norm(w) > config.max_rate:
        raise ValueError(f"initial_state: |w| = {np.linalg.norm(w):.4g} exceeds max_rate")
    return np.array(q, dtype=np.float64), w
