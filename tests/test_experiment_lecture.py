"""The lecture experiment: stable metrics keys, JSON-able, figures, findings reproduced."""

import json

import pytest

from flexarm.experiments.lecture import LectureConfig, run
from flexarm.io import dumps

KEYS = {
    "worked_example": {"alpha", "x0_error_max", "u_error_max", "Pi_error_max",
                       "Gamma_error_max"},
    "stable_inversion_tip": {"tip_zeros", "pre_s", "post_s", "tip_reproduction_error_rel",
                             "state_max", "causal_state_max", "freq_vs_time_rel"},
    "regulation": {"mode_freq_hz", "poles_requested", "poles_achieved", "gain_method",
                   "tip_error_after_5s", "tip_error_max", "Gamma"},
    "rest_to_rest": {"T_s", "displacement_deg", "n_modes_designed", "polynomial_degree", "c",
                     "residual_designed_max", "theta_final_error_rad", "residual_5mode_model",
                     "fast_T_s", "fast_residual_unmodelled", "fast_residual_designed_max",
                     "peak_torque_polynomial", "peak_torque_bang_bang",
                     "bang_bang_residual_max", "mismatch_J0", "pd_gains",
                     "mismatch_tip_error_ff", "mismatch_tip_error_pd"},
    "bang_bang_frequency": {"T_s", "support_start_s", "support_end_s", "support_length_s",
                            "support_threshold", "period_s", "peak_torque"},
    "two_link_flat": {"T_s", "polynomial_degree", "forearm_mode_hz", "peak_torque",
                      "max_deflection", "residual_deflection", "final_joint_error_rad",
                      "tracking_error_rad", "model"},
    "multilink_iteration": {"T_s", "outputs", "torque_change", "eom_residual", "rate",
                            "converged", "iterations", "peak_torque"},
    "multilink_iteration_preset": {"available", "robot", "reason", "added_damping",
                                   "amplitude_deg", "T_s", "anderson", "tip_zeros_undamped",
                                   "converged", "iterations", "eom_residual",
                                   "torque_change", "rate", "large_motion_deg",
                                   "large_motion_converged", "large_motion_eom_residual"},
}


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    return run(LectureConfig(quick=True), out=tmp_path_factory.mktemp("lecture"))


def test_metrics_keys_and_json(result):
    assert result.name == "lecture"
    assert set(result.metrics) == set(KEYS) | {"config"}
    assert result.metrics["config"] == {"seed": 0, "quick": True, "arm": None}
    for section, keys in KEYS.items():
        assert set(result.metrics[section]) == keys, section
    data = json.loads(dumps(result.metrics))
    assert data["rest_to_rest"]["polynomial_degree"] == 19
    assert data["two_link_flat"]["polynomial_degree"] == 11


def test_numbers(result):
    m = result.metrics
    assert m["worked_example"]["x0_error_max"] < 1e-8
    assert m["worked_example"]["Pi_error_max"] < 1e-8
    assert m["stable_inversion_tip"]["tip_reproduction_error_rel"] < 1e-6
    assert m["regulation"]["tip_error_after_5s"] < 1e-6
    assert m["rest_to_rest"]["residual_designed_max"] < 1e-6
    assert 0 < max(m["rest_to_rest"]["fast_residual_unmodelled"]) < 1e-2
    bb = m["bang_bang_frequency"]
    assert bb["support_start_s"] < 0 < bb["T_s"] < bb["support_end_s"]
    it = m["multilink_iteration"]
    assert it["converged"] and it["eom_residual"][-1] < it["eom_residual"][0] * 1e-6


def test_figures_and_findings(result):
    assert len(result.figures) == 7
    for path in result.figures.values():
        assert path.exists() and path.stat().st_size > 1000
    n_preset = 1 if result.metrics["multilink_iteration_preset"]["available"] else 0
    assert len(result.findings) == 10 + n_preset
    assert all(f.where.startswith("lecture") for f in result.findings)
    assert result.all_match, [f.claim for f in result.findings if not f.match]
