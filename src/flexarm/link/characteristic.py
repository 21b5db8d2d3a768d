"""The characteristic equation det 𝒜(β) = 0 of the link and its roots.

Lecture seed, "Dynamic modeling: solving the PDE and ODE" and "Characteristic equation".
The mode shape is written in a basis that stays bounded for large β,

    φ(x) = A sin βx + B cos βx + E e^{-βx} + F e^{β(x-ℓ)},

equivalent to the lecture's A sin + B cos + C sinh + D cosh (a non-singular change of
coefficients), so det 𝒜 has the same roots without overflow of cosh/sinh.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from flexarm.errors import FlexarmError
from flexarm.link.parameters import LinkParameters


def boundary_matrix(p: LinkParameters, beta: float) -> np.ndarray:
    """The 4×4 matrix 𝒜(β) acting on (A, B, E, F), rows scaled to unit size.

    Rows: φ(0) = 0; EIφ''(0) + J0ω²φ'(0) = 0 (clamped: φ'(0) = 0);
    EIφ''(ℓ) − J_pω²φ'(ℓ) = 0; EIφ'''(ℓ) + m_pω²φ(ℓ) = 0, with ω² = EIβ⁴/ρ.
    Scaling rows by positive factors keeps the sign and the roots of the determinant.
    """
    b = float(beta)
    ell = p.length
    s, c, e = np.sin(b * ell), np.cos(b * ell), np.exp(-b * ell)
    rows = np.empty((4, 4))
    rows[0] = (0.0, 1.0, 1.0, e)
    if p.clamped:
        rows[1] = (1.0, 0.0, -1.0, e)
    else:
        j0 = p.J0 * b**3 / p.rho
        rows[1] = np.array((j0, -1.0, 1.0 - j0, e * (1.0 + j0))) / (1.0 + j0)
    jp = p.Jp * b**3 / p.rho
    rows[2] = np.array((-s - jp * c, -c + jp * s, e * (1.0 + jp), 1.0 - jp)) / (1.0 + jp)
    mp = p.mp * b / p.rho
    rows[3] = np.array((-c + mp * s, s + mp * c, e * (mp - 1.0), 1.0 + mp)) / (1.0 + mp)
    return rows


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
    roots: list[float] = []
    grid = list(np.geomspace(1e-2, 1.0, 120)[:-1] / ell)
    step = np.pi / (64.0 * ell)
    f = lambda b: characteristic_function(p, b)
    b_prev = grid[0]
    f_prev = f(b_prev)
    i = 1
    b_limit = (n + 4) * np.pi / ell * 4 + 10.0 / ell
    while len(roots) < n:
        if i < len(grid):
            b = grid[i]
        else:
            b = b_prev + step
        i += 1
        if b > b_limit:
            raise FlexarmError(f"found only {len(roots)} of {n} roots below β = {b_limit:.3g}")
        fb = f(b)
        if fb == 0.0:
            roots.append(b)
        elif f_prev != 0.0 and np.sign(fb) != np.sign(f_prev):
            roots.append(brentq(f, b_prev, b, xtol=1e-15, rtol=1e-15, maxiter=200))
        b_prev, f_prev = b, fb
    return np.array(roots[:n])
