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


SECTION4_KEYS = ("below_2hz", "root_to_tip_delay", "gain_vs_speed", "adaptive_dsfb")


def test_all_findings_match(result):
    """The five claims of Figs. 7 and 8 hold (the section-4 additions are reported as they
    come out: see test_section4_verdicts_are_computed)."""
    fig = [f for f in result[0].findings if f.key not in SECTION4_KEYS]
    assert len(fig) == 5 and all(f.match for f in fig), [f for f in fig if not f.match]


def test_section4_keys_and_figure(result):
    from flexarm.experiments import gain_speed
    from flexarm.experiments.dsfb_section4 import ADAPTIVE_LABEL

    res, out = result
    m = res.metrics
    low = m["below_2hz_m"]
    assert m["below_2hz_ratio_dsfb"] == pytest.approx(low["dsfb"] / low["p"])
    assert m["below_2hz_ratio_dsfb_comp"] == pytest.approx(low["dsfb_comp"] / low["p"])
    assert m["root_to_tip_delay_s"] == m["root_to_tip_delay"]["link1"]["delay_s"]
    assert abs(m["root_to_tip_delay_s"]) < 0.5 / m["root_to_tip_delay"]["link1"]["frequency_hz"]
    gv = m["gain_vs_speed"]
    assert [b["speed_rad_s"] for b in gv] == list(gain_speed.SPEEDS_QUICK_RAD_S)
    rows = m["gain_vs_speed_sweep"]["rows"]
    assert len(rows) == len(gain_speed.SPEEDS_QUICK_RAD_S) * gain_speed.N_GAINS_QUICK
    for b in gv:
        assert set(b) == {"speed_rad_s", "best_ks_peak", "best_ks_rms", "peak_3hz_m",
                          "rms_error_m"}
        mine = [r for r in rows if r["speed_rad_s"] == b["speed_rad_s"]]
        assert b["peak_3hz_m"] == min(r["peak_3hz_m"] for r in mine)
        assert b["rms_error_m"] == min(r["rms_error_m"] for r in mine)
        assert 0.0 <= b["best_ks_peak"] < m["dsfb_stability"]["ks_limit"]
    assert ADAPTIVE_LABEL in m["controllers"] and len(m["controllers"]) == 3
    ad = m["adaptive_dsfb"]
    assert ad["box_spectral_radius"] < 1.0 and ad["gain_margin"] > 1.0
    assert all(0.0 <= g < ad["ks_max"] for g in ad["max_gain"])
    tor = m["torsion_strain"]
    assert {tor["link1"]["channel"], tor["link2"]["channel"]} == {2, 5}
    assert res.figure("gain_vs_speed").read_bytes()[:4] == b"\x89PNG"


def test_section4_verdicts_are_computed(result):
    from flexarm.experiments import dsfb_section4 as s4
    from flexarm.experiments.findings import verdict_from_parts

    res = result[0]
    m = res.metrics
    by_key = {f.key: f for f in res.findings}
    r, rc = m["below_2hz_ratio_dsfb"], m["below_2hz_ratio_dsfb_comp"]
    assert by_key["below_2hz"].verdict == verdict_from_parts(
        [r >= s4.SLOW_INCREASE, rc <= s4.SLOW_RESTORED])
    d = m["root_to_tip_delay"]["link1"]
    assert by_key["root_to_tip_delay"].holds == (
        d["delay_s"] > s4.DELAY_SIGMAS * d["delay_std_s"]
        and d["coherence"] >= s4.DELAY_MIN_COHERENCE)
    assert by_key["gain_vs_speed"].holds == (
        m["gain_vs_speed_sweep"]["regret"]["regret"] >= s4.REGRET_MARGIN)
    c = m["controllers"]
    ad, fx = c[s4.ADAPTIVE_LABEL], c[s4.FIXED_COMP_LABEL]
    assert by_key["adaptive_dsfb"].verdict == verdict_from_parts(
        [ad["peak_3hz"] <= fx["peak_3hz"],
         ad["rms_error_m"] <= (1 + s4.ADAPTIVE_RMS_MARGIN) * fx["rms_error_m"],
         m["adaptive_dsfb"]["box_spectral_radius"] < 1.0])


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
