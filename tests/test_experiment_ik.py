"""Experiment 1 (paper, section 3): IK + P control on the simulated gifu-3dof arm."""

import json

import numpy as np
import pytest

from flexarm.experiments import ik


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    out = tmp_path_factory.mktemp("ik")
    return ik.run(ik.IKConfig(seed=0, quick=True), out=out), out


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
    assert res.figure("fig4_ik") == out / "fig4_ik.png"


# gifu-3dof calibration (docs/robot-description.md): under the P loop the arm's lowest
# closed-loop modes are link 1's horizontal sway (2.83 Hz, zeta 0.013, joint-1 Ki = 4000)
# and the in-plane servo + arm mode (2.97 Hz, zeta 0.044, joint-2 Kv = 7); the circle's
# start and its running excitation show both in the motion-capture spectra: x 2.79-3.05 Hz,
# y 2.85-2.98, z 2.92-2.98 on seeds 0-2, quick and full runs.


def test_finding_radius_error_below_1cm(result):
    assert result[0].metrics["radius_error_m"] < 0.01


def test_finding_centre_deviation_below_1cm(result):
    # the PI servos hold the gravity load: the links' sag alone moves the centre (~4.6 mm)
    assert result[0].metrics["centre_deviation_m"] < 0.01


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


def test_all_findings_match(result):
    assert result[0].all_match, [f for f in result[0].findings if not f.match]


def test_same_seed_same_numbers():
    a = ik.run(ik.IKConfig(seed=3, quick=True, periods=0.3))
    b = ik.run(ik.IKConfig(seed=3, quick=True, periods=0.3))
    assert a.metrics["rms_error_m"] == b.metrics["rms_error_m"]
    # the metrics record the configuration they came from
    assert a.metrics["config"]["seed"] == 3 and a.metrics["config"]["periods"] == 0.3
    assert a.metrics["config"]["robot"] == "gifu-3dof" and a.metrics["kp"] == 3.0
