"""The points of a sweep: a full grid, random draws or a Latin hypercube.

- grid: the Cartesian product of every parameter's values (the first parameter varies
  slowest, as :func:`itertools.product`);
- random: ``n`` independent draws per parameter from ``numpy.random.default_rng(seed)``;
- latin-hypercube: ``n`` points of :class:`scipy.stats.qmc.LatinHypercube` (one stratum per
  draw in every parameter; McKay, Beckman & Conover 1979) mapped through each parameter's
  inverse distribution function.

Distributions: uniform on [lo, hi] (``x = lo + u (hi - lo)``), normal clipped to [lo, hi]
(``x = clip(mean + std Phi^-1(u), lo, hi)``: the tails beyond the bounds land on them), and a
uniform choice among listed values (``values[floor(u n)]``). ``for_each`` parameters are
enumerated and crossed with every draw (draws outer, for_each inner).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from flexarm.errors import FlexarmError
from flexarm.sweep.spec import ParameterSpec


@dataclass(frozen=True)
class Parameter:
    """One swept parameter, resolved against the robot and the command.

    ``target``: ``"description"`` (a description path), ``"option"`` (a command option by
    dest) or ``"seed"``; ``nominal``: the description value or option default (for
    ``spread`` and the normal mean), None where there is none; ``integer``: its values must
    be whole numbers (rounded when drawn).
    """

    name: str
    target: str
    dest: str
    spec: ParameterSpec
    nominal: float | None = None
    integer: bool = False

    def _nominal(self, why: str) -> float:
        if self.nominal is None or not math.isfinite(self.nominal):
            raise FlexarmError(f"parameters.{self.name}: {why} needs a nominal value, and "
                               f"{self.name} has none (give range or mean instead)")
        return float(self.nominal)

    def interval(self) -> tuple[float, float]:
        """[lo, hi] of a range or spread form (spread about the nominal)."""
        s = self.spec
        if s.range is not None:
            return float(s.range[0]), float(s.range[1])
        nom = self._nominal("spread")
        a, b = nom * (1 - s.spread), nom * (1 + s.spread)
        if a == b:
            raise FlexarmError(f"parameters.{self.name}: spread about a nominal of 0 is empty")
        return min(a, b), max(a, b)

    def normal(self) -> tuple[float, float, float, float]:
        """(mean, std, lo, hi) of a clipped normal."""
        s = self.spec
        mean = float(s.mean) if s.mean is not None else self._nominal("a normal without mean")
        std = float(s.std) if s.std is not None else abs(self._nominal("spread")) * s.spread
        if not std > 0:
            raise FlexarmError(f"parameters.{self.name}: spread about a nominal of 0 gives "
                               f"std 0")
        lo, hi = (float(s.clip[0]), float(s.clip[1])) if s.clip is not None else (-np.inf,
                                                                                  np.inf)
        if not lo <= mean <= hi:
            raise FlexarmError(f"parameters.{self.name}: mean {mean:g} is outside clip "
                               f"[{lo:g}, {hi:g}]")
        return mean, std, lo, hi

    def cast(self, value: Any) -> Any:
        """``value`` as the Python type the target takes (ints for integer targets)."""
        if isinstance(value, (np.floating, np.integer)):
            value = value.item()
        if self.integer and isinstance(value, float):
            if not value.is_integer():
                raise FlexarmError(f"parameters.{self.name}: takes whole numbers, got "
                                   f"{value:g}")
            return int(value)
        if self.target != "option" and (isinstance(value, (bool, str))):
            raise FlexarmError(f"parameters.{self.name}: takes numbers, got {value!r}")
        return value

    def enumerate(self) -> list[Any]:
        """The values of a grid (or for_each) parameter."""
        s = self.spec
        if s.values is not None:
            return [self.cast(v) for v in s.values]
        lo, hi = self.interval()
        return [self.cast(float(v)) for v in np.linspace(lo, hi, s.num)]

    def from_unit(self, u: np.ndarray) -> list[Any]:
        """Map uniform numbers ``u`` in [0, 1) through the inverse distribution function."""
        from scipy.special import ndtri

        s = self.spec
        if s.values is not None:
            idx = np.minimum((u * len(s.values)).astype(int), len(s.values) - 1)
            return [self.cast(s.values[i]) for i in idx]
        if s.distribution == "normal":
            mean, std, lo, hi = self.normal()
            x = np.clip(mean + std * ndtri(np.clip(u, 1e-300, 1 - 1e-16)), lo, hi)
        else:
            lo, hi = self.interval()
            x = lo + u * (hi - lo)
        if self.integer:
            x = np.rint(x)
        return [self.cast(float(v)) for v in x]


def grid_points(params: list[Parameter]) -> list[dict[str, Any]]:
    """Every combination of the parameters' values, first parameter slowest."""
    names = [p.name for p in params]
    return [dict(zip(names, combo)) for combo in itertools.product(*(p.enumerate()
                                                                    for p in params))]


def unit_draws(kind: str, n: int, d: int, seed: int) -> np.ndarray:
    """(n, d) numbers in [0, 1): independent uniforms or a scrambled Latin hypercube."""
    if kind == "random":
        return np.random.default_rng(seed).random((n, d))
    if kind == "latin-hypercube":
        from scipy.stats import qmc

        return qmc.LatinHypercube(d=d, rng=np.random.default_rng(seed)).random(n)
    raise FlexarmError(f"samples.kind: unknown kind {kind!r}")


def sample_points(params: list[Parameter], kind: str = "grid", n: int | None = None,
                  seed: int = 0, for_each: tuple[str, ...] = ()) -> list[dict[str, Any]]:
    """The sweep's points as {parameter name: value} in a fixed, reproducible order."""
    if kind == "grid":
        return grid_points(params)
    drawn = [p for p in params if p.name not in for_each]
    crossed = [p for p in params if p.name in for_each]
    u = unit_draws(kind, int(n), len(drawn), seed)
    cols = [p.from_unit(u[:, j]) for j, p in enumerate(drawn)]
    inner = grid_points(crossed) if crossed else [{}]
    order = [p.name for p in params]
    out = []
    for i in range(int(n)):
        base = {p.name: cols[j][i] for j, p in enumerate(drawn)}
        for extra in inner:
            pt = base | extra
            out.append({k: pt[k] for k in order})
    return out
