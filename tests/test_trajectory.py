"""Circle of the paper (section 3), rest-to-rest polynomials, via points."""

import numpy as np
import pytest

from flexarm.errors import FlexarmError
from flexarm.trajectory import (
    CircleTrajectory,
    CycloidalTrajectory,
    IKJointTrajectory,
    PolynomialTrajectory,
    ViaPointTrajectory,
    blend_coefficients,
    forward_kinematics,
)


def _num_derivs(traj, t, h=1e-5):
    p0 = traj.sample(t)[0]
    pp, pm = traj.sample(t + h)[0], traj.sample(t - h)[0]
    return (pp - pm) / (2 * h), (pp - 2 * p0 + pm) / h**2


def test_paper_circle_geometry():
    c = CircleTrajectory()
    t = np.linspace(0, c.period, 400)
    p = c.sample(t)[0]
    assert np.allclose(p[:, 1], 0.8)
    assert np.allclose(np.hypot(p[:, 0], p[:, 2] - 0.5), 0.15)
    assert np.allclose(p[0], [0.15, 0.8, 0.5])
    assert c.period == pytest.approx(2 * np.pi / 1.25)


@pytest.mark.parametrize("ramp", [0.0, 2.0])
def test_circle_analytic_derivatives(ramp):
    c = CircleTrajectory(ramp_time=ramp)
    for t in (0.3, 1.7, 4.2):
        _, v, a = c.sample(t)
        vn, an = _num_derivs(c, t)
        assert np.allclose(v, vn, atol=1e-7)
        assert np.allclose(a, an, atol=1e-4)
        h = 1e-5
        jn = (c.sample(t + h)[2] - c.sample(t - h)[2]) / (2 * h)
        assert np.allclose(c.jerk(t), jn, atol=1e-5)


def test_circle_starts_from_rest_with_ramp_and_steps_without():
    _, v0, _ = CircleTrajectory().sample(0.0)
    assert np.linalg.norm(v0) == pytest.approx(0.15 * 1.25)
    c = CircleTrajectory(ramp_time=2.0)
    _, v, a = c.sample(0.0)
    assert np.allclose(v, 0) and np.allclose(a, 0)
    assert c.phase(5.0)[1] == pytest.approx(1.25)


def test_ik_joint_trajectory_traces_circle():
    c = CircleTrajectory()
    qt = IKJointTrajectory(c)
    t = np.linspace(0, 5, 50)
    q, qd, qdd = qt.sample(t)
    assert np.max(np.linalg.norm(forward_kinematics(q) - c.sample(t)[0], axis=1)) < 1e-9
    qdn, qddn = _num_derivs(qt, 1.3)
    assert np.allclose(qt.sample(1.3)[1], qdn, atol=1e-6)
    assert np.allclose(qt.sample(1.3)[2], qddn, atol=1e-3)


def test_unreachable_circle_rejected():
    with pytest.raises(FlexarmError, match="unreachable"):
        IKJointTrajectory(CircleTrajectory(centre=(0, 1.2, 0.5)))


@pytest.mark.parametrize("degree", [1, 3, 5, 7, 9])
def test_rest_to_rest_polynomial_boundary_conditions(degree):
    c = blend_coefficients(degree)
    from numpy.polynomial import polynomial as P
    assert P.polyval(0, c) == pytest.approx(0) and P.polyval(1, c) == pytest.approx(1)
    k = (degree - 1) // 2
    for i in range(1, k + 1):
        d = P.polyder(c, i)
        assert abs(P.polyval(0, d)) < 1e-9 and abs(P.polyval(1, d)) < 1e-9
    assert len(c) == degree + 1


def test_quintic_coefficients_and_trajectory():
    assert np.allclose(blend_coefficients(5), [0, 0, 0, 10, -15, 6])
    tr = PolynomialTrajectory([0, 1], [1, -1], T=2.0, degree=7, t0=1.0)
    p, v, a = tr.sample(np.array([0.0, 1.0, 2.0, 3.0, 4.0]))
    assert np.allclose(p[0], [0, 1]) and np.allclose(p[-1], [1, -1])
    assert np.allclose(p[2], [0.5, 0.0])
    assert np.allclose(v[[0, 1, 3, 4]], 0) and np.allclose(a[[0, 1, 3, 4]], 0)
    vn, an = _num_derivs(tr, 1.6)
    assert np.allclose(tr.sample(1.6)[1], vn, atol=1e-6)


@pytest.mark.parametrize("bad", [0, 2, 4, -1, 2.5])
def test_even_degree_rejected(bad):
    with pytest.raises(FlexarmError, match="odd"):
        blend_coefficients(bad)


def test_cycloidal_rest_to_rest():
    tr = CycloidalTrajectory([0, 0], np.radians([45, 45]), T=8.0)
    p, v, a = tr.sample(np.array([0.0, 4.0, 8.0, 9.0]))
    assert np.allclose(p[-1], np.radians(45)) and np.allclose(p[1], np.radians(22.5))
    assert np.allclose(v[[0, 2, 3]], 0) and np.allclose(a[[0, 2, 3]], 0, atol=1e-12)
    vn, an = _num_derivs(tr, 2.5)
    assert np.allclose(tr.sample(2.5)[2], an, atol=1e-4)


@pytest.mark.parametrize("method", ["rest", "spline"])
def test_via_points(method):
    times = [0, 1, 2.5, 4]
    pts = [[0, 0], [1, 2], [0.5, 1], [2, 0]]
    tr = ViaPointTrajectory(times, pts, method=method)
    p, v, a = tr.sample(np.asarray(times, float))
    assert np.allclose(p, pts, atol=1e-9)
    assert np.allclose(v[[0, -1]], 0, atol=1e-9) and np.allclose(a[[0, -1]], 0, atol=1e-7)
    if method == "rest":
        assert np.allclose(v, 0, atol=1e-12)
    vn, _ = _num_derivs(tr, 1.7)
    assert np.allclose(tr.sample(1.7)[1], vn, atol=1e-5)
    assert np.allclose(tr.sample(10.0)[0], pts[-1])


def test_via_points_errors():
    with pytest.raises(FlexarmError, match="increasing"):
        ViaPointTrajectory([0, 2, 1], [[0], [1], [2]])
    with pytest.raises(FlexarmError, match="method"):
        ViaPointTrajectory([0, 1], [[0], [1]], method="cubic")


def test_delayed_trajectory_rests_then_follows():
    from flexarm.trajectory import DelayedTrajectory
    c = CircleTrajectory()
    d = DelayedTrajectory(c, 1.0)
    p, v, a = d.sample(np.array([0.0, 0.5, 1.0, 2.0]))
    assert np.allclose(p[:3], c.sample(0.0)[0]) and np.allclose(v[:2], 0)
    assert np.allclose(p[3], c.sample(1.0)[0]) and np.allclose(v[3], c.sample(1.0)[1])
    with pytest.raises(FlexarmError, match="t_start"):
        DelayedTrajectory(c, -1)


@pytest.mark.parametrize("ramp", [0.1, 0.25, 0.4])
def test_start_excitation_is_the_residual_vibration_of_an_undamped_mode(ramp):
    """Drive x'' + w^2 x = phi''(t) (an undamped mode forced by the circle's angular
    acceleration): after the ramp its free-vibration amplitude, relative to a rate step's
    (omega / w), is what start_excitation returns."""
    from scipy.integrate import solve_ivp

    c = CircleTrajectory(ramp_time=ramp)
    f = 2.9
    w = 2 * np.pi * f

    def rhs(t, x):
        return [x[1], c.phase(t)[2] - w**2 * x[0]]

    sol = solve_ivp(rhs, (0.0, ramp), [0.0, 0.0], rtol=1e-10, atol=1e-13, max_step=ramp / 200)
    x, v = sol.y[:, -1]
    amp = np.hypot(x, v / w)
    assert amp / (c.omega / w) == pytest.approx(c.start_excitation(f), rel=1e-4)


def test_rest_to_rest_representations_are_one_polynomial():
    """Power basis (stable inversion), Bernstein form (flat outputs) and the blend of
    PolynomialTrajectory are the same rest-to-rest polynomial."""
    from flexarm.trajectory import (
        profile_values,
        rest_to_rest_bernstein,
        rest_to_rest_derivatives,
        rest_to_rest_polynomial,
    )

    y0, yf, T, n = 0.2, 1.4, 2.0, 4
    t = np.linspace(-0.5, 2.5, 61)
    Y = rest_to_rest_derivatives(y0, yf, T, t, 2, n)
    bp = rest_to_rest_bernstein(y0, yf, T, n)
    assert bp.c.shape[0] - 1 == 2 * n + 1 == len(rest_to_rest_polynomial(y0, yf, T, n)) - 1
    for k in range(3):
        assert profile_values([bp], T, t, k)[0] == pytest.approx(Y[k], abs=1e-9)
    tr = PolynomialTrajectory([y0], [yf], T, degree=2 * n + 1)
    assert tr.sample(t)[0][:, 0] == pytest.approx(Y[0], abs=1e-12)
    # held at the end values outside [0, T]
    assert np.all(Y[1:, (t < 0) | (t > T)] == 0) and Y[0, -1] == pytest.approx(yf)


def test_bang_bang_acceleration_is_zero_mean_and_moves_a_t2_over_4():
    from flexarm.trajectory import bang_bang_acceleration

    a, T = 2.0, 0.5
    f = bang_bang_acceleration(a, T, t_start=0.1)
    t = np.linspace(0.0, 1.0, 100001)
    acc = f(t)
    assert set(np.unique(acc)) == {-a, 0.0, a}
    vel = np.cumsum(acc) * (t[1] - t[0])
    assert abs(vel[-1]) < 1e-3 and np.sum(vel) * (t[1] - t[0]) == pytest.approx(a * T**2 / 4,
                                                                                 rel=1e-3)


def test_sampled_trajectory_is_a_trajectory():
    from flexarm.trajectory import SampledTrajectory, Trajectory

    tr = SampledTrajectory(np.linspace(0, 1, 11), np.linspace(0, 1, 11)[:, None] ** 2)
    assert isinstance(tr, Trajectory)
    assert tr.sample(2.0)[0] == pytest.approx([1.0])  # end value held
