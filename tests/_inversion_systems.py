"""Random square systems with prescribed relative degrees and zeros (normal form).

States ``xi`` (output chains, y_i = xi_i0, xi_i,k' = xi_i,k+1, the chain's last state driven
by a random row times the state plus ``Delta_i u``) and ``eta`` (zero dynamics
``eta' = Q eta + P xi`` with eig(Q) = the prescribed zeros); then a random
well-conditioned similarity. Deterministic by seed.
"""

from __future__ import annotations

import control
import numpy as np


def system_with_zeros(rel_deg, zeros, seed=0, dt=0.0, spread=1.0, stable=False):
    """Square system with relative degrees ``rel_deg`` and transmission zeros ``zeros``.

    ``stable=True`` places each output chain's own poles (continuous -1.3 (i + 1) ... ,
    discrete 0.5 ...) and scales the random coupling rows by ``spread`` so that the
    system is (checked to be) stable.
    """
    rng = np.random.default_rng(seed)
    rel_deg = list(rel_deg)
    p = len(rel_deg)
    zeros = np.asarray(zeros, dtype=complex)
    nz = zeros.size
    nr = sum(rel_deg)
    n = nr + nz
    # Q: real block diagonal with the prescribed eigenvalues (conjugate pairs adjacent)
    Q = np.zeros((nz, nz))
    k = 0
    zl = list(zeros)
    while k < nz:
        z = zl[k]
        if abs(z.imag) > 0:
            Q[k:k + 2, k:k + 2] = [[z.real, z.imag], [-z.imag, z.real]]
            k += 2
        else:
            Q[k, k] = z.real
            k += 1
    V = np.eye(nz) + 0.3 * rng.standard_normal((nz, nz)) if nz else np.zeros((0, 0))
    Q = V @ Q @ np.linalg.inv(V) if nz else Q
    A = np.zeros((n, n))
    B = np.zeros((n, p))
    C = np.zeros((p, n))
    Delta = 0.5 * rng.standard_normal((p, p)) + 2 * np.eye(p)
    row = 0
    for i, r in enumerate(rel_deg):
        C[i, row] = 1.0
        for j in range(r - 1):
            A[row + j, row + j + 1] = 1.0
        last = row + r - 1
        A[last] = spread * rng.standard_normal(n)
        if stable:
            roots = (np.exp(-0.7 * (i + 1) * np.arange(1, r + 1) * 0.5) * 0.9 if dt
                     else -1.3 * (i + 1) * np.arange(1, r + 1))
            A[last, row:row + r] -= np.real(np.poly(roots))[1:][::-1]
        B[last] = Delta[i]
        row += r
    A[nr:, nr:] = Q
    A[nr:, :nr] = 0.5 * spread * rng.standard_normal((nz, nr))
    if stable:
        ev = np.linalg.eigvals(A)
        assert (np.abs(ev).max() < 1 if dt else ev.real.max() < 0), "unstable test system"
    T = np.eye(n) + 0.2 * rng.standard_normal((n, n))
    Ti = np.linalg.inv(T)
    return control.ss(T @ A @ Ti, T @ B, C @ Ti, np.zeros((p, p)), dt)


def freqresp(sys, s):
    """Complex (p, m) response C (sI - A)^-1 B + D at the complex point s."""
    A, B, C, D = (np.asarray(x) for x in (sys.A, sys.B, sys.C, sys.D))
    return C @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B) + D


def set_distance(a, b):
    """Largest distance between the complex sets a and b (greedy one-to-one matching);
    inf if the sizes differ."""
    a, b = list(np.asarray(a, dtype=complex)), list(np.asarray(b, dtype=complex))
    if len(a) != len(b):
        return np.inf
    worst = 0.0
    for z in a:
        k = int(np.argmin([abs(w - z) for w in b]))
        worst = max(worst, abs(b.pop(k) - z))
    return worst
