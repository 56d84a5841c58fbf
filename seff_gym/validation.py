"""Field validators shared by the configurations (ValueError naming the field)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["finite", "positive", "non_negative", "finite_array", "interval"]


def finite(name: str, value: Any) -> float:
    """``float(value)``, or ValueError if it is not a finite real number."""
    if isinstance(value, bool):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def positive(name: str, value: Any) -> float:
    """A finite number > 0."""
    v = finite(name, value)
    if v <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return v


def non_negative(name: str, value: Any) -> float:
    """A finite number >= 0."""
    v = finite(name, value)
    if v < 0.0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return v


def finite_array(name: str, value: Any, shape: tuple[int, ...] | None = None) -> NDArray:
    """A finite float64 array (of ``shape`` when given)."""
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of real numbers, got {value!r}") from None
    if shape is not None and arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def interval(name: str, value: Any, lower: float = -math.inf) -> tuple[float, float]:
    """A pair ``(lo, hi)`` of finite numbers with ``lower <= lo <= hi``."""
    arr = finite_array(name, value)
    if arr.shape != (2,):
        raise ValueError(f"{name} must be a pair (low, high), got {value!r}")
    lo, hi = float(arr[0]), float(arr[1])
    if lo > hi:
        raise ValueError(f"{name}: low must not exceed high, got {value!r}")
    if lo < lower:
        raise ValueError(f"{name}: low must be >= {lower}, got {value!r}")
    return lo, hi
