"""Experiment 1 (paper, section 3): IK + P control on the simulated gifu-3dof arm."""

import json

import numpy as np
import pytest

from flexarm.experiments import ik


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    out = tmp_path_factory.mktemp("ik")
    return ik.run(out=out, seed=0, quick=True), out


def test_metrics_and_files(result):
    res, out = result
    m = res.metrics
    for k in ("radius_error_m", "centre_deviation_m", "rms_error_m", "max_error_m",
              "sync_rms_error_m", "peak_joint_velocity_rad_s"):
        assert np.isfinite(m[k]) and m[k] >= 0
    assert set(m["resonance_hz"]) == {"x", "y", "z"}
    assert m["max_error_m"] >= m["rms_error_m"]
    saved = json.loads((out / "metrics.json").read_text())
    assert saved["radius_error_m"] == pytest.approx(m["radius_error_m"])
    assert (out / "fig4_ik.png").read_bytes()[:4] == b"\x89PNG"
    assert res.figures["fig4_ik"] == out / "fig4_ik.png"


CALIBRATION = (
    "gifu-3dof calibration (PI servos, 12 Dec 08:00): the circle hardly excites the arm's "
    "modes (closed-loop at the centre pose: 2.64 Hz zeta 0.13 out-of-plane sway, 5.02 Hz "
    "zeta 0.72 in-plane servo + arm), so the motion-capture tip spectra show no peak above "
    "the noise floor near 3 Hz in x, y or z (noise-free tip ~0.03 mm). Kv2 = 10 puts the "
    "in-plane mode at 2.97 Hz (zeta 0.08): peaks at 2.92 Hz in y and/or z in quick runs, "
    "none in full runs, none in x; Kv1 = 20, Ki1 = 1000 (sway 2.51 Hz, zeta 0.02) adds an x "
    "peak at 2.52 Hz; both break experiment 3's inverse (unreachable tip targets at the "
    "circle's start), so the preset keeps Kv = 60")


def test_finding_radius_error_below_1cm(result):
    assert result[0].metrics["radius_error_m"] < 0.01


def test_finding_centre_deviation_below_1cm(result):
    # the PI servos hold the gravity load: the links' sag alone moves the centre (~4.6 mm)
    assert result[0].metrics["centre_deviation_m"] < 0.01


@pytest.mark.xfail(reason=CALIBRATION, strict=False)
def test_finding_resonance_near_3hz_in_x_y_z(result):
    r = result[0].metrics["resonance_hz"]
    for ax in "xyz":
        assert abs(r[ax] - 3.0) <= 0.5, (ax, r[ax])


def test_findings_listed(result):
    res = result[0]
    assert len(res.findings) == 3
    m = res.metrics
    assert res.findings[0].match == (m["radius_error_m"] < 0.01)
    assert res.findings[1].match == (m["centre_deviation_m"] < 0.01)


@pytest.mark.xfail(reason=CALIBRATION, strict=False)
def test_all_findings_match(result):
    assert result[0].all_match, [f for f in result[0].findings if not f.match]


def test_same_seed_same_numbers():
    a = ik.run(seed=3, quick=True, periods=0.3)
    b = ik.run(seed=3, quick=True, periods=0.3)
    assert a.metrics["rms_error_m"] == b.metrics["rms_error_m"]
