"""Roots of the characteristic equation: known limits, completeness, monotonicity."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from flexarm.errors import FlexarmError
from flexarm.link import (
    LinkParameters,
    characteristic_roots,
    lecture_characteristic,
    link_modes,
)

# pinned-free: tan βℓ = tanh βℓ; clamped-free: cos βℓ cosh βℓ = -1 (classical tables)
PINNED_FREE = [3.926602312, 7.068582745, 10.210176124, 13.351768778, 16.493361431]
CLAMPED_FREE = [1.875104069, 4.694091133, 7.854757438, 10.995540735, 14.137168391]


def test_pinned_free_roots():
    roots = characteristic_roots(LinkParameters(length=1.0, rho=1.0, EI=1.0), 5)
    np.testing.assert_allclose(roots, PINNED_FREE, rtol=1e-9)


def test_clamped_free_roots_scale_with_length():
    ell = 2.5
    roots = characteristic_roots(LinkParameters(length=ell, rho=3.0, EI=7.0, clamped=True), 5)
    np.testing.assert_allclose(roots * ell, CLAMPED_FREE, rtol=1e-9)


def test_large_hub_tends_to_clamped():
    big = characteristic_roots(LinkParameters(length=1.0, rho=1.0, EI=1.0, J0=1e7), 3)
    np.testing.assert_allclose(big, CLAMPED_FREE[:3], rtol=1e-5)


def test_twenty_roots_asymptotic_spacing_and_no_overflow():
    p = LinkParameters(length=1.0, rho=0.5, EI=1.0, J0=0.002, mp=0.1, Jp=0.001)
    roots = characteristic_roots(p, 40)
    assert np.all(np.isfinite(roots))
    gaps = np.diff(roots)
    assert np.all(gaps > 0)
    # for large i consecutive roots are π/ℓ apart
    np.testing.assert_allclose(gaps[-10:], np.pi, rtol=1e-3)


def test_roots_agree_with_lecture_closed_form():
    p = LinkParameters(length=0.8, rho=0.7, EI=2.0, J0=0.01, mp=0.2, Jp=0.003)
    roots = characteristic_roots(p, 8)
    for b in roots:
        # the closed form changes sign across each root found with the bounded basis
        lo, hi = (
            lecture_characteristic(p, b * (1 - 1e-7)),
            lecture_characteristic(p, b * (1 + 1e-7)),
        )
        assert np.sign(lo) != np.sign(hi)


def _fe_frequencies(p: LinkParameters, n: int, n_el: int = 60) -> np.ndarray:
    """Independent model: Hermite-cubic finite elements of the pinned beam with the hub
    inertia on the root slope, payload mass and inertia at the tip (clamped: root slope
    fixed). Returns the first n non-zero eigenfrequencies [rad/s] (upper bounds)."""
    h = p.length / n_el
    k = (
        p.EI
        / h**3
        * np.array(
            [
                [12, 6 * h, -12, 6 * h],
                [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                [-12, -6 * h, 12, -6 * h],
                [6 * h, 2 * h * h, -6 * h, 4 * h * h],
            ]
        )
    )
    m = (
        p.rho
        * h
        / 420
        * np.array(
            [
                [156, 22 * h, 54, -13 * h],
                [22 * h, 4 * h * h, 13 * h, -3 * h * h],
                [54, 13 * h, 156, -22 * h],
                [-13 * h, -3 * h * h, -22 * h, 4 * h * h],
            ]
        )
    )
    ndof = 2 * (n_el + 1)
    K, M = np.zeros((ndof, ndof)), np.zeros((ndof, ndof))
    for e in range(n_el):
        idx = slice(2 * e, 2 * e + 4)
        K[idx, idx] += k
        M[idx, idx] += m
    M[1, 1] += p.J0
    M[-2, -2] += p.mp
    M[-1, -1] += p.Jp
    keep = np.arange(2 if p.clamped else 1, ndof)
    from scipy.linalg import eigh

    ev = eigh(K[np.ix_(keep, keep)], M[np.ix_(keep, keep)], eigvals_only=True)
    omega = np.sqrt(np.clip(ev, 0.0, None))
    return omega[omega > 1e-3][:n]


@settings(
    max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(
    j0=st.floats(0.0, 50.0),
    mp=st.floats(0.0, 20.0),
    jp=st.floats(0.0, 5.0),
)
def test_roots_complete_against_independent_finite_elements(j0, mp, jp):
    """None missed, none repeated: every exact frequency has its Ritz counterpart."""
    p = LinkParameters(length=1.0, rho=1.0, EI=1.0, J0=j0 / 3, mp=mp, Jp=jp / 3)
    m = link_modes(p, 6)
    fe = _fe_frequencies(p, 6)
    assert np.all(np.diff(m.beta) > 0)
    np.testing.assert_allclose(m.omega, fe, rtol=1e-4)
    assert np.all(fe >= m.omega * (1 - 1e-7))  # FE frequencies are upper bounds


@settings(max_examples=30, deadline=None, derandomize=True)
@given(
    base=st.tuples(st.floats(0.0, 1.0), st.floats(0.0, 2.0), st.floats(0.0, 0.5)),
    which=st.sampled_from(["J0", "mp", "Jp"]),
    factor=st.floats(1.5, 20.0),
)
def test_roots_move_the_right_way(base, which, factor):
    """More inertia anywhere (hub → clamped limit, payload mass or inertia) lowers every root."""
    j0, mp, jp = base
    p1 = LinkParameters(length=1.0, rho=1.0, EI=1.0, J0=j0, mp=mp, Jp=jp)
    bumped = {"J0": j0, "mp": mp, "Jp": jp}
    bumped[which] = bumped[which] * factor + 0.05
    p2 = LinkParameters(length=1.0, rho=1.0, EI=1.0, **bumped)
    r1, r2 = characteristic_roots(p1, 5), characteristic_roots(p2, 5)
    assert np.all(r2 <= r1 + 1e-9)
    assert r2[0] < r1[0]


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"length": 0.0}, "length"),
        ({"length": float("nan")}, "length"),
        ({"rho": -1.0}, "rho"),
        ({"EI": float("inf")}, "EI"),
        ({"J0": -0.1}, "J0"),
        ({"mp": -1.0}, "mp"),
        ({"Jp": -1.0}, "Jp"),
        ({"damping": -0.1}, "damping"),
        ({"damping": 1.0}, "damping"),
        ({"clamped": True, "J0": 0.1}, "J0"),
    ],
)
def test_bad_parameters_name_the_field(kwargs, field):
    args = {"length": 1.0, "rho": 1.0, "EI": 1.0} | kwargs
    with pytest.raises(FlexarmError, match=field):
        LinkParameters(**args)


def test_bad_mode_count():
    with pytest.raises(FlexarmError, match="modes"):
        characteristic_roots(LinkParameters(length=1.0, rho=1.0, EI=1.0), 0)


def test_lecture_hub_term_has_factor_one_not_two():
    """The slide's '2J0/ρ' would move the example's first root; the printed Ω² needs 1."""
    p = LinkParameters(length=1.0, rho=0.5, EI=1.0, J0=0.002)
    beta1 = characteristic_roots(p, 1)[0]
    assert abs(lecture_characteristic(p, beta1)) < 1e-9
    b = np.sqrt(np.sqrt(421.585 * p.rho / p.EI))
    s, c, sh, ch = np.sin(b), np.cos(b), np.sinh(b), np.cosh(b)
    with_two = (c * sh - s * ch) - 2 * (0.002 / 0.5) * b**3 * (1 + c * ch)
    assert abs(with_two) > 1e-3
