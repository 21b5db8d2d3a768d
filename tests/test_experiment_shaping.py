"""Input shaping on the paper's circle: shaped references ring less at the arm's mode."""

import numpy as np
import pytest

from flexarm.analysis.circle_run import SUMMARY_KEYS
from flexarm.dynamics import circle_centre_pose, load_model
from flexarm.experiments import shaping


@pytest.fixture(scope="module")
def result():
    return shaping.run(shaping.ShapingConfig(quick=True))


def test_design_mode_is_the_closed_loop_resonance():
    """The shaper is designed on the arm as operated (servos + P loop), not with the joints
    held: the servos' compliance lowers the first held-joint mode and their velocity loops
    dissipate, so it is more damped than the held mode (structural damping alone) and still
    lightly damped (below design_modes' 0.3)."""
    model = load_model("gifu-3dof")
    pose = circle_centre_pose(model)
    f, z = shaping.design_modes(model, pose)
    held = model.modal_analysis(pose)
    assert 0.5 * held.frequencies_hz[0] < f[0] < held.frequencies_hz[0]
    assert held.damping[0] < z[0] < 0.3


def test_shapers_cancel_the_design_mode(result):
    m = result.metrics
    assert m["shaper_delay_s"]["zvd"] == pytest.approx(2 * m["shaper_delay_s"]["zv"], rel=1e-9)
    assert all(r < 1e-9 for r in m["residual_vibration_design"]["zv"])
    assert all(r < 1e-9 for r in m["residual_vibration_design"]["zvd"])


def test_shaped_runs_ring_less_and_report_standard_keys(result):
    ctrl = result.metrics["controllers"]
    assert set(ctrl) == {"IK + P", "IK + P, ZV-shaped", "IK + P, ZVD-shaped"}
    for summary in ctrl.values():
        assert set(summary) == set(SUMMARY_KEYS)
        assert np.isfinite(list(summary.values())).all()
    vib = result.metrics["start_vibration_rms_m"]
    # both shapers cancel the start transient; what remains is the vibration the circle
    # itself keeps exciting, so ZVD need not beat ZV here
    assert vib["zv"] < 0.6 * vib["p"]
    assert vib["zvd"] < 0.6 * vib["p"]
    assert result.all_match
