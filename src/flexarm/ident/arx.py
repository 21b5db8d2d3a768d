"""Least-squares MIMO ARX models: a baseline that any subspace estimate should match.

The model (MATLAB ``arx`` with orders ``[na nb nk]``, one order for every channel):

    y_k + A_1 y_{k-1} + ... + A_na y_{k-na} = B_0 u_{k-nk} + ... + B_{nb-1} u_{k-nk-nb+1} + e_k

with ``A_i`` (p, p) and ``B_j`` (p, m), estimated by linear least squares on the one-step
prediction error (the normal equations come from the Gram of sliding windows,
:mod:`flexarm.ident.gram`, so memory does not grow with N). It is returned as an
:class:`IdentifiedModel` in block observer form with ``r = max(na, nk + nb - 1)`` blocks of
p states:

    A = [[-A_1, I, 0, ...], [-A_2, 0, I, ...], ..., [-A_r, 0, ..., 0]],
    B = [[b_1 - A_1 b_0], ..., [b_r - A_r b_0]],  C = [I, 0, ..., 0],  D = b_0,
    K = [[-A_1], ..., [-A_r]]

(``b_l`` the coefficient of ``u_{k-l}``, zero outside ``nk .. nk + nb - 1``), whose predictor
``A - K C`` is the nilpotent block shift: the ARX predictor is a finite impulse response in
past u and y. Reference: L. Ljung, *System Identification*, 2nd ed., 1999, sec. 4.2, 7.3.
"""

from __future__ import annotations

import numpy as np

from flexarm.errors import FlexarmError
from flexarm.ident.data import IOData
from flexarm.ident.gram import index_u, index_y, solve_normal, window_gram
from flexarm.ident.model import IdentifiedModel


def _records(data) -> list[IOData]:
    recs = list(data) if isinstance(data, (list, tuple)) else [data]
    if not recs or not all(isinstance(r, IOData) for r in recs):
        raise FlexarmError("data must be an IOData record or a list of them")
    m, p = recs[0].n_inputs, recs[0].n_outputs
    for r in recs[1:]:
        if (r.n_inputs, r.n_outputs) != (m, p):
            raise FlexarmError("all experiments must have the same inputs and outputs")
        if abs(r.dt - recs[0].dt) > 1e-9 * recs[0].dt:
            raise FlexarmError(f"all experiments must have the same dt ({recs[0].dt:g} s, "
                               f"{r.dt:g} s)")
    return recs


def arx(data: IOData | list[IOData], na: int, nb: int | None = None, nk: int = 1,
        chunk_rows: int = 4096) -> IdentifiedModel:
    """Least-squares ARX model with orders ``na``, ``nb`` (default ``na``) and input delay
    ``nk`` samples (0 estimates a feed-through ``D``); see the module docstring.

    ``data`` may be a list of records (experiments): their normal equations are summed.
    The innovation covariance is the residual covariance of the fit.
    """
    recs = _records(data)
    na, nk = int(na), int(nk)
    nb = na if nb is None else int(nb)
    if na < 0 or nb < 1 or nk < 0:
        raise FlexarmError(f"ARX orders need na >= 0, nb >= 1, nk >= 0; got {na}, {nb}, {nk}")
    r = max(na, nk + nb - 1, 1)
    m, p = recs[0].n_inputs, recs[0].n_outputs
    L = r + 1
    G = np.zeros((L * (m + p),) * 2)
    count = 0
    for rec in recs:
        g, c = window_gram(rec.u, rec.y, L, chunk_rows)
        G += g
        count += c
    n_par = na * p + nb * m
    if count < 2 * n_par:
        raise FlexarmError(f"too few samples for ARX({na}, {nb}, {nk}): {count} usable, "
                           f"{n_par} coefficients per output")
    now = L - 1  # window offset of time k
    rows = [index_y(now - i, L, m, p) for i in range(1, na + 1)]
    rows += [index_u(now - l, L, m, p) for l in range(nk, nk + nb)]
    rows = np.concatenate(rows)
    tgt = index_y(now, L, m, p)
    theta = solve_normal(G, rows, tgt)
    # residual covariance from the Gram: E = y - theta phi
    sel = np.concatenate([tgt, rows])
    Gs = G[np.ix_(sel, sel)]
    T = np.hstack([np.eye(p), -theta])
    noise_cov = T @ Gs @ T.T / max(count - n_par, 1)
    Acoef = [-theta[:, i * p:(i + 1) * p] for i in range(na)]  # A_i of the docstring
    bcoef = {l: theta[:, na * p + (l - nk) * m: na * p + (l - nk + 1) * m]
             for l in range(nk, nk + nb)}
    b0 = bcoef.get(0, np.zeros((p, m)))
    n = r * p
    A = np.zeros((n, n))
    B = np.zeros((n, m))
    K = np.zeros((n, p))
    for i in range(1, r + 1):
        ai = Acoef[i - 1] if i <= na else np.zeros((p, p))
        blk = slice((i - 1) * p, i * p)
        A[blk, :p] = -ai
        if i < r:
            A[blk, i * p:(i + 1) * p] = np.eye(p)
        B[blk] = bcoef.get(i, np.zeros((p, m))) - ai @ b0
        K[blk] = -ai
    C = np.zeros((p, n))
    C[:, :p] = np.eye(p)
    rec = recs[0]
    return IdentifiedModel(
        A=A, B=B, C=C, D=b0.copy(), K=K, dt=rec.dt, singular_values=np.zeros(0),
        method="arx", order=n, horizon=0, noise_cov=noise_cov,
        input_names=rec.input_names, output_names=rec.output_names,
        u_offset=rec.u_offset, y_offset=rec.y_offset,
    )
