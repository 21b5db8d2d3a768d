"""The outcome of a calibration (:class:`CalibrationResult`) and its JSON form."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from flexarm.calibrate.evaluate import TargetValue
from flexarm.calibrate.pairing import Pair


@dataclass(frozen=True)
class CalibrationResult:
    """A calibrated description and how well the targets pin it down.

    Attributes
    ----------
    description : RobotDescription
        The calibrated description (the free parameters at ``parameters``).
    parameters, initial : {path: value}
        Free parameters after and before, in the description's units.
    bounds : {path: (lower, upper)}
    uncertainty : {path: 1-sigma}
        Standard deviation of each parameter [its unit] if every target were off by its
        tolerance at random (first order: ``sqrt(diag((J^T J)^-1))`` of the scaled
        Jacobian J, mapped to the parameter); inf when the targets cannot determine it.
    targets, initial_targets : tuple of TargetValue
        Each target at the calibrated and at the initial description.
    pairing : tuple of Pair
        Measured and model modes paired at the calibrated description.
    cost : float
        ``0.5 * sum((residual / tolerance)^2)`` (scipy's least-squares cost).
    condition_number : float
        sigma_max / sigma_min of the scaled Jacobian (inf if rank deficient).
    singular_values : tuple of float
    weakest : {path: weight}
        The right singular vector of sigma_min: the parameter combination the targets
        determine least.
    converged, identifiable, targets_met : bool
    at_bounds : tuple of str
        Paths of parameters that ended on a bound.
    success : bool
        converged and identifiable and no parameter at a bound and every target within its
        tolerance.
    iterations, evaluations, builds : int
        Solver iterations (Jacobian evaluations), residual evaluations and model builds.
    warnings : tuple of str
        One sentence per reason ``success`` is false, plus weak MAC pairs.
    """

    description: Any
    parameters: Mapping[str, float]
    initial: Mapping[str, float]
    bounds: Mapping[str, tuple[float, float]]
    uncertainty: Mapping[str, float]
    targets: tuple[TargetValue, ...]
    initial_targets: tuple[TargetValue, ...]
    pairing: tuple[Pair, ...]
    cost: float
    initial_cost: float
    condition_number: float
    singular_values: tuple[float, ...]
    weakest: Mapping[str, float]
    converged: bool
    identifiable: bool
    targets_met: bool
    at_bounds: tuple[str, ...]
    success: bool
    iterations: int
    evaluations: int
    builds: int
    message: str
    warnings: tuple[str, ...]

    def to_dict(self) -> dict[str, Any]:
        """The ``flexarm calibrate --json`` object."""
        init = {t.name: t.model for t in self.initial_targets}
        return {
            "parameters": dict(self.parameters),
            "initial": dict(self.initial),
            "bounds": {k: list(v) for k, v in self.bounds.items()},
            "uncertainty": dict(self.uncertainty),
            "targets": [{"name": t.name, "condition": t.condition, "kind": t.kind,
                         "measured": t.measured, "model": t.model, "residual": t.residual,
                         "tolerance": t.tolerance, "within_tolerance": t.within_tolerance,
                         "initial_model": init.get(t.name)} for t in self.targets],
            "pairing": [{"condition": p.condition, "measured_mode": p.measured_mode + 1,
                         "model_mode": None if p.model_mode is None else p.model_mode + 1,
                         "model_frequency_hz": p.model_frequency_hz, "mac": p.mac}
                        for p in self.pairing],
            "cost": self.cost,
            "initial_cost": self.initial_cost,
            "success": self.success,
            "converged": self.converged,
            "identifiable": self.identifiable,
            "targets_met": self.targets_met,
            "at_bounds": list(self.at_bounds),
            "condition_number": self.condition_number,
            "singular_values": list(self.singular_values),
            "weakest_direction": dict(self.weakest),
            "iterations": self.iterations,
            "evaluations": self.evaluations,
            "model_builds": self.builds,
            "message": self.message,
            "warnings": list(self.warnings),
        }
