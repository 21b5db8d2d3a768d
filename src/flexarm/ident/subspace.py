"""MIMO subspace identification (N4SID, MOESP, CVA) from the LQ factor of block Hankel data.

The data enter only through the lower-triangular factor ``L`` of the stacked block Hankel
matrix ``H = [U_f; U_p; Y_p; Y_f] = L Q^T`` (:mod:`flexarm.ident.lq`). Every row-space
operation of Van Overschee & De Moor's unified theorem is then done on the coefficient
rows of ``L`` (a data row ``X = x Q^T`` is represented by its (k,) coefficients):

* orthogonal projection ``A/B = a b^T (b b^T)^+ b``;
* oblique projection ``A /_B C = (A/B^perp) (C/B^perp)^+ C``;
* ``O_i = Y_f /_{U_f} W_p`` with ``W_p = [U_p; Y_p]``, and the weighted SVD
  ``W1 O_i W2 = U S V^T`` with

  ========  ===============================================  =================
  method    W1                                               W2
  ========  ===============================================  =================
  n4sid     I                                                I
  moesp     I                                                Pi_{U_f^perp}
  cva       ((Y_f/U_f^perp)(Y_f/U_f^perp)^T + δ I)^{-1/2}    Pi_{U_f^perp}
  ========  ===============================================  =================

  (δ = ``CVA_REGULARISATION`` times the largest eigenvalue: the canonical weighting stays
  defined for nearly noise-free data, where ``Y_f/U_f^perp`` is rank deficient);
* extended observability ``Gamma_i = W1^{-1} U_1 S_1^{1/2}``; ``C`` = first block row,
  ``A`` from the shift invariance ``Gamma_i[p:] = Gamma_i[:-p] A`` (least squares);
* ``B, D`` from ``Gamma^perp (Y_f/[U_f; W_p]) U_f^+ = Gamma^perp H_i(B, D)`` (H_i the block
  Toeplitz matrix of Markov parameters), linear least squares in (D, B) (MOESP style);
* Kalman gain: states ``X_i = Gamma_i^+ O_i``, ``X_{i+1} = Gamma_{i-1}^+ O_{i-1}``, residual
  covariance of ``[X_{i+1}; Y_{i|i}] - [A B; C D][X_i; U_{i|i}]`` gives (Q, S, R); ``K``
  from the filter Riccati equation (:func:`scipy.linalg.solve_discrete_are`).

The entry point :func:`identify` (in :mod:`flexarm.ident.estimate`) adds channel scaling,
the horizon and order choice, stabilisation and the simulation-focused B, D.

References
----------
Seed 000, section 5 (CVA identification of a 10-state 3x3 model, D = 0).
P. Van Overschee, B. De Moor, *Subspace Identification for Linear Systems*, Kluwer 1996,
ch. 4 (unified theorem, weightings). M. Verhaegen, V. Verdult, *Filtering and System
Identification*, CUP 2007, ch. 9 (PO-MOESP, B/D estimation).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

OPEN_LOOP_METHODS = ("n4sid", "moesp", "cva")
#: relative Tikhonov term of the CVA weighting (fraction of the largest eigenvalue)
CVA_REGULARISATION = 1e-8
_RANK_RTOL = 1e-10


class _Rows:
    """Row indices of the stacked Hankel matrix for input/output time offsets."""

    def __init__(self, i: int, m: int, p: int):
        self.i, self.m, self.p = i, m, p

    def u(self, a: int, b: int) -> np.ndarray:
        """Rows of U at time offsets a..b-1 (0 <= a < b <= 2i)."""
        i, m = self.i, self.m
        idx = [((r - i) * m if r >= i else i * m + r * m) + np.arange(m) for r in range(a, b)]
        return np.concatenate(idx)

    def y(self, a: int, b: int) -> np.ndarray:
        i, p = self.i, self.p
        return 2 * i * self.m + np.arange(a * p, b * p)


# ---------------------------------------------------------------------------- projections
def _rowspace(b: np.ndarray) -> np.ndarray:
    """Orthonormal basis (r x k) of the row space of the coefficient matrix ``b``."""
    _, s, vt = np.linalg.svd(b, full_matrices=False)
    if s.size == 0 or s[0] == 0:
        return np.zeros((0, b.shape[1]))
    return vt[s > _RANK_RTOL * s[0]]


def _proj(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Orthogonal projection A/B of the rows of A onto the row space of B."""
    v = _rowspace(b)
    return (a @ v.T) @ v


def _perp(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A/B^perp."""
    return a - _proj(a, b)


def _oblique(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Oblique projection A /_B C of A along B onto C."""
    return _perp(a, b) @ np.linalg.pinv(_perp(c, b), rcond=_RANK_RTOL) @ c


def input_condition(L: np.ndarray, i: int, m: int, p: int) -> float:
    """Condition number of the input block Hankel matrix ``[U_p; U_f]`` (from ``L``)."""
    su = np.linalg.svd(L[_Rows(i, m, p).u(0, 2 * i)], compute_uv=False)
    return float(su[0] / max(su[-1], 1e-300))


# ---------------------------------------------------------------------------- order
def select_order(singular_values: np.ndarray, max_order: int) -> int:
    """Order at the largest gap ``log(s_n / s_{n+1})`` for n = 1..max_order."""
    s = np.asarray(singular_values, dtype=float)
    nmax = int(min(max_order, s.size - 1))
    if nmax < 1:
        return 1
    floor = max(s[0], 1e-300) * 1e-300
    ls = np.log(np.maximum(s[: nmax + 1], floor))
    return int(np.argmax(ls[:-1] - ls[1:]) + 1)


class Projection:
    """The weighted oblique projection of one LQ factor; :meth:`model` for each order."""

    def __init__(self, L: np.ndarray, i: int, m: int, p: int, method: str,
                 include_d: bool = True):
        self.L, self.i, self.m, self.p, self.method = L, i, m, p, method
        self.include_d = include_d
        rows = self.rows = _Rows(i, m, p)
        Uf, Up = L[rows.u(i, 2 * i)], L[rows.u(0, i)]
        Yp, Yf = L[rows.y(0, i)], L[rows.y(i, 2 * i)]
        Wp = np.vstack([Up, Yp])
        self.Uf, self.Wp = Uf, Wp
        self.O = O = _oblique(Yf, Uf, Wp)
        if method == "n4sid":
            self.W1inv = np.eye(i * p)
            OW = O
        else:
            OW = _perp(O, Uf)
            self.W1inv = np.eye(i * p)
            if method == "cva":
                Yfp = _perp(Yf, Uf)
                lam, V = np.linalg.eigh(Yfp @ Yfp.T)
                lam = np.clip(lam, 0.0, None) + CVA_REGULARISATION * max(lam[-1], 1e-300)
                self.W1inv = (V * np.sqrt(lam)) @ V.T
                OW = ((V / np.sqrt(lam)) @ V.T) @ OW
        self.U, self.singular_values, _ = np.linalg.svd(OW, full_matrices=False)
        self.max_order = (i - 1) * p
        self._Z = None

    def model(self, n: int):
        """(A, B, C, D, K, noise_cov) of order n from the subspace step."""
        i, m, p, L, rows = self.i, self.m, self.p, self.L, self.rows
        s = self.singular_values
        Gamma = self.W1inv @ (self.U[:, :n] * np.sqrt(s[:n]))
        C = Gamma[:p].copy()
        A = np.linalg.lstsq(Gamma[:-p], Gamma[p:], rcond=None)[0]
        if self._Z is None:
            self._Z = _proj(L[rows.y(i, 2 * i)], np.vstack([self.Uf, self.Wp]))
        Gp = scipy.linalg.null_space(Gamma.T).T  # (ip - n, ip)
        Mb = Gp @ self._Z @ np.linalg.pinv(self.Uf, rcond=_RANK_RTOL)
        B, D = _solve_bd(Gp, Mb, A, C, i, m, p, self.include_d)
        Ym, Um = L[rows.y(i + 1, 2 * i)], L[rows.u(i + 1, 2 * i)]
        Wpp = np.vstack([L[rows.u(0, i + 1)], L[rows.y(0, i + 1)]])
        Om = _oblique(Ym, Um, Wpp)
        Xi = np.linalg.pinv(Gamma) @ self.O
        Xi1 = np.linalg.pinv(Gamma[:-p]) @ Om
        Uii, Yii = L[rows.u(i, i + 1)], L[rows.y(i, i + 1)]
        res = np.vstack([Xi1 - A @ Xi - B @ Uii, Yii - C @ Xi - D @ Uii])
        cov = res @ res.T
        K, noise_cov = kalman_gain(A, C, cov[:n, :n], cov[:n, n:], cov[n:, n:])
        return A, B, C, D, K, noise_cov


def _solve_bd(Gp, M, A, C, i, m, p, include_d):
    """Least squares for (D, B) in ``M_l = G_l D + Xi_l B`` (l = 0..i-1).

    ``G_l`` are the p-column blocks of Gamma^perp and
    ``Xi_l = sum_{k > l} G_k C A^{k-l-1}`` (backward recursion).
    """
    n = A.shape[0]
    G = [Gp[:, l * p:(l + 1) * p] for l in range(i)]
    Xi = [None] * i
    Xi[i - 1] = np.zeros((Gp.shape[0], n))
    for l in range(i - 2, -1, -1):
        Xi[l] = G[l + 1] @ C + Xi[l + 1] @ A
    rhs = np.vstack([M[:, l * m:(l + 1) * m] for l in range(i)])
    if include_d:
        lhs = np.vstack([np.hstack([G[l], Xi[l]]) for l in range(i)])
        sol = np.linalg.lstsq(lhs, rhs, rcond=None)[0]
        return sol[p:], sol[:p]
    lhs = np.vstack(Xi)
    return np.linalg.lstsq(lhs, rhs, rcond=None)[0], np.zeros((p, m))


def kalman_gain(A, C, Q, S, R):
    """Steady-state predictor gain K and innovation covariance from noise covariances.

    Solves ``P = A P A^T + Q - (A P C^T + S)(C P C^T + R)^{-1}(A P C^T + S)^T`` and returns
    ``K = (A P C^T + S)(C P C^T + R)^{-1}``, ``C P C^T + R``. Falls back to ``K = 0``,
    ``R`` when the Riccati equation has no stabilising solution (e.g. noise-free data).
    """
    n, p = A.shape[0], C.shape[0]
    Q = 0.5 * (Q + Q.T)
    R = 0.5 * (R + R.T)
    R = R + 1e-12 * max(np.trace(R), 1e-300) * np.eye(p)
    try:
        P = scipy.linalg.solve_discrete_are(A.T, C.T, Q, R, s=S)
        Re = C @ P @ C.T + R
        K = np.linalg.solve(Re.T, (A @ P @ C.T + S).T).T
        if not np.all(np.isfinite(K)):
            raise ValueError("non-finite gain")
        return K, Re
    except (ValueError, np.linalg.LinAlgError):
        return np.zeros((n, p)), R
