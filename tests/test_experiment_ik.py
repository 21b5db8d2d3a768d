"""Experiment 1 (paper, section 3): IK + P control on the simulated gifu-3dof arm."""

import json

import numpy as np
import pytest

from flexarm.experiments import ik
from flexarm.experiments.config import STRAIN_RANGE_UE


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


def test_paper_settings_and_keys(result):
    """The paper's sensors by default: encoders on the 50:1 motor shafts, one fixed strain
    amplifier range; per-axis tip peaks and floors, strain analogues."""
    m = result[0].metrics
    assert m["encoder_gear_ratio"] == [50.0, 50.0, 50.0]
    assert m["strain_amplifier"]["range_ue"] == STRAIN_RANGE_UE
    for k in ("tip_peak_3hz_m", "tip_peak_7hz_m", "tip_noise_floor_m"):
        assert set(m[k]) == {"x", "y", "z"} and all(v > 0 for v in m[k].values())
    for k in ("strain_peak_3hz_v", "strain_peak_7hz_v", "strain_noise_floor_v"):
        assert set(m[k]) == {"link1", "link2"} and all(v > 0 for v in m[k].values())


def test_finding_radius_error_below_1cm(result):
    assert result[0].metrics["radius_error_m"] < 0.01


def test_finding_centre_deviation_below_1cm(result):
    # the PI servos hold the gravity load: the links' sag alone moves the centre (~4.6 mm)
    assert result[0].metrics["centre_deviation_m"] < 0.01


def test_findings_listed(result):
    res = result[0]
    assert len(res.findings) == 3
    m = res.metrics
    assert res.findings[0].match == (m["radius_error_m"] < 0.01)
    assert res.findings[1].match == (m["centre_deviation_m"] < 0.01)
    # the resonance finding is the check on the computed resonances (NaN: no peak)
    r = m["resonance_hz"]
    near = all(r[ax] is not None and abs(r[ax] - 3.0) <= 0.5 for ax in "xyz")
    assert res.findings[2].match == near


def test_same_seed_same_numbers():
    a = ik.run(ik.IKConfig(seed=3, quick=True, periods=0.3))
    b = ik.run(ik.IKConfig(seed=3, quick=True, periods=0.3))
    assert a.metrics["rms_error_m"] == b.metrics["rms_error_m"]
    # the metrics record the configuration they came from
    assert a.metrics["config"]["seed"] == 3 and a.metrics["config"]["periods"] == 0.3
    assert a.metrics["config"]["robot"] == "gifu-3dof" and a.metrics["kp"] == 3.0


def test_a_missing_resonance_states_its_ratio_to_the_floor(result):
    m = result[0].metrics
    text = result[0].findings[2].ours
    for ax in "xyz":
        if m["resonance_hz"][ax] is None or m["resonance_hz"][ax] != m["resonance_hz"][ax]:
            ratio = m["tip_peak_3hz_m"][ax] / m["tip_noise_floor_m"][ax]
            assert f"{ax}: no peak above the noise floor (3 Hz band maximum {ratio:.1f}x" \
                in text
            assert "noise-free tip" in text
