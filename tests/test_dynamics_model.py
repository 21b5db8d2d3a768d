"""Multi-link model: M SPD, kinetic/potential energy against independent kinematics,
forward kinematics against the paper's eq. (3.12), strains, input matrix."""

from __future__ import annotations

import numpy as np
import pytest

from flexarm.dynamics import load_model
from flexarm.robot import load_robot, parse_robot


@pytest.fixture(scope="module")
def gifu():
    return load_model("gifu-3dof")


def _bare_links_model():
    """gifu-3dof geometry with only the distributed link mass (for independent checks)."""
    d = load_robot("gifu-3dof").model_dump()
    for j in d["joints"]:
        j["hub"] = {"mass": 0.0, "inertia": [0.0, 0.0, 0.0]}
        j["counterweight"] = None
        j["motor"]["rotor_inertia"] = 0.0
        if j["link"]:
            j["link"]["payload"] = {"mass": 0.0, "inertia": [0.0, 0.0, 0.0]}
            j["link"]["modes"]["torsion"] = 0  # the reference integrates only ½ρA|ṗ|²
    # give joint 1 a tiny hub so that M stays regular
    d["joints"][0]["hub"] = {"mass": 0.0, "inertia": [0.01, 0.01, 0.01]}
    return load_model(parse_robot(d), actuator="torque")


def _strain_scaled(model, rng, strain):
    """Random modal coordinates scaled so that the largest root surface strain is ``strain``."""
    d = rng.normal(0, 1.0, model.n_modes)
    return d * strain / np.abs(model.strain_matrix @ d).max()


def test_mass_matrix_spd_along_random_states(gifu):
    """M is symmetric and positive definite over the elastic range: root strains up to 1 %
    (five times the yield strain of SUS304; the kinetic energy of the axial shortening is
    kept to second order in the deflection, see flexarm.dynamics.kernels)."""
    rng = np.random.default_rng(1)
    for _ in range(25):
        q = gifu.join(rng.uniform(-np.pi, np.pi, 3), _strain_scaled(gifu, rng, 0.01))
        M = gifu.mass_matrix(q)
        assert np.allclose(M, M.T, atol=1e-14 * np.abs(M).max())
        assert np.linalg.eigvalsh(M).min() > 0


def _energies_by_quadrature(m, q, qd):
    T_ref = 0.0
    U_ref = 0.0
    eps = 1e-6
    g = m.description.gravity_vector
    for k, ln in enumerate(m.built.links):
        x, w = np.polynomial.legendre.leggauss(40)
        x = 0.5 * ln.length * (x + 1)
        w = 0.5 * ln.length * w
        rhoA = ln.props["rhoA"]
        for xi, wi in zip(x, w):
            p, _ = m.point_pose(q, k, xi)
            v = (m.point_pose(q + eps * qd, k, xi)[0] - m.point_pose(q - eps * qd, k, xi)[0]) / (
                2 * eps)
            T_ref += 0.5 * rhoA * wi * v @ v
            U_ref -= rhoA * wi * g @ p
    return T_ref + _hub1_energy(m, q, qd), U_ref


def test_kinetic_and_potential_energy_match_independent_kinematics():
    """T = ½ q̇ᵀMq̇ and U_g from the kernels against ½∫ρA|ṗ|² and -g·∫ρA p by quadrature over
    the separately written point kinematics (point_pose, with the exact axial shortening
    f(x) = -½∫w'²). U_g is exact; T is exact to second order in the deflection: its error
    falls as the square of the deflection (halving it quarters the error)."""
    m = _bare_links_model()
    rng = np.random.default_rng(2)
    d = _strain_scaled(m, rng, 2e-3)
    qd = np.concatenate([[0.7, -0.4, 1.1], rng.normal(0, 0.3, m.n_modes)])
    errors = []
    for scale in (1.0, 0.5, 0.25):
        q = m.join([0.4, 0.3, 0.9], scale * d)
        T_ref, U_ref = _energies_by_quadrature(m, q, qd)
        E = m.energy(q, qd)
        assert E["gravity"] == pytest.approx(U_ref, rel=1e-9)
        errors.append(abs(E["kinetic"] - T_ref) / T_ref)
    assert errors[0] < 1e-3
    assert 3.0 < errors[0] / errors[1] < 5.0 and 3.0 < errors[1] / errors[2] < 5.0
    # without deflection the two agree to rounding
    q = m.join([0.4, 0.3, 0.9])
    T_ref, _ = _energies_by_quadrature(m, q, qd)
    assert m.energy(q, qd)["kinetic"] == pytest.approx(T_ref, rel=1e-8)


def _hub1_energy(m, q, qd):
    # rotary hub of joint 1 (diag 0.01) spins about the vertical axis at theta1_dot
    return 0.5 * 0.01 * qd[0] ** 2


def test_gravity_forces_are_the_gradient_of_the_potential(gifu):
    rng = np.random.default_rng(3)
    q = gifu.join([0.2, -0.5, 0.7], rng.normal(0, 0.01, gifu.n_modes))
    g = gifu.gravity_forces(q)
    eps = 1e-6
    for k in range(gifu.nq):
        dq = np.zeros(gifu.nq)
        dq[k] = eps
        up = gifu.energy(q + dq, np.zeros(gifu.nq))["gravity"]
        dn = gifu.energy(q - dq, np.zeros(gifu.nq))["gravity"]
        assert g[k] == pytest.approx((up - dn) / (2 * eps), rel=1e-6, abs=1e-8)


def test_rigid_tip_matches_paper_fk(gifu):
    from flexarm.trajectory.rigid_kinematics import forward_kinematics

    rng = np.random.default_rng(4)
    for _ in range(10):
        th = rng.uniform(-2, 2, 3)
        assert np.allclose(gifu.tip_position(gifu.join(th)), forward_kinematics(th), atol=1e-12)
        p, _ = gifu.point_pose(gifu.join(th), 1, 0.57)
        assert np.allclose(p, forward_kinematics(th), atol=1e-12)


def test_deflection_moves_the_tip_and_strain_is_linear(gifu):
    th = np.array([0.0, 0.3, 0.5])
    d = np.zeros(gifu.n_modes)
    d[0] = 1e-3  # link 1, first in-plane mode
    q = gifu.join(th, d)
    assert np.linalg.norm(gifu.tip_position(q) - gifu.tip_position(gifu.join(th))) > 1e-5
    s1 = gifu.root_strains(q)
    s2 = gifu.root_strains(gifu.join(th, 2 * d))
    assert s1.shape == (2, 3)
    assert s1[0, 0] != 0 and s1[0, 1] == 0 and s1[1].tolist() == [0, 0, 0]
    assert np.allclose(s2, 2 * s1)
    # eps = (h/2) w''(0): link 1 in-plane h = 20 mm
    ln = gifu.built.links[0]
    assert s1[0, 0] == pytest.approx(0.5 * 0.020 * ln.modes_in.phi(0.0, 2)[0, 0] * 1e-3)


def test_forward_dynamics_consistent_with_matrices(gifu):
    rng = np.random.default_rng(5)
    q = gifu.join([0.1, 0.2, 0.3], rng.normal(0, 0.005, gifu.n_modes))
    qd = rng.normal(0, 0.2, gifu.nq)
    tau = np.array([0.5, -1.0, 0.3])
    qdd = gifu.forward_dynamics(q, qd, tau)
    N = gifu.n_joints
    lhs = gifu.mass_matrix(q) @ qdd + gifu.bias_forces(q, qd) + gifu.gravity_forces(q)
    lhs[N:] += gifu.stiffness @ q[N:] + gifu.damping @ qd[N:]
    lhs[:N] += gifu.joint_viscous * qd[:N]
    assert np.allclose(lhs, gifu.input_matrix @ tau, atol=1e-9)
    assert gifu.input_matrix.shape == (gifu.nq, 3)
    assert np.allclose(gifu.bias_forces(q, np.zeros(gifu.nq)), 0.0)


def test_servo_torque_saturates(gifu):
    qd = np.zeros(gifu.nq)
    tau = gifu.actuator_torque(qd, [1e3, 0.01, 0.0])
    assert tau[0] == pytest.approx(gifu.data.tau_max[0])
    assert tau[1] == pytest.approx(gifu.data.Kv[1] * 0.01)


def test_explicit_frames_equal_dh(gifu):
    """The same arm written with explicit joint frames instead of the DH table."""
    d = load_robot("gifu-3dof").model_dump()
    for j in d["joints"]:
        j["dh"] = None
    d["joints"][0]["frame"] = {"axis": [0, 0, 1]}
    d["joints"][1]["frame"] = {"rpy": [np.pi / 2, 0, 0]}
    d["joints"][2]["frame"] = {}
    m = load_model(parse_robot(d))
    rng = np.random.default_rng(6)
    q = gifu.join([0.3, 0.2, 0.6], rng.normal(0, 0.01, gifu.n_modes))
    assert np.allclose(m.tip_position(q), gifu.tip_position(q), atol=1e-12)
    assert np.allclose(m.mass_matrix(q), gifu.mass_matrix(q), atol=1e-12)
    assert np.allclose(m.gravity_forces(q), gifu.gravity_forces(q), atol=1e-10)
    p, R = gifu.tip_frame(q)
    assert np.allclose(p, gifu.tip_position(q), atol=1e-12)
    assert np.allclose(R @ R.T, np.eye(3), atol=1e-12)


def test_model_is_immutable_and_evaluations_use_the_callers_data(gifu):
    """Pinocchio's split: the model holds no evaluation state; each caller's ArmData does."""
    from flexarm.dynamics import ArmData

    with pytest.raises(AttributeError, match="immutable"):
        gifu.nq = 3
    rng = np.random.default_rng(4)
    q1, q2 = rng.normal(0, 0.3, gifu.nq), rng.normal(0, 0.3, gifu.nq)
    qd = rng.normal(0, 1.0, gifu.nq)
    d1, d2 = gifu.create_data(), gifu.create_data()
    assert isinstance(d1, ArmData) and d1 is not d2
    M1 = gifu.mass_matrix(q1, d1)
    gifu.mass_matrix(q2, d2)  # another caller's evaluation leaves d1 alone
    assert d1.tip == pytest.approx(gifu.tip_position(q1))
    assert gifu.mass_matrix(q1) == pytest.approx(M1, abs=0)  # fresh data, same numbers
    # energy reads the potential of its own evaluation, not a previous call's
    gifu.mass_matrix(q2, d1)
    e = gifu.energy(q1, qd, d1)
    assert e["gravity"] == gifu.evaluate(q1).potential
    assert e["kinetic"] == pytest.approx(0.5 * qd @ M1 @ qd)
    # a diverged state passes through the unchecked tip (for logs)
    bad = q1.copy()
    bad[0] = np.nan
    assert np.all(np.isnan(gifu.tip_position(bad, d1, check=False)))


def test_tip_pose_uses_the_models_link_lengths(gifu):
    from flexarm.dynamics import circle_centre_pose, tip_pose
    from flexarm.trajectory import arm_link_lengths, forward_kinematics

    assert arm_link_lengths(gifu.description) == (0.569, 0.57)
    th = circle_centre_pose(gifu)
    assert gifu.tip_position(gifu.join(th)) == pytest.approx([0.0, 0.8, 0.5], abs=1e-12)
    # an arm with longer links: the IK follows its description
    d = load_robot("gifu-3dof").model_dump()
    d["joints"][2]["link"]["length"] = 0.7
    longer = load_model(parse_robot(d))
    a1, a2 = arm_link_lengths(longer.description)
    assert (a1, a2) == (0.569, 0.7)
    p = np.array([0.1, 0.9, 0.4])
    q = tip_pose(longer, p)
    assert forward_kinematics(q, a1, a2) == pytest.approx(p, abs=1e-12)
    assert longer.tip_position(longer.join(q)) == pytest.approx(p, abs=1e-12)
    planar = load_model("planar-2link")
    with pytest.raises(Exception, match="3 joints"):
        tip_pose(planar, p)


def test_forearm_arm_has_the_arm_model_interface():
    """The hand-written two-link model answers what the assumed-modes model answers, and
    its forward dynamics solve M q'' = B tau - h."""
    from flexarm.dynamics import ForearmArm

    arm = ForearmArm(zeta=0.02)
    planar = load_model("planar-2link-horizontal")
    for m in (arm, planar):  # the same attributes with the same shapes in N, M
        N, M = m.n_joints, m.n_modes
        assert m.nq == N + M and m.joint_viscous.shape == (N,)
        assert m.stiffness.shape == m.damping.shape == (M, M)
        assert m.input_matrix.shape == (m.nq, N) and m.tip_angle_matrix.shape == (N, M)
    q, qd, tau = np.array([0.3, 0.8, 0.01]), np.array([0.5, -1.0, 0.2]), np.array([1.0, -0.5])
    qdd = arm.forward_dynamics(q, qd, tau)
    lhs = arm.mass_matrix(q) @ qdd + arm.generalized_forces(q, qd)
    assert lhs == pytest.approx(arm.input_matrix @ tau, abs=1e-12)
    assert arm.create_data() is None and arm.join(q[:2], q[2:]) == pytest.approx(q)
    e = arm.energy(q, qd)
    assert e["total"] == pytest.approx(e["kinetic"] + e["elastic"]) and e["kinetic"] > 0
    assert planar.tip_angle_matrix.shape == (2, planar.n_modes)
    assert np.all(planar.tip_angle_matrix[0, planar.built.links[0].public_in[0]
                                         - planar.n_joints] != 0)
