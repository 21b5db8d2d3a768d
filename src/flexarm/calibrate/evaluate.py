"""Model values of the targets: build the arm, compute its modes per condition, pair them.

:func:`model_targets` compares one description with the targets (no solving: what the
lecture helper and the digital-twin checks call); :class:`Evaluator` does the same for the
solver at scaled parameter vectors, with a cache so that the solver's repeated points and
the several conditions of one point share one model build.

The relative residual of a target is ``(model - measured) / measured``; the solver
minimises the sum of squares of the residuals divided by their tolerances.
"""

from __future__ import annotations

import math
import os
from collections import OrderedDict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from flexarm.calibrate.free import FreeParameter
from flexarm.calibrate.modal import ModelModes, condition_modes
from flexarm.calibrate.pairing import Pair, pair_modes
from flexarm.calibrate.targets import ResolvedCondition, Target, load_targets, resolve
from flexarm.errors import FlexarmError


@dataclass(frozen=True)
class TargetValue:
    """One target compared with the model: ``residual = (model - measured) / measured``
    (NaN when the model has no mode to pair with it)."""

    name: str
    condition: str
    kind: str
    mode: int | None
    measured: float
    model: float
    residual: float
    tolerance: float

    @property
    def within_tolerance(self) -> bool:
        return bool(abs(self.residual) <= self.tolerance)


@dataclass(frozen=True)
class Comparison:
    """Targets against one description: the values, the mode pairing and the model modes
    of each condition (by condition name)."""

    targets: tuple[TargetValue, ...]
    pairing: tuple[Pair, ...]
    modes: Mapping[str, ModelModes]

    @property
    def residuals(self) -> np.ndarray:
        """Relative residuals (n_targets,)."""
        return np.array([t.residual for t in self.targets])

    @property
    def weighted(self) -> np.ndarray:
        """Residuals divided by their tolerances: what the solver squares and sums."""
        return np.array([t.residual / t.tolerance for t in self.targets])


def _model_value(t: Target, modes: ModelModes, pairs: Sequence[Pair]) -> float:
    if t.kind == "static_tip_deflection":
        return float(modes.static_tip_deflection_m)
    j = pairs[t.mode].model_mode
    if j is None:
        return math.nan
    return float((modes.frequencies_hz if t.kind == "frequency" else modes.damping)[j])


def compare_model(model, conditions: Sequence[ResolvedCondition]) -> Comparison:
    """:class:`Comparison` of a built :class:`~flexarm.dynamics.ArmModel` with resolved
    conditions."""
    values: list[TargetValue] = []
    pairing: list[Pair] = []
    per: dict[str, ModelModes] = {}
    for cond in conditions:
        modes = condition_modes(model, cond)
        pairs = pair_modes(cond, modes)
        per[cond.name] = modes
        pairing.extend(pairs)
        for t in cond.targets:
            v = _model_value(t, modes, pairs)
            values.append(TargetValue(t.name, t.condition, t.kind, t.mode, t.measured, v,
                                      (v - t.measured) / t.measured, t.tolerance))
    return Comparison(tuple(values), tuple(pairing), per)


def _resolved(conditions, desc) -> tuple[ResolvedCondition, ...]:
    if isinstance(conditions, tuple) and conditions and all(
            isinstance(c, ResolvedCondition) for c in conditions):
        return conditions
    source = str(conditions) if isinstance(conditions, (str, os.PathLike)) else "targets"
    return resolve(load_targets(conditions), desc, source)


def model_targets(description, conditions, actuator: str | None = None) -> Comparison:
    """The model side of the targets for one description, without calibrating.

    Parameters
    ----------
    description : preset name, YAML path or :class:`~flexarm.robot.RobotDescription`
    conditions : targets YAML path, its loaded list/mapping, a
        :class:`~flexarm.calibrate.targets.TargetsFile` or resolved conditions
    actuator : override of the description's actuator (``"torque"``/``"servo"``)

    Returns the :class:`Comparison`: each target's measured and model value and relative
    residual, and the pairing of measured and model modes.
    """
    from flexarm.dynamics import load_model
    from flexarm.robot import load_robot

    desc = load_robot(description)
    conds = _resolved(conditions, desc)
    model = load_model(desc, actuator)
    comp = compare_model(model, conds)
    missing = [t.name for t in comp.targets if not np.isfinite(t.model)]
    if missing:
        raise FlexarmError(f"{missing[0]}: the model has fewer modes in the condition's band "
                           f"than are measured (widen band_hz or max_damping, or check the "
                           f"mode list)")
    return comp


class Evaluator:
    """The targets' model values at scaled parameter vectors ``p`` (see
    :mod:`flexarm.calibrate.free`), one model build per distinct ``p`` (LRU cache)."""

    def __init__(self, desc, conditions: Sequence[ResolvedCondition],
                 params: Sequence[FreeParameter], actuator: str | None = None,
                 cache_size: int = 64) -> None:
        self.desc = desc
        self.conditions = tuple(conditions)
        self.params = tuple(params)
        self.actuator = actuator
        self.cache_size = cache_size
        self._cache: OrderedDict[bytes, Comparison | None] = OrderedDict()
        self.builds = 0

    def values(self, p) -> dict[str, float]:
        """Physical values {path: x} at scaled ``p``."""
        return {q.path: q.physical(float(v)) for q, v in zip(self.params, np.asarray(p))}

    def description(self, p):
        """The description with the free parameters at scaled ``p``."""
        from flexarm.robot.paths import with_values

        return with_values(self.desc, self.values(p), "calibrated description")

    def compare(self, p, strict: bool = False) -> Comparison | None:
        """:class:`Comparison` at ``p``; None when the model cannot be built or solved
        there (a value the schema rejects, no static equilibrium) unless ``strict``, in
        which case that error is raised."""
        from flexarm.dynamics import load_model

        key = np.asarray(p, float).tobytes()
        if key in self._cache and not (strict and self._cache[key] is None):
            self._cache.move_to_end(key)
            return self._cache[key]
        try:
            model = load_model(self.description(p), self.actuator)
            self.builds += 1
            comp = compare_model(model, self.conditions)
        except (FlexarmError, np.linalg.LinAlgError):
            if strict:
                raise
            comp = None
        self._cache[key] = comp
        if len(self._cache) > self.cache_size:
            self._cache.popitem(last=False)
        return comp

    def residuals(self, p) -> np.ndarray:
        """Weighted residuals at ``p`` (NaN where the model cannot be evaluated)."""
        comp = self.compare(p)
        n = sum(len(c.targets) for c in self.conditions)
        return np.full(n, np.nan) if comp is None else comp.weighted

    def jacobian(self, p, step: float = 1e-6, lower=None, upper=None,
                 central: bool = False) -> np.ndarray:
        """d(weighted residuals)/dp by finite differences in the scaled parameters.

        Forward differences, or with ``central`` central ones (error O(step^2)); where a
        side leaves the bounds or cannot be evaluated, the other side is used (with
        ``central`` by the second-order one-sided formula (-3 r0 + 4 r1 - r2) / (2 step)).
        """
        p = np.asarray(p, float)
        r0 = self.residuals(p)
        J = np.empty((r0.size, p.size))
        lo = np.full(p.size, -np.inf) if lower is None else np.asarray(lower, float)
        hi = np.full(p.size, np.inf) if upper is None else np.asarray(upper, float)

        def side(k: int, sign: int, reach: int = 1):
            e = np.zeros(p.size)
            e[k] = sign * reach * step
            inside = p[k] + e[k] <= hi[k] if sign > 0 else p[k] + e[k] >= lo[k]
            if not inside:
                return None
            r = self.residuals(p + e)
            return r if np.all(np.isfinite(r)) else None

        for k in range(p.size):
            fwd = side(k, +1)
            bwd = side(k, -1) if central or fwd is None else None
            if fwd is not None and bwd is not None:
                J[:, k] = (fwd - bwd) / (2 * step)
                continue
            sign, r1 = (+1, fwd) if fwd is not None else (-1, bwd)
            if r1 is None:
                J[:, k] = np.nan
                continue
            r2 = side(k, sign, 2) if central else None
            if r2 is not None:
                J[:, k] = sign * (-3 * r0 + 4 * r1 - r2) / (2 * step)
            else:
                J[:, k] = sign * (r1 - r0) / step
        return J
