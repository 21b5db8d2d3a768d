"""Sensor models: encoder quantisation, strain-gauge scaling and noise, motion capture."""

import numpy as np
import pytest

from flexarm.errors import FlexarmError
from flexarm.sim.sensors import Encoder, MotionCapture, StateSensor, StrainGauge, Tachometer


def test_encoder_x4_resolution_and_quantisation():
    enc = Encoder()
    assert enc.resolution == pytest.approx(2 * np.pi / 4000)
    q = np.linspace(-1, 1, 20001)
    y = enc.measure(0.0, {"q": q})
    assert np.max(np.abs(y - q)) <= enc.resolution / 2 + 1e-15
    assert np.allclose(np.round(y / enc.resolution), y / enc.resolution)
    assert len(np.unique(y)) == pytest.approx(2 / enc.resolution, abs=2)
    assert Encoder(quadrature=1).resolution == pytest.approx(2 * np.pi / 1000)
    with pytest.raises(FlexarmError, match="quadrature"):
        Encoder(quadrature=3)


def test_strain_gauge_scaling_2_gauge_method():
    g = StrainGauge(noise_std=0.0)
    eps = np.array([[100e-6, -20e-6, 50e-6], [10e-6, 0.0, -5e-6]])
    v = g.measure(0.0, {"strain": eps})
    # bending: indicated 2 eps -> 0.005 V/ue * 200 ue = 1.0 V; torsion indicated gamma
    assert v[0] == pytest.approx(1.0) and v[1] == pytest.approx(-0.2)
    assert v[2] == pytest.approx(0.25) and v[3] == pytest.approx(0.1)
    assert np.allclose(g.to_microstrain(v), [100, -20, 50, 10, 0, -5])
    # half bridge, 2 V excitation, GF 2: V_b = 2 * 2 * 2 eps / 4
    assert g.bridge_voltage(eps)[0] == pytest.approx(2e-4)
    assert g.channel_names()[2] == "link 1 torsion"
    assert g.channel_index(1, 0) == 3


def test_strain_gauge_noise_is_seeded_and_polarity():
    eps = {"strain": np.zeros((2, 3))}
    a = StrainGauge(noise_std=0.01, seed=7)
    r1 = np.array([a.measure(0, eps) for _ in range(2000)])
    a.reset()
    r2 = np.array([a.measure(0, eps) for _ in range(2000)])
    assert np.array_equal(r1, r2)
    assert np.std(r1) == pytest.approx(0.01, rel=0.05)
    g = StrainGauge(channels=[(0, 0)], polarity=[-1], noise_std=0)
    assert g.measure(0, {"strain": np.array([[1e-6, 0, 0]])})[0] == pytest.approx(-0.01)
    with pytest.raises(FlexarmError, match="polarity"):
        StrainGauge(channels=[(0, 0)], polarity=[2])
    with pytest.raises(FlexarmError, match="root strains"):
        StrainGauge().measure(0, {"strain": np.zeros((1, 3))})


def test_motion_capture_rate_latency_and_noise():
    mc = MotionCapture(rate=50.0, noise_std=0.0)
    mc.reset()
    out = [mc.measure(k * 0.01, {"tip": np.array([k, 0.0, 0.0])})[0] for k in range(6)]
    assert out == [0, 0, 2, 2, 4, 4]
    mc = MotionCapture(rate=100.0, noise_std=0.0, latency=0.02)
    mc.reset()
    out = [mc.measure(k * 0.01, {"tip": np.array([k, 0.0, 0.0])})[0] for k in range(6)]
    assert out == [0, 0, 0, 1, 2, 3]
    mc = MotionCapture(noise_std=0.3e-3, seed=1)
    mc.reset()
    e = np.array([mc.measure(k * 0.01, {"tip": np.zeros(3)}) for k in range(3000)])
    assert np.std(e) == pytest.approx(0.3e-3, rel=0.05)


def test_tacho_and_state_and_missing_output():
    assert np.allclose(Tachometer().measure(0, {"qd": np.array([1.0, 2.0])}), [1, 2])
    assert np.allclose(StateSensor().measure(0, {"x": np.arange(4.0)}), np.arange(4))
    with pytest.raises(FlexarmError, match="tip"):
        MotionCapture().measure(0, {})


def test_strain_noise_scales_with_the_amplifier_range():
    assert StrainGauge().noise_std == pytest.approx(0.002)
    assert StrainGauge(volts_per_microstrain=0.0005).noise_std == pytest.approx(0.0002)
    assert StrainGauge(noise_std=0.01).noise_std == 0.01


def test_encoder_gear_ratio_per_joint():
    """Encoders on motor shafts with different gears: the joint resolution of each is
    2 pi / (4000 n_i), and a mismatch with the number of joints is a clear error."""
    enc = Encoder(gear_ratio=[1.0, 50.0, 100.0])
    r = 2 * np.pi / 4000 / np.array([1.0, 50.0, 100.0])
    assert enc.resolution == pytest.approx(r)
    q = np.array([0.123456, 0.123456, 0.123456])
    y = enc.measure(0.0, {"q": q})
    assert np.all(np.abs(y - q) <= r / 2 + 1e-15)
    assert abs(y[2] - q[2]) < abs(y[0] - q[0])
    with pytest.raises(FlexarmError, match="3 gear ratios for 2 joints"):
        enc.measure(0.0, {"q": q[:2]})
    for bad in (0.0, [1.0, -2.0], [[1.0]], float("nan")):
        with pytest.raises(FlexarmError, match="gear_ratio"):
            Encoder(gear_ratio=bad)
