"""FFT inversion: agreement with time-domain stable inversion, non-causal torque, iterations."""

import numpy as np
import pytest

from flexarm.dynamics.forearm import ForearmArm
from flexarm.errors import FlexarmError
from flexarm.inversion.frequency import frequency_inversion, output_transfer, torque_support
from flexarm.inversion.frequency_multilink import multilink_frequency_inversion
from flexarm.inversion.stable_inversion import stable_inversion
from flexarm.link import LinkParameters, link_modes, modal_model, output_row, state_space
from flexarm.lti import simulate_exact
from flexarm.trajectory.rest_to_rest import (
    bang_bang_acceleration,
    bang_bang_profile,
    rest_to_rest_bernstein,
    rest_to_rest_derivatives,
)


@pytest.fixture(scope="module")
def link3():
    return link_modes(LinkParameters(length=1.0, rho=0.5, EI=1.0, J0=0.002), n=3)


def _acc(T, n_zero=4):
    ydd = rest_to_rest_bernstein(0.0, np.pi / 2, T, n_zero).derivative(2)
    return lambda t: np.where((t >= 0) & (t <= T), ydd(np.clip(t, 0, T)), 0.0)


def test_frequency_and_time_domain_inversions_agree(link3):
    M, D, K, B = modal_model(link3)
    c = output_row(link3, "tip")
    T, h = 1.0, 1e-3
    t = np.arange(0.0, T + h / 2, h)
    si = stable_inversion(state_space(link3, ("tip",)), t, rest_to_rest_derivatives(
        0.0, np.pi / 2, T, t, 2, n_zero=4))
    fi = frequency_inversion(M, D, K, B, c, _acc(T), (0.0, T), n_samples=2**14)
    tau_si = np.interp(fi.t, si.t, si.u[0], left=0.0, right=0.0)
    rel = np.max(np.abs(fi.tau - tau_si)) / np.max(np.abs(tau_si))
    assert rel < 1e-4
    # the same bounded flexible state at the start of the motion
    k0 = np.argmin(np.abs(fi.t))
    x_si = np.array([np.interp(fi.t[k0], si.t, row) for row in si.x])
    np.testing.assert_allclose(fi.delta[:, k0], x_si[1:4], atol=1e-4 * np.max(np.abs(si.x[1:4])))
    np.testing.assert_allclose(fi.delta_dot[:, k0], x_si[5:8],
                               atol=1e-4 * np.max(np.abs(si.x[5:8])))


def test_bang_bang_torque_starts_before_and_ends_after(link3):
    M, D, K, B = modal_model(link3)
    c = output_row(link3, "tip")
    T = 0.5
    fi = frequency_inversion(M, D, K, B, c, bang_bang_acceleration(4 * (np.pi / 2) / T**2, T),
                             (0.0, T), n_samples=2**14)
    t0, t1 = fi.support
    assert t0 < -0.05 and t1 > T + 0.05  # pre-charging and discharging
    assert 0.7 < t1 - t0 < 1.6  # lecture: about 0.95 s for its link
    # applying it from rest reproduces the tip motion (up to the FFT's truncations)
    sys = state_space(link3, ("tip",))
    X, y = simulate_exact(sys, fi.t, fi.tau[None], np.zeros(8))
    yd = np.cumsum(np.cumsum(fi.ydd)) * (fi.t[1] - fi.t[0]) ** 2
    end = fi.t > T + 0.6
    assert np.max(np.abs(y[0, end] - np.pi / 2)) < 2e-2
    assert np.max(np.abs(y[0] - yd)) < 5e-2


def test_truncation_controls(link3):
    M, D, K, B = modal_model(link3)
    c = output_row(link3, "tip")
    acc = _acc(1.0)
    full = frequency_inversion(M, D, K, B, c, acc, (0.0, 1.0), n_samples=4096)
    cut = frequency_inversion(M, D, K, B, c, acc, (0.0, 1.0), n_samples=4096, cutoff=30.0)
    assert 0 < np.max(np.abs(full.tau - cut.tau)) < np.max(np.abs(full.tau))
    short = frequency_inversion(M, D, K, B, c, acc, (0.0, 1.0), period=1.2, n_samples=4096)
    assert np.max(np.abs(short.tau - np.interp(short.t, full.t, full.tau))) > 1e-4  # wrap-around
    zero = frequency_inversion(M, D, K, B, c, acc, (0.0, 1.0), n_samples=4096, omega0="zero")
    np.testing.assert_allclose(zero.tau, full.tau, atol=1e-9 * np.max(np.abs(full.tau)))
    with pytest.raises(FlexarmError, match="zero-mean"):
        frequency_inversion(M, D, K, B, c, lambda t: np.where((t >= 0) & (t < 1), 1.0, 0.0),
                            (0.0, 1.0), omega0="error")
    with pytest.raises(FlexarmError, match="shorter"):
        frequency_inversion(M, D, K, B, c, acc, (0.0, 1.0), period=0.5)
    padded = frequency_inversion(M, D, K, B, c, acc, (0.0, 1.0), padding=0.4, n_samples=4096)
    assert padded.period == pytest.approx(1.8)
    assert output_transfer(M, D, K, B, c).nstates == 8
    assert torque_support(np.arange(3.0), np.zeros(3)) == (0.0, 0.0)


def _profile_eval(prof, T):
    def make(k):
        def f(t):
            t = np.asarray(t, dtype=float)
            out = np.vstack([(p.derivative(k) if k else p)(np.clip(t, 0, T)) for p in prof])
            if k:
                out[:, (t < 0) | (t > T)] = 0.0
            return out
        return f
    return make(0), make(1), make(2)


def test_multilink_iteration_converges_geometrically():
    arm = ForearmArm()
    T = 1.5
    prof = [bang_bang_profile(0.0, np.pi / 2, T, 2, 0.1) for _ in range(2)]
    y, yd, ydd = _profile_eval(prof, T)
    res = multilink_frequency_inversion(arm, arm.tip_angle_matrix, y, yd, ydd, (0.0, T),
                                        n_samples=1024, max_iter=30, tol=1e-11)
    assert res.converged
    e = np.asarray(res.eom_residual)
    assert e.size >= 3
    assert np.all(e[1:] < 0.5 * e[:-1])  # at least halves each iteration
    assert e[-1] < 1e-8
    assert res.rate < 0.5
    # the output trajectory is the desired one by construction; the rigid start differs
    assert res.torque_change[0] == pytest.approx(1.0)


def test_generic_g11_equals_the_lecture_y_delta_form(link3):
    from flexarm.inversion.frequency import lecture_g11
    from flexarm.link import clamped_model

    # clamped coordinates (theta_c, delta): torque on the first equation only, B = (1, 0)
    Mc, Dc, Kc, Bc = clamped_model(link3)
    ce = link3.phiL / link3.params.length - link3.dphi0  # tip = theta_c + c_e^T delta
    c = np.concatenate([[1.0], ce])
    acc = _acc(1.0)
    fi = frequency_inversion(Mc, Dc, Kc, Bc, c, acc, (0.0, 1.0), n_samples=1024)
    M, D, K, B = modal_model(link3)
    fm = frequency_inversion(M, D, K, B, output_row(link3, "tip"), acc, (0.0, 1.0),
                             n_samples=1024)
    for k in (1, 7, 40, 200):
        g = lecture_g11(Mc, Dc, Kc, ce, fi.omega[k])
        assert fi.r[k] == pytest.approx(1.0 / g, rel=1e-9)
        assert fm.r[k] == pytest.approx(1.0 / g, rel=1e-7)  # same link, modal coordinates
    np.testing.assert_allclose(fi.tau, fm.tau, atol=1e-7 * np.max(np.abs(fm.tau)))


def test_multilink_anderson_acceleration_and_divergence_report():
    arm = ForearmArm()
    T = 1.5
    prof = [bang_bang_profile(0.0, np.pi / 2, T, 2, 0.1) for _ in range(2)]
    y, yd, ydd = _profile_eval(prof, T)
    plain = multilink_frequency_inversion(arm, arm.tip_angle_matrix, y, yd, ydd, (0.0, T),
                                          n_samples=512, tol=1e-10)
    acc = multilink_frequency_inversion(arm, arm.tip_angle_matrix, y, yd, ydd, (0.0, T),
                                        n_samples=512, tol=1e-10, anderson=3)
    assert plain.converged and acc.converged
    assert len(acc.eom_residual) <= len(plain.eom_residual)
    np.testing.assert_allclose(acc.tau, plain.tau, atol=1e-8 * np.max(np.abs(plain.tau)))
    # a 3 s-period embedding of a motion that cannot be inverted by a soft arm in 0.2 s
    soft = ForearmArm(EI2=0.5)
    fast = [bang_bang_profile(0.0, np.pi / 2, 0.2, 2, 0.1) for _ in range(2)]
    y, yd, ydd = _profile_eval(fast, 0.2)
    bad = multilink_frequency_inversion(soft, soft.tip_angle_matrix, y, yd, ydd, (0.0, 0.2),
                                        n_samples=512, max_iter=15)
    assert not bad.converged  # reported, not raised
