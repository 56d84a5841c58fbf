"""Field validators shared by the configurations (ValueError naming the field), and the
:class:`Range` that a config field states in its metadata (``valid(...)``), which the env
cards print and ``tests/envs/test_config_ranges.py`` holds to the validators."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "Range",
    "valid",
    "finite",
    "positive",
    "non_negative",
    "at_most",
    "integer",
    "finite_array",
    "unit_vector",
    "interval",
]


@dataclass(frozen=True)
class Range:
    """The values a numeric config field accepts on its own: ``low`` to ``high`` (None:
    unbounded), each end open or closed; ``integer`` for whole numbers; ``note`` for a
    condition on other fields (``"<= 1/(2 dt)"``), which the interval does not show."""

    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    integer: bool = False
    unit: str = ""
    note: str = ""

    def __str__(self) -> str:
        def num(x: float | None, inf: str) -> str:
            return inf if x is None else f"{x:g}"

        left = "(" if self.low is None or self.low_open else "["
        right = ")" if self.high is None or self.high_open else "]"
        text = f"{left}{num(self.low, '-inf')}, {num(self.high, 'inf')}{right}"
        if self.integer:
            text = "integer in " + text
        if self.unit:
            text += f" {self.unit}"
        return f"{text}; {self.note}" if self.note else text


def valid(
    low: float | None = None,
    high: float | None = None,
    *,
    low_open: bool = False,
    high_open: bool = False,
    integer: bool = False,
    unit: str = "",
    note: str = "",
    **metadata: Any,
) -> dict[str, Any]:
    """Field metadata stating the field's :class:`Range` (``field(metadata=valid(0, 1))``);
    other ``metadata`` entries are kept."""
    return {
        **metadata,
        "valid": Range(low, high, low_open, high_open, integer, unit, note),
    }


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


def at_most(name: str, value: float, bound: float, unit: str = "") -> float:
    """``value`` unchanged, or ValueError if it exceeds ``bound`` (the physical or memory
    limit the caller states)."""
    if value > bound:
        raise ValueError(f"{name} must be <= {bound:g}{unit}, got {value!r}")
    return value


def integer(name: str, value: Any, low: int = 1, high: int | None = None) -> int:
    """``int(value)`` for a whole number in ``[low, high]``, or ValueError naming the field.

    Whole floats (``3.0``) and numpy integers are accepted; bools, strings, NaN, inf and
    fractions are not."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.number)):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    if isinstance(value, (float, np.floating)) and not (
        math.isfinite(value) and float(value).is_integer()
    ):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    if isinstance(value, np.complexfloating):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    v = int(value)
    if v < low:
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    if high is not None and v > high:
        raise ValueError(f"{name} must be an integer <= {high}, got {value!r}")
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


def unit_vector(name: str, value: Any, size: int = 3) -> NDArray:
    """``value / |value|`` for a finite non-zero vector of ``size`` components.

    The vector is scaled by its largest component before the norm is taken, so components
    near the float range (``1e308``) neither overflow the norm nor underflow it."""
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a {size}-vector, got {value!r}") from None
    if arr.shape != (size,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be a finite {size}-vector, got {value!r}")
    peak = float(np.max(np.abs(arr)))
    if peak == 0.0:
        raise ValueError(f"{name} must be a non-zero vector, got {value!r}")
    arr = arr / peak
    return arr / float(np.linalg.norm(arr))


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
