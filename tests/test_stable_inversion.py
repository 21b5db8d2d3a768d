"""Stable (non-causal) inversion: the lecture's worked example and the flexible link's tip."""

import control
import numpy as np
import pytest

from flexarm.errors import FlexarmError
from flexarm.inversion.stable_inversion import (
    causal_inversion,
    exponential_trajectory,
    normal_form,
    stable_inversion,
)
from flexarm.link import LinkParameters, link_modes, state_space
from flexarm.lti import simulate_exact
from flexarm.trajectory.rest_to_rest import rest_to_rest_derivatives, rest_to_rest_polynomial

# Lecture, "Stable inversion of non-minimum phase system": P(s) = (s - 1)/(s (s + 2))
A = [[0.0, 1.0], [0.0, -2.0]]
B = [[0.0], [1.0]]
C = [[-1.0, 1.0]]
WORKED = control.ss(A, B, C, [[0.0]])


@pytest.mark.parametrize("alpha", [0.5, 1.0, 2.0, 3.0])
def test_worked_example_bounded_initial_state_and_input(alpha):
    h = 2e-3
    t = np.arange(0.0, 40.0 / alpha + h / 2, h)
    res = stable_inversion(WORKED, t, exponential_trajectory(alpha, t, 1))
    x0 = -alpha / (alpha + 1.0)
    np.testing.assert_allclose(res.x_start, [x0, x0], atol=1e-8, rtol=0)
    after = res.t >= 0.0
    tt = res.t[after]
    e = np.exp(-alpha * tt)
    np.testing.assert_allclose(res.u[0, after], alpha * (alpha - 2) / (alpha + 1) * e, atol=1e-8)
    np.testing.assert_allclose(res.x[0, after], (e - (alpha + 1)) / (alpha + 1), atol=1e-8)
    np.testing.assert_allclose(res.x[1, after], -alpha / (alpha + 1) * e, atol=1e-8)
    # pre-actuation: the antistable zero at s = 1 charges the state from rest before t = 0
    assert res.pre > 20.0
    assert np.max(np.abs(res.x0)) < 1e-10
    np.testing.assert_allclose(res.zeros_antistable, [1.0])
    # Laplace-domain form: no unstable pole in u_d(s) iff N(x(0), s) = 3 alpha/(alpha + 1),
    # i.e. x2(0) - x1(0) = 0 and 2 x1(0) + x2(0) = -3 alpha/(alpha + 1)
    x1, x2 = res.x_start
    assert abs(x2 - x1) < 1e-8
    assert abs(2 * x1 + x2 + 3 * alpha / (alpha + 1)) < 1e-8


def test_worked_example_normal_form():
    nf = normal_form(WORKED)
    assert nf.r == (1,)
    np.testing.assert_allclose(nf.zeros, [1.0])
    np.testing.assert_allclose(nf.Delta, [[1.0]])


def test_causal_inverse_of_worked_example_diverges():
    alpha = 1.0
    t = np.arange(0.0, 20.0, 1e-3)
    Y = exponential_trajectory(alpha, t, 1)
    X, _ = causal_inversion(WORKED, t, Y, x0=np.zeros(2))
    assert np.max(np.abs(X)) > 1e6  # grows like e^t
    Xb, Ub = causal_inversion(WORKED, t[:2000], Y[:, :2000], x0=[-0.5, -0.5])
    assert np.max(np.abs(Xb)) < 1.0  # from the bounded state it stays bounded (short run)


@pytest.fixture(scope="module")
def link3():
    return link_modes(LinkParameters(length=1.0, rho=0.5, EI=1.0, J0=0.002), n=3)


def test_link_tip_stable_inversion_reproduces_output(link3):
    sys = state_space(link3, ("tip",))
    T, h = 1.0, 1e-3
    t = np.arange(0.0, T + h / 2, h)
    Y = rest_to_rest_derivatives(0.0, np.pi / 2, T, t, 2, n_zero=4)
    res = stable_inversion(sys, t, Y)
    assert res.normal_form.r == (2,)
    assert res.zeros_antistable.size == 3 and res.zeros_stable.size == 3
    # apply u_d to the model from the computed initial state
    X, y = simulate_exact(sys, res.t, res.u, res.x0)
    yref = np.interp(res.t, t, Y[0], left=0.0, right=np.pi / 2)
    assert np.max(np.abs(y[0] - yref)) / (np.pi / 2) < 1e-6
    # an independent integrator (python-control, linear interpolation of u)
    resp = control.forced_response(sys, res.t, res.u[0], X0=res.x0)
    assert np.max(np.abs(resp.outputs - yref)) / (np.pi / 2) < 1e-5
    # bounded state, at rest at both ends of the extended grid
    assert np.max(np.abs(res.x)) < 10.0
    np.testing.assert_allclose(res.x[:, 0], 0.0, atol=1e-9)
    np.testing.assert_allclose(res.x[1:, -1], 0.0, atol=1e-9)
    np.testing.assert_allclose(res.x[0, -1], np.pi / 2, atol=1e-9)
    # non-causal: torque before the motion starts and after it ends
    assert np.max(np.abs(res.u[0, res.t < -0.05])) > 1e-3
    assert np.max(np.abs(res.u[0, res.t > T + 0.05])) > 1e-3


def test_link_tip_causal_inverse_diverges(link3):
    sys = state_space(link3, ("tip",))
    T, h = 1.0, 1e-3
    t = np.arange(0.0, 3.0, h)
    Y = rest_to_rest_derivatives(0.0, np.pi / 2, T, t, 2, n_zero=4)
    X, _ = causal_inversion(sys, t, Y)
    assert np.max(np.abs(X)) > 1e6  # the real zero at +15.5 rad/s blows up


def test_hand_built_lecture_model_has_the_same_tip_zeros(link3):
    # lecture's printed values for J0 = 0.002, l = 1, rho = 0.5, EI = 1 (first 3 modes)
    W2 = np.array([421.585, 3122.603, 10273.194])
    dphi = np.array([7.8259, 14.6803, 12.1284])
    phil = np.array([-2.6954, 2.3268, -2.4970])
    J = 0.002 + 0.5 / 3.0
    n = 4
    Mi = np.diag(np.concatenate([[1.0 / J], np.ones(3)]))
    K = np.diag(np.concatenate([[0.0], W2]))
    Am = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, np.zeros((n, n))]])
    Bm = np.concatenate([np.zeros(n), Mi @ np.concatenate([[1.0], dphi])])[:, None]
    Cm = np.concatenate([[1.0], phil, np.zeros(n)])[None, :]
    z_hand = np.sort_complex(normal_form(control.ss(Am, Bm, Cm, 0)).zeros)
    z_link = np.sort_complex(normal_form(state_space(link3, ("tip",))).zeros)
    np.testing.assert_allclose(z_hand, z_link, rtol=1e-3)


def test_mimo_square_system():
    # two worked-example channels mixed by an invertible input matrix
    Ab = np.kron(np.eye(2), np.array(A))
    Bb = np.kron(np.eye(2), np.array(B)) @ np.array([[1.0, 0.5], [-0.3, 1.0]])
    Cb = np.kron(np.eye(2), np.array(C))
    sys = control.ss(Ab, Bb, Cb, np.zeros((2, 2)))
    h = 1e-3
    t = np.arange(0.0, 3.0 + h / 2, h)
    Y1 = rest_to_rest_derivatives(0.0, 1.0, 2.0, t, 1, n_zero=3)
    Y2 = rest_to_rest_derivatives(0.0, -0.5, 1.5, t, 1, n_zero=3)
    res = stable_inversion(sys, t, [Y1, Y2])
    assert res.normal_form.r == (1, 1)
    X, y = simulate_exact(sys, res.t, res.u, res.x0)
    ref = np.vstack([np.interp(res.t, t, Y1[0], left=0, right=1.0),
                     np.interp(res.t, t, Y2[0], left=0, right=-0.5)])
    assert np.max(np.abs(y - ref)) < 1e-6


def test_rest_to_rest_polynomial_conditions():
    c = rest_to_rest_polynomial(0.2, 1.4, 2.0, 3)
    P = np.polynomial.Polynomial(c)
    assert P.degree() == 7
    assert P(0.0) == pytest.approx(0.2) and P(2.0) == pytest.approx(1.4)
    for k in range(1, 4):
        assert abs(P.deriv(k)(0.0)) < 1e-12 and abs(P.deriv(k)(2.0)) < 1e-10


def test_user_errors():
    t = np.linspace(0, 1, 11)
    with pytest.raises(FlexarmError, match="derivatives"):
        stable_inversion(WORKED, t, np.zeros((1, 11)))
    with pytest.raises(FlexarmError, match="uniformly"):
        stable_inversion(WORKED, np.r_[0.0, 0.1, 0.3], np.zeros((2, 3)))
    with pytest.raises(FlexarmError, match="strictly proper"):
        stable_inversion(control.ss(A, B, C, [[1.0]]), t, np.zeros((2, 11)))
    with pytest.raises(FlexarmError, match="square"):
        stable_inversion(control.ss(A, B, np.eye(2), np.zeros((2, 1))), t, np.zeros((2, 11)))
