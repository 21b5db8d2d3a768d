"""The one calibration of gifu-3dof (examples/gifu-3dof_targets.yaml): the preset meets its
targets, and the same condition recovers a perturbation of parameters it did not free."""

from __future__ import annotations

from pathlib import Path

import pytest

from flexarm.calibrate import calibrate, load_targets, model_targets
from flexarm.robot import load_robot
from flexarm.robot.paths import get_value, with_values

TARGETS = Path(__file__).resolve().parent.parent / "examples" / "gifu-3dof_targets.yaml"
CALIBRATED = {"joints[2].hub.mass": 0.5, "joints[2].link.payload.mass": 0.402,
              "joints[1].link.section.width": 0.0068}
"""The calibration's result as written into the preset (docs/robot-description.md)."""


@pytest.fixture(scope="module")
def gifu():
    return load_robot("gifu-3dof")


def _condition():
    (cond,) = load_targets(TARGETS).conditions
    return cond.model_dump(exclude_none=True)


def test_the_preset_carries_the_calibration_and_meets_its_targets(gifu):
    for path, value in CALIBRATED.items():
        assert get_value(gifu, path) == value
    comp = model_targets(gifu, TARGETS)
    kinds = sorted(t.kind for t in comp.targets)
    assert kinds == ["frequency", "frequency", "static_tip_deflection"]
    for t in comp.targets:
        assert t.within_tolerance, (t.name, t.measured, t.model)
    # the two ringing modes are the paper's 3 and 7 Hz within their printed digit
    f1, f2 = (t.model for t in comp.targets if t.kind == "frequency")
    assert abs(f1 - 3.0) <= 0.5 and abs(f2 - 7.0) <= 0.5


def test_recovers_a_perturbation_of_parameters_it_did_not_free(gifu):
    """Perturb two parameters the calibration kept fixed (joint 3's counterweight, link 2's
    height), measure the perturbed arm in the targets' operated condition (frequencies
    and sag computed, not typed in), calibrate the preset back: recovered to 1 %."""
    factors = {"joints[2].counterweight.mass": 1.15, "joints[2].link.section.height": 0.96}
    truth = with_values(gifu, {p: get_value(gifu, p) * f for p, f in factors.items()})
    cond = {**_condition(), "tolerance": 0.01}
    cond["frequencies_hz"] = [1.0, 1.0]
    cond["static_tip_deflection_m"] = 1.0
    comp = model_targets(truth, [cond])
    measured = {**cond,
                "frequencies_hz": [t.model for t in comp.targets if t.kind == "frequency"],
                "static_tip_deflection_m": next(t.model for t in comp.targets
                                                if t.kind == "static_tip_deflection")}
    res = calibrate(gifu, [measured], list(factors))
    assert res.success and res.targets_met, res.warnings
    for p in factors:
        assert res.parameters[p] == pytest.approx(get_value(truth, p), rel=1e-2)
        assert res.initial[p] == get_value(gifu, p)
