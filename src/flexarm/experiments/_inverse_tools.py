"""Helpers of the inverse-system experiment (paper, section 5) that are generic enough to move.

* :class:`SampledTrajectory` -- a joint or tip reference given on a time grid (linear
  interpolation, finite-difference rates); belongs in :mod:`flexarm.trajectory`.
* :func:`shaped_multisine` -- a periodic excitation with most of its power in a low band and
  a full-band floor that keeps the input persistently exciting for long subspace horizons;
  belongs in :mod:`flexarm.ident.excitation`.
* :func:`steady_state` and :func:`offline_inverse` -- the filtered inverse run off line on
  a fine grid, started in its steady state for the first reference value; belong in
  :mod:`flexarm.inversion.filtered` (as ``FilteredInverse.simulate(..., x0="steady")``).
* :func:`interval_mean` -- the loop-period average of a fine-grid reference (what a held
  sample should be); with the above, in :mod:`flexarm.inversion.filtered`.
* :func:`bounded_response` -- non-causal (stable-inversion) run of an LTI system with
  unstable poles; belongs in :mod:`flexarm.inversion`.
* :func:`model_response` -- a discrete identified model driven from its steady state;
  belongs in :mod:`flexarm.ident.validation`.

References
----------
Paper (Maeno et al.), section 5 (identification, filtered inverse with a 50 Hz low-pass,
Fig. 13: "the input was the target displacement of the tip while the angular displacement
that emerged from the inverse system was the input to the identification system").
"""

from __future__ import annotations

import numpy as np
import scipy.signal

from flexarm.errors import FlexarmError, require_finite_array, require_positive
from flexarm.ident.excitation import multisine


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


def shaped_multisine(duration: float, dt: float, amplitude, operating_point, period: float,
                     f_band: float = 2.0, floor: float = 0.2, seed: int = 0):
    """Joint references ``q0 + a * (w_low + floor * w_full) / max|.|`` [rad].

    ``w_low`` is a Schroeder multisine over ``[1/period, f_band]`` Hz, ``w_full`` one over
    ``[1/period, Nyquist)`` (independent phases, :func:`flexarm.ident.excitation.multisine`),
    so most of the power lies where the P-controlled arm responds (its joint loops have a
    ~0.5 Hz bandwidth) while the full-band floor keeps the input block Hankel matrix well
    conditioned for a horizon of 30 block rows (a band-limited input alone is not
    persistently exciting: ``identify`` refuses it). Peak per channel: ``amplitude``.

    Returns ``(t, u)`` with t (N,) [s] and u (N, m) [rad]; periodic with ``period``.
    """
    amp = np.asarray(amplitude, dtype=float)
    q0 = np.asarray(operating_point, dtype=float)
    m = q0.size
    f_band = require_positive("f_band", f_band)
    t, w1 = multisine(duration, dt, m, amplitude=1.0, f_min=1.0 / period, f_max=f_band,
                      seed=seed, period=period)
    w = w1
    if floor > 0:
        _, w2 = multisine(duration, dt, m, amplitude=1.0, f_min=1.0 / period,
                          seed=seed + 1, period=period)
        w = w1 + float(floor) * w2
    return t, q0 + amp * w / np.max(np.abs(w), axis=0)


def _mats(sys):
    return tuple(np.asarray(x, dtype=float) for x in (sys.A, sys.B, sys.C, sys.D))


def interval_mean(x, n: int) -> np.ndarray:
    """Centred running mean of x (K, ...) over ``n`` grid steps (trapezoid weights
    ``[1/2, 1, ..., 1, 1/2] / n``; end values held): on a grid of step h, the mean of the
    piecewise-linear signal over ``[t - n h / 2, t + n h / 2]`` for even n."""
    import scipy.ndimage

    n = int(n)
    if n < 1:
        raise FlexarmError(f"averaging window must be >= 1 grid step, got {n}")
    w = np.ones(n + 1)
    w[[0, -1]] = 0.5
    return scipy.ndimage.convolve1d(np.asarray(x, dtype=float), w / n, axis=0, mode="nearest")


def steady_state(sys, u0) -> np.ndarray:
    """State of a stable LTI system at rest under the constant input ``u0``.

    Continuous: ``x = -A^{-1} B u0``; discrete: ``x = (I - A)^{-1} B u0``.
    """
    A, B, _, _ = _mats(sys)
    u0 = np.asarray(u0, dtype=float).ravel()
    if getattr(sys, "dt", 0):
        return np.linalg.solve(np.eye(A.shape[0]) - A, B @ u0)
    return -np.linalg.solve(A, B @ u0)


def offline_inverse(fi, t, r) -> np.ndarray:
    """Output of the continuous filtered inverse ``fi`` (r -> u) for the reference r.

    Parameters
    ----------
    fi : :class:`flexarm.inversion.FilteredInverse` (continuous).
    t : (K,) fine, uniform time grid [s]; r : (K, p) reference (deviation from the model's
        operating point).

    Returns u (K, m). The inverse starts in its steady state for ``r[0]`` (the arm rests
    at the first point of the path), so a path that starts at rest has no start transient;
    ``H = G^{-1} F`` is simulated exactly for r linear between grid points
    (:func:`scipy.signal.lsim`).
    """
    S = fi.system
    if getattr(S, "dt", 0):
        raise FlexarmError("offline_inverse needs the continuous filtered inverse")
    r = require_finite_array("r", r)
    x0 = steady_state(S, r[0])
    _, u, _ = scipy.signal.lsim(_mats(S), r, np.asarray(t, float), X0=x0)
    u = np.asarray(u)
    return u[:, None] if u.ndim == 1 else u


def bounded_response(sys, t, r) -> np.ndarray:
    """Bounded (non-causal) response of a continuous LTI system with unstable poles.

    The state is split by an ordered real Schur form and a Sylvester equation into a stable
    part, integrated forward from its steady state for ``r[0]``, and an antistable part,
    integrated backward in time from its steady state for ``r[-1]`` (stable inversion of
    the non-minimum-phase zeros, which are poles of ``H = G^-1 F``). For a system without
    unstable poles it equals :func:`offline_inverse`. The antistable part makes the output
    act ahead of the reference (pre-actuation, here ~1/|Re z| ~ 10 ms per zero).

    Parameters: sys continuous ``control.StateSpace`` (r -> u); t (K,) uniform grid [s];
    r (K, p). Returns (K, m).
    """
    import scipy.linalg

    A, B, C, D = _mats(sys)
    r = require_finite_array("r", r)
    t = np.asarray(t, dtype=float)
    T, Z, k = scipy.linalg.schur(A, output="real", sort="lhp")
    n = A.shape[0]
    T11, T12, T22 = T[:k, :k], T[:k, k:], T[k:, k:]
    X = scipy.linalg.solve_sylvester(T11, -T22, -T12) if 0 < k < n else np.zeros((k, n - k))
    V = np.eye(n)
    V[:k, k:] = X
    Vi = np.eye(n)
    Vi[:k, k:] = -X
    Bw = Vi @ Z.T @ B
    Cw = C @ Z @ V
    u = r @ D.T
    if k:
        As, Bs, Cs = T11, Bw[:k], Cw[:, :k]
        x0 = -np.linalg.solve(As, Bs @ r[0])
        _, y, _ = scipy.signal.lsim((As, Bs, Cs, np.zeros_like(D)), r, t, X0=x0)
        u = u + np.asarray(y).reshape(u.shape)
    if k < n:
        Au, Bu, Cu = T22, Bw[k:], Cw[:, k:]
        x0 = -np.linalg.solve(Au, Bu @ r[-1])
        tau = t[-1] - t[::-1]
        _, y, _ = scipy.signal.lsim((-Au, -Bu, Cu, np.zeros_like(D)), r[::-1], tau, X0=x0)
        u = u + np.asarray(y).reshape(u.shape)[::-1]
    return u


def model_response(A, B, C, D, u) -> np.ndarray:
    """Outputs (K, p) of the discrete model ``x+ = A x + B u, y = C x + D u`` started at
    rest for ``u[0]`` (its steady state)."""
    A, B, C, D = (np.asarray(x, dtype=float) for x in (A, B, C, D))
    u = np.asarray(u, dtype=float)
    x0 = np.linalg.solve(np.eye(A.shape[0]) - A, B @ u[0])
    _, y, _ = scipy.signal.dlsim((A, B, C, D, 1.0), u, x0=x0)
    return np.asarray(y)


