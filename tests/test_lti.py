"""State-space helpers (flexarm.lti): matrices, steady states, the Schur/Sylvester split and
the linear simulations, checked against closed forms and python-control."""

import control
import numpy as np
import pytest
import scipy.signal

from flexarm.errors import FlexarmError
from flexarm.lti import (
    abcd,
    bounded_response,
    discrete_response,
    freqresp,
    schur_split,
    second_order_system,
    simulate_exact,
    steady_state,
    strictly_proper_abc,
)


def test_abcd_takes_statespace_transfer_function_tuple_and_to_statespace():
    g = control.tf([1.0], [1.0, 2.0, 5.0])
    A, B, C, D, dt = abcd(g)
    assert A.shape == (2, 2) and dt == 0.0
    # the matrices realise g: C (sI - A)^-1 B + D at s = 1j
    s = 1j
    assert (C @ np.linalg.solve(s * np.eye(2) - A, B) + D)[0, 0] == pytest.approx(
        1.0 / (s * s + 2 * s + 5))
    d = control.c2d(control.ss(g), 0.01)
    assert abcd(d).dt == 0.01
    m = abcd((np.eye(2), np.ones((2, 1)), np.ones((1, 2)), None, 0.1))
    assert m.D.shape == (1, 1) and m.D[0, 0] == 0.0 and m.dt == 0.1

    class Model:
        def to_statespace(self):
            return control.ss(-1.0, 1.0, 1.0, 0.0)

    assert abcd(Model()).A[0, 0] == -1.0
    with pytest.raises(FlexarmError, match="inconsistent shapes"):
        abcd((np.eye(2), np.ones((3, 1)), np.ones((1, 2)), None))
    with pytest.raises(FlexarmError, match="StateSpace"):
        abcd("not a system")


def test_strictly_proper_abc_refuses_feedthrough_and_discrete():
    assert strictly_proper_abc(control.ss(-1.0, 1.0, 1.0, 0.0), "test")[0][0, 0] == -1.0
    with pytest.raises(FlexarmError, match="strictly proper"):
        strictly_proper_abc(control.ss(-1.0, 1.0, 1.0, 1.0), "test")
    with pytest.raises(FlexarmError, match="continuous"):
        strictly_proper_abc(control.ss(0.5, 1.0, 1.0, 0.0, 0.1), "test")


def test_steady_state_and_frequency_response():
    sys = control.ss([[-2.0, 1.0], [0.0, -3.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.5]])
    x = steady_state(sys, [2.0])
    assert np.asarray(sys.A) @ x + np.asarray(sys.B)[:, 0] * 2.0 == pytest.approx(0.0)
    sd = control.c2d(sys, 0.1)
    xd = steady_state(sd, [2.0])
    assert np.asarray(sd.A) @ xd + np.asarray(sd.B)[:, 0] * 2.0 == pytest.approx(xd)
    w = np.array([0.1, 1.0, 10.0])
    H = freqresp(sys, w)
    ref = np.asarray(control.frequency_response(sys, w).complex).reshape(-1)
    assert H.shape == (3, 1, 1) and H[:, 0, 0] == pytest.approx(ref)


def test_second_order_system_is_the_mass_spring_damper():
    # m x'' + d x' + k x = u, y = x: G(s) = 1 / (m s^2 + d s + k)
    m, d, k = 2.0, 0.3, 50.0
    sys = second_order_system([[m]], [[d]], [[k]], [[1.0]], [[1.0]])
    s = 2j
    G = freqresp(sys, [2.0])[0, 0, 0]
    assert G == pytest.approx(1.0 / (m * s * s + d * s + k))
    assert np.sort(np.linalg.eigvals(np.asarray(sys.A))) == pytest.approx(
        np.sort(np.roots([m, d, k])))


def test_schur_split_separates_stable_and_antistable_parts():
    rng = np.random.default_rng(0)
    V = rng.standard_normal((4, 4))
    A = V @ np.diag([-1.0, -3.0, 2.0, 0.0]) @ np.linalg.inv(V)
    lhp = schur_split(A)  # strict: the eigenvalue 0 is antistable
    assert lhp.n_stable == 2
    assert np.sort(np.linalg.eigvals(lhp.T11).real) == pytest.approx([-3.0, -1.0])
    assert np.sort(np.linalg.eigvals(lhp.T22).real) == pytest.approx([0.0, 2.0], abs=1e-9)
    marginal = schur_split(A, tol=1e-9)  # Re <= tol: 0 counts as stable
    assert marginal.n_stable == 3
    # the bases span invariant subspaces: A Vs = Vs T11, A Vu = Vu T22
    assert A @ lhp.stable_basis == pytest.approx(lhp.stable_basis @ lhp.T11)
    assert A @ lhp.antistable_basis == pytest.approx(lhp.antistable_basis @ lhp.T22)


def test_simulate_exact_is_exact_for_cubic_inputs():
    # x' = -x + u with u = t^3: exact solution from x(0) = 0
    sys = control.ss(-1.0, 1.0, 1.0, 0.0)
    t = np.linspace(0.0, 2.0, 21)
    X, y = simulate_exact(sys, t, t**3, [0.0], 3 * t**2)
    exact = t**3 - 3 * t**2 + 6 * t - 6 + 6 * np.exp(-t)
    assert y[0] == pytest.approx(exact, abs=1e-12)
    with pytest.raises(FlexarmError, match="uniformly"):
        simulate_exact(sys, np.array([0.0, 1.0, 3.0]), np.zeros(3), [0.0])


def test_bounded_response_anticipates_a_step_through_an_unstable_pole():
    # H(s) = 1/(s - a): the bounded response to a unit step at t = 1 is
    # -(1/a) exp(a (t - 1)) before it and -1/a after it (pre-actuation)
    a = 4.0
    t = np.linspace(0.0, 2.0, 20001)
    r = (t >= 1.0).astype(float)[:, None]
    u = bounded_response(control.ss(a, 1.0, 1.0, 0.0), t, r)[:, 0]
    before = t < 0.9
    assert u[before] == pytest.approx(-np.exp(a * (t[before] - 1.0)) / a, abs=1e-3)
    assert u[t > 1.1] == pytest.approx(-1.0 / a, abs=1e-6)


def test_discrete_response_starts_in_the_steady_state():
    sd = control.c2d(control.ss([[-1.0, 0.5], [0.0, -2.0]], [[0.0], [1.0]], [[1.0, 1.0]],
                                [[0.0]]), 0.05)
    A, B, C, D, _ = abcd(sd)
    u = np.r_[np.full(10, 2.0), np.linspace(2.0, 3.0, 30)][:, None]
    y = discrete_response((A, B, C, D), u)
    x0 = steady_state(sd, u[0])
    _, ref, _ = scipy.signal.dlsim((A, B, C, D, 0.05), u, x0=x0)
    assert y == pytest.approx(ref)
    assert y[:10, 0] == pytest.approx(np.full(10, (C @ x0)[0]))  # constant while u is
