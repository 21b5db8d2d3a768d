"""A reference known on a time grid, as a trajectory (``sample(t) -> (p, v, a)``).

E.g. the joint references a filtered inverse computes off line for the paper's circle
(paper, section 5: "the angular displacement that emerged from the inverse system"), held
by the loop sample by sample.
"""

from __future__ import annotations

import numpy as np

from flexarm.errors import FlexarmError, require_finite_array


class SampledTrajectory:
    """A reference known on a time grid: ``sample(t) -> (p, v, a)``.

    Parameters
    ----------
    t : (K,) increasing times [s].
    p : (K, n) positions (rad or m).
    shift : float
        Time advance [s]: ``sample(t)`` returns the grid value at ``t + shift`` (e.g.
        ``T / 2`` so that a reference sampled at ``t_k`` and held over one period T equals
        the continuous reference at mid-interval, O(T^2) instead of O(T)).

    Notes
    -----
    Linear interpolation of p, and of the central-difference rates ``v = dp/dt``,
    ``a = dv/dt`` (:func:`numpy.gradient`); outside the grid the end values are held.
    """

    def __init__(self, t, p, shift: float = 0.0) -> None:
        self.t = require_finite_array("t", t).ravel()
        p = require_finite_array("p", p)
        self.p = p[:, None] if p.ndim == 1 else p
        if self.p.shape[0] != self.t.size or self.t.size < 3:
            raise FlexarmError(f"need >= 3 samples with one row per time, got t {self.t.shape}"
                               f" and p {self.p.shape}")
        if np.any(np.diff(self.t) <= 0):
            raise FlexarmError("sample times must be strictly increasing")
        self.n = self.p.shape[1]
        self.shift = float(shift)
        self.v = np.gradient(self.p, self.t, axis=0)
        self.a = np.gradient(self.v, self.t, axis=0)

    def _interp(self, arr, t):
        return np.stack([np.interp(t, self.t, arr[:, j]) for j in range(self.n)], axis=-1)

    def sample(self, t):
        t = np.asarray(t, dtype=float) + self.shift
        return self._interp(self.p, t), self._interp(self.v, t), self._interp(self.a, t)
