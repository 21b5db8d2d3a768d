"""The characteristic equation det 𝒜(β) = 0 of the link and its roots.

Lecture seed, "Dynamic modeling: solving the PDE and ODE" and "Characteristic equation".
The mode shape is written in a basis that stays bounded for large β,

    φ(x) = A sin βx + B cos βx + E e^{-βx} + F e^{β(x-ℓ)},

equivalent to the lecture's A sin + B cos + C sinh + D cosh (a non-singular change of
coefficients), so det 𝒜 has the same roots without overflow of cosh/sinh.
"""

from __future__ import annotations

from itertools import accumulate, repeat

import numpy as np
from scipy.optimize import brentq

from flexarm.errors import FlexarmError
from flexarm.link.parameters import LinkParameters


def boundary_matrix(p: LinkParameters, beta: float) -> np.ndarray:
    """The 4×4 matrix 𝒜(β) acting on (A, B, E, F), rows scaled to unit size.

    Rows: φ(0) = 0; EIφ''(0) + J0ω²φ'(0) = 0 (clamped: φ'(0) = 0);
    EIφ''(ℓ) − J_pω²φ'(ℓ) = 0; EIφ'''(ℓ) + m_pω²φ(ℓ) = 0, with ω² = EIβ⁴/ρ.
    Scaling rows by positive factors keeps the sign and the roots of the determinant.
    ``beta`` [1/m] may be an array of shape S: the result then has shape S + (4, 4).
    """
    b = np.asarray(beta, dtype=float)
    ell = p.length
    s, c, e = np.sin(b * ell), np.cos(b * ell), np.exp(-b * ell)
    one, zero = np.ones_like(b), np.zeros_like(b)
    r0 = (zero, one, one, e)
    if p.clamped:
        r1 = (one, zero, -one, e)
    else:
        j0 = p.J0 * b**3 / p.rho
        r1 = (j0 / (1.0 + j0), -1.0 / (1.0 + j0), (1.0 - j0) / (1.0 + j0),
              e * (1.0 + j0) / (1.0 + j0))
    jp = p.Jp * b**3 / p.rho
    r2 = ((-s - jp * c) / (1.0 + jp), (-c + jp * s) / (1.0 + jp), e * (1.0 + jp) / (1.0 + jp),
          (1.0 - jp) / (1.0 + jp))
    mp = p.mp * b / p.rho
    r3 = ((-c + mp * s) / (1.0 + mp), (s + mp * c) / (1.0 + mp), e * (mp - 1.0) / (1.0 + mp),
          (1.0 + mp) / (1.0 + mp))
    return np.moveaxis(np.array((r0, r1, r2, r3)), (0, 1), (-2, -1))


def characteristic_function(p: LinkParameters, beta: float) -> float:
    """det 𝒜(β) in the bounded basis (same roots as the lecture's equation)."""
    return float(np.linalg.det(boundary_matrix(p, beta)))


def lecture_characteristic(p: LinkParameters, beta: float) -> float:
    """The lecture's closed-form characteristic equation, for any length ℓ.

    The lecture writes it for ℓ = 1; here β → βℓ, m_p/ρ → m_p/(ρℓ), J/ρ → J/(ρℓ³).
    The hub term is −(J0/ρ)β³(1 + c ch): the slide prints a factor 2 there, which
    contradicts its own numerical example (Ω², Φ', Φ_ℓ are reproduced only with 1) and
    the boundary-value problem (checked against finite elements in the tests).
    Overflows for βℓ ≳ 700: use it only as an independent check.
    """
    if p.clamped:
        raise FlexarmError("the lecture's closed form has no clamped case (take J0 → ∞)")
    ell, rho = p.length, p.rho
    bl = beta * ell
    m = p.mp / (rho * ell)
    j0 = p.J0 / (rho * ell**3)
    jp = p.Jp / (rho * ell**3)
    s, c, sh, ch = np.sin(bl), np.cos(bl), np.sinh(bl), np.cosh(bl)
    return float(
        (c * sh - s * ch)
        - 2 * m * bl * s * sh
        - m * bl**4 * (j0 + jp) * (c * sh - s * ch)
        - 2 * jp * bl**3 * c * ch
        - j0 * bl**3 * (1 + c * ch)
        + j0 * jp * bl**6 * (c * sh + s * ch)
        - m * j0 * jp * bl**7 * (1 - c * ch)
    )


def characteristic_roots(p: LinkParameters, n: int) -> np.ndarray:
    """The first ``n`` positive roots β_i [1/m] of det 𝒜(β) = 0, increasing.

    The rigid-body root β = 0 of a free hub is excluded. The scan is fine enough
    (π/(64ℓ) in βℓ, log-spaced below βℓ = 1) that consecutive roots, which are about
    π/ℓ apart for large i, cannot hide between two samples; each bracket is refined
    with Brent's method to machine precision.
    """
    if int(n) != n or n < 1:
        raise FlexarmError(f"modes must be an integer >= 1, got {n!r}")
    n = int(n)
    ell = p.length
    b_limit = (n + 4) * np.pi / ell * 4 + 10.0 / ell
    step = np.pi / (64.0 * ell)
    f = lambda b: characteristic_function(p, b)
    # the scan's samples, evaluated a block at a time (one batched determinant per block)
    grid = np.geomspace(1e-2, 1.0, 120)[:-1] / ell
    b_prev, f_prev = float(grid[0]), f(grid[0])
    samples = grid[1:]
    roots: list[float] = []
    block = 64 * (n + 2)
    while True:
        values = np.linalg.det(boundary_matrix(p, samples))
        for b, fb in zip(samples.tolist(), values.tolist()):
            if b > b_limit:
                raise FlexarmError(f"found only {len(roots)} of {n} roots below "
                                   f"β = {b_limit:.3g}")
            if fb == 0.0:
                roots.append(b)
            elif f_prev != 0.0 and np.sign(fb) != np.sign(f_prev):
                roots.append(brentq(f, b_prev, b, xtol=1e-15, rtol=1e-15, maxiter=200))
            b_prev, f_prev = b, fb
            if len(roots) >= n:
                return np.array(roots[:n])
        # past the logarithmic part: steps of π/(64ℓ) from the last sample, added one by one
        samples = np.fromiter(accumulate(repeat(step, block), initial=b_prev), float)[1:]
