"""The linear modal model of one link, its outputs and transfer functions.

Lecture seed, "Dynamic model: equations of motion of a single flexible link", "Addition of
dissipative effects", "Change of coordinates", "Choice of system output", "Transfer
functions: joint and tip level" and "Control-oriented remarks".
"""

from __future__ import annotations

from dataclasses import replace

import control
import numpy as np
from scipy.optimize import brentq

from flexarm.errors import FlexarmError
from flexarm.link.modes import LinkModes


def modal_model(m: LinkModes) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Matrices of M q̈ + D q̇ + K q = B τ in q = (θ, δ_1..δ_n).

    M = diag(J, I), D = diag(0, 2ZΩ), K = diag(0, Ω²), B = (1, Φ'(0)). θ is the angle of
    the rigid line through the centre of mass [rad], δ_i modal amplitudes, τ [N m].
    """
    if m.params.clamped:
        raise FlexarmError("a clamped link has no rigid joint coordinate: use it as assumed modes")
    n = m.n
    M = np.diag(np.concatenate([[m.J], np.ones(n)]))
    D = np.diag(np.concatenate([[0.0], 2.0 * m.zeta * m.omega]))
    K = np.diag(np.concatenate([[0.0], m.omega**2]))
    B = np.concatenate([[1.0], m.dphi0])[:, None]
    return M, D, K, B


def clamped_model(
    m: LinkModes, viscous_friction: float = 0.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The same model in clamped-angle coordinates (θ_c, δ), θ_c = θ + Φ'ᵀδ.

    M = [[J, −JΦ'ᵀ], [−JΦ', I + JΦ'Φ'ᵀ]], D = diag(F_v, 2ZΩ), K = diag(0, Ω²), B = (1, 0):
    the torque enters only the first equation (lecture, "Change of coordinates").
    """
    _, D, K, _ = modal_model(m)
    J, f = m.J, m.dphi0
    n = m.n
    M = np.empty((n + 1, n + 1))
    M[0, 0] = J
    M[0, 1:] = M[1:, 0] = -J * f
    M[1:, 1:] = np.eye(n) + J * np.outer(f, f)
    D = D.copy()
    D[0, 0] = viscous_friction
    B = np.zeros((n + 1, 1))
    B[0, 0] = 1.0
    return M, D, K, B


def output_row(m: LinkModes, output: str | float) -> np.ndarray:
    """Row c with y = c·q for q = (θ, δ).

    ``"clamped"``: θ_c = θ + Σφ_i'(0)δ_i; ``"tip"``: θ_t = θ + Σφ_i(ℓ)/ℓ δ_i; ``"com"``:
    θ itself, the angle of the centre-of-mass frame (no modal weights: P = 1/(J s²),
    lecture, "Control-oriented remarks": total pole-zero cancellation at the CoM); a number
    x ∈ (0, ℓ]: θ_x = θ + Σφ_i(x)/x δ_i [rad].
    """
    if isinstance(output, str):
        if output == "clamped":
            w = m.dphi0
        elif output == "tip":
            w = m.phiL / m.params.length
        elif output == "com":
            w = np.zeros(m.n)
        else:
            raise FlexarmError(f"output must be 'clamped', 'tip', 'com' or a point x, got "
                               f"{output!r}")
    else:
        x = float(output)
        if not 0.0 < x <= m.params.length:
            raise FlexarmError(f"output point x must lie in (0, {m.params.length}] m, got {x}")
        w = m.phi(x)[:, 0] / x
    return np.concatenate([[1.0], w])


def state_space(m: LinkModes, outputs=("clamped", "tip")) -> control.StateSpace:
    """State-space model τ → outputs, state (θ, δ, θ̇, δ̇).

    Each output is ``"clamped"``, ``"tip"`` or a point x [m] (see :func:`output_row`).
    """
    M, D, K, B = modal_model(m)
    nq = M.shape[0]
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((nq, nq)), np.eye(nq)], [-Minv @ K, -Minv @ D]])
    Bs = np.vstack([np.zeros((nq, 1)), Minv @ B])
    C = np.array([np.concatenate([output_row(m, o), np.zeros(nq)]) for o in outputs])
    return control.ss(A, Bs, C, np.zeros((len(outputs), 1)))


def _numerator_denominator(m: LinkModes, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Polynomials of P(s) = 1/(Js²) + Σ b_i /(s² + 2ζ_iω_is + ω_i²) with b_i = φ_i'(0) w_i."""
    d = [np.array([1.0, 2.0 * z * w, w * w]) for z, w in zip(m.zeta, m.omega)]
    prod = np.array([1.0])
    for di in d:
        prod = np.polymul(prod, di)
    num = prod / m.J
    b = m.dphi0 * weights
    for i, bi in enumerate(b):
        others = np.array([1.0])
        for j, dj in enumerate(d):
            if j != i:
                others = np.polymul(others, dj)
        num = np.polyadd(num, bi * np.polymul([1.0, 0.0, 0.0], others))
    den = np.polymul([1.0, 0.0, 0.0], prod)
    return num, den


def transfer_function(m: LinkModes, output: str | float = "clamped") -> control.TransferFunction:
    """P_c(s), P_t(s) or P_x(s): torque [N m] → angle [rad] (lecture, "Transfer functions").

    Built from the modal sum P(s) = 1/(Js²) + Σ φ_i'(0)w_i/(s² + 2ζ_iω_is + ω_i²), with
    w the output weights of :func:`output_row`. Numerator coefficients below 1e-12 of
    the largest are dropped so that the relative degree is exact at x*.
    """
    w = output_row(m, output)[1:]
    num, den = _numerator_denominator(m, w)
    return control.tf(_trim(num, m.omega[-1]), den)


def transfer_zeros(m: LinkModes, output: str | float = "clamped") -> np.ndarray:
    """Finite zeros of P_c, P_t or P_x [rad/s], from the scaled numerator polynomial."""
    w = output_row(m, output)[1:]
    num, _ = _numerator_denominator(m, w)
    return _scaled_roots(_trim(num, m.omega[-1]), m.omega[-1])


def _trim(num: np.ndarray, s0: float, rtol: float = 1e-12) -> np.ndarray:
    """Drop leading coefficients that are round-off, judged in σ = s/s0."""
    num = np.asarray(num, dtype=float)
    scaled = np.abs(num) * s0 ** np.arange(num.size - 1, -1, -1)
    k = 0
    while k < num.size - 1 and scaled[k] <= rtol * scaled.max():
        k += 1
    return num[k:]


def _scaled_roots(poly: np.ndarray, s0: float) -> np.ndarray:
    """Roots of a polynomial in s computed in σ = s/s0 for conditioning."""
    deg = poly.size - 1
    if deg < 1:
        return np.zeros(0, dtype=complex)
    scaled = poly * s0 ** np.arange(deg, -1, -1)
    return np.roots(scaled) * s0


def leading_zero_coefficient(m: LinkModes, x: float) -> float:
    """1/J + Σ_i φ_i'(0) φ_i(x)/x: the coefficient of s^{2n} in the numerator of P_x(s).

    It vanishes where the highest pair of zeros of P_x escapes to infinity.
    """
    return float(1.0 / m.J + np.sum(m.dphi0 * m.phi(x)[:, 0] / x))


def zero_crossings(m: LinkModes, samples: int = 400) -> np.ndarray:
    """Points x ∈ (0, ℓ] [m] where a pair of zeros of P_x(s) passes through infinity.

    Lecture, "Control-oriented remarks": moving the output along the link, the zeros of
    P_x migrate on the imaginary axis; each time the leading numerator coefficient
    1/J + Σφ_i'(0)φ_i(x)/x changes sign, one pair escapes to infinity and comes back on
    the real axis (±σ, non-minimum phase). With n modes there are n such points: before
    the first, all zeros are on the imaginary axis (minimum phase); beyond the last (e.g.
    at the tip), all pairs are real or in symmetric quadruplets.
    """
    ell = m.params.length
    xs = np.linspace(ell * 1e-3, ell, samples)
    f = lambda x: leading_zero_coefficient(m, x)
    vals = np.array([f(x) for x in xs])
    out = []
    for a, b, fa, fb in zip(xs[:-1], xs[1:], vals[:-1], vals[1:]):
        if fa != 0.0 and np.sign(fa) != np.sign(fb):
            out.append(brentq(f, a, b, xtol=1e-14))
    return np.array(out)


def zero_free_point(m: LinkModes, tol: float = 1e-6) -> float | None:
    """The point x* where P_x(s) has no finite zeros (relative degree 2(n+1)), or None.

    A candidate is a point of :func:`zero_crossings`; it is x* only if there every other
    non-constant coefficient of the undamped numerator vanishes too (relative size below
    ``tol`` with s scaled by ω_n). This holds exactly for one mode. For n > 1 the n pairs
    escape at n distinct points spread along the link (on the lecture's link, 0.09 to
    0.97 m for n = 10), so no point output has a relative degree above 4 and there is no
    such x (None); the lecture's remark ("Control-oriented remarks", "Rest-to-rest motion:
    remarks") holds for one mode (:mod:`flexarm.experiments.lecture_zeros` computes it).
    """
    for x in zero_crossings(m):
        if _relative_degree_defect(m, x) < tol:
            return float(x)
    return None


def _relative_degree_defect(m: LinkModes, x: float) -> float:
    """Largest non-constant coefficient of the undamped numerator of P_x relative to the
    constant one, with s scaled by ω_n (0 when P_x has no finite zeros)."""
    undamped = LinkModes(replace(m.params, damping=0.0), m.beta, m.coeffs)
    num, _ = _numerator_denominator(undamped, output_row(m, x)[1:])
    deg = num.size - 1
    scaled = num * m.omega[-1] ** np.arange(deg, -1, -1)
    return float(np.max(np.abs(scaled[:-1])) / abs(scaled[-1]))


def interlacing(m: LinkModes, output: str | float = "clamped", rtol: float = 1e-9):
    """Whether the zeros of the undamped P_output(s) lie on the imaginary axis and precede
    and alternate with the flexible poles, ``0 < z_1 < ω_1 < z_2 < ω_2 < ... < z_n < ω_n``
    (lecture, "Control-oriented remarks": the passivity of P_c).

    Returns ``(holds, z, ω)``: ``z`` the zero magnitudes [rad/s] of the upper half-plane,
    increasing (NaN-free only when every zero is imaginary), ``ω`` the mode frequencies.
    A zero counts as imaginary when ``|Re z| <= rtol |z|``.
    """
    undamped = LinkModes(replace(m.params, damping=0.0), m.beta, m.coeffs)
    z = transfer_zeros(undamped, output)
    imaginary = bool(z.size == 2 * m.n and np.all(np.abs(z.real) <= rtol * np.abs(z)))
    upper = np.sort(np.abs(z[z.imag > 0])) if imaginary else np.sort(np.abs(z))[::2]
    w = np.sort(m.omega)
    if not imaginary or upper.size != w.size:
        return False, upper, w
    seq = np.empty(2 * w.size)
    seq[0::2], seq[1::2] = upper, w
    return bool(np.all(np.diff(seq) > 0) and seq[0] > 0), upper, w
