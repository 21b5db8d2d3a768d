"""Model updating from measured modal data: ``flexarm calibrate``.

>>> from flexarm.calibrate import calibrate
>>> res = calibrate("examples/dma_link.yaml", "examples/dma_link_targets.yaml",
...                 "joints[0].hub.inertia[2]")                       # doctest: +SKIP
>>> res.parameters, [t.residual for t in res.targets], res.success  # doctest: +SKIP

A user measures a few frequencies, damping ratios or a static sag of a real arm in some
conditions (pose, loop: free / held / operated) and frees some numbers of its description
by path; :func:`calibrate` finds the values that explain the measurements (weighted least
squares on scaled parameters, modes paired by order or MAC) and says whether the
measurements pin them down. :func:`model_targets` computes the model side alone.

One file per step: ``targets`` (the TARGETS file), ``free`` (paths, bounds, scaling),
``modal`` (the model's modes in a condition), ``pairing`` (order / MAC), ``evaluate``
(targets against a description), ``solve`` (the least-squares fit and its conditioning),
``result`` (:class:`CalibrationResult`). See docs/calibration.md.
"""

from flexarm.calibrate.evaluate import Comparison, TargetValue, model_targets
from flexarm.calibrate.free import FreeParameter, parse_free
from flexarm.calibrate.modal import ModelModes, condition_modes
from flexarm.calibrate.pairing import Pair, mac
from flexarm.calibrate.result import CalibrationResult
from flexarm.calibrate.solve import KAPPA_MAX, UNCERTAINTY_MAX, calibrate
from flexarm.calibrate.targets import (
    Condition,
    ResolvedCondition,
    TargetsFile,
    load_targets,
    parse_targets,
    resolve,
)

__all__ = [
    "KAPPA_MAX",
    "UNCERTAINTY_MAX",
    "CalibrationResult",
    "Comparison",
    "Condition",
    "FreeParameter",
    "ModelModes",
    "Pair",
    "ResolvedCondition",
    "TargetValue",
    "TargetsFile",
    "calibrate",
    "condition_modes",
    "load_targets",
    "mac",
    "model_targets",
    "parse_free",
    "parse_targets",
    "resolve",
]
