"""Gram matrices of sliding data windows, accumulated chunk by chunk (memory bounded).

For a record ``z_k = [u_k; y_k]`` (m + p channels) and a window length ``L`` the window
vector is ``w_k = [z_k; z_{k+1}; ...; z_{k+L-1}]`` (time runs down the vector) and

    G = sum_k w_k w_k^T,   k = 0 .. N - L,

an ``L (m + p)`` square matrix. Every least-squares problem of the ARX baseline and of
the predictor-based subspace method (:mod:`flexarm.ident.pbsid`) is a quadratic form in
``G``; several experiments are merged by adding their Grams (the windows never straddle
two records). Only ``chunk_rows`` windows exist at any time.
"""

from __future__ import annotations

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view


def window_gram(u: np.ndarray, y: np.ndarray, length: int, chunk_rows: int = 4096,
                u_scale=None, y_scale=None) -> tuple[np.ndarray, int]:
    """``(G, count)``: the Gram matrix of the length-``length`` windows of ``[u, y]`` and the
    number of windows ``N - length + 1`` (see the module docstring for the ordering).
    Channels are divided by ``u_scale`` (m,) / ``y_scale`` (p,) inside the chunks."""
    N, m = u.shape
    p = y.shape[1]
    L = int(length)
    d = m + p
    count = N - L + 1
    G = np.zeros((L * d, L * d))
    if count <= 0:
        return G, 0
    scale = None
    if u_scale is not None or y_scale is not None:
        su = np.ones(m) if u_scale is None else np.asarray(u_scale, float)
        sy = np.ones(p) if y_scale is None else np.asarray(y_scale, float)
        scale = np.tile(1.0 / np.concatenate([su, sy]), L)
    for start in range(0, count, chunk_rows):
        stop = min(start + chunk_rows, count)
        W = window_chunk(u, y, L, start, stop)
        if scale is not None:
            W *= scale
        G += W.T @ W
    return G, count


def window_chunk(u: np.ndarray, y: np.ndarray, length: int, start: int,
                 stop: int) -> np.ndarray:
    """Window vectors ``w_start .. w_{stop-1}`` as rows, (stop - start, L (m + p))."""
    L = int(length)
    n = stop - start
    m, p = u.shape[1], y.shape[1]
    wu = sliding_window_view(u[start:stop + L - 1], L, axis=0)  # (n, m, L)
    wy = sliding_window_view(y[start:stop + L - 1], L, axis=0)
    out = np.empty((n, L, m + p))
    out[:, :, :m] = wu.transpose(0, 2, 1)
    out[:, :, m:] = wy.transpose(0, 2, 1)
    return out.reshape(n, L * (m + p))


def index_u(lag: int, length: int, m: int, p: int) -> np.ndarray:
    """Positions in ``w_k`` of ``u`` at window offset ``lag`` (0 = oldest, L-1 = newest)."""
    return lag * (m + p) + np.arange(m)


def index_y(lag: int, length: int, m: int, p: int) -> np.ndarray:
    """Positions in ``w_k`` of ``y`` at window offset ``lag``."""
    return lag * (m + p) + m + np.arange(p)


def solve_normal(G: np.ndarray, rows: np.ndarray, target: np.ndarray,
                 rcond: float = 1e-12) -> np.ndarray:
    """Least-squares coefficients ``Theta`` (len(target), len(rows)) of
    ``w[target] ~ Theta w[rows]`` from the window Gram ``G`` (normal equations solved by
    a truncated eigen-decomposition, relative cut-off ``rcond``)."""
    Grr = G[np.ix_(rows, rows)]
    Grt = G[np.ix_(rows, target)]
    lam, V = np.linalg.eigh(Grr)
    keep = lam > rcond * max(lam[-1], 1e-300)
    sol = (V[:, keep] / lam[keep]) @ (V[:, keep].T @ Grt)
    return sol.T
