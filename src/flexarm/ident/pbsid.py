"""Predictor-based subspace identification (PBSID-opt), consistent in closed loop.

Open-loop subspace methods (N4SID, MOESP, CVA) project the future outputs along the
future inputs; under feedback the future inputs are correlated with the past noise and the
estimate is biased however long the record. PBSID works on the one-step *predictor*

    x_{t+1} = Ã x_t + B̃ u_t + K y_t,   y_t = C x_t + D u_t + e_t,
    Ã = A - K C,  B̃ = B - K D,  z_t = [u_t; y_t],  B̄ = [B̃, K],

whose state is a linear function of the past data only, ``x_t ≈ Σ_{j=1..p} Ã^{j-1} B̄ z_{t-j}``
(the neglected ``Ã^p x_{t-p}`` vanishes as the past horizon p grows). Every regression
below has regressors from the past of its left-hand side and the white innovation ``e``
as residual, so it stays unbiased under feedback (A. Chiuso, *The role of vector
autoregressive modeling in predictor-based subspace identification*, Automatica 43(6),
2007, 1034-1048: PBSID-opt):

1. For each future step r = 0..f-1 regress ``y_{t+r}`` on ``z_{t-p} .. z_{t+r-1}`` (and
   ``u_{t+r}`` when D is estimated). The coefficients of the past ``z_{t-p} .. z_{t-1}``
   form block row r of ``M = Γ̃_f K̃_p`` (``C Ã^{r+j-1} B̄`` for ``z_{t-j}``).
2. SVD of ``M Σ_p^{1/2}`` (``Σ_p`` the covariance of the past): ``U_n S_n``; the state
   estimate is ``x_t = S_n^{-1/2} U_n^T M z_past``.
3. ``[C D]`` by least squares of ``y_t`` on ``[x_t; u_t]``, innovations ``e_t``, then
   ``[A B K]`` by least squares of ``x_{t+1}`` on ``[x_t; u_t; e_t]``.

All regressions are quadratic forms in the Gram of sliding windows of length p + f
(:func:`flexarm.ident.gram.window_gram`): memory independent of N, experiments merged by
adding Grams.
"""

from __future__ import annotations

import numpy as np

from flexarm.errors import FlexarmError
from flexarm.ident.gram import index_u, index_y, solve_normal


class Pbsid:
    """PBSID-opt from a window Gram ``G`` (windows of length ``past + future``).

    ``singular_values`` after construction; :meth:`model` gives (A, B, C, D, K, noise_cov)
    for an order n.
    """

    def __init__(self, G: np.ndarray, count: int, m: int, p: int, past: int, future: int,
                 include_d: bool):
        P, F = int(past), int(future)
        self.G, self.count, self.m, self.p, self.P, self.F = G, count, m, p, P, F
        self.include_d = include_d
        L, d = P + F, m + p
        M = np.zeros((F * p, P * d))
        for r in range(F):
            rows = np.arange((P + r) * d)
            if include_d:
                rows = np.concatenate([rows, index_u(P + r, L, m, p)])
            theta = solve_normal(G, rows, index_y(P + r, L, m, p))
            M[r * p:(r + 1) * p] = theta[:, :P * d]
        past_idx = np.arange(P * d)
        lam, V = np.linalg.eigh(G[np.ix_(past_idx, past_idx)] / max(count, 1))
        Wh = (V * np.sqrt(np.clip(lam, 0.0, None))) @ V.T
        self.U, self.singular_values, _ = np.linalg.svd(M @ Wh, full_matrices=False)
        self.M = M
        self.max_order = min(F * p, P * d) - 1

    def model(self, n: int):
        """(A, B, C, D, K, noise_cov) of order n."""
        if not 1 <= n <= self.max_order:
            raise FlexarmError(f"order {n} too large for the PBSID horizons (max "
                               f"{self.max_order}); increase the horizon")
        G, m, p, P, F = self.G, self.m, self.p, self.P, self.F
        L, d = P + F, m + p
        s = self.singular_values
        T = (self.U[:, :n] / np.sqrt(np.maximum(s[:n], 1e-300))).T @ self.M  # (n, P d)
        Sx = np.zeros((n, L * d))
        Sx[:, :P * d] = T
        Sx1 = np.zeros((n, L * d))
        Sx1[:, d:(P + 1) * d] = T
        Su = np.zeros((m, L * d))
        Su[:, index_u(P, L, m, p)] = np.eye(m)
        Sy = np.zeros((p, L * d))
        Sy[:, index_y(P, L, m, p)] = np.eye(p)

        def ls(target, regs):
            return np.linalg.lstsq(regs @ G @ regs.T, regs @ G @ target.T, rcond=1e-12)[0].T

        if self.include_d:
            CD = ls(Sy, np.vstack([Sx, Su]))
            C, D = CD[:, :n], CD[:, n:]
        else:
            C, D = ls(Sy, Sx), np.zeros((p, m))
        Se = Sy - C @ Sx - D @ Su
        ABK = ls(Sx1, np.vstack([Sx, Su, Se]))
        A, B, K = ABK[:, :n], ABK[:, n:n + m], ABK[:, n + m:]
        return A, B, C, D, K, Se @ G @ Se.T / max(self.count, 1)
