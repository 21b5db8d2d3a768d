"""Experiment 2 (paper, section 4): DSFB with K_S = 0.4 on joints 2 and 3."""

import json

import pytest

from flexarm.experiments import dsfb
from flexarm.experiments.config import STRAIN_RANGE_UE
from flexarm.experiments.findings import PEAK_FLOOR_FACTOR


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


def test_findings_are_the_checks_on_the_metrics(result):
    """A suppression claim holds per link only where the P run shows the peak (at least
    PEAK_FLOOR_FACTOR times its band's noise floor) and the ratio is as claimed."""
    res = result[0]
    m = res.metrics
    floor = m["runs"]["p"]["strain_noise_floor_v"]
    links = ("link1", "link2")
    seen = {f: [m[f"strain_{f}_{k}_p_v"] >= PEAK_FLOOR_FACTOR * floor[k] for k in links]
            for f in ("3hz", "7hz")}
    r3 = [m[f"strain_3hz_{k}_ratio_dsfb"] for k in links]
    r7 = [m[f"strain_7hz_{k}_ratio_dsfb"] for k in links]
    halved = [s_ and r <= 0.5 for s_, r in zip(seen["3hz"], r3)]
    less = [a and b and y > x for a, b, x, y in zip(seen["3hz"], seen["7hz"], r3, r7)]
    by_claim = {f.claim: f for f in res.findings}
    f3 = by_claim["DSFB at least halves the ~3 Hz root-strain peaks (ratio <= 0.5)"]
    f7 = by_claim["the ~7 Hz peak is reduced much less than the 3 Hz peak"]
    for f, parts in ((f3, halved), (f7, less)):
        assert f.verdict == ("reproduced" if all(parts) else "partly" if any(parts)
                             else "not")
    if not all(seen["3hz"]):
        assert "no peak in the P run's strain spectrum" in f3.reason


def test_steady_strain_fed_back_spoils_the_path_and_its_removal_restores_it(result):
    """Physics of section 4: DSFB feeds the self-weight strain back as a joint-rate offset,
    the P loop settles at an angle error, the path is worse than IK's; subtracting the
    predicted static strain removes that offset (within 2 mm of the IK run)."""
    runs = result[0].metrics["runs"]
    assert runs["dsfb"]["rms_error_m"] - runs["p"]["rms_error_m"] > 5e-3
    for k in ("radius_error_m", "centre_deviation_m", "rms_error_m"):
        assert abs(runs["dsfb_comp"][k] - runs["p"][k]) <= 2e-3


def test_one_fixed_amplifier_range_and_motor_shaft_encoders(result):
    m = result[0].metrics
    assert m["strain_amplifier"]["range_ue"] == STRAIN_RANGE_UE
    assert m["strain_amplifier"]["volts_per_microstrain"] == 5.0 / STRAIN_RANGE_UE
    assert m["encoder_gear_ratio"] == [50.0, 50.0, 50.0]


def test_the_fixed_range_keeps_the_sampled_dsfb_loop_stable():
    """STRAIN_RANGE_UE's reason, on the linearised arm at the circle centre with the
    paper's K_S = 0.4, Kp = 3 and a zero-order hold at T = 0.01 s: stable at the fixed
    range, unstable one standard range lower (1000 ue, twice the gain), although the
    continuous loop is stable there."""
    import numpy as np
    from scipy.linalg import expm

    from flexarm.control import PAPER_KP, PAPER_KS, dsfb_polarity
    from flexarm.dynamics import circle_centre_pose, load_model
    from flexarm.lti import abcd

    m = load_model("gifu-3dof")
    th = circle_centre_pose(m)
    A, B, C, _, _ = abcd(m.linearize(th, inputs="velocity", outputs=("joints", "strain")))
    n, N, T = A.shape[0], 3, 0.01
    E = expm(np.block([[A, B], [np.zeros((N, n + N))]]) * T)
    Phi, Gam = E[:n, :n], E[:n, n:]
    pol = [dsfb_polarity(m, th, 1, 0), dsfb_polarity(m, th, 2, 1)]

    def gain_matrix(range_ue):
        K = np.zeros((N, C.shape[0]))
        K[:, :N] = -PAPER_KP * np.eye(N)
        for j, link, p in zip((1, 2), (0, 1), pol):
            K[j, N + 3 * link] += PAPER_KS * p * 5.0 / range_ue * 2e6  # V per unit strain
        return K

    def radius(range_ue):
        return np.max(np.abs(np.linalg.eigvals(Phi + Gam @ gain_matrix(range_ue) @ C)))

    assert radius(STRAIN_RANGE_UE) < 1.0 < radius(STRAIN_RANGE_UE / 2)
    assert np.max(np.linalg.eigvals(A + B @ gain_matrix(STRAIN_RANGE_UE / 2) @ C).real) < 0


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


def _section4_metrics(r=3.0, rc=1.0, delay=0.03, delay_std=0.01, coherence=0.8,
                      peaks=((1.0, 0.5), (2.0, 1.0)), ad_peak=1.0, ad_rms=1.0, radius=0.99):
    """Section-4 metrics by hand: ratios, one delay, a 2-speed x 2-gain sweep, the
    adaptive and fixed rows (peaks [m] per speed at K_S = 0 and 0.3)."""
    from flexarm.experiments import dsfb_section4 as s4
    from flexarm.experiments.gain_speed import best_gains, common_gain_regret

    rows = [{"speed_rad_s": w, "ks": k, "peak_3hz_m": p, "rms_error_m": 0.01}
            for w, ps in zip((0.6, 2.5), peaks) for k, p in zip((0.0, 0.3), ps)]
    d = {"delay_s": delay, "delay_std_s": delay_std, "coherence": coherence,
         "frequency_hz": 3.0}
    return {"below_2hz_ratio_dsfb": r, "below_2hz_ratio_dsfb_comp": rc,
            "below_2hz_m": {"p": 2e-3},
            "root_to_tip_delay": {"link1": d, "link2": {"delay_s": 0.0}},
            "gain_vs_speed": best_gains(rows),
            "gain_vs_speed_sweep": {"rows": rows, "regret": common_gain_regret(rows)},
            "controllers": {s4.ADAPTIVE_LABEL: {"peak_3hz": ad_peak, "rms_error_m": ad_rms},
                            s4.FIXED_COMP_LABEL: {"peak_3hz": 1.0, "rms_error_m": 1.0}},
            "adaptive_dsfb": {"box_spectral_radius": radius, "gain_margin": 2.0}}


def test_section4_findings_that_fail_say_why_with_their_numbers():
    """Each section-4 claim: held on metrics that satisfy it (no reason), and when a part
    fails, a verdict from the parts and a reason naming the failing number."""
    from flexarm.experiments import dsfb_section4 as s4

    def by_key(**kw):
        return {f.key: f for f in s4.findings(_section4_metrics(**kw))}

    ok = by_key()
    # the 3 Hz peak halves with the gain at both speeds: the best gain does not move
    assert ok["gain_vs_speed"].verdict == "not"
    assert "within 0.0 %" in ok["gain_vs_speed"].reason
    assert "at most 100 %" in ok["gain_vs_speed"].reason
    for k in ("below_2hz", "root_to_tip_delay", "adaptive_dsfb"):
        assert ok[k].verdict == "reproduced" and ok[k].reason == ""
    # the gain that is best at one speed is twice the best at the other: it moves
    moved = by_key(peaks=((1.0, 0.5), (1.0, 2.0)))["gain_vs_speed"]
    assert moved.verdict == "reproduced" and moved.reason == ""

    f = by_key(rc=1.6)["below_2hz"]
    assert f.verdict == "partly" and "still 1.60 x" in f.reason
    f = by_key(r=1.1, rc=1.6)["below_2hz"]
    assert f.verdict == "not" and "1.10 x the P run's" in f.reason and "1.60" in f.reason

    f = by_key(delay=0.015)["root_to_tip_delay"]
    assert f.verdict == "not" and "15.0 ms is within 2 standard errors" in f.reason
    f = by_key(delay=-0.05)["root_to_tip_delay"]
    assert "the tip leads the root strain (-50.0 ms" in f.reason
    f = by_key(coherence=0.2)["root_to_tip_delay"]
    assert "coherence 0.20 below 0.5" in f.reason and "within" not in f.reason

    f = by_key(ad_peak=1.2, ad_rms=1.05)["adaptive_dsfb"]
    assert f.verdict == "partly" and "um above the fixed gain's" in f.reason
    assert "RMS error" not in f.reason
    f = by_key(ad_rms=1.2, radius=1.01)["adaptive_dsfb"]
    assert f.verdict == "partly" and "1200.00 mm above 1.1 x" in f.reason
    assert "spectral radius 1.0100" in f.reason and "tip peak" not in f.reason
