"""Modal model, outputs, transfer functions and the lecture's pole–zero facts."""

import control
import numpy as np
import pytest

from flexarm.errors import FlexarmError
from flexarm.link import (
    LinkParameters,
    clamped_model,
    link_modes,
    modal_model,
    state_space,
    transfer_function,
    transfer_zeros,
    zero_crossings,
    zero_free_point,
)

EXAMPLE = LinkParameters(length=1.0, rho=0.5, EI=1.0, J0=0.002)


@pytest.fixture(scope="module")
def m5():
    return link_modes(EXAMPLE, 5)


@pytest.mark.parametrize(
    "params",
    [
        EXAMPLE,
        LinkParameters(length=0.7, rho=1.3, EI=4.0, J0=0.05, mp=0.4, Jp=0.01),
        LinkParameters(length=0.57, rho=0.3, EI=2.0, mp=1.0, Jp=0.002, clamped=True),
    ],
)
def test_modes_orthonormal_and_stiffness_diagonal(params):
    m = link_modes(params, 8)
    np.testing.assert_allclose(m.inner_products(), np.eye(8), atol=1e-9)
    np.testing.assert_allclose(
        m.stiffness_products(), np.diag(m.omega**2), atol=1e-8 * m.omega[-1] ** 2
    )


def test_sign_convention():
    free = link_modes(EXAMPLE, 6)
    assert np.all(free.dphi0 > 0)
    clamped = link_modes(LinkParameters(length=1.0, rho=1.0, EI=1.0, clamped=True), 6)
    np.testing.assert_allclose(clamped.dphi0, 0.0, atol=1e-10)
    assert np.all(clamped.phi(0.0, 2)[:, 0] > 0)
    np.testing.assert_allclose(clamped.phi(0.0)[:, 0], 0.0, atol=1e-10)


def test_mode_shapes_satisfy_beam_equation_and_tip_conditions():
    p = LinkParameters(length=0.9, rho=0.8, EI=3.0, J0=0.02, mp=0.3, Jp=0.004)
    m = link_modes(p, 5)
    x = np.linspace(0.0, p.length, 7)
    np.testing.assert_allclose(m.phi(x, 4), m.beta[:, None] ** 4 * m.phi(x), rtol=1e-8, atol=1e-8)
    w2 = m.omega**2
    L = p.length
    # EIφ''(ℓ) − J_p ω² φ'(ℓ) = 0 and EIφ'''(ℓ) + m_p ω² φ(ℓ) = 0
    np.testing.assert_allclose(p.EI * m.phi(L, 2)[:, 0], p.Jp * w2 * m.dphiL, rtol=1e-8)
    np.testing.assert_allclose(p.EI * m.phi(L, 3)[:, 0], -p.mp * w2 * m.phiL, rtol=1e-8)
    np.testing.assert_allclose(p.EI * m.phi(0.0, 2)[:, 0], -p.J0 * w2 * m.dphi0, rtol=1e-8)


def test_modal_matrices(m5):
    M, D, K, B = modal_model(m5)
    assert M[0, 0] == pytest.approx(m5.J)
    np.testing.assert_allclose(np.diag(K)[1:], m5.omega**2)
    np.testing.assert_allclose(B[1:, 0], m5.dphi0)
    assert np.all(np.linalg.eigvalsh(M) > 0)


def test_transfer_functions_match_state_space(m5):
    w = np.logspace(0, 3, 50) * 1.0137
    ss = state_space(m5, ("clamped", "tip", 0.5))
    for k, out in enumerate(("clamped", "tip", 0.5)):
        h_tf = np.asarray(control.frequency_response(transfer_function(m5, out), w).complex).ravel()
        h_ss = np.asarray(control.frequency_response(ss[k, 0], w).complex).ravel()
        np.testing.assert_allclose(h_tf, h_ss, rtol=1e-6)


def test_clamped_coordinates_give_the_same_joint_response():
    p = LinkParameters(length=1.0, rho=0.5, EI=1.0, J0=0.002, damping=0.02)
    m = link_modes(p, 3)
    M, D, K, B = clamped_model(m)
    nq = M.shape[0]
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((nq, nq)), np.eye(nq)], [-Mi @ K, -Mi @ D]])
    sys = control.ss(A, np.vstack([np.zeros((nq, 1)), Mi @ B]), np.eye(1, 2 * nq), 0)
    w = np.logspace(0.5, 2.5, 40)
    h1 = np.asarray(control.frequency_response(sys, w).complex).ravel()
    h2 = np.asarray(control.frequency_response(transfer_function(m, "clamped"), w).complex).ravel()
    np.testing.assert_allclose(h1, h2, rtol=1e-8)
    # full inertia matrix, input in the first equation only
    assert np.all(B[1:] == 0) and abs(M[0, 1]) > 0


def test_joint_zeros_interlace_with_poles_on_imaginary_axis(m5):
    """Lecture: 'zeros always precede and alternate with poles on the imaginary axis'."""
    z = transfer_zeros(m5, "clamped")
    assert np.all(np.abs(z.real) < 1e-6 * np.abs(z))
    zi = np.sort(z.imag[z.imag > 0])
    assert zi.size == 5
    poles = m5.omega
    assert zi[0] < poles[0]
    assert np.all(zi[1:] > poles[:-1]) and np.all(zi[1:] < poles[1:])


def test_tip_zeros_symmetric_about_imaginary_axis(m5):
    """Lecture: P_t zeros are symmetric w.r.t. the imaginary axis (non-minimum phase)."""
    z = transfer_zeros(m5, "tip")
    assert np.any(z.real > 1.0)
    mirrored = -np.conj(z)
    for zz in mirrored:
        assert np.min(np.abs(z - zz)) < 1e-6 * np.abs(zz)


def test_damping_keeps_tip_non_minimum_phase():
    m = link_modes(LinkParameters(length=1.0, rho=0.5, EI=1.0, J0=0.002, damping=0.05), 3)
    assert np.any(transfer_zeros(m, "tip").real > 0)
    assert np.all(transfer_zeros(m, "clamped").real < 0)


def test_zero_migration_along_the_link(m5):
    xs = zero_crossings(m5)
    assert xs.size == 5 and np.all(np.diff(xs) > 0)
    before = transfer_zeros(m5, 0.5 * xs[0])
    assert before.size == 10 and np.all(np.abs(before.real) < 1e-6 * np.abs(before))
    beyond = transfer_zeros(m5, 0.5 * (xs[-1] + 1.0))
    assert np.sum(beyond.real > 1e-3) == 5  # every pair has reappeared with a RHP member


def test_one_mode_has_an_exact_zero_free_point():
    m = link_modes(EXAMPLE, 1)
    x_star = zero_free_point(m)
    assert x_star is not None and 0 < x_star < 1
    tf = transfer_function(m, x_star)
    assert len(np.trim_zeros(tf.num[0][0], "f")) == 1  # relative degree 2(n+1) = 4
    assert np.all(np.abs(transfer_zeros(m, x_star - 0.05).real) < 1e-6)
    assert np.all(np.abs(transfer_zeros(m, x_star + 0.05).imag) < 1e-6)
    assert zero_free_point(link_modes(EXAMPLE, 5)) is None


def test_bad_output():
    m = link_modes(EXAMPLE, 2)
    with pytest.raises(FlexarmError, match="output"):
        transfer_function(m, "elbow")
    with pytest.raises(FlexarmError, match="x must lie"):
        transfer_function(m, 1.5)
