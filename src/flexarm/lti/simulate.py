"""Simulation of linear models: exact cubic-Hermite stepping, non-causal bounded responses
and discrete models started in their steady state.

Exact stepping: for ``z' = A z + P g(t)`` on a uniform grid with ``g`` and ``g'`` known
at the grid points, the forcing between two points is their cubic Hermite interpolant and
each step is one matrix exponential of an augmented matrix (error O(h^4)). The stable
inversion of :mod:`flexarm.inversion.stable_inversion` integrates its zero dynamics this
way; :func:`simulate_exact` checks the inverses with the same stepping.
"""

from __future__ import annotations

from math import factorial

import numpy as np
import scipy.linalg as sla
import scipy.signal

from flexarm.errors import FlexarmError, require_finite_array
from flexarm.lti.dichotomy import schur_split
from flexarm.lti.statespace import abcd


def uniform_step(t: np.ndarray) -> float:
    """Step [s] of a uniform, increasing 1-D time grid (a FlexarmError otherwise)."""
    if t.ndim != 1 or t.size < 2:
        raise FlexarmError("t must be a 1-D time grid with at least two samples")
    d = np.diff(t)
    h = float(d.mean())
    if not h > 0 or np.max(np.abs(d - h)) > 1e-9 * max(h, abs(t[-1])):
        raise FlexarmError("t must be uniformly spaced and increasing")
    return h


def _cubic_step_matrices(A: np.ndarray, h: float) -> tuple[np.ndarray, list[np.ndarray]]:
    """``Phi = e^{A h}`` and ``G_j = int_0^h e^{A (h - s)} s^j ds`` for j = 0..3."""
    k = A.shape[0]
    Mb = np.zeros((5 * k, 5 * k))
    Mb[:k, :k] = A
    for j in range(4):
        Mb[j * k : (j + 1) * k, (j + 1) * k : (j + 2) * k] = np.eye(k)
    E = sla.expm(Mb * h)
    Phi = E[:k, :k]
    G = [factorial(j) * E[:k, (j + 1) * k : (j + 2) * k] for j in range(4)]
    return Phi, G


def _hermite_coeffs(ga, da, gb, db, h):
    """Local cubic ``c0 + c1 s + c2 s^2 + c3 s^3`` on [0, h] (columns = intervals)."""
    c0 = ga
    c1 = da
    c2 = (3.0 * (gb - ga) / h - 2.0 * da - db) / h
    c3 = (2.0 * (ga - gb) / h + da + db) / h**2
    return c0, c1, c2, c3


def propagate_cubic(A, P, g, dg, h, z0, backward=False):
    """Exact solution of ``z' = A z + P g(t)`` on a uniform grid of step ``h`` [s], ``g``
    cubic-Hermite between the grid points.

    ``g``, ``dg``: (q, K) samples of the forcing and its time derivative. Forward: from
    ``z[:, 0] = z0``; backward: from ``z[:, -1] = z0``. Returns (k, K).
    """
    k = A.shape[0]
    K = g.shape[1]
    Z = np.zeros((k, K))
    if k == 0:
        return Z
    if backward:
        # reversed time s = t_{j+1} - t: dz/ds = -A z - P g
        A_, P_ = -A, -P
        ga, da, gb, db = g[:, 1:], -dg[:, 1:], g[:, :-1], -dg[:, :-1]
    else:
        A_, P_ = A, P
        ga, da, gb, db = g[:, :-1], dg[:, :-1], g[:, 1:], dg[:, 1:]
    Phi, G = _cubic_step_matrices(A_, h)
    cs = _hermite_coeffs(ga, da, gb, db, h)
    forcing = sum(Gj @ (P_ @ cj) for Gj, cj in zip(G, cs))  # (k, K-1)
    if backward:
        Z[:, -1] = z0
        for j in range(K - 2, -1, -1):
            Z[:, j] = Phi @ Z[:, j + 1] + forcing[:, j]
    else:
        Z[:, 0] = z0
        for j in range(K - 1):
            Z[:, j + 1] = Phi @ Z[:, j] + forcing[:, j]
    return Z


def simulate_exact(sys, t: np.ndarray, u: np.ndarray, x0: np.ndarray, du: np.ndarray | None = None):
    """Response of ``x' = A x + B u``, ``y = C x + D u`` on a uniform grid, ``u``
    cubic-Hermite between samples (:func:`propagate_cubic`).

    ``u`` (m, K); ``du`` (the input's time derivative) defaults to ``numpy.gradient``.
    Returns ``x (n, K)`` and ``y (p, K)``.
    """
    A, B, C, D, _ = abcd(sys)
    t = np.asarray(t, dtype=float).ravel()
    h = uniform_step(t)
    u = np.atleast_2d(np.asarray(u, dtype=float))
    if du is None:
        du = np.gradient(u, h, axis=1, edge_order=2)
    X = propagate_cubic(A, B, u, np.atleast_2d(du), h, np.asarray(x0, dtype=float))
    return X, C @ X + D @ u


def bounded_response(sys, t, r) -> np.ndarray:
    """Bounded (non-causal) response of a continuous LTI system with unstable poles.

    The state is split (:func:`flexarm.lti.dichotomy.schur_split`) into a stable part,
    integrated forward from its steady state for ``r[0]``, and an antistable part,
    integrated backward in time from its steady state for ``r[-1]`` (stable inversion of
    non-minimum-phase zeros, which are poles of an inverse system). For a system without
    unstable poles it is the causal response from the steady state. The antistable part
    acts ahead of the input (pre-actuation, about 1/|Re p| per unstable pole p).

    Parameters: sys continuous ``control.StateSpace`` (input r, output u); t (K,) uniform
    grid [s]; r (K, p) (:func:`scipy.signal.lsim`: linear between samples). Returns (K, m).
    """
    A, B, C, D, _ = abcd(sys)
    r = require_finite_array("r", r)
    t = np.asarray(t, dtype=float)
    sp = schur_split(A)
    T, Z, X, k = sp.T, sp.Z, sp.X, sp.n_stable
    n = A.shape[0]
    T11, T22 = T[:k, :k], T[k:, k:]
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


def discrete_response(sys, u) -> np.ndarray:
    """Outputs (K, p) of a discrete model ``x+ = A x + B u, y = C x + D u`` for the
    inputs ``u`` (K, m), started at rest for ``u[0]`` (its steady state).

    ``sys`` as :func:`flexarm.lti.statespace.abcd` takes it; the sampling time plays no
    part (one sample per row of ``u``)."""
    A, B, C, D, _ = abcd(sys)
    u = np.asarray(u, dtype=float)
    x0 = np.linalg.solve(np.eye(A.shape[0]) - A, B @ u[0])
    _, y, _ = scipy.signal.dlsim((A, B, C, D, 1.0), u, x0=x0)
    return np.asarray(y)
