"""Silverman inverse: G^-1 G = I, inverse poles = zeros of G, errors, non-minimum phase."""

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flexarm.errors import FlexarmError
from flexarm.inversion import (
    closest_minimum_phase,
    invariant_zeros,
    relative_degrees,
    silverman_inverse,
)
from tests._inversion_systems import freqresp, set_distance, system_with_zeros

FAST = settings(max_examples=25, derandomize=True, deadline=None, database=None)
W = np.geomspace(0.01, 100.0, 60)


def _stable_zeros(rng, k):
    """k stable zeros: conjugate pairs with Re in [-3, -0.3], |Im| in [0.5, 4], reals."""
    zs = []
    while len(zs) < k:
        if k - len(zs) >= 2 and rng.random() < 0.5:
            z = complex(-rng.uniform(0.3, 3.0), rng.uniform(0.5, 4.0))
            zs += [z, z.conjugate()]
        else:
            zs.append(complex(-rng.uniform(0.3, 3.0), 0.0))
    return np.array(zs)


def _check_identity(g, inv, pts, scale_fn):
    worst = 0.0
    H = inv.to_statespace()
    for s in pts:
        P = freqresp(H, s) @ np.diag([scale_fn(s) ** r for r in inv.relative_degree]) \
            @ freqresp(g, s)
        worst = max(worst, np.abs(P - np.eye(P.shape[0])).max())
    return worst


@FAST
@given(seed=st.integers(0, 10_000),
       rel=st.lists(st.integers(1, 3), min_size=2, max_size=3),
       nz=st.integers(0, 4))
def test_inverse_times_model_is_identity_continuous(seed, rel, nz):
    rng = np.random.default_rng(seed)
    zeros = _stable_zeros(rng, nz)
    g = system_with_zeros(rel, zeros, seed=seed)
    inv = silverman_inverse(g)
    assert inv.relative_degree == tuple(rel)
    assert inv.minimum_phase
    assert _check_identity(g, inv, 1j * W, lambda s: s) < 1e-6
    # poles of the inverse = the zeros of G (plus sum(r) at the origin)
    assert set_distance(inv.zeros, zeros) < 1e-6
    poles = inv.poles
    for z in zeros:
        assert np.min(np.abs(poles - z)) < 1e-6
    near0 = np.sum(np.abs(poles) < 1e-3)
    assert near0 == sum(rel)
    # independent check: generalized eigenvalues of the Rosenbrock pencil
    iz = invariant_zeros(g, n_zeros=nz)
    assert set_distance(iz, inv.zeros) < 1e-6
    assert nz == 0 or inv.zero_mismatch < 1e-6


@FAST
@given(seed=st.integers(0, 10_000), rel=st.lists(st.integers(1, 3), min_size=2, max_size=3))
def test_inverse_times_model_is_identity_discrete(seed, rel):
    rng = np.random.default_rng(seed)
    zeros = rng.uniform(-0.8, 0.8, 3).astype(complex)
    g = system_with_zeros(rel, zeros, seed=seed, dt=0.01)
    inv = silverman_inverse(g)
    assert inv.dt == 0.01 and inv.relative_degree == tuple(rel)  # delays in samples
    pts = np.exp(1j * W * 0.01)
    assert _check_identity(g, inv, pts, lambda z: z) < 1e-6
    assert set_distance(inv.zeros, zeros) < 1e-6
    assert inv.input_labels[0] == f"y1(k+{rel[0]})"


def test_paper_equations_for_uniform_relative_degree():
    # eq. 6 with n = 1: Ahat = A - B (CB)^-1 CA, Bhat = B (CB)^-1, Chat = -(CB)^-1 CA, ...
    g = system_with_zeros([1, 1, 1], [-1.0, -2.0, -3.0 + 1j, -3.0 - 1j], seed=4)
    A, B, C = g.A, g.B, g.C
    inv = silverman_inverse(g)
    CBi = np.linalg.inv(C @ B)
    assert np.allclose(inv.A, A - B @ CBi @ C @ A)
    assert np.allclose(inv.B, B @ CBi)
    assert np.allclose(inv.C, -CBi @ C @ A)
    assert np.allclose(inv.D, CBi)
    assert inv.input_labels == ["y1^(1)", "y2^(1)", "y3^(1)"]


def test_feedthrough_outputs_have_relative_degree_zero():
    g = system_with_zeros([1, 2], [-1.0, -2.0], seed=2)
    D = np.array([[0.0, 0.0], [0.0, 0.0]])
    D[0] = [1.0, 0.5]
    g0 = control.ss(g.A, g.B, g.C, D)
    inv = silverman_inverse(g0)
    assert inv.relative_degree[0] == 0
    assert _check_identity(g0, inv, 1j * W, lambda s: s) < 1e-6


def test_singular_decoupling_matrix_is_an_error():
    g = system_with_zeros([1, 1], [-1.0, -2.0], seed=3)
    C = g.C.copy()
    # make c_2 B parallel to c_1 B: decoupling matrix of rank 1
    B = g.B
    CB = C @ B
    C[1] = C[1] - (CB[1] @ np.linalg.pinv(CB[0:1]))[0] * C[0] + 0.0
    C[1] += np.linalg.lstsq(B.T, 2 * CB[0] - (C[1] @ B), rcond=None)[0]
    sys = control.ss(g.A, B, C, np.zeros((2, 2)))
    assert np.allclose((C @ B)[1], 2 * (C @ B)[0])
    with pytest.raises(FlexarmError, match="decoupling matrix .* singular"):
        silverman_inverse(sys)


def test_non_square_and_uncontrolled_outputs_are_errors():
    with pytest.raises(FlexarmError, match="square"):
        silverman_inverse(control.ss(-np.eye(2), np.ones((2, 1)), np.eye(2), np.zeros((2, 1))))
    A = np.diag([-1.0, -2.0])
    B = np.array([[1.0], [0.0]])
    C = np.array([[0.0, 1.0]])
    with pytest.raises(FlexarmError, match="output 1 is not affected"):
        relative_degrees(A, B, C)


def test_non_minimum_phase_detection_and_mirroring():
    zeros = np.array([1.5, -2 + 1j, -2 - 1j, 0.5 + 2j, 0.5 - 2j])
    g = system_with_zeros([2, 1, 1], zeros, seed=3)
    inv = silverman_inverse(g)
    assert not inv.minimum_phase
    assert set_distance(inv.unstable_zeros, [1.5, 0.5 + 2j, 0.5 - 2j]) < 1e-8
    rep = inv.report()
    assert rep["minimum_phase"] is False and len(rep["unstable_zeros"]) == 3
    with pytest.raises(FlexarmError, match="non-minimum-phase.*1.5"):
        silverman_inverse(g, require_minimum_phase=True)

    mp = closest_minimum_phase(g)
    mirrored = np.where(zeros.real > 0, -zeros.conj(), zeros)
    assert set_distance(invariant_zeros(mp), mirrored) < 1e-6
    assert set_distance(np.linalg.eigvals(mp.A), np.linalg.eigvals(g.A)) < 1e-9
    assert np.allclose(freqresp(mp, 0), freqresp(g, 0), atol=1e-9)
    for w in (0.1, 1.0, 10.0):
        sv_mp = np.linalg.svd(freqresp(mp, 1j * w), compute_uv=False)
        sv_g = np.linalg.svd(freqresp(g, 1j * w), compute_uv=False)
        assert np.allclose(sv_mp, sv_g, rtol=1e-7)
    inv_mp = silverman_inverse(mp, require_minimum_phase=True)
    assert inv_mp.relative_degree == (2, 1, 1)


def test_discrete_non_minimum_phase_mirroring():
    g = system_with_zeros([1, 2], [1.5, 0.3], seed=2, dt=0.01)
    assert not silverman_inverse(g).minimum_phase
    mp = closest_minimum_phase(g)
    assert np.allclose(np.sort(invariant_zeros(mp).real), [0.3, 1 / 1.5], atol=1e-8)
    assert np.allclose(freqresp(mp, 1.0), freqresp(g, 1.0), atol=1e-9)
    assert silverman_inverse(mp).minimum_phase


def test_minimum_phase_model_is_returned_unchanged():
    g = system_with_zeros([1, 1], [-1.0, -2.0], seed=1)
    mp = closest_minimum_phase(g)
    assert np.array_equal(mp.B, g.B) and np.array_equal(mp.C, g.C)


def test_invariant_zeros_drop_the_spurious_infinite_eigenvalues():
    zeros = np.array([-1.0, -2 + 3j, -2 - 3j, -0.5])
    g = system_with_zeros([1, 2, 3], zeros, seed=1)
    iz = invariant_zeros(g)  # no count given: cross-checked in other coordinates
    assert set_distance(iz, zeros) < 1e-6


def test_identified_model_is_accepted():
    from flexarm.ident import IdentifiedModel

    g = system_with_zeros([1, 1], [0.5, -0.3], seed=2, dt=0.01)
    m = IdentifiedModel(A=g.A, B=g.B, C=g.C, D=g.D, K=np.zeros((4, 2)), dt=0.01,
                        singular_values=np.ones(4), method="cva", order=4)
    inv = silverman_inverse(m)
    assert inv.dt == 0.01 and set_distance(inv.zeros, [0.5, -0.3]) < 1e-8
