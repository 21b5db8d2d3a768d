"""Stable/antistable split of a linear system by an ordered real Schur form.

``A = Z T Z^T`` with ``T = [[T11, T12], [0, T22]]``, the eigenvalues of ``T11`` stable
(first) and those of ``T22`` antistable. The Sylvester equation ``T11 X - X T22 = -T12``
block-diagonalises ``T``: with ``z = [[I, X], [0, I]] w``, ``w' = diag(T11, T22) w``. The
stable part is then integrated forward in time and the antistable part backward (stable
inversion; lecture seed, "Stable inversion of non-minimum phase system").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla


@dataclass(frozen=True)
class SchurSplit:
    """Ordered real Schur form ``A = Z T Z^T`` and the decoupling ``X`` of its blocks.

    Attributes
    ----------
    T, Z : (n, n) arrays
        Quasi-triangular ``T`` (stable block first) and orthogonal ``Z``.
    X : (k, n - k) array
        Solution of ``T11 X - X T22 = -T12``.
    n_stable : int
        ``k``, the size of the stable block.
    """

    T: np.ndarray
    Z: np.ndarray
    X: np.ndarray
    n_stable: int

    @property
    def T11(self) -> np.ndarray:
        """Stable block of ``T``."""
        k = self.n_stable
        return self.T[:k, :k]

    @property
    def T22(self) -> np.ndarray:
        """Antistable block of ``T``."""
        k = self.n_stable
        return self.T[k:, k:]

    @property
    def stable_basis(self) -> np.ndarray:
        """(n, k) columns spanning the stable invariant subspace: ``Z[:, :k]``."""
        return self.Z[:, : self.n_stable]

    @property
    def antistable_basis(self) -> np.ndarray:
        """(n, n - k) columns spanning the antistable invariant subspace:
        ``Z[:, :k] X + Z[:, k:]``."""
        k = self.n_stable
        return self.Z[:, :k] @ self.X + self.Z[:, k:]


def schur_split(A, tol: float | None = None) -> SchurSplit:
    """Split ``A`` (n, n) into its stable and antistable parts.

    ``tol=None``: an eigenvalue is stable when ``Re < 0`` (``scipy.linalg.schur``'s
    ``sort="lhp"``); a number: when ``Re <= tol`` (``tol >= 0`` counts marginal
    eigenvalues as stable).
    """
    A = np.asarray(A, dtype=float)
    sort = "lhp" if tol is None else (lambda x, y: x <= tol)
    T, Z, k = sla.schur(A, output="real", sort=sort)
    n = A.shape[0]
    X = sla.solve_sylvester(T[:k, :k], -T[k:, k:], -T[:k, k:]) if 0 < k < n \
        else np.zeros((k, n - k))
    return SchurSplit(T=T, Z=Z, X=X, n_stable=int(k))
