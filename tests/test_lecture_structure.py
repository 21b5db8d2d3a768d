"""Structural properties the lecture states, checked on flexarm's models.

- "Model properties" (planar robots with multiple flexible links): with the centrifugal and
  Coriolis terms factorised by the Christoffel symbols of M, c = S(q, q̇) q̇ and M-dot - 2S
  is skew-symmetric, also blockwise (e.g. M-dot_δδ - 2 S_δδ), along trajectories of every
  preset. S here is built from finite differences of flexarm's M(q) alone; the skewness
  is then an identity, so what is checked on the model is that its own c(q, q̇) (the
  kernels) equals S q̇ (and so q̇ᵀ M-dot q̇ = 2 q̇ᵀ c), and that M-dot is the time
  derivative of M along the trajectory.
- "Control-oriented remarks" (single link): the output at the centre of mass, θ, has no
  finite zeros, P(s) = 1/(J s²) (total pole-zero cancellation), unlike the tip.
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from flexarm.dynamics import load_model
from flexarm.link import LinkParameters, link_modes, transfer_function, transfer_zeros
from flexarm.robot.description import PRESETS

EPS = 1e-6


def _dM(model, q, data):
    """∂M/∂q_k by central differences, shape (n, n, n) [k, i, j]."""
    n = q.size
    out = np.empty((n, n, n))
    for k in range(n):
        e = np.zeros(n)
        e[k] = EPS
        out[k] = (model.mass_matrix(q + e, data) - model.mass_matrix(q - e, data)) / (2 * EPS)
    return out


def _christoffel_S(dM, qd):
    """S_ij = Σ_k Γ_ijk q̇_k, Γ_ijk = ½(∂M_ij/∂q_k + ∂M_ik/∂q_j - ∂M_jk/∂q_i)."""
    a = np.einsum("kij,k->ij", dM, qd)  # Σ_k ∂M_ij/∂q_k q̇_k = M-dot
    b = np.einsum("jik,k->ij", dM, qd)  # Σ_k ∂M_ik/∂q_j q̇_k
    c = np.einsum("ijk,k->ij", dM, qd)  # Σ_k ∂M_jk/∂q_i q̇_k
    return 0.5 * (a + b - c), a


def _trajectory(model, seed):
    """A smooth random trajectory: q(t) = q0 + a sin(w t + p) (joints ~1 rad, modes at a
    fraction of their static scale) and its derivative."""
    rng = np.random.default_rng(seed)
    n, N = model.nq, model.n_joints
    amp = np.r_[rng.uniform(0.3, 1.2, N), 0.02 * rng.uniform(0.2, 1.0, n - N)
                / np.sqrt(np.diag(model.stiffness) / np.min(np.diag(model.stiffness)))]
    q0 = np.r_[rng.uniform(-1.5, 1.5, N), np.zeros(n - N)]
    w = rng.uniform(0.5, 3.0, n)
    p = rng.uniform(0, 2 * np.pi, n)
    return (lambda t: q0 + amp * np.sin(w * t + p)), (lambda t: amp * w * np.cos(w * t + p))




@pytest.mark.parametrize("robot", PRESETS)
def test_model_coriolis_is_christoffel_S_qdot_along_random_trajectories(robot):
    """c(q, q̇) of the kernels is S q̇ with S from the Christoffel symbols of M(q) (finite
    differences here), so M-dot - 2S is skew-symmetric for the model's own c: the passivity
    identity q̇ᵀ M-dot q̇ = 2 q̇ᵀ c holds with c alone. (That M-dot - 2S and its blocks are
    skew once S is built from Christoffel symbols is an identity for any M(q):
    test_christoffel_S_skewness_is_an_identity_and_gives_the_rigid_arm_coriolis.)"""
    model = load_model(robot)
    data = model.create_data()
    q_of, qd_of = _trajectory(model, seed=sum(map(ord, robot)))
    for t in np.linspace(0.0, 3.0, 4):
        q, qd = q_of(t), qd_of(t)
        M = model.mass_matrix(q, data)
        assert np.array_equal(M, M.T)
        S, Mdot = _christoffel_S(_dM(model, q, data), qd)
        scale = np.max(np.abs(Mdot))
        assert scale > 0  # the inertia really varies along the trajectory
        c = model.bias_forces(q, qd, data)
        assert np.max(np.abs(c - S @ qd)) <= 1e-7 * np.max(np.abs(c))
        assert abs(qd @ Mdot @ qd - 2 * qd @ c) <= 1e-7 * abs(qd @ Mdot @ qd)
        # M-dot is the time derivative of M along the trajectory
        h = 1e-5
        Mdot_t = (model.mass_matrix(q_of(t + h), data)
                  - model.mass_matrix(q_of(t - h), data)) / (2 * h)
        assert np.max(np.abs(Mdot_t - Mdot)) <= 1e-5 * scale


def test_christoffel_S_skewness_is_an_identity_and_gives_the_rigid_arm_coriolis():
    """flexarm.experiments.lecture_structure.christoffel_S: for a rigid two-link arm's
    textbook M(q) its S q̇ is the textbook c(q, q̇) (which a wrong index order would miss),
    and M-dot - 2S is skew (blockwise too) for an arbitrary, even non-physical M(q)."""
    from flexarm.experiments.lecture_structure import christoffel_S

    m2, l1, lc2 = 1.3, 0.7, 0.4
    q, qd = np.array([0.3, 1.1]), np.array([0.8, -1.7])
    s2 = np.sin(q[1])
    # M = [[a + 2 b cos q2, d + b cos q2], [d + b cos q2, d]]: only ∂/∂q2 is nonzero
    b = m2 * l1 * lc2
    dM = np.zeros((2, 2, 2))
    dM[1] = -b * s2 * np.array([[2.0, 1.0], [1.0, 0.0]])
    S, Mdot = christoffel_S(dM, qd)
    c = np.array([-b * s2 * (2 * qd[0] * qd[1] + qd[1] ** 2), b * s2 * qd[0] ** 2])
    assert np.allclose(S @ qd, c, rtol=1e-14, atol=1e-15)
    assert np.allclose(Mdot, dM[1] * qd[1])
    rng = np.random.default_rng(1)
    dM = rng.normal(size=(5, 5, 5))  # not even symmetric in (i, j)
    qd = rng.normal(size=5)
    S, Mdot = christoffel_S(dM, qd)
    N = Mdot - 2 * S
    assert np.max(np.abs(N + N.T)) < 1e-13
    assert np.max(np.abs(N[3:, 3:] + N[3:, 3:].T)) < 1e-13


def test_structure_finding_fails_for_a_model_with_a_wrong_coriolis_term():
    """The experiment's finding can fail: the same preset with half of its centrifugal and
    Coriolis forces leaves c far from S q̇ and breaks the passivity identity."""
    from flexarm.experiments import lecture_structure as st

    model = load_model("planar-2link")

    class HalfCoriolis:
        def __getattr__(self, name):
            return getattr(model, name)

        def bias_forces(self, q, qd, data=None):
            return 0.5 * model.bias_forces(q, qd, data)

    q_of, qd_of = st.random_trajectory(model, seed=5)
    good = st.structure_along(model, q_of, qd_of, [0.0, 1.0])
    bad = st.structure_along(HalfCoriolis(), q_of, qd_of, [0.0, 1.0])
    assert np.max(good["coriolis"]) < st.FD_TOL and np.max(good["passivity"]) < st.FD_TOL
    assert np.min(bad["coriolis"]) > 0.1 and np.min(bad["passivity"]) > 0.1
    # the identity does not notice: it is built from M alone
    assert np.max(bad["skew"]) < st.ROUNDING_TOL


LINK = LinkParameters(length=1.0, rho=0.5, EI=1.0, J0=0.002)


@pytest.mark.parametrize("n", [1, 3, 5])
def test_centre_of_mass_output_has_no_finite_zeros(n):
    m = link_modes(LINK, n)
    # independent of the transfer-function code: the modes are orthogonal to the rigid
    # rotation in the inertia inner product, so the angular momentum about the joint is
    # J θ̇ and dH/dt = τ gives θ = τ / (J s²)
    x, w = np.polynomial.legendre.leggauss(200)
    x, w = 0.5 * (x + 1.0), 0.5 * w
    moment = LINK.rho * (m.phi(x) * x * w).sum(axis=1) + LINK.J0 * m.dphi0
    scale = np.max(LINK.rho * (np.abs(m.phi(x)) * x * w).sum(axis=1))
    assert np.max(np.abs(moment)) < 1e-10 * scale
    # the transfer function: all 2n zeros cancel the 2n flexible poles
    P = control.minreal(transfer_function(m, "com"), tol=1e-6, verbose=False)
    num, den = np.asarray(P.num[0][0]), np.asarray(P.den[0][0])
    assert num.size == 1 and den.size == 3
    assert abs(den[1]) <= 1e-9 * den[0] and abs(den[2]) <= 1e-9 * den[0]
    assert num[0] / den[0] == pytest.approx(1.0 / m.J, rel=1e-9)
    z = transfer_zeros(m, "com")
    assert np.allclose(np.sort(np.abs(z.imag)), np.sort(np.repeat(m.omega, 2)), rtol=1e-8)
    # unlike the tip: its zeros do not cancel (real pairs, non-minimum phase)
    zt = transfer_zeros(m, "tip")
    assert zt.size == 2 * n and np.max(zt.real) > 1.0
