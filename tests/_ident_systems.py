"""Random test systems for the identification and inversion tests (deterministic by seed).

Generator (documented so the tolerances make sense):

* discrete poles: ``n // 2`` complex pairs, moduli uniform in [0.70, 0.92] (well damped),
  angles ``0.25, 0.6, 1.0, 1.5, 2.1, ...`` rad jittered by +-0.04 rad (well separated); an
  odd n adds one real pole uniform in [0.3, 0.6];
* real block-diagonal A turned into a dense A by a random orthogonal similarity;
* B, C standard normal, D = 0;
* simulation with white Gaussian inputs, output noise at a given SNR (per output channel,
  ratio of signal and noise standard deviations, 40 dB: noise std = 1 % of the signal's).
"""

from __future__ import annotations

import control
import numpy as np
import scipy.linalg

ANGLES = (0.25, 0.6, 1.0, 1.5, 2.1, 2.6)


def random_discrete_system(n=10, m=3, p=3, seed=0, dt=0.01):
    rng = np.random.default_rng(seed)
    npair = n // 2
    A = np.zeros((n, n))
    for k in range(npair):
        r = rng.uniform(0.70, 0.92)
        th = ANGLES[k] + rng.uniform(-0.04, 0.04)
        A[2 * k:2 * k + 2, 2 * k:2 * k + 2] = r * np.array(
            [[np.cos(th), np.sin(th)], [-np.sin(th), np.cos(th)]])
    if n % 2:
        A[-1, -1] = rng.uniform(0.3, 0.6)
    Q = scipy.linalg.qr(rng.standard_normal((n, n)))[0]
    A = Q @ A @ Q.T
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((p, n))
    return control.ss(A, B, C, np.zeros((p, m)), dt)


def simulate_record(sys, N=10_000, snr_db=40.0, seed=0):
    """(t, u, y_noisy) for white Gaussian inputs; noise std = signal std * 10^(-snr/20)."""
    rng = np.random.default_rng(seed + 1000)
    m = sys.ninputs
    u = rng.standard_normal((N, m))
    t = np.arange(N) * sys.dt
    y = control.forced_response(sys, T=t, U=u.T).outputs
    y = np.atleast_2d(y).T
    if snr_db is not None:
        y = y + rng.standard_normal(y.shape) * y.std(axis=0) * 10 ** (-snr_db / 20)
    return t, u, y


def pole_errors(true, est):
    """Relative error |z_est - z| / |z| of each true pole to its nearest estimate (matched
    one to one, greedy by distance)."""
    true = list(np.asarray(true))
    est = list(np.asarray(est))
    errs = []
    for z in true:
        k = int(np.argmin([abs(e - z) for e in est]))
        errs.append(abs(est.pop(k) - z) / abs(z))
    return np.array(errs)
