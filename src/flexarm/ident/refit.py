"""Simulation-error re-estimation of B (and D) of a subspace model ("focus = simulation").

Given A and C from the subspace step (poles and output directions kept), the simulated
output of x_{k+1} = A x_k + B u_k, y_k = C x_k + D u_k from an unknown x_0,

    y_k = C A^k x_0 + Σ_{j<k} C A^{k-1-j} B u_j + D u_k,

is linear in (B, D, x_0), so the B and D that minimise the simulation error over a record
follow from one linear least-squares problem. Subspace methods estimate B and D from a
projection weighted over the horizon, not from the simulation error; for a model of lower
order than the plant the truncation error then falls anywhere in frequency. The
simulation fit puts it where the record has its power (MATLAB's ``n4sid`` with
``Focus = "simulation"``). Used by the paper pipeline (seed 000, section 5), where the
10-state model of a higher-order arm must have the right gain at the circle's 0.2 Hz.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from scipy.signal import lfilter

from flexarm.errors import FlexarmError
from flexarm.ident.data import IOData
from flexarm.ident.model import IdentifiedModel


def _responses(A: np.ndarray, C: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """dy_k/dB (N, p, n, m) per input column and dy_k/dx_0 (N, p, n), with A = V Λ V⁻¹.

    For input b, Σ_{j<k} A^{k-1-j} u_{j,b} = V diag(s_k) V⁻¹ where s_k,i is the scalar
    recursion s_k = λ_i s_{k-1} + u_{k-1,b}: one IIR filter per pole (scipy lfilter).
    """
    lam, V = np.linalg.eig(A)
    Vinv = np.linalg.inv(V)
    CV = C @ V
    N, m = u.shape
    n = A.shape[0]
    dB = np.empty((N, C.shape[0], n, m))
    for b in range(m):
        ub = np.concatenate([[0.0], u[:-1, b]])  # s_k uses u_{k-1}
        s = np.stack([lfilter([1.0], [1.0, -li], ub.astype(complex)) for li in lam], axis=1)
        dB[..., b] = np.einsum("pi,ki,in->kpn", CV, s, Vinv).real
    powers = lam[None, :] ** np.arange(N)[:, None]  # (N, n)
    dx0 = np.einsum("pi,ki,in->kpn", CV, powers, Vinv).real
    return dB, dx0


def refit_input_matrix(model: IdentifiedModel, data: IOData) -> IdentifiedModel:
    """``model`` with B (and D when it is nonzero) re-estimated for the least simulation
    error on ``data`` (an :class:`IOData` detrended like the model's estimation data).

    A, C, K and the rest are kept. Raises :class:`FlexarmError` when the record is shorter
    than the number of unknowns or A is not diagonalisable to working accuracy (a
    defective or unstable A).
    """
    if not isinstance(data, IOData):
        raise FlexarmError("data must be an IOData record (see flexarm.ident.make_iodata)")
    A, C, D0 = (np.asarray(x, dtype=float) for x in (model.A, model.C, model.D))
    u = np.asarray(data.u, dtype=float)
    y = np.asarray(data.y, dtype=float)
    if u.shape[1] != model.n_inputs or y.shape[1] != model.n_outputs:
        raise FlexarmError(f"data has {u.shape[1]} inputs and {y.shape[1]} outputs; the model "
                           f"{model.n_inputs} and {model.n_outputs}")
    lam, V = np.linalg.eig(A)
    if np.any(np.abs(lam) >= 1.0) or np.linalg.cond(V) > 1e8:
        raise FlexarmError("simulation focus needs a stable, diagonalisable A "
                           f"(|λ|max = {np.max(np.abs(lam)):.4g}, cond(V) = "
                           f"{np.linalg.cond(V):.3g})")
    N, m = u.shape
    n, p = A.shape[0], C.shape[0]
    with_d = bool(np.any(D0 != 0))
    n_par = n * m + n + (p * m if with_d else 0)
    if N * p < 2 * n_par:
        raise FlexarmError(f"too few samples for the simulation fit: {N} samples, "
                           f"{n_par} unknowns")
    dB, dx0 = _responses(A, C, u)
    cols = [dB.transpose(0, 1, 3, 2).reshape(N, p, m * n)]  # B column by column
    if with_d:
        cols.append(np.einsum("ij,kb->kijb", np.eye(p), u).reshape(N, p, p * m))
    cols.append(dx0)
    Phi = np.concatenate(cols, axis=2).reshape(N * p, -1)
    theta = np.linalg.lstsq(Phi, y.reshape(-1), rcond=None)[0]
    B = theta[: n * m].reshape(m, n).T
    D = theta[n * m : n * m + p * m].reshape(p, m) if with_d else D0
    return replace(model, B=B, D=D)
