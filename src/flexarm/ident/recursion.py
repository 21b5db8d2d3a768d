"""First-order recursions ``y_k = λ_i y_{k-1} + v_k`` for many poles at once, in blocks.

The simulation of a diagonalised model and the simulation-error regressors are such
recursions, one per pole. Block form (block length b): inside each block the response is
a lower-triangular Toeplitz product ``T_i[r, s] = λ_i^{r-s}`` (one batched matrix product
for all poles and blocks); the values carried from block to block obey the same recursion
with ``λ^b`` and are solved by calling this function on them (depth ``log_b N``). Work
~ b + 1 multiply-adds per sample and pole in BLAS, no Python loop over samples, and no
import of :mod:`scipy.signal` (import time matters for a 2 s command line).
"""

from __future__ import annotations

import numpy as np

BLOCK = 32


def recursion(lam: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``y`` (c, n) with ``y_k = lam * y_{k-1} + v_k`` and ``y_{-1} = 0`` (v: (c, n))."""
    lam = np.asarray(lam)
    v = np.asarray(v)
    c, n = v.shape
    dtype = np.result_type(lam, v, float)
    if c <= 2 * BLOCK:
        y = np.empty((c, n), dtype=dtype)
        acc = np.zeros(n, dtype=dtype)
        for k in range(c):
            acc = lam * acc + v[k]
            y[k] = acc
        return y
    b = BLOCK
    nb = -(-c // b)
    vp = np.zeros((nb * b, n), dtype=dtype)
    vp[:c] = v
    W = vp.reshape(nb, b, n).transpose(2, 1, 0)  # (n, b, nb)
    r = np.arange(b)
    expo = r[:, None] - r[None, :]
    pw = lam[:, None] ** np.arange(b + 1)[None, :]  # (n, b + 1): λ^0 .. λ^b
    T = np.where(expo >= 0, pw[:, np.clip(expo, 0, b)], 0.0)  # (n, b, b)
    X = T @ W  # (n, b, nb): local responses from zero at each block start
    ends = X[:, -1, :].T  # (nb, n)
    carry = recursion(pw[:, b], ends)  # state at the end of each block
    prev = np.vstack([np.zeros((1, n), dtype=dtype), carry[:-1]])  # (nb, n)
    X = X + pw[:, 1:, None] * prev.T[:, None, :]  # + λ^{r+1} carry_{j-1}
    return X.transpose(2, 1, 0).reshape(nb * b, n)[:c]
