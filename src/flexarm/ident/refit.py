"""Simulation-error re-estimation of B (and D) of a subspace model ("focus = simulation").

Given A and C from the subspace step (poles and output directions kept), the simulated
output of x_{k+1} = A x_k + B u_k, y_k = C x_k + D u_k from an unknown x_0,

    y_k = C A^k x_0 + Σ_{j<k} C A^{k-1-j} B u_j + D u_k,

is linear in (B, D, x_0) (regressors: one first-order recursion per pole and input,
:mod:`flexarm.ident.recursion`), so the B and D that minimise the simulation error over a record
follow from one linear least-squares problem. Subspace methods estimate B and D from a
projection weighted over the horizon, not from the simulation error; for a model of lower
order than the plant, or an input band-limited well below Nyquist, the error then falls
anywhere in frequency. The simulation fit puts it where the record has its power
(MATLAB's ``n4sid`` with ``Focus = "simulation"``). Each output's residual is weighted by
``1 / y_scale`` (channels of different units count alike). The normal equations are
accumulated chunk by chunk with the filter states carried over, so memory does not grow
with N; several records (experiments) share B and D and have one x_0 each.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from flexarm.errors import FlexarmError
from flexarm.ident.data import IOData
from flexarm.ident.model import IdentifiedModel
from flexarm.ident.recursion import recursion

#: doubles per chunk of the regression matrix (rows x unknowns)
_CHUNK_DOUBLES = 500_000


def refit_input_matrix(model: IdentifiedModel, data, with_d: bool | None = None,
                       y_scale=None) -> IdentifiedModel:
    """``model`` with B (and D) re-estimated for the least simulation error on ``data``
    (an :class:`IOData`, or a list of them, detrended like the model's estimation data).

    ``with_d``: estimate D (default: when the model's D is nonzero). ``y_scale`` (p,):
    residual weights ``1 / y_scale`` (default: the RMS of each output). A, C, K and the rest
    are kept. Raises :class:`FlexarmError` when the records are shorter than the number of
    unknowns or A is unstable or not diagonalisable to working accuracy.
    """
    recs = list(data) if isinstance(data, (list, tuple)) else [data]
    if not recs or not all(isinstance(r, IOData) for r in recs):
        raise FlexarmError("data must be an IOData record (see flexarm.ident.make_iodata)")
    A, C, D0 = (np.asarray(x, dtype=float) for x in (model.A, model.C, model.D))
    for r in recs:
        if r.n_inputs != model.n_inputs or r.n_outputs != model.n_outputs:
            raise FlexarmError(f"data has {r.n_inputs} inputs and {r.n_outputs} outputs; "
                               f"the model {model.n_inputs} and {model.n_outputs}")
    lam, V = np.linalg.eig(A)
    if np.any(np.abs(lam) >= 1.0) or np.linalg.cond(V) > 1e8:
        raise FlexarmError("simulation focus needs a stable, diagonalisable A "
                           f"(largest |pole| {np.max(np.abs(lam)):.4g}, eigenvector condition "
                           f"number {np.linalg.cond(V):.3g})")
    n, p, m = A.shape[0], C.shape[0], model.n_inputs
    with_d = bool(np.any(D0 != 0)) if with_d is None else bool(with_d)
    E = len(recs)
    nb, nd = n * m, (p * m if with_d else 0)
    q = nb + nd + n * E
    if y_scale is None:
        y_scale = np.sqrt(sum(_sumsq(r.y) for r in recs) / sum(r.n_samples for r in recs))
    w = 1.0 / np.where(np.asarray(y_scale, float) > 0, y_scale, 1.0)
    N_total = sum(r.n_samples for r in recs)
    if N_total * p < 2 * q:
        raise FlexarmError(f"too few samples for the simulation fit: {N_total} samples, "
                           f"{q} unknowns")
    Vinv = np.linalg.inv(V)
    # y_k = Σ_i (W C V)[:, i] s_k,i (V^{-1} B)[i]: the regression rows of B column b are
    # s_b (c, n) @ Mst (n, p n) with Mst[i] = outer((W C V)[:, i], V^{-1}[i, :])
    WCV = (C * w[:, None]) @ V
    Mst = (WCV.T[:, :, None] * Vinv[:, None, :]).reshape(n, p * n)
    nbx = nb + n * E  # dense columns: B and the initial states
    Hd = np.zeros((nbx, nbx))
    gd = np.zeros(nbx)
    HdD = np.zeros((nbx, p, m))  # cross terms with D_{i b} (output i only)
    Huu = np.zeros((m, m))
    gD = np.zeros((p, m))
    delay = np.asarray(getattr(model, "input_delay", np.zeros(m, int)), int)
    chunk = max(64, _CHUNK_DOUBLES // max(p * nbx, 1))
    for e, rec in enumerate(recs):
        u_all, y_all = rec.u, rec.y
        N = rec.n_samples
        last = np.zeros((m, n), dtype=complex)  # s of the previous chunk's last sample
        prev = np.zeros(m)  # u_{k-1} at the start of the chunk (after the delay)
        for start in range(0, N, chunk):
            stop = min(start + chunk, N)
            c = stop - start
            u = _delayed(u_all, delay, start, stop)
            Phi = np.zeros((c, p, nbx))
            for b in range(m):
                ub = np.concatenate([[prev[b]], u[:-1, b]])  # u_{k-1}
                vb = np.repeat(ub[:, None], n, axis=1).astype(complex)
                vb[0] += lam * last[b]
                sb = recursion(lam, vb)  # s_k = λ s_{k-1} + u_{k-1}
                last[b] = sb[-1]
                Phi[:, :, b * n:(b + 1) * n] = (sb @ Mst).real.reshape(c, p, n)
            powers = lam[None, :] ** np.arange(start, stop)[:, None]
            Phi[:, :, nb + e * n: nb + (e + 1) * n] = (powers @ Mst).real.reshape(c, p, n)
            prev = u[-1].copy()
            yw = y_all[start:stop] * w
            Pm = Phi.reshape(c * p, nbx)
            Hd += Pm.T @ Pm
            gd += Pm.T @ yw.reshape(-1)
            if with_d:
                HdD += np.einsum("kiq,kb->qib", Phi, u) * w[None, :, None]
                Huu += u.T @ u
                gD += (yw * w).T @ u
    if with_d:
        # D columns ordered (i, b); the D-D block is diag_i(w_i^2) kron (u^T u)
        H = np.zeros((q, q))
        dense = np.r_[0:nb, nb + nd:q]
        dcols = np.arange(nb, nb + nd)
        H[np.ix_(dense, dense)] = Hd
        H[np.ix_(dense, dcols)] = HdD.reshape(nbx, nd)
        H[np.ix_(dcols, dense)] = HdD.reshape(nbx, nd).T
        H[np.ix_(dcols, dcols)] = np.kron(np.diag(w ** 2), Huu)
        g = np.zeros(q)
        g[dense] = gd
        g[dcols] = gD.reshape(-1)
    else:
        H, g = Hd, gd
    lam_h, Vh = np.linalg.eigh(H)
    keep = lam_h > 1e-13 * max(lam_h[-1], 1e-300)
    theta = (Vh[:, keep] / lam_h[keep]) @ (Vh[:, keep].T @ g)
    B = theta[:nb].reshape(m, n).T
    D = theta[nb:nb + nd].reshape(p, m) if with_d else np.zeros((p, m))
    return replace(model, B=B, D=D)


def _delayed(u: np.ndarray, delay: np.ndarray, start: int, stop: int) -> np.ndarray:
    """Samples ``start:stop`` of u with input j delayed by ``delay[j]`` samples (zeros
    before the record)."""
    if not np.any(delay):
        return u[start:stop]
    out = np.zeros((stop - start, u.shape[1]))
    for j, d in enumerate(delay):
        a = max(start - d, 0)
        b = stop - d
        if b > a:
            out[a + d - start:, j] = u[a:b, j]
    return out


def _sumsq(a: np.ndarray, chunk: int = 65536) -> np.ndarray:
    s = np.zeros(a.shape[1])
    for k in range(0, a.shape[0], chunk):
        c = a[k:k + chunk]
        s += np.einsum("ij,ij->j", c, c)
    return s
