"""Stable (non-causal) inversion of linear non-minimum-phase systems in the time domain.

For a strictly proper SISO or square MIMO system ``x' = A x + B u``, ``y = C x`` with
vector relative degree ``r = (r_1, ..., r_p)`` and invertible decoupling matrix, the
normal form splits the state into the output chain
``xi = (y_i, y_i', ..., y_i^(r_i - 1))_i = O x`` and the zero dynamics coordinates
``eta = N x`` (``N B = 0``)::

    y_i^(r_i) = C_i A^(r_i) x + C_i A^(r_i - 1) B u        (output chain)
    eta'      = A_eta_eta eta + A_eta_xi xi                 (zero dynamics, input free)

The eigenvalues of ``A_eta_eta`` are the transmission zeros. Tracking ``y_d`` exactly
forces ``xi = xi_d(t)``; the zero dynamics, driven by ``xi_d``, are split (ordered Schur
form plus a Sylvester equation) into a stable part, integrated forward from its rest
equilibrium before the motion, and an antistable part, integrated backward from its
rest equilibrium after the motion. The result is the unique bounded state trajectory
``x_d(t)`` and the non-causal input ``u_d(t)`` with pre-actuation (before the motion:
the antistable part charges up) and post-actuation (after it: the stable part decays).

Integration is exact for a forcing that is cubic between grid points: ``xi_d`` and its
derivative are known at every grid point (the output derivatives up to ``r_i``), so the
forcing is the cubic Hermite interpolant and each step is one matrix exponential
(error O(h^4)).

References
----------
Lecture "Robots with flexible links: modeling and control" (seeds/002), section
"Stable inversion of non-minimum phase system" (worked example
``P(s) = (s - 1)/(s (s + 2))``, ``y_d = 1 - exp(-alpha t)``) and "Inversion in the
frequency domain — remarks" (recast in the time domain with stable/antistable dynamics).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from flexarm.errors import FlexarmError, require_finite_array, require_positive
from flexarm.lti import propagate_cubic, schur_split, strictly_proper_abc, uniform_step

__all__ = [
    "NormalForm",
    "StableInversionResult",
    "causal_inversion",
    "exponential_trajectory",
    "normal_form",
    "stable_inversion",
]


# --------------------------------------------------------------------------- the worked example


def exponential_trajectory(alpha: float, t: np.ndarray, n_deriv: int, final: float = 1.0):
    """The worked example ``y_d(t) = final (1 - exp(-alpha t))`` for ``t >= 0`` (0 before).

    Returns shape ``(n_deriv + 1, len(t))``; ``alpha`` in [1/s].
    """
    a = require_positive("alpha", alpha)
    t = np.asarray(t, dtype=float)
    e = np.exp(-a * np.maximum(t, 0.0))
    rows = [final * (1.0 - e)]
    for k in range(1, n_deriv + 1):
        rows.append(final * (-((-a) ** k)) * e)
    Y = np.vstack(rows)
    Y[:, t < 0] = 0.0
    return Y


# --------------------------------------------------------------------------- normal form


@dataclass(frozen=True)
class NormalForm:
    """Linear normal form ``z = T x = (xi, eta)``.

    Attributes
    ----------
    r : tuple of int
        Relative degree of each output.
    T, Tinv : (n, n) arrays
        ``(xi, eta) = T x`` and its inverse.
    Delta : (m, m) array
        Decoupling matrix, rows ``C_i A^(r_i - 1) B``.
    Ar : (m, n) array
        Rows ``C_i A^(r_i)``: ``y_i^(r_i) = Ar_i x + Delta_i u``.
    A_eta_xi, A_eta_eta : arrays
        Zero dynamics ``eta' = A_eta_eta eta + A_eta_xi xi``.
    zeros : array
        Eigenvalues of ``A_eta_eta`` (the transmission zeros) [1/s].
    """

    r: tuple[int, ...]
    T: np.ndarray
    Tinv: np.ndarray
    Delta: np.ndarray
    Ar: np.ndarray
    A_eta_xi: np.ndarray
    A_eta_eta: np.ndarray
    zeros: np.ndarray

    @property
    def n_xi(self) -> int:
        return int(sum(self.r))


def _abc(sys) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    A, B, C = strictly_proper_abc(sys, "stable inversion")
    if B.shape[1] != C.shape[0]:
        raise FlexarmError(
            f"stable inversion needs a square system: {B.shape[1]} inputs, {C.shape[0]} outputs"
        )
    return A, B, C


def normal_form(sys, rtol: float = 1e-10) -> NormalForm:
    """Normal form of a strictly proper square system.

    The relative degree ``r_i`` is the first ``k`` with ``C_i A^(k-1) B != 0`` (relative to
    ``|C_i A^(k-1)| |B|``). ``N`` spans the left null space of ``B`` orthogonal to the
    rows ``C_i A^k``, ``k < r_i - 1`` (which lie in it), so that ``[O; N]`` is invertible.

    Raises
    ------
    FlexarmError
        No finite relative degree, or singular decoupling matrix.
    """
    A, B, C = _abc(sys)
    n, m = B.shape
    nB = max(np.linalg.norm(B, 2), 1e-300)
    rows_first: list[np.ndarray] = []
    rows_last: list[np.ndarray] = []
    Ar = []
    r = []
    for i in range(C.shape[0]):
        ci = C[i]
        v = ci.copy()
        for k in range(1, n + 1):
            cb = v @ B
            if np.linalg.norm(cb) > rtol * np.linalg.norm(v) * nB:
                r.append(k)
                rows_last.append(v.copy())
                Ar.append(v @ A)
                break
            rows_first.append(v.copy())
            v = v @ A
        else:
            raise FlexarmError(f"output {i} has no finite relative degree (not affected by u)")
    O_last = np.array(rows_last)
    Delta = O_last @ B
    if np.linalg.cond(Delta) > 1e12:
        raise FlexarmError("decoupling matrix is singular: the system is not invertible")
    # xi ordering: per output, y_i, y_i', ..., y_i^(r_i - 1)
    O = []
    idx = 0
    for i, ri in enumerate(r):
        O.extend(rows_first[idx : idx + ri - 1])
        O.append(rows_last[i])
        idx += ri - 1
    O = np.array(O)
    rho = int(sum(r))
    L = sla.null_space(B.T).T  # (n - m, n), L B = 0
    if rho < n:
        F = np.array(rows_first) if rows_first else np.zeros((0, n))
        if F.shape[0]:
            # coordinates of F's rows in the L basis, then the orthogonal complement there
            Fc = F @ L.T
            Nc = sla.null_space(Fc).T
            N = Nc @ L
        else:
            N = L
        if N.shape[0] != n - rho:
            raise FlexarmError("could not build zero-dynamics coordinates (rank defect)")
    else:
        N = np.zeros((0, n))
    T = np.vstack([O, N])
    Tinv = np.linalg.inv(T)
    At = T @ A @ Tinv
    A_eta_xi = At[rho:, :rho]
    A_eta_eta = At[rho:, rho:]
    zeros = np.linalg.eigvals(A_eta_eta) if rho < n else np.zeros(0, dtype=complex)
    return NormalForm(
        r=tuple(r), T=T, Tinv=Tinv, Delta=Delta, Ar=np.array(Ar),
        A_eta_xi=A_eta_xi, A_eta_eta=A_eta_eta, zeros=zeros,
    )


# --------------------------------------------------------------------------- inputs


def _desired_chain(yd, r: Sequence[int], K: int):
    """Stack ``xi_d`` (rho, K), its derivative (rho, K) and ``v = y^(r)`` (p, K)."""
    p = len(r)
    if isinstance(yd, np.ndarray) and yd.ndim == 2:
        if p != 1:
            raise FlexarmError(f"system has {p} outputs: pass yd as a list of {p} arrays")
        yd = [yd]
    if len(yd) != p:
        raise FlexarmError(f"yd must hold {p} outputs, got {len(yd)}")
    xi, dxi, v = [], [], []
    for i, (Yi, ri) in enumerate(zip(yd, r)):
        Yi = require_finite_array(f"yd[{i}]", Yi)
        if Yi.ndim != 2 or Yi.shape[1] != K:
            raise FlexarmError(f"yd[{i}] must have shape (>= {ri + 1}, {K}), got {Yi.shape}")
        if Yi.shape[0] < ri + 1:
            raise FlexarmError(
                f"yd[{i}] needs derivatives up to the relative degree {ri}: "
                f"{ri + 1} rows, got {Yi.shape[0]}"
            )
        xi.append(Yi[:ri])
        dxi.append(Yi[1 : ri + 1])
        v.append(Yi[ri])
    return np.vstack(xi), np.vstack(dxi), np.vstack(v)


# --------------------------------------------------------------------------- stable inversion


@dataclass(frozen=True)
class StableInversionResult:
    """Bounded non-causal inverse on the extended time grid.

    Attributes
    ----------
    t : (K,) array
        Time grid [s]: the given grid extended by ``pre`` before and ``post`` after.
    u : (m, K) array
        Input ``u_d(t)`` (e.g. joint torque [N m]).
    x : (n, K) array
        Bounded state trajectory ``x_d(t)``.
    y : (p, K) array
        Desired output ``C x_d(t)`` (held at rest values outside the given grid).
    t_motion : (float, float)
        First and last time of the given grid [s].
    x_start : (n,) array
        ``x_d`` at the first time of the given grid (the lecture's bounded ``x(0)``).
    zeros_stable, zeros_antistable : arrays
        Zero-dynamics eigenvalues integrated forward / backward [1/s].
    pre, post : float
        Lengths of the pre- and post-actuation windows [s].
    normal_form : NormalForm
    """

    t: np.ndarray
    u: np.ndarray
    x: np.ndarray
    y: np.ndarray
    t_motion: tuple[float, float]
    x_start: np.ndarray
    zeros_stable: np.ndarray
    zeros_antistable: np.ndarray
    pre: float
    post: float
    normal_form: NormalForm

    @property
    def x0(self) -> np.ndarray:
        """State at the first time of the extended grid (start of pre-actuation)."""
        return self.x[:, 0]


def _split(Aee: np.ndarray, tol: float):
    """Block-diagonalise ``Aee = V diag(As, Au) V^{-1}`` with Re(As) <= tol < Re(Au)."""
    k = Aee.shape[0]
    if k == 0:
        e = np.zeros((0, 0))
        return e, e, np.zeros((0, 0)), np.zeros((0, 0)), np.zeros((0, 0)), np.zeros((0, 0))
    sp = schur_split(Aee, tol)
    ns = sp.n_stable
    # eta = Z w, w = [s + X a; a]: eta = Vs s + Vu a
    Vs = sp.stable_basis
    Vu = sp.antistable_basis
    V = np.hstack([Vs, Vu])
    W = np.linalg.inv(V)
    return sp.T11, sp.T22, Vs, Vu, W[:ns], W[ns:]


def _problem(sys, t, yd):
    """Normal form, (A, B, C), the uniform grid (t, h, K) and the desired output chain."""
    nf = normal_form(sys)
    t = require_finite_array("t", t).ravel()
    h = uniform_step(t)
    xi, dxi, v = _desired_chain(yd, nf.r, t.size)
    return nf, _abc(sys), t, h, t.size, xi, dxi, v


def stable_inversion(
    sys,
    t: np.ndarray,
    yd,
    pre: float | None = None,
    post: float | None = None,
    decay: float = 1e-12,
    marginal_tol: float = 1e-9,
) -> StableInversionResult:
    """Bounded non-causal input and state reproducing ``y_d`` exactly.

    Parameters
    ----------
    sys : control.StateSpace
        Strictly proper SISO or square MIMO system, continuous time.
    t : (K,) array
        Uniform time grid of the desired motion [s]. Before ``t[0]`` and after ``t[-1]``
        the output is taken at rest at its end values (all derivatives zero); the output is
        reproduced exactly when the given derivatives vanish at both ends (rest-to-rest),
        or, for relative degree one, whenever ``y_d`` is continuous there.
    yd : (r + 1, K) array, or list of such arrays (one per output)
        Desired output and its derivatives up to the relative degree, row ``k`` being
        ``y_d^(k)`` (see :func:`flexarm.trajectory.rest_to_rest.rest_to_rest_derivatives`,
        :func:`exponential_trajectory`).
    pre, post : float, optional
        Pre-/post-actuation windows [s]; default ``ln(1/decay) / min |Re z|`` over the
        antistable / stable zeros (so the neglected tail is below ``decay``).
    decay : float
        Relative size of the neglected pre/post tails for the default windows.
    marginal_tol : float
        Zeros with ``|Re z| <= marginal_tol max(1, |z|)`` count as stable (forward).

    Returns
    -------
    StableInversionResult

    Notes
    -----
    With ``eta = V_s s + V_u a`` (stable ``s``, antistable ``a``) and
    ``g(t) = A_eta_xi xi_d(t)``: ``s' = A_s s + W_s g`` from ``s = -A_s^{-1} W_s g(t_0)``
    (rest) forward; ``a' = A_u a + W_u g`` from ``a = -A_u^{-1} W_u g(t_f)`` backward.
    Outside the grid the forcing is constant, so ``a`` is exactly constant after
    ``t_f`` and ``s`` exactly constant before ``t_0``; the pre-window carries the
    decaying ``a``, the post-window the decaying ``s``. Then
    ``x = T^{-1} (xi_d, eta)`` and ``u = Delta^{-1} (y_d^(r) - Ar x)``.

    References
    ----------
    Lecture seeds/002, "Stable inversion of non-minimum phase system".
    """
    nf, (A, B, C), t, h, K, xi, dxi, v = _problem(sys, t, yd)
    g, dg = nf.A_eta_xi @ xi, nf.A_eta_xi @ dxi
    Aee = nf.A_eta_eta
    k = Aee.shape[0]
    z = nf.zeros
    if k and np.any(np.abs(z) <= 1e-12 * max(1.0, np.max(np.abs(z)))):
        raise FlexarmError("a transmission zero at s = 0: no bounded inverse for rest-to-rest")
    tol = 0.0 if k == 0 else marginal_tol * max(1.0, float(np.max(np.abs(z))))
    As, Au, Vs, Vu, Ws, Wu = _split(Aee, tol)
    zs = np.linalg.eigvals(As) if As.size else np.zeros(0, dtype=complex)
    zu = np.linalg.eigvals(Au) if Au.size else np.zeros(0, dtype=complex)
    ln = np.log(1.0 / decay)
    if pre is None:
        pre = ln / np.min(np.real(zu)) if zu.size else 0.0
    if post is None:
        dec = np.real(zs)[np.real(zs) < -tol]
        post = ln / np.min(-dec) if dec.size else 0.0
    pre = float(pre)
    post = float(post)
    if pre < 0 or post < 0:
        raise FlexarmError("pre and post windows must be >= 0")
    npre = int(np.ceil(pre / h - 1e-9))
    npost = int(np.ceil(post / h - 1e-9))

    # rest values outside the motion: xi at rest = (y(t0), 0, ..., 0) per output
    rho = nf.n_xi
    xi_rest0 = np.zeros(rho)
    xi_restf = np.zeros(rho)
    pos = 0
    for ri in nf.r:
        xi_rest0[pos] = xi[pos, 0]
        xi_restf[pos] = xi[pos, -1]
        pos += ri
    g0, gf = nf.A_eta_xi @ xi_rest0, nf.A_eta_xi @ xi_restf
    ns, nu = As.shape[0], Au.shape[0]
    s_eq0 = -np.linalg.solve(As, Ws @ g0) if ns else np.zeros(0)
    s_eqf = -np.linalg.solve(As, Ws @ gf) if ns else np.zeros(0)
    a_eq0 = -np.linalg.solve(Au, Wu @ g0) if nu else np.zeros(0)
    a_eqf = -np.linalg.solve(Au, Wu @ gf) if nu else np.zeros(0)

    S_m = propagate_cubic(As, Ws, g, dg, h, s_eq0) if ns else np.zeros((0, K))
    A_m = propagate_cubic(Au, Wu, g, dg, h, a_eqf, backward=True) if nu else np.zeros((0, K))

    tpre = t[0] - h * np.arange(npre, 0, -1)
    tpost = t[-1] + h * np.arange(1, npost + 1)
    # closed forms outside the motion (constant forcing)
    if nu:
        dA = A_m[:, 0] - a_eq0
        A_pre = np.zeros((nu, npre))
        if npre:
            Pb = sla.expm(-Au * h)
            cur = dA.copy()
            for j in range(npre - 1, -1, -1):
                cur = Pb @ cur
                A_pre[:, j] = a_eq0 + cur
        A_post = np.repeat(a_eqf[:, None], npost, axis=1)
    else:
        A_pre, A_post = np.zeros((0, npre)), np.zeros((0, npost))
    if ns:
        dS = S_m[:, -1] - s_eqf
        S_pre = np.repeat(s_eq0[:, None], npre, axis=1)
        if npost:
            Ph = sla.expm(As * h)
            S_post = np.zeros((ns, npost))
            cur = dS.copy()
            for j in range(npost):
                cur = Ph @ cur
                S_post[:, j] = s_eqf + cur
        else:
            S_post = np.zeros((ns, 0))
    else:
        S_pre, S_post = np.zeros((0, npre)), np.zeros((0, npost))

    S_all = np.hstack([S_pre, S_m, S_post])
    A_all = np.hstack([A_pre, A_m, A_post])
    eta = Vs @ S_all + Vu @ A_all if k else np.zeros((0, S_all.shape[1]))
    xi_all = np.hstack(
        [
            np.repeat(xi_rest0[:, None], npre, axis=1),
            xi,
            np.repeat(xi_restf[:, None], npost, axis=1),
        ]
    )
    v_all = np.hstack([np.zeros((v.shape[0], npre)), v, np.zeros((v.shape[0], npost))])
    x = nf.Tinv @ np.vstack([xi_all, eta])
    u = np.linalg.solve(nf.Delta, v_all - nf.Ar @ x)
    t_all = np.concatenate([tpre, t, tpost])
    return StableInversionResult(
        t=t_all, u=u, x=x, y=C @ x, t_motion=(float(t[0]), float(t[-1])),
        x_start=x[:, npre].copy(), zeros_stable=zs, zeros_antistable=zu,
        pre=npre * h, post=npost * h, normal_form=nf,
    )


def causal_inversion(sys, t: np.ndarray, yd, x0: np.ndarray | None = None):
    """Plain (causal) inversion control integrated forward from ``x0``.

    Feeds ``u = Delta^{-1} (y_d^(r) - Ar x)`` back and integrates the closed loop
    ``x' = (A - B Delta^{-1} Ar) x + B Delta^{-1} y_d^(r)`` exactly (cubic forcing). For a
    non-minimum-phase system the internal state diverges like ``exp(z t)`` unless ``x0``
    is the unique bounded initial state; this is the lecture's "clearly unstable" inverse.

    Parameters
    ----------
    x0 : (n,) array, optional
        Initial state; default the rest state consistent with ``y_d(t0)`` (``eta = 0``).

    Returns
    -------
    x : (n, K) array, u : (m, K) array
    """
    nf, (A, B, C), t, h, K, xi, dxi, v = _problem(sys, t, yd)
    if x0 is None:
        z0 = np.concatenate([xi[:, 0], np.zeros(A.shape[0] - nf.n_xi)])
        x0 = nf.Tinv @ z0
    Dinv = np.linalg.inv(nf.Delta)
    Acl = A - B @ Dinv @ nf.Ar
    Bcl = B @ Dinv
    # the forcing y_d^(r) is known only at the samples: its slope for the cubic-Hermite
    # stepping comes from finite differences (second order, enough to show divergence)
    dv = np.gradient(v, h, axis=1)
    X = propagate_cubic(Acl, Bcl, v, dv, h, np.asarray(x0, dtype=float))
    U = Dinv @ (v - nf.Ar @ X)
    return X, U
