"""Output regulation (Francis equations): worked example and the link's tip tracking."""

import control
import numpy as np
import pytest
import scipy.linalg as sla

from flexarm.control import RegulatorController
from flexarm.errors import FlexarmError
from flexarm.inversion.output_regulation import (
    Exosystem,
    exo_exponential,
    exo_polynomial,
    exo_ramp,
    exo_sinusoid,
    exo_step,
    regulator_gain,
    solve_regulator_equations,
    stack_exosystems,
    sum_exosystems,
)
from flexarm.inversion.stable_inversion import exponential_trajectory, stable_inversion
from flexarm.link import LinkParameters, link_modes, state_space, transfer_zeros

WORKED = control.ss([[0.0, 1.0], [0.0, -2.0]], [[0.0], [1.0]], [[-1.0, 1.0]], [[0.0]])


@pytest.mark.parametrize("alpha", [0.5, 1.0, 2.0, 3.0, 7.5])
def test_worked_example_regulator_solution(alpha):
    exo = exo_exponential(alpha)
    np.testing.assert_allclose(exo.S, np.diag([0.0, -alpha]))
    np.testing.assert_allclose(exo.Q, [[-1.0, 1.0]])
    sol = solve_regulator_equations(WORKED, exo)
    Pi = np.array([[-1.0, 1.0 / (alpha + 1)], [0.0, -alpha / (alpha + 1)]])
    Gamma = np.array([[0.0, alpha * (alpha - 2) / (alpha + 1)]])
    np.testing.assert_allclose(sol.Pi, Pi, atol=1e-8, rtol=0)
    np.testing.assert_allclose(sol.Gamma, Gamma, atol=1e-8, rtol=0)
    assert sol.residual < 1e-10


@pytest.mark.parametrize("alpha", [0.5, 3.0])
def test_regulator_and_time_domain_forms_agree(alpha):
    exo = exo_exponential(alpha)
    sol = solve_regulator_equations(WORKED, exo)
    h = 2e-3
    t = np.arange(0.0, 40.0 / alpha + h / 2, h)
    res = stable_inversion(WORKED, t, exponential_trajectory(alpha, t, 1))
    # x_d(0) = Pi w(0) is the unique bounded initial state; u_d = Gamma w(t)
    np.testing.assert_allclose(sol.Pi @ exo.w0, res.x_start, atol=1e-8)
    after = (res.t >= 0) & (res.t <= 5.0)
    ud = (sol.Gamma @ exo.state(res.t[after][::50]))[0]
    np.testing.assert_allclose(ud, res.u[0, after][::50], atol=1e-8)


def test_exosystem_builders_generate_their_trajectories():
    t = np.linspace(0.0, 2.0, 9)
    np.testing.assert_allclose(exo_step(0.7).output(t)[0], 0.7)
    np.testing.assert_allclose(exo_ramp(0.5, -2.0).output(t)[0], 0.5 - 2.0 * t)
    c = [1.0, -0.5, 0.25, 0.125]
    np.testing.assert_allclose(exo_polynomial(c).output(t)[0], np.polyval(c[::-1], t), atol=1e-12)
    s = exo_sinusoid(1.5, 3.0, phase=0.4, offset=0.2)
    np.testing.assert_allclose(s.output(t)[0], 1.5 * np.sin(3.0 * t + 0.4) + 0.2, atol=1e-12)
    e = exo_exponential(2.0)
    np.testing.assert_allclose(e.output(t)[0], 1.0 - np.exp(-2.0 * t), atol=1e-12)
    both = stack_exosystems([exo_step(1.0), exo_sinusoid(1.0, 1.0)])
    assert both.output(t).shape == (2, t.size)
    tot = sum_exosystems([exo_step(1.0), exo_ramp(0.0, 1.0)])
    np.testing.assert_allclose(tot.output(t)[0], 1.0 + t, atol=1e-12)


def test_exosystem_at_transmission_zero_has_no_solution():
    growing = Exosystem([[1.0]], [[-1.0]], [1.0])  # e^t, the zero of P(s) at s = 1
    with pytest.raises(FlexarmError, match="transmission zero"):
        solve_regulator_equations(WORKED, growing)


@pytest.fixture(scope="module")
def link3():
    return link_modes(LinkParameters(length=1.0, rho=0.5, EI=1.0, J0=0.002), n=3)


def test_sinusoid_at_clamped_joint_zero_has_no_solution(link3):
    # undamped clamped-joint output: zeros on the imaginary axis (antiresonances)
    z = transfer_zeros(link3, "clamped")
    w = float(np.min(np.abs(z.imag[z.imag > 0])))
    with pytest.raises(FlexarmError, match="no solution"):
        solve_regulator_equations(state_space(link3, ("clamped",)), exo_sinusoid(1.0, w))


def _tip_error(sys, ctl, t_end=8.0, h=0.01):
    cl = ctl.closed_loop(sys)
    A, C = np.asarray(cl.A), np.asarray(cl.C)
    n = np.asarray(sys.A).shape[0]
    z = np.concatenate([np.zeros(n), ctl.exo.w0])  # arm at rest, exosystem running
    P = sla.expm(A * h)
    t = h * np.arange(int(round(t_end / h)) + 1)
    e = np.empty(t.size)
    for k in range(t.size):
        e[k] = (C @ z)[0]
        z = P @ z
    return t, e


def test_link_tip_tracks_sinusoid_by_regulation(link3):
    sys = state_space(link3, ("tip",))
    exo = exo_sinusoid(np.pi / 2, 2 * np.pi / 3)
    poles = -10.0 * (1.0 + 0.05 * np.arange(8))  # near-repeated around -10
    F = regulator_gain(sys, poles)
    ctl = RegulatorController(sys, exo, F)
    np.testing.assert_allclose(np.sort(ctl.closed_loop_poles.real), np.sort(poles), rtol=1e-3)
    t, e = _tip_error(sys, ctl)
    assert np.max(np.abs(e[t >= 5.0])) < 1e-6
    assert np.max(np.abs(e)) > 0.1  # it did start off the trajectory
    # the controller law itself: u = F (x - Pi w) + Gamma w
    x = np.linspace(-0.1, 0.1, 8)
    w = exo.state(0.3)
    u = ctl.step(0.3, {"x": x})
    np.testing.assert_allclose(u, F @ (x - ctl.Pi @ w) + ctl.Gamma @ w)
    # exact tracking from x_d(0) = Pi w(0): the output equals y_d
    np.testing.assert_allclose(
        (np.asarray(sys.C) @ ctl.Pi @ exo.state(np.linspace(0, 3, 7)))[0],
        exo.output(np.linspace(0, 3, 7))[0], atol=1e-10,
    )


def test_gains_by_ackermann_and_lqr(link3):
    sys = state_space(link3, ("tip",))
    Fa = regulator_gain(sys, [-10.0] * 8, method="acker")
    ev = np.linalg.eigvals(np.asarray(sys.A) + np.asarray(sys.B) @ Fa)
    assert np.max(np.abs(ev + 10.0)) < 1.0  # an 8-fold eigenvalue is ill-conditioned
    Fl = regulator_gain(sys, method="lqr")
    ev = np.linalg.eigvals(np.asarray(sys.A) + np.asarray(sys.B) @ Fl)
    assert np.max(ev.real) < 0
    with pytest.raises(FlexarmError, match="poles"):
        regulator_gain(sys, [-1.0] * 3)
    with pytest.raises(FlexarmError, match="not Hurwitz"):
        RegulatorController(sys, exo_step(1.0), np.zeros((1, 8)))
