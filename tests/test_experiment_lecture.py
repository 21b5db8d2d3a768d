"""The lecture experiment: stable metrics keys, JSON-able, figures, and every finding's
verdict with the numbers behind it (quick run)."""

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
    "multilink_iteration": {"T_s", "outputs", "motions", "bang_bang", "sinusoidal"},
    "multilink_iteration_preset": {"robot", "modes_per_link", "added_damping",
                                   "tip_zeros_undamped", "tip_zeros", "T_s", "period_s",
                                   "n_samples", "newton", "frozen_bang_bang",
                                   "frozen_vs_newton_torque_rel", "fast"},
    "dma_calibration": {"measured_hz", "free", "J0_kg_m2", "model_hz", "exact_link_hz",
                        "residual_rel", "within_tolerance", "calibration_success",
                        "condition_number", "best_worst_case_rel",
                        "best_worst_case_J0_kg_m2", "tip_mass_free_kg", "tip_mass_at_bound",
                        "tip_mass_free_J0_kg_m2", "tip_mass_free_residual_rel",
                        "exact_ls_by_tip_mass", "best_worst_case_vs_printed_interval_rel",
                        "best_worst_case_vs_printed_interval_J0_kg_m2"},
    "dma_rest_to_rest": {"J0_kg_m2", "design_modes", "converged_modes", "nonlinear_modes",
                         "pd_gains", "pd_rule", "slews"},
    "interlacing": {"n_modes", "clamped_interlaced", "zeros_5_modes_rad_s",
                    "poles_5_modes_rad_s", "tip_interlaced"},
    "centre_of_mass": {"n_modes", "relative_degree_after_minreal", "gain_error_rel",
                       "zero_pole_distance_rel", "tip_rhp_zeros"},
    "zero_free_point": {"n_modes", "escape_points_m", "escape_spread_m",
                        "max_relative_degree_point_output", "zero_free_point_m",
                        "design_output_c1", "design_output_best_point_m",
                        "design_output_point_misfit_rel", "tip_real_zero_pairs"},
    "pd_gravity": {"description", "mass_scale", "frequencies_hz", "alpha_small_deformation",
                   "alpha_full_model", "alpha_preset_small_deformation", "kp", "kd",
                   "lambda_min", "condition_holds", "convexity_min_eig_full_model",
                   "final_joint_error_deg", "final_deflection_error_rel",
                   "second_mode_share_of_tip_deflection", "random_starts_converged",
                   "random_starts", "preset_final_joint_error_deg", "condition_failing",
                   "spurious_trap", "converged_model_modes",
                   "converged_model_final_joint_error_deg", "sampled_1ms_spectral_radius"},
    "skew_symmetry": {"robots", "samples_per_trajectory", "fd_step", "fd_tolerance",
                      "per_robot", "worst"},
    "joint_tracking": {"kp", "kd", "T_s", "final_deg", "lecture_model", "converged_model"},
    "nonlinear_regulation": {"model", "feedback", "frozen_max_real_eig", "cases"},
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
    for motion in ("bang_bang", "sinusoidal"):
        it = m["multilink_iteration"][motion]
        assert it["converged"] and it["eom_residual"][-1] < it["eom_residual"][0] * 1e-6
        nt = m["multilink_iteration_preset"]["newton"][motion]
        assert nt["converged"] and nt["eom_residual"][-1] < 1e-12
    pre = m["multilink_iteration_preset"]
    assert pre["frozen_bang_bang"]["converged"] and pre["frozen_vs_newton_torque_rel"] < 1e-6
    # 90 deg in 2 s: the frozen iteration diverges, Newton stops short of 90 deg
    assert not pre["fast"]["frozen_90deg"]["converged"] and pre["fast"]["frozen_10deg"]["converged"]
    assert 30 <= pre["fast"]["newton_largest_amplitude_deg"] < 90


def test_lecture_numbers_of_the_new_items(result):
    m = result.metrics
    cal = m["dma_calibration"]
    assert cal["J0_kg_m2"] == pytest.approx(1.886e-3, abs=1e-6)
    assert [100 * r for r in cal["residual_rel"]] == pytest.approx([-1.23, 0.58, 0.16], abs=0.01)
    assert cal["best_worst_case_rel"] == pytest.approx(0.0101, abs=5e-5)
    # a tip mass freed too ends at 0 with the hub-only fit; any tip mass fits worse
    assert cal["tip_mass_free_kg"] == 0.0 and cal["tip_mass_at_bound"]
    assert cal["tip_mass_free_J0_kg_m2"] == pytest.approx(cal["J0_kg_m2"], rel=1e-4)
    costs = [v["cost"] for v in cal["exact_ls_by_tip_mass"].values()]
    assert costs[0] < costs[1] < costs[2]
    # against the 0.1 Hz intervals of the printed frequencies the best J0 is within 1 %
    assert cal["best_worst_case_vs_printed_interval_rel"] == pytest.approx(0.0073, abs=5e-5)
    for slew in m["dma_rest_to_rest"]["slews"].values():
        assert slew["polynomial_degree"] == 19
        assert slew["design"]["residual_over_peak_deformation"] < 1e-9
        # the nonlinear assumed-modes arm and the exact link agree on the deformation
        assert slew["nonlinear"]["peak_tip_deformation_rad"] == pytest.approx(
            slew["converged"]["peak_tip_deformation_rad"], rel=0.01)
    zf = m["zero_free_point"]
    assert zf["zero_free_point_m"][0] == pytest.approx(0.7908, abs=1e-4)
    assert zf["zero_free_point_m"][1:] == [None] * 9
    assert zf["max_relative_degree_point_output"][1:] == [4] * 9
    sk = m["skew_symmetry"]
    assert sk["robots"] == ["gifu-3dof", "planar-2link", "planar-2link-horizontal"]
    for k in ("coriolis", "passivity", "mdot_time"):
        assert 0 < sk["worst"][k] < 1e-8  # observed 1e-9 and below, margin 1e-6
    assert sk["worst"]["skew"] < 1e-13 and sk["worst"]["asymmetry"] == 0.0
    pd = m["pd_gravity"]
    assert pd["alpha_small_deformation"] == pytest.approx(17.0, abs=0.01)
    assert pd["alpha_full_model"] > 100 and pd["alpha_preset_small_deformation"] > 18
    assert pd["final_joint_error_deg"] < 0.01 and pd["converged_model_final_joint_error_deg"] < 0.01
    assert pd["spurious_trap"] is not None and not pd["spurious_trap"]["reached_theta_d"]
    assert pd["sampled_1ms_spectral_radius"]["2_modes"] > 1.0
    jt = m["joint_tracking"]
    for k in ("lecture_model", "converged_model"):
        assert max(jt[k]["joint_error_max_deg"]) < 1e-4
        assert 0.02 < jt[k]["tip2_error_max_deg"] < 0.3
    for case in m["nonlinear_regulation"]["cases"].values():
        assert case["polynomial_degree"] == 7 and case["error_over_stroke"] < 0.01
    assert m["nonlinear_regulation"]["frozen_max_real_eig"] < 0


def test_figures_and_findings(result):
    assert len(result.figures) == 15
    for path in result.figures.values():
        assert path.exists() and path.stat().st_size > 1000
    assert len(result.findings) == 28
    assert all(f.where.startswith("lecture") for f in result.findings)
    verdicts = {f.key: f.verdict for f in result.findings}
    # the 90 deg motions in the arm's first period (T = 2 s): Newton stops short of 90 deg
    partly = {"dma_frequencies", "zero_free_point", "design_output_point", "tip_zeros_real",
              "multilink_iteration_preset"}
    assert {k for k, v in verdicts.items() if v != "reproduced"} == partly
    assert all(verdicts[k] == "partly" for k in partly)
    for f in result.findings:
        if f.verdict != "reproduced":
            assert f.reason
    assert "Newton in T = 2 s beyond" in next(
        f.reason for f in result.findings if f.key == "multilink_iteration_preset")
