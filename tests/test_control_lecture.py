"""The lecture's numerical examples on the planar-2link presets (lecture, "Regulation with
joint PD + feedforward" and "Joint trajectory tracking", numerical results)."""

import numpy as np
import pytest

from flexarm.control import (
    JointTrackingController,
    PDGravityRegulator,
    check_regulation_gains,
    desired_deflection,
    gravity_gradient_bound,
)
from flexarm.dynamics import load_model
from flexarm.dynamics.statics import gravity_jacobian
from flexarm.sim.loop import run_loop
from flexarm.sim.sensors import Encoder, StateSensor, Tachometer
from flexarm.sim.simulator import ArmSimulator
from flexarm.trajectory import CycloidalTrajectory


def _model(name):
    return load_model(name)


def _plant(model):
    return ArmSimulator(model)


def test_pd_gravity_regulation_vertical_planar_2link():
    m = _model("planar-2link")
    th0, th_d = np.radians([-90.0, 0.0]), np.radians([-45.0, 0.0])
    kp, kd = np.array([18.0, 18.0]), np.array([10.0, 2.0])
    d_d = desired_deflection(m, th_d)
    # delta_d = -K^-1 g_delta(theta_d) (nonlinear: K d + g_d(theta_d, d) = 0)
    g = m.gravity_forces(np.r_[th_d, d_d])
    assert np.allclose(m.stiffness @ d_d + g[2:], 0, atol=1e-9)
    reg = PDGravityRegulator(m, th_d, kp, kd)
    x0 = np.r_[th0, m.static_deflection(th0), np.zeros(m.nq)]
    # the lecture simulates in continuous time; a light hub (J = 0.01 kg m^2) and K_D = 10
    # need a fast loop (K_D T / J_hub < 1): T = 1 ms
    log = run_loop(_plant(m), reg, 10.0, sensors=[Encoder(), Tachometer()], x0=x0, period=1e-3)
    enc = Encoder().resolution
    assert np.max(np.abs(log.q[-1] - th_d)) < 3 * enc
    assert np.max(np.abs(log.delta[-1] - d_d)) < 1e-2 * np.max(np.abs(d_d)) + 1e-6
    assert np.max(np.abs(log.qd[-1])) < 1e-2


def test_gravity_bound_planar_2link_and_gain_condition():
    m = _model("planar-2link")
    b = gravity_gradient_bound(m, n_samples=60, seed=0)
    assert 0 < b.alpha0 <= b.alpha
    ok, lam = check_regulation_gains(m, [18.0, 18.0], b.alpha)
    # lambda_min(diag(K_P, K)) is K_P: the smallest modal stiffness, (2 pi 1.4 Hz)^2 = 77
    # (unit modal mass), lies above 18
    assert np.min(np.linalg.eigvalsh(m.stiffness)) == pytest.approx((2 * np.pi * 1.4) ** 2,
                                                                     rel=1e-3)
    assert lam == 18.0
    # the full model's bound carries gravity's geometric stiffness (axial loads on the
    # axial shortening), largest on link 2's stiff second mode: far above K_P
    G = gravity_jacobian(m, np.r_[-np.pi / 2, 0.0, np.zeros(m.n_modes)])
    assert G[-1, -1] > 100.0 and b.alpha > 100.0 and not ok
    # the lecture's small-deformation gravity (g_delta = g_delta(theta)): alpha = 24 for the
    # preset's masses, still above 18 (the lecture's arm has alpha ~ 17)
    small = gravity_gradient_bound(m, n_samples=60, seed=0, small_deformation=True)
    assert small.alpha == pytest.approx(24.0, abs=0.5)
    assert not check_regulation_gains(m, [18.0, 18.0], small.alpha)[0]
    assert check_regulation_gains(m, [25.0, 25.0], small.alpha)[0]


def _link2_tip_angle(m, q):
    """y_t2 = theta_2 + w_2(l_2)/l_2 (lecture), from link 2's frame and tip point."""
    R, r = m.link_frames(q)[1]
    length = m.description.joints[1].link.length
    p, _ = m.point_pose(q, 1, length)
    w = (R.T @ (p - r))[1]
    return q[1] + np.arctan2(w, length)


@pytest.mark.slow
@pytest.mark.parametrize("modes", [2, 3])
def test_joint_tracking_by_inversion_horizontal_planar_2link(modes):
    """The sampled-data loop (2 ms, hold compensation) on the lecture's model (two modes
    per link) and on the converged one (the preset's three)."""
    from flexarm.experiments.lecture_multilink import lecture_arm

    m = lecture_arm("planar-2link-horizontal", modes=modes)
    ref = CycloidalTrajectory([0.0, 0.0], np.radians([45.0, 45.0]), T=8.0)
    ctrl = JointTrackingController(m, ref, kp=[1.0, 4.0], kd=[2.0, 4.0])
    log = run_loop(_plant(m), ctrl, 10.0, sensors=[StateSensor()], period=0.002)
    th_d = ref.sample(log.t)[0]
    e = np.degrees(log.q - th_d)
    # the lecture: less than 0.3 deg at the second joint; on the two-mode model the
    # sampled loop stays within 0.01 deg (its hold-compensation error is O(T^2))
    assert np.max(np.abs(e[log.t > 1.0])) < (0.01 if modes == 2 else 0.3)
    yt2 = np.array([_link2_tip_angle(m, x[: m.nq]) for x in log.x])
    e_tip = np.degrees(yt2 - th_d[:, 1])
    # less than 0.3 deg tip error on the second link, and a non-minimum-phase tip: it lags
    # the joint, its error having the sign opposite to the joint's acceleration
    assert 0.02 < np.max(np.abs(e_tip)) < 0.3
    acc = ref.sample(log.t)[2][:, 1]
    moving = np.abs(acc) > 0.5 * np.max(np.abs(acc))
    frac = np.mean(np.sign(e_tip[moving]) == -np.sign(acc[moving]))
    assert frac > 0.9
