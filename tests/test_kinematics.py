"""Paper eq. (3.12)/(3.13): forward and inverse kinematics, Jacobian."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flexarm.errors import FlexarmError
from flexarm.trajectory import A1, A2, forward_kinematics, inverse_kinematics, jacobian, joint_rates


def test_dh_table_lengths():
    assert (A1, A2) == (0.569, 0.57)


def test_fk_matches_appendix_a3_transform():
    # 0T3 = 0T1 1T2 2T3 from the DH table (paper section 3), last column = eq. (3.12)
    q = np.array([0.3, 0.7, -1.1])
    c, s = np.cos, np.sin

    def T(th, d, alpha, a):
        return np.array([[c(th), -s(th) * c(alpha), s(th) * s(alpha), a * c(th)],
                         [s(th), c(th) * c(alpha), -c(th) * s(alpha), a * s(th)],
                         [0, s(alpha), c(alpha), d], [0, 0, 0, 1]])

    T03 = T(q[0], 0, np.pi / 2, 0) @ T(q[1], 0, 0, A1) @ T(q[2], 0, 0, A2)
    assert np.allclose(T03[:3, 3], forward_kinematics(q), atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(st.floats(-3.0, 3.0), st.floats(-1.5, 1.5), st.floats(0.05, 3.0),
       st.sampled_from(["up", "down"]))
def test_ik_fk_round_trip(t1, t2, t3abs, elbow):
    q = np.array([t1, t2, -t3abs if elbow == "up" else t3abs])
    p = forward_kinematics(q)
    if np.hypot(p[0], p[1]) < 1e-3:
        return
    q2 = inverse_kinematics(p, elbow=elbow)
    assert np.linalg.norm(forward_kinematics(q2) - p) < 1e-9


def test_ik_workspace_grid_round_trip_and_branches():
    rng = np.random.default_rng(1)
    d = rng.normal(size=(2000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    r = rng.uniform(0.01, A1 + A2 - 1e-6, size=2000)
    P = d * r[:, None]
    for elbow in ("up", "down"):
        Q = inverse_kinematics(P, elbow=elbow)
        assert np.max(np.linalg.norm(forward_kinematics(Q) - P, axis=1)) < 1e-9
        assert np.all(Q[:, 2] <= 0) if elbow == "up" else np.all(Q[:, 2] >= 0)


def test_ik_paper_circle_start_elbow_up_is_above_line():
    q = inverse_kinematics([0.15, 0.8, 0.5])
    elbow_z = A1 * np.sin(q[1])
    # the elbow lies above the shoulder-tip line for "up"
    assert elbow_z > 0.5 * A1 / np.linalg.norm([0.15, 0.8, 0.5])
    assert q[2] < 0


@pytest.mark.parametrize("p", [[1.2, 0, 0], [0, 0, 1.14], [0.0005, 0, 0]])
def test_unreachable_target_raises_clear_error(p):
    with pytest.raises(FlexarmError, match="unreachable"):
        inverse_kinematics(p)


def test_bad_elbow_and_shape():
    with pytest.raises(FlexarmError, match="elbow"):
        inverse_kinematics([0.5, 0.5, 0.5], elbow="left")
    with pytest.raises(FlexarmError, match="3 coordinates"):
        inverse_kinematics([0.5, 0.5])


def test_jacobian_matches_finite_differences():
    q = np.array([0.4, 0.5, -0.9])
    J = jacobian(q)
    h = 1e-6
    Jn = np.column_stack([(forward_kinematics(q + h * e) - forward_kinematics(q - h * e)) / (2 * h)
                          for e in np.eye(3)])
    assert np.allclose(J, Jn, atol=1e-8)
    v = np.array([0.01, -0.02, 0.03])
    assert np.allclose(J @ joint_rates(q, v), v)


def test_singularity_raises():
    with pytest.raises(FlexarmError, match="singularity"):
        joint_rates([0.0, 0.3, 0.0], [0.0, 0.0, 0.1])
