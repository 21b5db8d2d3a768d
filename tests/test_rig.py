"""The simulated rig (flexarm.sim.rig), the typed circle-run metrics
(flexarm.analysis.circle_run), the experiments' configurations and the inverse design
(flexarm.inversion.design)."""

import dataclasses

import numpy as np
import pytest

from flexarm.analysis.circle_run import SUMMARY_KEYS, TRAJECTORY_KEYS, circle_run_metrics
from flexarm.control import JointPController
from flexarm.dynamics import load_model
from flexarm.errors import FlexarmError
from flexarm.experiments import circle_setup, registry
from flexarm.experiments.config import CircleConfig, config_record
from flexarm.io import dumps
from flexarm.sim.rig import PaperSensors, Rig, strain_gauge
from flexarm.sim.sensors import Encoder, MotionCapture, StrainGauge, motor_encoder_gear_ratio
from flexarm.trajectory import ConstantTrajectory
from tests._inversion_systems import set_distance, system_with_zeros


@pytest.fixture(scope="module")
def gifu():
    return load_model("gifu-3dof")


def test_paper_sensors_are_fresh_and_seeded_per_offset():
    ps = PaperSensors(seed=4, gauge_polarity=[1, 1, 1, -1, 1, 1], volts_per_microstrain=1e-3,
                      encoder_gear_ratio=[50, 50, 50])
    a, b, c = ps(0), ps(0), ps(1)
    assert [type(s) for s in a] == [Encoder, StrainGauge, MotionCapture]
    assert a[0] is not b[0] and strain_gauge(a) is a[1]
    assert a[0].resolution == pytest.approx(2 * np.pi / 4000 / 50)
    assert ps.encoder_gear_ratio == (50.0, 50.0, 50.0)
    tip = np.zeros(3)
    outputs = {"q": np.zeros(3), "qd": np.zeros(3), "tip": tip, "strain": np.zeros((2, 3))}
    ra = a[2].measure(0.0, outputs)
    assert np.array_equal(ra, b[2].measure(0.0, outputs))  # same offset: same noise
    assert not np.array_equal(ra, c[2].measure(0.0, outputs))
    with pytest.raises(FlexarmError, match="encoder_gear_ratio"):
        PaperSensors(0, [1] * 6, 1e-3, encoder_gear_ratio=-1.0)
    with pytest.raises(FlexarmError, match="strain gauge"):
        strain_gauge([a[0]])


def test_rig_starts_at_rest_at_the_reference_and_holds(gifu):
    th = np.asarray(gifu.description.home, float)
    ps = PaperSensors(0, [1.0] * 6, 1e-3)
    rig = Rig(gifu, ConstantTrajectory(th), 0.5, ps)
    x0 = rig.initial_state()
    assert x0[: gifu.nq] == pytest.approx(gifu.equilibrium(th)) and not np.any(x0[gifu.nq:])
    log = rig.run(JointPController(rig.reference, kp=3.0))
    assert log.t.size == 50 and log.period == 0.01
    # the PI servos hold the equilibrium: the joints stay within a few encoder counts
    assert np.max(np.abs(log.q - th)) < 5e-3
    other = rig.with_reference(ConstantTrajectory(th + [0.05, 0, 0]), duration=0.2)
    assert other.duration == 0.2 and rig.duration == 0.5  # a copy, the rig is immutable
    with pytest.raises(dataclasses.FrozenInstanceError):
        rig.duration = 1.0


def test_circle_metrics_layout_and_summary(gifu):
    s = circle_setup.setup(CircleConfig(robot=gifu, quick=True, periods=0.4))
    sens = s.sensors()
    log = s.run(JointPController(s.reference, kp=3.0), sens)
    m = circle_run_metrics(log, s.circle, s.settle, strain_gauge(sens))
    d = m.to_dict()
    assert list(d)[:10] == ["radius_fit_m", "radius_error_m", "radius_error_signed_m",
                            "centre_fit", "centre_deviation_m", "plane_offset_m",
                            "rms_error_m", "max_error_m", "sync_rms_error_m",
                            "sync_max_error_m"]
    assert "centre_fit" not in d["true_tip"] and set(d["tip_peak_3hz_m"]) == set("xyz")
    assert set(m.summary()) == set(SUMMARY_KEYS)
    assert set(m.trajectory()) == set(TRAJECTORY_KEYS)
    assert m.summary()["peak_3hz"] == max(d["tip_peak_3hz_m"].values())
    assert m.trajectory()["rms_error_m"] == d["rms_error_m"] == m.tip.rms_error_m
    # the set-up's own analysis is the same function
    assert dumps(s.metrics(log, sens).to_dict()) == dumps(d)  # (NaN: no peak)


def test_circle_setup_uses_the_robots_link_lengths(gifu):
    s = circle_setup.setup(CircleConfig(robot=gifu, quick=True))
    assert s.link_lengths == (0.569, 0.57)
    q0 = s.reference.sample(0.0)[0]
    assert gifu.tip_position(gifu.join(q0)) == pytest.approx(s.circle.sample(0.0)[0], abs=1e-12)
    assert s.revolutions == pytest.approx(1.5)
    with pytest.raises(FlexarmError, match="3-joint"):
        circle_setup.setup(CircleConfig(robot="planar-2link"))


def test_configs_are_frozen_checked_and_recorded():
    c = CircleConfig(encoder_gear_ratio=[50, 50, 40], strain_range=10000)
    assert c.encoder_gear_ratio == (50.0, 50.0, 40.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.kp = 1.0
    for bad in ({"strain_range": -1}, {"strain_range": "wide"}, {"elbow": "left"}):
        with pytest.raises(FlexarmError, match=next(iter(bad))):
            CircleConfig(**bad)
    rec = config_record(CircleConfig(robot=load_model("gifu-3dof"), seed=2))
    assert rec["robot"] == "gifu-3dof" and rec["seed"] == 2 and rec["periods"] is None
    info = registry.get("ik")
    cfg = registry.make_config(info, robot="gifu-3dof", seed=5, quick=True,
                               encoder_gear_ratio=50.0)
    assert type(cfg).__name__ == "IKConfig" and cfg.seed == 5 and cfg.encoder_gear_ratio == 50
    lec = registry.make_config(registry.get("lecture"), robot="gifu-3dof", quick=True)
    assert not hasattr(lec, "robot") and lec.quick
    with pytest.raises(FlexarmError, match="no option encoder_gear_ratio"):
        registry.make_config(registry.get("lecture"), encoder_gear_ratio=50.0)


def test_motor_encoder_gear_ratio_reads_the_description(gifu):
    assert motor_encoder_gear_ratio(gifu) == pytest.approx([50.0, 50.0, 50.0])


def test_pole_zero_check_finds_the_zeros_as_inverse_poles():
    from flexarm.inversion import silverman_inverse
    from flexarm.inversion.design import build_inverse, pole_zero_check

    zeros = [-1.0, -2 + 3j, -2 - 3j]
    g = system_with_zeros([1, 2], zeros, seed=3, spread=0.2, stable=True)
    inv = silverman_inverse(g)
    pz = pole_zero_check(g, inv)
    assert set_distance(pz.inverse_poles, zeros) < 1e-6 and pz.poles_vs_zeros < 1e-6
    assert pz.zeros_vs_poles < 1e-6
    assert set_distance(pz.model_poles, np.linalg.eigvals(np.asarray(g.A))) < 1e-12

    class Identified:  # a continuous model standing in for an identified one
        def to_continuous(self):
            return g

    d = build_inverse(Identified(), cutoff_hz=20.0)
    assert d.n_unstable == 0 and d.inverted is d.continuous
    assert np.all(np.real(d.filtered.poles) < 0)
    with pytest.raises(FlexarmError, match="nmp"):
        build_inverse(Identified(), nmp="flip")
