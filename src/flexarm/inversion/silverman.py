"""Silverman's structure algorithm: the inverse of a square MIMO linear system.

For ``x' = A x + B u``, ``y = C x + D u`` (p outputs, m = p inputs), output i has relative
degree ``r_i``: the smallest k >= 1 with ``c_i A^(k-1) B != 0`` (``r_i = 0`` when the
feed-through row ``d_i != 0``). Differentiating output i ``r_i`` times (seed 000, eqs. 2-4,
generalised to a different r_i per output):

.. math::
    y_i^{(r_i)} = c_i A^{r_i} x + c_i A^{r_i - 1} B u  \\quad\\Longrightarrow\\quad
    v = E x + \\Delta u,

with the decoupling matrix ``Delta`` (rows ``c_i A^(r_i - 1) B``, or ``d_i``) and
``E`` (rows ``c_i A^(r_i)``, or ``c_i``). If ``Delta`` is invertible (eq. 5)
``u = Delta^{-1} (v - E x)`` and the inverse system (eq. 6) is

.. math::
    \\hat A = A - B \\Delta^{-1} E,\\quad \\hat B = B \\Delta^{-1},\\quad
    \\hat C = -\\Delta^{-1} E,\\quad \\hat D = \\Delta^{-1},

whose input is ``v = (y_1^(r_1), ..., y_p^(r_p))`` and whose output is u. In discrete time
the same algebra holds with the derivative replaced by the advance: ``r_i`` is the delay
(in samples) of output i and ``v_i(k) = y_i(k + r_i)``.

Poles of the inverse. ``hat A`` has ``sum r_i`` eigenvalues at s = 0 (z = 0 in discrete
time): the integrator chains that rebuild ``y_i, ..., y_i^(r_i - 1)`` from ``v`` (the seed's
"pole near the origin"). The other ``n - sum r_i`` are the zero dynamics: ``hat A``
restricted to its invariant subspace ``ker T_xi`` (``T_xi`` stacks ``c_i A^k``,
k < r_i), i.e. the transmission zeros of the model. They are computed on that subspace
(no perturbation of the multiple eigenvalue at 0) and checked against the invariant zeros
from the Rosenbrock pencil (:func:`invariant_zeros`). Unstable ones (Re > 0, |z| > 1)
make the inverse unstable: the model is non-minimum-phase.

Closest minimum-phase model (:func:`closest_minimum_phase`). The seed settled on a
minimum-phase model to avoid inverting a non-minimum-phase one. We mirror each unstable
zero (s -> -conj(s); z -> 1/conj(z)) by a left factor ``M(s) = I + (phi(s) - 1) w w^H``
with ``w`` the zero's output direction and ``phi(s) = g (s - z')/(s - z)``, ``|phi| = 1``
on the stability boundary and ``phi = 1`` at DC. ``G_mp = M G`` therefore keeps the poles,
the DC gain and the singular values of ``G`` on the imaginary axis (unit circle); only
the zero moves. ``A, B`` are kept and ``C, D`` re-fitted (exactly, by linear least
squares on a frequency grid).

References
----------
Seed 000, section 5, eqs. 2-6 (Silverman inverse of the identified 10-state model).
L. M. Silverman, "Inversion of multivariable linear systems", IEEE TAC 14 (1969).
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg

from flexarm.errors import FlexarmError
from flexarm.lti import abcd

__all__ = [
    "SilvermanInverse",
    "closest_minimum_phase",
    "invariant_zeros",
    "relative_degrees",
    "silverman_inverse",
]

_RTOL = 1e-10


def _is_unstable(z: np.ndarray, dt: float, tol: float = 1e-9) -> np.ndarray:
    z = np.asarray(z, dtype=complex)
    return np.abs(z) > 1 + tol if dt else z.real > tol * np.maximum(1.0, np.abs(z))


def relative_degrees(A, B, C, D=None, rtol: float = _RTOL) -> tuple[int, ...]:
    """Relative degree r_i of each output (0 if its feed-through row is non-zero).

    A row ``c_i A^(k-1) B`` counts as zero when its norm is below
    ``rtol * ||c_i|| ||A||^(k-1) ||B||``.

    Raises FlexarmError if an output is not affected by any input.
    """
    A, B, C = (np.asarray(x, dtype=float) for x in (A, B, C))
    n = A.shape[0]
    D = np.zeros((C.shape[0], B.shape[1])) if D is None else np.asarray(D, dtype=float)
    nA, nB = max(np.linalg.norm(A, 2), 1e-300), max(np.linalg.norm(B, 2), 1e-300)
    out = []
    for i in range(C.shape[0]):
        ci = C[i]
        if np.linalg.norm(D[i]) > rtol * (np.linalg.norm(ci) * nB + np.linalg.norm(D[i])):
            out.append(0)
            continue
        row, scale = ci.copy(), np.linalg.norm(ci) * nB
        for k in range(1, n + 1):
            if np.linalg.norm(row @ B) > rtol * scale:
                out.append(k)
                break
            row, scale = row @ A, scale * nA
        else:
            raise FlexarmError(f"output {i + 1} is not affected by any input: "
                               "the system is not invertible")
    return tuple(out)


@dataclass(frozen=True)
class SilvermanInverse:
    """The inverse system of eq. 6 and what it needs.

    Attributes
    ----------
    A, B, C, D : arrays (n, n), (n, p), (m, n), (m, p)
        ``hat A, hat B, hat C, hat D``; input ``v = (y_i^(r_i))_i`` (continuous) or
        ``(y_i(k + r_i))_i`` (discrete), output u.
    relative_degree : tuple of int, r_i per output.
    decoupling : (p, m) array, Delta.
    E : (p, n) array, rows ``c_i A^(r_i)`` (``c_i`` where r_i = 0).
    T_xi : (sum r, n) array, rows ``c_i A^k`` for k = 0..r_i - 1, output by output:
        ``T_xi x = (y_1, y_1', ..., y_1^(r_1 - 1), y_2, ...)``.
    dt : float, 0 for continuous time, else the sampling interval [s].
    zeros : (n - sum r,) complex array, eigenvalues of the zero dynamics = transmission
        zeros of the model = poles of the inverse other than the sum r at the origin.
    unstable_zeros : the zeros with Re > 0 (|z| > 1 discrete): poles of an unstable inverse.
    pencil_zeros : the same zeros computed independently from the Rosenbrock pencil
        (:func:`invariant_zeros`); ``zero_mismatch`` is the largest distance between the two.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    relative_degree: tuple[int, ...]
    decoupling: np.ndarray
    E: np.ndarray
    T_xi: np.ndarray
    dt: float
    zeros: np.ndarray
    unstable_zeros: np.ndarray
    pencil_zeros: np.ndarray = None  # type: ignore[assignment]

    @property
    def zero_mismatch(self) -> float:
        """Largest distance between ``zeros`` and ``pencil_zeros`` (nan if not computed)."""
        if self.pencil_zeros is None or self.pencil_zeros.size != self.zeros.size:
            return float("nan")
        a, b = list(self.zeros), list(self.pencil_zeros)
        worst = 0.0
        for z in a:
            k = int(np.argmin([abs(w - z) for w in b]))
            worst = max(worst, abs(b.pop(k) - z))
        return worst

    @property
    def minimum_phase(self) -> bool:
        """True if no transmission zero is unstable (the inverse's zero dynamics are stable)."""
        return self.unstable_zeros.size == 0

    @property
    def input_labels(self) -> list[str]:
        """Names of the inverse's inputs, e.g. ``["y1^(2)", "y2^(1)"]`` or ``y1(k+2)``."""
        if self.dt:
            return [f"y{i + 1}(k+{r})" for i, r in enumerate(self.relative_degree)]
        return [f"y{i + 1}^({r})" for i, r in enumerate(self.relative_degree)]

    @property
    def poles(self) -> np.ndarray:
        """Eigenvalues of hat A (sum r of them at the origin, up to rounding)."""
        return np.linalg.eigvals(self.A)

    def to_statespace(self) -> control.StateSpace:
        """``control.StateSpace`` (hat A, hat B, hat C, hat D) from v to u (with dt)."""
        return control.ss(self.A, self.B, self.C, self.D, self.dt if self.dt else 0)

    def report(self) -> dict:
        """JSON-able summary: relative degrees, zeros [re, im], unstable zeros, flag."""
        return {
            "relative_degree": list(self.relative_degree),
            "inputs": self.input_labels,
            "zeros": [[float(z.real), float(z.imag)] for z in self.zeros],
            "unstable_zeros": [[float(z.real), float(z.imag)] for z in self.unstable_zeros],
            "minimum_phase": self.minimum_phase,
            "zero_mismatch_vs_pencil": self.zero_mismatch,
        }


def silverman_inverse(sys, require_minimum_phase: bool = False,
                      rtol: float = _RTOL) -> SilvermanInverse:
    """Inverse of a square system by Silverman's structure algorithm (seed 000, eqs. 2-6).

    Parameters
    ----------
    sys : control.StateSpace (continuous or discrete) or (A, B, C, D[, dt])
        Square model (as many inputs as outputs), e.g. ``IdentifiedModel.to_continuous()``.
    require_minimum_phase : bool
        Raise :class:`FlexarmError` listing the unstable inverse poles if the model is
        non-minimum-phase (otherwise they are reported in ``unstable_zeros``).
    rtol : relative tolerance for the relative degrees and the rank of Delta.

    Raises
    ------
    FlexarmError
        Non-square system, an output unaffected by the inputs, singular decoupling matrix
        (the system has no inverse of this form), or (on request) non-minimum phase.
    """
    A, B, C, D, dt = abcd(sys)
    n, m = B.shape
    p = C.shape[0]
    if p != m:
        raise FlexarmError(f"Silverman inverse needs a square system: {p} outputs, {m} inputs")
    r = relative_degrees(A, B, C, D, rtol)
    Delta = np.empty((p, m))
    E = np.empty((p, n))
    chain = []
    for i, ri in enumerate(r):
        if ri == 0:
            Delta[i], E[i] = D[i], C[i]
            continue
        row = C[i].copy()
        for _ in range(ri - 1):
            chain.append(row.copy())
            row = row @ A
        chain.append(row.copy())
        Delta[i] = row @ B
        E[i] = row @ A
    sv = np.linalg.svd(Delta, compute_uv=False)
    if sv[-1] <= 1e-9 * sv[0]:
        raise FlexarmError(
            f"decoupling matrix Delta (rows c_i A^(r_i-1) B, relative degrees {list(r)}) is "
            f"singular (rank {int(np.sum(sv > 1e-9 * sv[0]))} of {p}, condition "
            f"{sv[0] / max(sv[-1], 1e-300):.3g}): no Silverman inverse of this form"
        )
    Dinv = np.linalg.inv(Delta)
    Ahat = A - B @ Dinv @ E
    Bhat = B @ Dinv
    Chat = -Dinv @ E
    T_xi = np.array(chain).reshape(-1, n)
    if T_xi.shape[0] < n:
        Z = scipy.linalg.null_space(T_xi) if T_xi.size else np.eye(n)
        zeros = np.linalg.eigvals(Z.T @ Ahat @ Z)
    else:
        zeros = np.zeros(0, dtype=complex)
    zeros = np.sort_complex(zeros.astype(complex))
    unstable = zeros[_is_unstable(zeros, dt)]
    pencil = invariant_zeros((A, B, C, D, dt), n_zeros=zeros.size) if zeros.size else zeros
    inv = SilvermanInverse(A=Ahat, B=Bhat, C=Chat, D=Dinv, relative_degree=r, decoupling=Delta,
                           E=E, T_xi=T_xi, dt=dt, zeros=zeros, unstable_zeros=unstable,
                           pencil_zeros=pencil)
    if require_minimum_phase and unstable.size:
        raise FlexarmError(
            "the model is non-minimum-phase: unstable inverse pole(s) "
            + ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" for z in unstable)
            + " (use closest_minimum_phase or stable inversion)"
        )
    return inv


def _pencil_eigs(A, B, C, D) -> np.ndarray:
    n = A.shape[0]
    M = np.block([[A, B], [C, D]])
    N = np.zeros_like(M)
    N[:n, :n] = np.eye(n)
    alpha, beta = scipy.linalg.eig(M, N, right=False, homogeneous_eigvals=True)
    ok = np.abs(beta) > 0
    return alpha[ok] / beta[ok]


def invariant_zeros(sys, n_zeros: int | None = None, big: float = 1e5,
                    rtol: float = 1e-6) -> np.ndarray:
    """Invariant zeros of a square system: finite generalized eigenvalues of the
    Rosenbrock pencil ``[[A, B], [C, D]] - s [[I, 0], [0, 0]]`` (:func:`scipy.linalg.eig`).

    Independent of the Silverman construction; used to cross-check ``SilvermanInverse.zeros``.
    The infinite eigenvalues of a pencil with relative degree r > 1 are ill conditioned and
    come out as large finite numbers (~ eps^(-1/r)). With ``n_zeros`` the ``n_zeros``
    eigenvalues of smallest modulus are kept. Otherwise a value is kept only if it is
    reproduced (within ``rtol`` relative) by the pencil of the same system in other
    coordinates (fixed random orthogonal state, input and output transformations, which leave
    the zeros invariant but move the spurious values) and ``|s| < big * ||[[A, B], [C, D]]||``.
    """
    A, B, C, D, _ = abcd(sys)
    n, m = B.shape
    p = C.shape[0]
    if p != m:
        raise FlexarmError(f"invariant zeros need a square system: {p} outputs, {m} inputs")
    lam = _pencil_eigs(A, B, C, D)
    if n_zeros is not None:
        return np.sort_complex(lam[np.argsort(np.abs(lam))][: int(n_zeros)])
    scale = max(np.linalg.norm(np.block([[A, B], [C, D]]), 1), 1e-300)
    lam = lam[np.abs(lam) < big * scale]
    rng = np.random.default_rng(12345)
    Q = scipy.linalg.qr(rng.standard_normal((n, n)))[0]
    Tu = scipy.linalg.qr(rng.standard_normal((m, m)))[0]
    Ty = scipy.linalg.qr(rng.standard_normal((p, p)))[0]
    other = _pencil_eigs(Q.T @ A @ Q, Q.T @ B @ Tu, Ty @ C @ Q, Ty @ D @ Tu)
    keep = [z for z in lam
            if other.size and np.min(np.abs(other - z)) <= rtol * max(1.0, abs(z), 1e-3 * scale)]
    return np.sort_complex(np.array(keep, dtype=complex))


def _mirror(z: complex, dt: float) -> complex:
    return 1.0 / np.conj(z) if dt else -np.conj(z)


def _frequency_points(A: np.ndarray, dt: float, zs, k: int = 120) -> np.ndarray:
    ev = np.abs(np.linalg.eigvals(A))
    if dt:
        th = np.linspace(0.003, np.pi - 0.003, k)
        return np.exp(1j * th)
    mags = np.concatenate([ev[ev > 0], np.abs(np.asarray(zs))])
    lo = max(float(mags.min()) if mags.size else 1.0, 1e-6) / 30
    hi = max(float(mags.max()) if mags.size else 1.0, lo * 10) * 30
    return 1j * np.geomspace(lo, hi, k)


def closest_minimum_phase(sys, rtol: float = 1e-9) -> control.StateSpace:
    """The minimum-phase model closest to ``sys``: unstable zeros mirrored, A and C kept.

    ``G_mp(s) = G(s) M_1(s) ... M_k(s)`` with one factor ``M = I + (phi - 1) w w^H`` per
    unstable zero z (input direction w: ``G(z) w = 0``, from the right null vector of the
    Rosenbrock pencil at z), ``phi(s) = g (s - z')/(s - z)``, ``z' = -conj(z)`` (discrete:
    ``1/conj(z)``) and ``g`` such that ``phi(0) = 1`` (discrete ``phi(1) = 1``); ``|phi| = 1``
    on the imaginary axis (unit circle), so each M is unitary there.

    Consequences: same poles, same DC gain, same singular values on the imaginary axis
    (unit circle), zeros z -> z', and -- because the factor acts on the input side -- the
    same relative degree of every output (the decoupling matrix becomes ``Delta M(inf)``,
    still invertible), so the result can be fed to :func:`silverman_inverse`. ``B`` and
    ``D`` are re-fitted by linear least squares on a frequency grid (exact up to rounding:
    ``G M`` is realisable with the same A and C).

    Returns ``sys`` unchanged (as a ``control.StateSpace``) when it is minimum phase.
    """
    A, B, C, D, dt = abcd(sys)
    n = A.shape[0]
    zs = invariant_zeros((A, B, C, D, dt))
    bad = zs[_is_unstable(zs, dt)]
    if bad.size == 0:
        return control.ss(A, B, C, D, dt if dt else 0)
    order = np.lexsort((-bad.imag, np.round(bad.real, 8)))  # conjugate pairs together
    bad = bad[order]
    pts = _frequency_points(A, dt, zs)
    Y = np.stack([np.linalg.solve((s * np.eye(n) - A).T, C.T).T for s in pts])  # (K, p, n)
    Yv = np.concatenate(list(Y), axis=0)  # (K p, n)
    Bc, Dc = B.astype(complex), D.astype(complex)
    for z in bad:
        M0 = np.block([[A - z * np.eye(n), Bc], [C, Dc]])
        _, _, Vh = np.linalg.svd(M0)
        w = Vh[-1].conj()[n:]  # M0 [x; w] = 0
        if np.linalg.norm(w) < 1e-12:
            raise FlexarmError(f"cannot mirror zero {z:.4g}: no input direction")
        w = w / np.linalg.norm(w)
        zp = _mirror(z, dt)
        g = (1 - z) / (1 - zp) if dt else z / zp
        P = np.outer(w, w.conj())
        G = np.einsum("kpn,nm->kpm", Y, Bc) + Dc
        phi = g * (pts - zp) / (pts - z)
        target = G + (phi - 1)[:, None, None] * np.einsum("kpi,ij->kpj", G, P)
        Dc = Dc + (g - 1) * Dc @ P
        T = np.concatenate(list(target - Dc), axis=0)  # (K p, m)
        Bc = np.linalg.lstsq(Yv, T, rcond=None)[0]
    scale = max(np.abs(Bc).max(), 1e-300)
    if np.abs(Bc.imag).max() > 1e-6 * scale or np.abs(Dc.imag).max() > 1e-6 * max(
            np.abs(Dc).max(), 1.0):
        raise FlexarmError("minimum-phase re-fit did not give a real model (zeros not in "
                           "conjugate pairs?)")
    return control.ss(A, Bc.real, C, Dc.real, dt if dt else 0)
