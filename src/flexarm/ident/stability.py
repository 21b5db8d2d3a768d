"""Stabilisation of an identified A: poles on or outside the unit circle moved inside.

Method (documented default of :func:`flexarm.ident.identify`): with ``A = V Λ V^{-1}``
every eigenvalue with ``|λ| > 1`` is reflected into the unit disc, ``λ -> 1 / conj(λ)``
(same frequency, the magnitude response of the mode kept up to a constant: an all-pass
factor), and every eigenvalue then at or beyond ``MAX_RADIUS`` is pulled onto that radius;
conjugate pairs stay pairs, so ``V Λ_s V^{-1}`` is real. B and D are afterwards re-fitted
for the least simulation error (:func:`flexarm.ident.refit.refit_input_matrix`), which
absorbs the gain change of the reflection. For a defective A (eigenvector matrix with
condition number above 1e8) the fallback scales the whole matrix, ``A_s = A r / ρ(A)``
with ``r = MAX_RADIUS``. Reference: J. M. Maciejowski, *Guaranteed stability with subspace
methods*, Systems & Control Letters 26, 1995 (why subspace estimates can be unstable);
the reflection is the classical stabilisation of an AR polynomial (Ljung 1999, sec. 10.1).
"""

from __future__ import annotations

import numpy as np

#: largest modulus a stabilised pole may have (a discrete pole at 1 - 1e-6 is a time
#: constant of 10^6 samples)
MAX_RADIUS = 1.0 - 1e-6


def spectral_radius(A: np.ndarray) -> float:
    """max |eig(A)|."""
    A = np.asarray(A, dtype=float)
    return float(np.max(np.abs(np.linalg.eigvals(A)))) if A.size else 0.0


def stabilise(A: np.ndarray, max_radius: float = MAX_RADIUS) -> tuple[np.ndarray, bool]:
    """``(A_s, changed)``: A with its poles inside ``|z| <= max_radius`` (module docstring).

    ``changed`` is False (and A returned as is) when every pole is already inside.
    """
    A = np.asarray(A, dtype=float)
    lam, V = np.linalg.eig(A)
    r = np.abs(lam)
    if np.all(r < max_radius):
        return A, False
    if np.linalg.cond(V) > 1e8:
        return A * (max_radius / float(r.max())), True
    out = lam.copy()
    big = r > 1.0
    out[big] = 1.0 / np.conj(lam[big])
    ro = np.abs(out)
    edge = ro > max_radius
    out[edge] = out[edge] * (max_radius / ro[edge])
    As = (V * out) @ np.linalg.inv(V)
    return np.real(As), True
