"""MIMO subspace identification (N4SID, MOESP, CVA) from the LQ factor of block Hankel data.

The data enter only through the lower-triangular factor ``L`` of the stacked block Hankel
matrix ``H = [U_f; U_p; Y_p; Y_f] = L Q^T`` (``Q`` orthonormal, never formed). ``L`` is
accumulated chunk by chunk (Householder ``R <- qr([R; H_chunk^T])``, or CholeskyQR2 over the
chunks, see :func:`hankel_lq`), so memory is bounded by ``chunk_rows x 2 i (m + p)``
whatever the record length: no N x N (nor N x k Q) matrix.

Every row-space operation of Van Overschee & De Moor's unified theorem is then done on the
coefficient rows of ``L`` (a data row ``X = x Q^T`` is represented by its (k,) coefficients):

* orthogonal projection ``A/B = a b^T (b b^T)^+ b``;
* oblique projection ``A /_B C = (A/B^perp) (C/B^perp)^+ C``;
* ``O_i = Y_f /_{U_f} W_p`` with ``W_p = [U_p; Y_p]``, and the weighted SVD
  ``W1 O_i W2 = U S V^T`` with

  ========  ===============================================  =================
  method    W1                                               W2
  ========  ===============================================  =================
  n4sid     I                                                I
  moesp     I                                                Pi_{U_f^perp}
  cva       ((Y_f/U_f^perp)(Y_f/U_f^perp)^T)^{-1/2}          Pi_{U_f^perp}
  ========  ===============================================  =================

* extended observability ``Gamma_i = W1^{-1} U_1 S_1^{1/2}``; ``C`` = first block row,
  ``A`` from the shift invariance ``Gamma_i[p:] = Gamma_i[:-p] A`` (least squares);
* ``B, D`` from ``Gamma^perp (Y_f/[U_f; W_p]) U_f^+ = Gamma^perp H_i(B, D)`` (H_i the block
  Toeplitz matrix of Markov parameters), linear least squares in (D, B) (MOESP style);
* Kalman gain: states ``X_i = Gamma_i^+ O_i``, ``X_{i+1} = Gamma_{i-1}^+ O_{i-1}``, residual
  covariance of ``[X_{i+1}; Y_{i|i}] - [A B; C D][X_i; U_{i|i}]`` gives (Q, S, R); ``K``
  from the filter Riccati equation (:func:`scipy.linalg.solve_discrete_are`).

References
----------
Seed 000, section 5 (CVA identification of a 10-state 3x3 model, D = 0).
P. Van Overschee, B. De Moor, *Subspace Identification for Linear Systems*, Kluwer 1996,
ch. 4 (unified theorem, weightings). M. Verhaegen, V. Verdult, *Filtering and System
Identification*, CUP 2007, ch. 9 (PO-MOESP, B/D estimation).
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.linalg
from numpy.lib.stride_tricks import sliding_window_view

from flexarm.errors import FlexarmError
from flexarm.ident.data import IOData
from flexarm.ident.model import IdentifiedModel

METHODS = ("n4sid", "moesp", "cva")
DEFAULT_HORIZON = 10
#: condition number of the input block Hankel matrix above which identify() warns
WEAK_EXCITATION_COND = 1e6
_RANK_RTOL = 1e-10


# ---------------------------------------------------------------------------- LQ factor
def hankel_lq(u: np.ndarray, y: np.ndarray, horizon: int, chunk_rows: int = 8192,
              algorithm: str = "auto") -> np.ndarray:
    """Lower-triangular ``L`` (k x k, k = 2 i (m + p)) with ``H / sqrt(j) = L Q^T``.

    ``H`` stacks the block Hankel matrices (block rows of m resp. p, ``j = N - 2i + 1``
    columns) in the order ``[U_{i|2i-1}; U_{0|i-1}; Y_{0|i-1}; Y_{i|2i-1}]``. Only
    ``chunk_rows`` Hankel columns exist at any time (peak memory ~ chunk_rows x k doubles).

    algorithm
        ``"householder"``: ``R <- qr([R; H_chunk^T])`` chunk by chunk (LAPACK geqrf).
        ``"cholqr2"``: CholeskyQR2 over the chunks -- ``R1 = chol(sum H_c H_c^T)``, then
        ``R2 = chol(sum Q_c^T Q_c)`` with ``Q_c = H_c^T R1^{-1}``, ``R = R2 R1``: two passes
        of level-3 BLAS, as accurate as Householder while cond(H) << 1/sqrt(eps)
        (Fukaya et al. 2014).
        ``"auto"`` (default): cholqr2, falling back to householder when the data matrix is
        rank deficient or ill conditioned (cond(R1) > 1e6), e.g. noise-free data.
    """
    u = np.asarray(u, dtype=float)
    y = np.asarray(y, dtype=float)
    N, m = u.shape
    p = y.shape[1]
    i = int(horizon)
    j = N - 2 * i + 1
    k = 2 * i * (m + p)
    chunk = max(int(chunk_rows), k)
    if algorithm not in ("auto", "cholqr2", "householder"):
        raise FlexarmError(f"algorithm must be auto, cholqr2 or householder, got {algorithm!r}")
    starts = range(0, j, chunk)
    R = None
    if algorithm in ("auto", "cholqr2"):
        R = _cholqr2(u, y, i, j, k, chunk, strict=algorithm == "cholqr2")
    if R is None:
        R = np.zeros((0, k))
        for start in starts:
            Ht = _hankel_chunk(u, y, i, start, min(start + chunk, j))
            R = np.linalg.qr(np.vstack([R, Ht]) if R.size else Ht, mode="r")
        if R.shape[0] < k:  # fewer columns than rows: pad (rank deficient, caught later)
            R = np.vstack([R, np.zeros((k - R.shape[0], k))])
    return R.T / np.sqrt(j)


def _cholqr2(u, y, i, j, k, chunk, strict):
    """R factor by chunked CholeskyQR2, or None if ill conditioned (and not ``strict``)."""
    G = np.zeros((k, k))
    for start in range(0, j, chunk):
        Ht = _hankel_chunk(u, y, i, start, min(start + chunk, j))
        G += Ht.T @ Ht
    try:
        R1 = scipy.linalg.cholesky(G, lower=False, check_finite=False)
    except np.linalg.LinAlgError:
        if strict:
            raise FlexarmError("cholqr2: the data matrix is rank deficient "
                               "(use algorithm='householder')") from None
        return None
    d = np.abs(np.diag(R1))
    if not strict and (d.min() <= 1e-6 * d.max() or np.linalg.cond(R1) > 1e6):
        return None
    G2 = np.zeros((k, k))
    for start in range(0, j, chunk):
        Ht = _hankel_chunk(u, y, i, start, min(start + chunk, j))
        Qc = scipy.linalg.solve_triangular(R1, Ht.T, trans="T", lower=False,
                                           check_finite=False).T
        G2 += Qc.T @ Qc
    R2 = scipy.linalg.cholesky(G2, lower=False, check_finite=False)
    return R2 @ R1


def _hankel_chunk(u, y, i, start, stop):
    """Rows ``start:stop`` of ``H^T``: [u_{t+i..t+2i-1}, u_{t..t+i-1}, y_{t..t+i-1}, y_{t+i..}]."""
    n = stop - start
    m, p = u.shape[1], y.shape[1]
    wu = sliding_window_view(u[start:stop + 2 * i - 1], 2 * i, axis=0)  # (n, m, 2i)
    wy = sliding_window_view(y[start:stop + 2 * i - 1], 2 * i, axis=0)
    out = np.empty((n, 2 * i * (m + p)))
    im, ip = i * m, i * p
    out[:, :im] = wu[:, :, i:].transpose(0, 2, 1).reshape(n, im)
    out[:, im:2 * im] = wu[:, :, :i].transpose(0, 2, 1).reshape(n, im)
    out[:, 2 * im:2 * im + ip] = wy[:, :, :i].transpose(0, 2, 1).reshape(n, ip)
    out[:, 2 * im + ip:] = wy[:, :, i:].transpose(0, 2, 1).reshape(n, ip)
    return out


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
        i, m, p = self.i, self.m, self.p
        return 2 * i * m + np.arange(a * p, b * p)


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


# ---------------------------------------------------------------------------- main entry
def identify(
    data: IOData,
    order: int | None = None,
    method: str = "n4sid",
    horizon: int | None = None,
    include_d: bool = True,
    chunk_rows: int = 8192,
    lq_algorithm: str = "auto",
    focus: str = "prediction",
) -> IdentifiedModel:
    """Identify a discrete innovations model ``(A, B, C, D, K)`` from an input/output record.

    Parameters
    ----------
    data : IOData
        Uniformly sampled record (u: N x m, y: N x p), ideally detrended
        (:meth:`IOData.detrend`). The model's sampling interval is ``data.dt`` [s].
    order : int or None
        Model order n; ``None`` picks it at the largest gap of the singular values
        (:func:`select_order`). Must satisfy 1 <= n <= (i - 1) p.
    method : {"n4sid", "moesp", "cva"}
        Weighting of the SVD (see the module docstring). The seed uses CVA.
    horizon : int or None
        Number of block rows i (past = future horizon). Default
        ``max(10, ceil(2 n / p) + 1)``. The past horizon acts as the memory of the state
        estimate: for slow, well-damped modes (poles near z = 1) use a longer one, of the
        order of a third of the slowest mode's settling time in samples (e.g. i = 30 for a
        0.8 Hz mode with damping 0.5 sampled at 100 Hz: the DC gain error falls from 7 % at
        i = 10 to 0.2 %). Cost grows like i^2 (LQ) and i^3 (SVDs).
    include_d : bool
        Estimate the feed-through D; ``False`` fixes D = 0 (as the seed).
    chunk_rows : int
        Hankel columns per QR step (memory ~ chunk_rows x 2 i (m + p) doubles).
    lq_algorithm : {"auto", "cholqr2", "householder"}
        How the LQ factor is computed (see :func:`hankel_lq`).
    focus : {"prediction", "simulation"}
        ``"simulation"`` re-estimates B (and D) for the least simulation error on ``data``
        (:func:`flexarm.ident.refit.refit_input_matrix`), keeping A and C: better low-order
        models of higher-order plants where the record has its power.

    Returns
    -------
    IdentifiedModel
        With ``singular_values`` (i p weighted singular values) and the chosen ``order``.

    Raises
    ------
    FlexarmError
        Unknown method, bad order or horizon, too few samples for the horizon, inputs not
        persistently exciting (input Hankel condition number >= 1e9; a ``UserWarning``
        from 1e6: weak excitation, e.g. an input band-limited well below Nyquist).
    """
    if focus not in ("prediction", "simulation"):
        raise FlexarmError(f"focus must be 'prediction' or 'simulation', got {focus!r}")
    method = str(method).lower()
    if method not in METHODS:
        raise FlexarmError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    if not isinstance(data, IOData):
        raise FlexarmError("data must be an IOData record (see flexarm.ident.make_iodata)")
    m, p, N = data.n_inputs, data.n_outputs, data.n_samples
    if order is not None:
        order = int(order)
        if order < 1:
            raise FlexarmError(f"order must be >= 1, got {order}")
    if horizon is None:
        i = DEFAULT_HORIZON if order is None else max(DEFAULT_HORIZON, -(-2 * order // p) + 1)
    else:
        i = int(horizon)
        if i < 2:
            raise FlexarmError(f"horizon must be >= 2 block rows, got {horizon}")
    if order is not None and order > (i - 1) * p:
        raise FlexarmError(
            f"order {order} too large for horizon {i} with {p} outputs (max {(i - 1) * p}); "
            "increase --horizon"
        )
    k = 2 * i * (m + p)
    need = 2 * i - 1 + 2 * k
    if N < need:
        raise FlexarmError(
            f"too few samples for the horizon: {N} samples, horizon {i} needs at least {need}"
        )
    data.check_excitation()

    L = hankel_lq(data.u, data.y, i, chunk_rows, lq_algorithm)
    rows = _Rows(i, m, p)
    Uf, Up = L[rows.u(i, 2 * i)], L[rows.u(0, i)]
    Yp, Yf = L[rows.y(0, i)], L[rows.y(i, 2 * i)]
    Uall = L[rows.u(0, 2 * i)]
    su = np.linalg.svd(Uall, compute_uv=False)
    input_cond = float(su[0] / max(su[-1], 1e-300))
    if input_cond >= 1e9:
        raise FlexarmError(
            f"no excitation: the input is not persistently exciting of order {2 * i} "
            f"(condition number {input_cond:.3g}); use a richer input (e.g. a band up to "
            "near the Nyquist frequency) or a smaller horizon"
        )
    if input_cond >= WEAK_EXCITATION_COND:
        warnings.warn(
            f"weak excitation: the input Hankel matrix has condition number {input_cond:.3g} "
            f"(horizon {i}); a band-limited input leaves directions unexcited and the model "
            "is reliable only in the excited band",
            stacklevel=2,
        )
    Wp = np.vstack([Up, Yp])
    O = _oblique(Yf, Uf, Wp)

    if method == "n4sid":
        W1 = W1inv = np.eye(i * p)
        OW = O
    else:
        OW = _perp(O, Uf)
        if method == "moesp":
            W1 = W1inv = np.eye(i * p)
        else:
            Yfp = _perp(Yf, Uf)
            lam, V = np.linalg.eigh(Yfp @ Yfp.T)
            if lam[0] <= 1e-14 * lam[-1]:
                raise FlexarmError("CVA weighting undefined: the future outputs are exactly "
                                   "explained by the inputs (no noise); use n4sid or moesp")
            W1 = (V / np.sqrt(lam)) @ V.T
            W1inv = (V * np.sqrt(lam)) @ V.T
            OW = W1 @ OW
    Us, s, _ = np.linalg.svd(OW, full_matrices=False)
    if order is None:
        order = select_order(s, (i - 1) * p)
    n = order
    Gamma = W1inv @ (Us[:, :n] * np.sqrt(s[:n]))

    C = Gamma[:p].copy()
    A = np.linalg.lstsq(Gamma[:-p], Gamma[p:], rcond=None)[0]

    # B, D from Gamma^perp (Y_f/[U_f; W_p]) U_f^+ = Gamma^perp H_i(B, D)
    Z = _proj(Yf, np.vstack([Uf, Wp]))
    Gp = scipy.linalg.null_space(Gamma.T).T  # (ip - n, ip)
    M = Gp @ Z @ np.linalg.pinv(Uf, rcond=_RANK_RTOL)  # (ip - n, im)
    B, D = _solve_bd(Gp, M, A, C, i, m, p, include_d)

    # Kalman gain from the residuals of the state equations
    Ym, Um = L[rows.y(i + 1, 2 * i)], L[rows.u(i + 1, 2 * i)]
    Wpp = np.vstack([L[rows.u(0, i + 1)], L[rows.y(0, i + 1)]])
    Om = _oblique(Ym, Um, Wpp)
    Xi = np.linalg.pinv(Gamma) @ O
    Xi1 = np.linalg.pinv(Gamma[:-p]) @ Om
    Uii, Yii = L[rows.u(i, i + 1)], L[rows.y(i, i + 1)]
    res = np.vstack([Xi1 - A @ Xi - B @ Uii, Yii - C @ Xi - D @ Uii])
    cov = res @ res.T
    K, noise_cov = kalman_gain(A, C, cov[:n, :n], cov[:n, n:], cov[n:, n:])

    model = IdentifiedModel(
        A=A, B=B, C=C, D=D, K=K, dt=data.dt, singular_values=s, method=method, order=n,
        horizon=i, noise_cov=noise_cov, input_condition=input_cond,
        input_names=data.input_names,
        output_names=data.output_names, u_offset=data.u_offset, y_offset=data.y_offset,
    )
    if focus == "simulation":
        from flexarm.ident.refit import refit_input_matrix

        model = refit_input_matrix(model, data)
    return model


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
