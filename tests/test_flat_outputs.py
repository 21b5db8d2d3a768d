"""Rest-to-rest motion by flat outputs: single link (lecture's algorithm) and two-link arm."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline

from flexarm.dynamics.forearm import ForearmArm
from flexarm.errors import FlexarmError
from flexarm.inversion.flat import (
    damped_flat_output,
    flat_output_coefficients,
    plan_rest_to_rest,
    simulate_rest_to_rest,
)
from flexarm.inversion.flat_two_link import plan_forearm_rest_to_rest
from flexarm.link import LinkParameters, link_modes, zero_free_point
from flexarm.trajectory.rest_to_rest import bang_bang_profile, rest_to_rest_bernstein

P = LinkParameters(length=1.0, rho=0.5, EI=1.0, J0=0.002)


@pytest.fixture(scope="module")
def m3():
    return link_modes(P, n=3)


@pytest.fixture(scope="module")
def m5():
    return link_modes(P, n=5)


def test_vandermonde_coefficients_remove_the_input_from_low_derivatives(m3):
    c = flat_output_coefficients(m3.omega, m3.dphi0, m3.J)
    # sum c_i phi_i'(0) omega_i^(2k) = -1/J (k = 0), 0 (k = 1..n-1)
    for k in range(3):
        val = np.sum(c * m3.dphi0 * m3.omega ** (2 * k))
        expected = -1.0 / m3.J if k == 0 else 0.0
        assert val == pytest.approx(expected, abs=1e-9 * m3.omega[-1] ** (2 * k) / m3.J)
    c2, gamma, d = damped_flat_output(m3.omega, np.zeros(3), m3.dphi0, m3.J)
    np.testing.assert_allclose(c2, c, rtol=1e-9)
    assert abs(gamma) < 1e-12 and np.max(np.abs(d)) < 1e-12


def test_coefficients_equal_mode_shapes_at_the_zero_free_point():
    m1 = link_modes(P, n=1)
    xs = zero_free_point(m1)
    if xs is None:
        pytest.skip("flexarm.link provides no zero-free point")
    c = flat_output_coefficients(m1.omega, m1.dphi0, m1.J)
    np.testing.assert_allclose(c, m1.phi(xs)[:, 0] / xs, rtol=1e-8)


def test_plan_polynomial_degree_and_rest_conditions(m3):
    plan = plan_rest_to_rest(m3, 0.0, np.pi / 2, 2.0)
    assert plan.profile.c.shape[0] - 1 == 4 * 3 + 3  # degree 4 n_e + 3
    assert plan.relative_degree == 8
    t = np.linspace(-0.5, 2.5, 601)
    np.testing.assert_allclose(plan.output(t), plan.y(t), atol=1e-12)  # design output = y_d
    before, after = t < 0, t > 2.0
    assert np.all(plan.tau(t[before]) == 0) and np.all(plan.tau(t[after]) == 0)
    np.testing.assert_allclose(plan.delta(t[after]), 0.0, atol=1e-12)
    np.testing.assert_allclose(plan.theta(t[after]), np.pi / 2, atol=1e-12)
    smooth = plan_rest_to_rest(m3, 0.0, np.pi / 2, 2.0, extra_smoothness=2)
    assert smooth.profile.c.shape[0] - 1 == 19  # the lecture's 19th-degree polynomial
    assert abs(smooth.tau(np.array([1e-9]))[0]) < 1e-6  # torque continuous at the start


def test_rest_to_rest_no_residual_vibration_in_designed_modes(m3):
    plan = plan_rest_to_rest(m3, 0.0, np.pi / 2, 2.0)
    chk = simulate_rest_to_rest(m3, plan, h=5e-4)
    assert np.all(chk.residual < 1e-6)
    assert chk.theta_error < 1e-6 and chk.theta_rate < 1e-6
    # follows the design state during the motion
    inside = chk.t <= 2.0
    np.testing.assert_allclose(chk.x[0, inside], plan.theta(chk.t[inside]), atol=1e-6)


def test_truncation_leaves_residual_in_unmodelled_modes(m3, m5):
    plan = plan_rest_to_rest(m3, 0.0, np.pi / 2, 0.5)  # fast slew, designed on 3 modes
    chk3 = simulate_rest_to_rest(m3, plan)
    chk5 = simulate_rest_to_rest(m5, plan)
    assert np.all(chk5.residual[:3] < 1e-6)  # designed modes still at rest
    spill = chk5.residual[3:]
    assert np.all(spill > 1e-6) and np.all(spill < 1e-2)  # nonzero but small
    assert np.all(spill > 100 * np.max(chk3.residual))


def test_damped_flat_output_gives_rest_to_rest_on_damped_link():
    md = link_modes(LinkParameters(length=1.0, rho=0.5, EI=1.0, J0=0.002, damping=0.03), n=3)
    plan = plan_rest_to_rest(md, 0.0, np.pi / 2, 1.5)
    assert abs(plan.gamma) > 0 and np.all(plan.d != 0)
    t = np.linspace(0, 1.5, 301)
    np.testing.assert_allclose(plan.output(t), plan.y(t), atol=1e-10)
    chk = simulate_rest_to_rest(md, plan)
    assert np.all(chk.residual < 1e-6) and chk.theta_error < 1e-6


def test_bang_bang_profile(m3):
    y = bang_bang_profile(0.0, 1.0, 2.0, n_cont=6, ramp=0.1)
    assert y(0.0) == pytest.approx(0.0) and y(2.0) == pytest.approx(1.0)
    tt = np.linspace(0.0, 2.0, 2001)
    for k in range(1, 9):
        scale = np.max(np.abs(y.derivative(k)(tt)))
        assert abs(y.derivative(k)(0.0)) < 1e-9 * scale
        assert abs(y.derivative(k)(2.0)) < 1e-8 * scale
    acc = y.derivative(2)
    assert acc(0.5) > 0 and acc(1.5) < 0 and acc(0.5) == pytest.approx(-acc(1.5))
    plan = plan_rest_to_rest(m3, 0.0, np.pi / 2, 2.0, profile="bang-bang")
    chk = simulate_rest_to_rest(m3, plan)
    assert np.all(chk.residual < 1e-6)
    poly = plan_rest_to_rest(m3, 0.0, np.pi / 2, 2.0)
    t = np.linspace(0, 2, 801)
    assert np.max(np.abs(plan.tau(t))) < np.max(np.abs(poly.tau(t)))  # lower peak torque


def test_clamped_joint_pd_is_pure_feedforward_on_the_plan(m3):
    # on the design model the state follows the plan, so the clamped-joint PD of
    # simulate_rest_to_rest adds nothing: the response equals the open-loop one
    plan = plan_rest_to_rest(m3, 0.0, 1.0, 1.0)
    ff = simulate_rest_to_rest(m3, plan, t_after=0.5)
    pd = simulate_rest_to_rest(m3, plan, t_after=0.5, kp=5.0, kd=0.5)
    np.testing.assert_allclose(pd.x, ff.x, atol=1e-9)
    inside = pd.t <= 1.0
    np.testing.assert_allclose(pd.x[:, inside], plan.state(pd.t[inside]), atol=1e-6)


def test_user_errors(m3):
    with pytest.raises(FlexarmError, match="distinct"):
        flat_output_coefficients([10.0, 10.0], [1.0, 2.0], 1.0)
    with pytest.raises(FlexarmError, match="profile"):
        plan_rest_to_rest(m3, profile="triangle")
    with pytest.raises(FlexarmError, match="n_modes"):
        plan_rest_to_rest(m3, n_modes=4)
    with pytest.raises(FlexarmError, match="ramp"):
        bang_bang_profile(0.0, 1.0, 1.0, 3, ramp=0.4)
    assert rest_to_rest_bernstein(0.0, 1.0, 1.0, 5).c.shape[0] == 12


@pytest.fixture(scope="module")
def forearm_plan():
    arm = ForearmArm()
    return arm, plan_forearm_rest_to_rest(arm, (0.0, 0.0), (np.pi / 2, np.pi / 2), 2.0)


def test_forearm_flat_outputs_reproduce_the_deflection_equation(forearm_plan):
    arm, plan = forearm_plan
    assert arm.omega / (2 * np.pi) == pytest.approx(4.7, abs=0.05)
    assert plan.profiles[0].c.shape[0] - 1 == 11  # 11th-order polynomials
    t = np.linspace(0.0, 2.0, 401)
    assert plan.deflection_residual(t) < 1e-9
    q_end = plan.q(np.array([2.0]))[:, 0]
    np.testing.assert_allclose(q_end, [np.pi / 2, np.pi / 2, 0.0], atol=1e-12)
    assert np.max(np.abs(plan.q(t)[2])) > 1e-3  # the forearm does deflect on the way


def test_forearm_rest_to_rest_on_the_nonlinear_model(forearm_plan):
    arm, plan = forearm_plan
    tg = np.linspace(0.0, 2.0, 2001)
    sp = CubicSpline(tg, plan.tau(tg), axis=1)

    def f(t, x):
        tau = sp(t) if t <= 2.0 else np.zeros(2)
        return np.concatenate([x[3:], arm.forward_dynamics(x[:3], x[3:], tau)])

    sol = solve_ivp(f, (0.0, 3.0), np.zeros(6), method="DOP853", rtol=1e-10, atol=1e-12,
                    dense_output=True)
    X = sol.sol(np.linspace(2.0, 3.0, 51))
    np.testing.assert_allclose(X[0], np.pi / 2, atol=1e-6)
    np.testing.assert_allclose(X[1], np.pi / 2, atol=1e-6)
    assert np.max(np.abs(X[2])) < 1e-6 and np.max(np.abs(X[3:])) < 1e-6


def test_forearm_damped_is_refused():
    with pytest.raises(FlexarmError, match="undamped"):
        plan_forearm_rest_to_rest(ForearmArm(zeta=0.01))


def test_clamped_pd_corrects_a_model_mismatch(m3):
    plan = plan_rest_to_rest(m3, 0.0, np.pi / 2, 2.0, extra_smoothness=2)
    nominal = simulate_rest_to_rest(m3, plan, kp=20.0, kd=2.0)
    assert np.all(nominal.residual < 1e-6) and nominal.tip_error < 1e-6  # PD idle on plan
    heavy = link_modes(LinkParameters(length=1.0, rho=0.5, EI=1.0, J0=0.02), n=5)
    ff = simulate_rest_to_rest(heavy, plan, t_after=2.0)
    pd = simulate_rest_to_rest(heavy, plan, t_after=2.0, kp=20.0, kd=2.0)
    assert ff.theta_error > 0.05  # feedforward alone misses by about 0.15 rad
    assert pd.theta_error < 0.1 * ff.theta_error
    assert pd.tip_error < 0.2 * ff.tip_error


def test_flat_output_has_no_zero_dynamics_and_matches_stable_inversion(m3):
    import control

    from flexarm.inversion.stable_inversion import stable_inversion
    from flexarm.link import state_space

    plan = plan_rest_to_rest(m3, 0.0, np.pi / 2, 2.0)
    sys = state_space(m3, ("tip",))
    C = np.concatenate([[1.0], plan.c, np.zeros(4)])[None, :]
    flat = control.ss(sys.A, sys.B, C, 0)
    t = np.arange(0.0, 2.0 + 5e-4, 1e-3)
    Y = np.vstack([plan.y(t, k) for k in range(9)])
    res = stable_inversion(flat, t, Y)
    assert res.normal_form.r == (8,) and res.normal_form.zeros.size == 0
    assert res.pre == 0 and res.post == 0  # nothing non-causal about a flat output
    np.testing.assert_allclose(res.u[0], plan.tau(res.t), atol=1e-9 * np.max(np.abs(res.u)))
    np.testing.assert_allclose(res.x, plan.state(res.t), atol=1e-9)
