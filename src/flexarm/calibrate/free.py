"""Free parameters of a calibration: description paths, bounds and their scaling.

``--free PATH[=LO:HI],PATH...`` names numbers of the description by the path addressing of
:mod:`flexarm.robot.paths` (``joints[1].link.section.height``, ``joints[0].hub.inertia[2]``)
with optional bounds; an empty side of ``LO:HI`` is open.

The solver works on scaled parameters p, so that every parameter moves by O(1):

- a positive parameter with a positive lower bound (or none) is scaled logarithmically,
  ``x = x0 e^p``: p is the relative change (to first order) and x stays positive. Without
  given bounds it is kept within ``[x0 / 1000, 1000 x0]`` (:data:`DEFAULT_RANGE`);
- any other parameter linearly, ``x = x0 + s p`` with ``s = |x0|``, or ``s = HI - LO`` for a
  parameter that starts at 0 (which therefore needs bounds).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from flexarm.errors import FlexarmError
from flexarm.robot.paths import get_value, parse_path

DEFAULT_RANGE = 1000.0
"""Factor a log-scaled parameter without bounds may move either way."""


@dataclass(frozen=True)
class FreeParameter:
    """One free number of the description: ``path``, ``initial`` value, physical bounds
    ``lower``/``upper`` and the scaling (``"log"`` or ``"linear"`` with ``unit`` s)."""

    path: str
    initial: float
    lower: float
    upper: float
    scale: str
    unit: float = 1.0

    def physical(self, p: float) -> float:
        """x from the scaled p (see the module docstring)."""
        if self.scale == "log":
            return float(self.initial * math.exp(p))
        return float(self.initial + self.unit * p)

    def scaled(self, x: float) -> float:
        """p from the physical x (bounds of ±inf map to ±inf)."""
        if self.scale == "log":
            return math.log(x / self.initial) if x > 0 else -math.inf
        return (x - self.initial) / self.unit if math.isfinite(x) else x


def _is_integer_field(desc, path: str) -> bool:
    node = desc.model_dump(mode="json")
    for k in parse_path(path):
        try:
            node = node[k]
        except (KeyError, IndexError, TypeError):
            return False
    return isinstance(node, int) and not isinstance(node, bool)


def _number(text: str, what: str, path: str) -> float | None:
    text = text.strip()
    if not text:
        return None
    try:
        v = float(text)
    except ValueError:
        raise FlexarmError(f"{path}: {what} bound {text!r} is not a number") from None
    if math.isnan(v):
        raise FlexarmError(f"{path}: {what} bound is NaN")
    return v


def _split(spec: str) -> list[tuple[str, float | None, float | None]]:
    items = []
    for raw in spec.split(","):
        raw = raw.strip()
        if not raw:
            raise FlexarmError(f"--free: empty entry in {spec!r} (PATH[=LO:HI],PATH...)")
        path, eq, bounds = raw.partition("=")
        path = path.strip()
        lo = hi = None
        if eq:
            lo_t, colon, hi_t = bounds.partition(":")
            if not colon:
                raise FlexarmError(f"{path}: bounds must be written LO:HI (an empty side is "
                                   f"open), got {bounds!r}")
            lo, hi = _number(lo_t, "lower", path), _number(hi_t, "upper", path)
        items.append((path, lo, hi))
    return items


def make_parameter(desc, path: str, lower: float | None = None,
                   upper: float | None = None) -> FreeParameter:
    """Check ``path`` and its bounds against ``desc`` and choose the scaling.

    Raises :class:`FlexarmError` naming the path for an unknown path, a field that is not
    a real number, bounds with LO >= HI, or an initial value outside the bounds.
    """
    parse_path(path)
    x0 = get_value(desc, path)  # names the path if unknown or not a number
    if _is_integer_field(desc, path):
        raise FlexarmError(f"{path}: is a whole number (a count), not a continuous parameter")
    lo = -math.inf if lower is None else float(lower)
    hi = math.inf if upper is None else float(upper)
    if not lo < hi:
        raise FlexarmError(f"{path}: bounds must satisfy LO < HI, got {lo:g}:{hi:g}")
    if not lo <= x0 <= hi:
        raise FlexarmError(f"{path}: initial value {x0:g} lies outside its bounds "
                           f"[{lo:g}, {hi:g}]")
    if x0 > 0 and lo > 0 or (x0 > 0 and lower is None):
        lo_d = x0 / DEFAULT_RANGE if lower is None else lo
        hi_d = x0 * DEFAULT_RANGE if upper is None else hi
        return FreeParameter(path, x0, lo_d, hi_d, "log")
    if x0 != 0:
        return FreeParameter(path, x0, lo, hi, "linear", abs(x0))
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise FlexarmError(f"{path}: starts at 0, so it needs both bounds (PATH=LO:HI) to set "
                           f"its scale")
    return FreeParameter(path, x0, lo, hi, "linear", hi - lo)


def parse_free(free, desc) -> tuple[FreeParameter, ...]:
    """Free parameters from ``--free`` text (``"PATH[=LO:HI],PATH..."``), a sequence of
    such entries, a mapping ``{PATH: (LO, HI) or None}``, or FreeParameter objects."""
    if isinstance(free, str):
        items = _split(free)
    elif isinstance(free, Mapping):
        items = []
        for path, b in free.items():
            lo, hi = (None, None) if b is None else b
            items.append((path, lo, hi))
    elif isinstance(free, Sequence):
        items = []
        for entry in free:
            if isinstance(entry, FreeParameter):
                items.append((entry.path, entry.lower, entry.upper))
            elif isinstance(entry, str):
                items.extend(_split(entry))
            else:
                raise FlexarmError(f"free parameter {entry!r}: expected a path string")
    else:
        raise FlexarmError("free parameters: give PATH[=LO:HI] strings or {PATH: (LO, HI)}")
    if not items:
        raise FlexarmError("--free: name at least one parameter (PATH[=LO:HI],PATH...)")
    seen = set()
    out = []
    for path, lo, hi in items:
        if path in seen:
            raise FlexarmError(f"{path}: named twice in --free")
        seen.add(path)
        out.append(make_parameter(desc, path, lo, hi))
    return tuple(out)


def bounds_scaled(params: Sequence[FreeParameter]) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds of the scaled parameters."""
    return (np.array([p.scaled(p.lower) for p in params]),
            np.array([p.scaled(p.upper) for p in params]))
