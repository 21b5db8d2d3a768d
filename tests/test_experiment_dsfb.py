"""Experiment 2 (paper, section 4): DSFB with K_S = 0.4 on joints 2 and 3."""

import json

import pytest

from flexarm.experiments import dsfb


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    out = tmp_path_factory.mktemp("dsfb")
    return dsfb.run(dsfb.DSFBConfig(seed=0, quick=True), out=out), out


def test_metrics_keys_and_files(result):
    res, out = result
    m = res.metrics
    for link in ("link1", "link2"):
        for f in ("3hz", "7hz"):
            for run in ("p", "dsfb", "dsfb_comp"):
                assert m[f"strain_{f}_{link}_{run}_v"] > 0
    for run in ("p", "dsfb", "dsfb_comp"):
        assert {"radius_error_m", "centre_deviation_m", "rms_error_m", "max_error_m",
                "peak_joint_velocity_rad_s"} <= set(m["runs"][run])
    assert json.loads((out / "metrics.json").read_text())["ks"] == 0.4
    for name in ("fig7_strain_spectra", "fig8_dsfb_tip"):
        assert res.figure(name).read_bytes()[:4] == b"\x89PNG"


# gifu-3dof calibration (docs/robot-description.md): joint-2 Kv = 7 puts the in-plane
# servo + arm mode DSFB acts on at 2.97 Hz, zeta 0.044; seeds 0-2 give 3 Hz strain ratios
# 0.08-0.12 (quick) and 0.33-0.39 (full), compensated 0.18-0.48, 7 Hz ratios 0.69-1.32.


def test_finding_3hz_strain_peak_at_least_halved(result):
    m = result[0].metrics
    for link in ("link1", "link2"):
        assert m[f"strain_3hz_{link}_ratio_dsfb"] <= 0.5


def test_finding_7hz_reduced_much_less(result):
    m = result[0].metrics
    for link in ("link1", "link2"):
        assert m[f"strain_7hz_{link}_ratio_dsfb"] > m[f"strain_3hz_{link}_ratio_dsfb"]


def test_finding_dsfb_path_worse_than_ik(result):
    runs = result[0].metrics["runs"]
    assert runs["dsfb"]["rms_error_m"] > runs["p"]["rms_error_m"]


def test_finding_compensated_dsfb_keeps_half_the_3hz_reduction(result):
    m = result[0].metrics
    for link in ("link1", "link2"):
        red = 1 - m[f"strain_3hz_{link}_ratio_dsfb"]
        red_c = 1 - m[f"strain_3hz_{link}_ratio_dsfb_comp"]
        assert red > 0 and red_c >= 0.5 * red


def test_finding_compensated_dsfb_tracks_within_2mm_of_ik(result):
    runs = result[0].metrics["runs"]
    for k in ("radius_error_m", "centre_deviation_m", "rms_error_m"):
        assert abs(runs["dsfb_comp"][k] - runs["p"][k]) <= 2e-3
    # and the steady strain removed, DSFB no longer spoils the path
    assert runs["dsfb"]["rms_error_m"] - runs["p"]["rms_error_m"] > 5e-3


def test_all_findings_match(result):
    assert result[0].all_match, [f for f in result[0].findings if not f.match]


def test_dsfb_polarity_damps_and_wrong_polarity_does_not():
    """Physics check on the linearised gifu-3dof arm: with the polarity wired by
    dsfb_polarity, K_S = 0.4 raises the damping of the in-plane mode DSFB acts on; the
    opposite wiring lowers it."""
    import numpy as np

    from flexarm.control import dsfb_polarity
    from flexarm.control.joint import dsfb_closed_loop_modes, dsfb_controllable_mode
    from flexarm.dynamics import load_model
    from flexarm.trajectory import inverse_kinematics

    m = load_model("gifu-3dof")
    th = inverse_kinematics([0.0, 0.8, 0.5], elbow="down")
    pol = [dsfb_polarity(m, th, 1, 0), dsfb_polarity(m, th, 2, 1)]
    f0, z0 = dsfb_closed_loop_modes(m, th, 0.0)
    gain = 0.0005 * 2e6  # 10000 ue range: 0.0005 V per indicated ue
    f1, z1 = dsfb_closed_loop_modes(m, th, gain, polarity=pol)
    f2, z2 = dsfb_closed_loop_modes(m, th, gain, polarity=[-p for p in pol])
    i = int(np.argmin(np.abs(f0 - dsfb_controllable_mode(m, th))))  # lowest in-plane mode

    def near(f, z):
        return z[int(np.argmin(np.abs(f - f0[i])))]

    assert near(f2, z2) < z0[i] < near(f1, z1)


def _amplifier_choice():
    from flexarm.control.joint import (
        AMPLIFIER_RANGES_UE,
        dsfb_controllable_mode,
        dsfb_damping_gain,
        strain_amplifier_range,
    )
    from flexarm.dynamics import load_model
    from flexarm.trajectory import inverse_kinematics

    m = load_model("gifu-3dof")
    th = inverse_kinematics([0.0, 0.8, 0.5], elbow="down")
    f = dsfb_controllable_mode(m, th)
    R, vpu, fac = strain_amplifier_range(m, th, f)
    return R, vpu, fac, AMPLIFIER_RANGES_UE, dsfb_damping_gain(m, th, f, vpu * 2e6)


def test_amplifier_range_is_a_standard_setting_with_its_predicted_effect():
    R, vpu, fac, ranges, fac_check = _amplifier_choice()
    assert R in ranges and vpu == pytest.approx(5.0 / R)
    assert fac == pytest.approx(fac_check)


def test_amplifier_range_gives_ks_a_real_damping_effect_on_the_arm():
    import numpy as np

    fac = _amplifier_choice()[2]
    assert 1.2 < fac < 10 or not np.isfinite(fac)
