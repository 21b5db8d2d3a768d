"""The LQ factor of stacked block Hankel data, chunk by chunk (memory independent of N).

``H = [U_{i|2i-1}; U_{0|i-1}; Y_{0|i-1}; Y_{i|2i-1}]`` (block rows of m resp. p,
``j = N - 2i + 1`` columns) is reduced to the lower-triangular ``L`` with
``H / sqrt(j) = L Q^T``; ``Q`` is never formed. Each channel may be divided by a scale
(``u_scale``, ``y_scale``) inside the chunks, so that no scaled copy of the record exists.
Several experiments are merged by stacking their R factors (``L L^T`` is the sum of the
experiments' Grams over the total column count): no Hankel column straddles two records.

References: P. Van Overschee, B. De Moor, *Subspace Identification for Linear Systems*,
Kluwer 1996, sec. 6.1 (the LQ factor); Y. Fukaya et al., *CholeskyQR2*, ScalA 2014.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
from numpy.lib.stride_tricks import sliding_window_view

from flexarm.errors import FlexarmError

ALGORITHMS = ("auto", "cholqr2", "householder")


def hankel_lq(u: np.ndarray, y: np.ndarray, horizon: int, chunk_rows: int = 8192,
              algorithm: str = "auto", u_scale=None, y_scale=None) -> np.ndarray:
    """Lower-triangular ``L`` (k x k, k = 2 i (m + p)) with ``H / sqrt(j) = L Q^T``.

    Only ``chunk_rows`` Hankel columns exist at any time (peak memory ~ chunk_rows x k
    doubles).

    algorithm
        ``"householder"``: ``R <- qr([R; H_chunk^T])`` chunk by chunk (LAPACK geqrf).
        ``"cholqr2"``: CholeskyQR2 over the chunks -- ``R1 = chol(sum H_c H_c^T)``, then
        ``R2 = chol(sum Q_c^T Q_c)`` with ``Q_c = H_c^T R1^{-1}``, ``R = R2 R1``: two passes
        of level-3 BLAS, as accurate as Householder while cond(H) << 1/sqrt(eps).
        ``"auto"`` (default): cholqr2, falling back to householder when the data matrix is
        rank deficient or ill conditioned (cond(R1) > 1e6), e.g. noise-free data.
    """
    R, j = hankel_r(u, y, horizon, chunk_rows, algorithm, u_scale, y_scale)
    return R.T / np.sqrt(j)


def merged_lq(records, horizon: int, chunk_rows: int = 8192, algorithm: str = "auto",
              u_scale=None, y_scale=None) -> np.ndarray:
    """``L`` of several records ``[(u, y), ...]``: ``L L^T = sum_e H_e H_e^T / sum_e j_e``."""
    parts, total = [], 0
    for u, y in records:
        R, j = hankel_r(u, y, horizon, chunk_rows, algorithm, u_scale, y_scale)
        parts.append(R)
        total += j
    R = parts[0] if len(parts) == 1 else np.linalg.qr(np.vstack(parts), mode="r")
    k = R.shape[1]
    if R.shape[0] < k:
        R = np.vstack([R, np.zeros((k - R.shape[0], k))])
    return R.T / np.sqrt(total)


def hankel_r(u, y, horizon, chunk_rows=8192, algorithm="auto", u_scale=None, y_scale=None):
    """``(R, j)``: upper-triangular R with ``H^T = Q R`` (unnormalised) and the column count."""
    u = np.asarray(u, dtype=float)
    y = np.asarray(y, dtype=float)
    N, m = u.shape
    p = y.shape[1]
    i = int(horizon)
    j = N - 2 * i + 1
    k = 2 * i * (m + p)
    if j < 1:
        raise FlexarmError(f"too few samples for the horizon: {N} samples, horizon {i}")
    chunk = max(int(chunk_rows), k)
    if algorithm not in ALGORITHMS:
        raise FlexarmError(f"algorithm must be auto, cholqr2 or householder, got {algorithm!r}")
    scale = _scale_vector(i, m, p, u_scale, y_scale)
    R = None
    if algorithm in ("auto", "cholqr2"):
        R = _cholqr2(u, y, i, j, k, chunk, algorithm == "cholqr2", scale)
    if R is None:
        R = np.zeros((0, k))
        for start in range(0, j, chunk):
            Ht = _hankel_chunk(u, y, i, start, min(start + chunk, j), scale)
            R = np.linalg.qr(np.vstack([R, Ht]) if R.size else Ht, mode="r")
        if R.shape[0] < k:  # fewer columns than rows: pad (rank deficient, caught later)
            R = np.vstack([R, np.zeros((k - R.shape[0], k))])
    return R, j


def _scale_vector(i, m, p, u_scale, y_scale):
    if u_scale is None and y_scale is None:
        return None
    su = np.ones(m) if u_scale is None else 1.0 / np.asarray(u_scale, float)
    sy = np.ones(p) if y_scale is None else 1.0 / np.asarray(y_scale, float)
    return np.concatenate([np.tile(su, 2 * i), np.tile(sy, 2 * i)])


def _cholqr2(u, y, i, j, k, chunk, strict, scale):
    """R factor by chunked CholeskyQR2, or None if ill conditioned (and not ``strict``)."""
    G = np.zeros((k, k))
    for start in range(0, j, chunk):
        Ht = _hankel_chunk(u, y, i, start, min(start + chunk, j), scale)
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
        Ht = _hankel_chunk(u, y, i, start, min(start + chunk, j), scale)
        Qc = scipy.linalg.solve_triangular(R1, Ht.T, trans="T", lower=False,
                                           check_finite=False).T
        G2 += Qc.T @ Qc
    R2 = scipy.linalg.cholesky(G2, lower=False, check_finite=False)
    return R2 @ R1


def _hankel_chunk(u, y, i, start, stop, scale=None):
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
    if scale is not None:
        out *= scale
    return out
