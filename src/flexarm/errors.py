"""The one error type for user mistakes.

Every bad value, bad file, unreachable target or unusable data set raises
:class:`FlexarmError` (a :class:`ValueError`), whose message names the field or the
cause. The command line turns it into one line on stderr and exit code 2.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np


class FlexarmError(ValueError):
    """A user error: the message names the offending field or cause."""


def require_positive(name: str, value: float) -> float:
    """Return ``float(value)`` or raise :class:`FlexarmError` unless finite and > 0."""
    v = _as_float(name, value)
    if not v > 0.0:
        raise FlexarmError(f"{name} must be positive and finite, got {value!r}")
    return v


def require_nonnegative(name: str, value: float) -> float:
    """Return ``float(value)`` or raise :class:`FlexarmError` unless finite and >= 0."""
    v = _as_float(name, value)
    if not v >= 0.0:
        raise FlexarmError(f"{name} must be non-negative and finite, got {value!r}")
    return v


def require_finite_array(name: str, values: Iterable[float] | np.ndarray) -> np.ndarray:
    """Return ``values`` as a float array, raising :class:`FlexarmError` on NaN/inf."""
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise FlexarmError(f"{name} must be numeric: {exc}") from None
    if not np.all(np.isfinite(arr)):
        raise FlexarmError(f"{name} contains NaN or infinite values")
    return arr


def _as_float(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise FlexarmError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise FlexarmError(f"{name} must be finite, got {value!r}")
    return v
