"""Non-parametric frequency response (Welch / spectral analysis) and Bode overlays.

The H1 estimate of the MIMO frequency response at each frequency f [Hz],

    G(f) = S_yu(f) S_uu(f)^{-1},

with the cross-spectral densities ``S_yu[i, j] = csd(u_j, y_i)`` and ``S_uu`` by Welch's
method (Hann windows of ``nperseg`` samples, 50 % overlap, :func:`scipy.signal.csd`) --
MATLAB's ``spa``/``tfestimate`` family. Unbiased for noise on the outputs, biased (towards
the inverse controller) on closed-loop data.
"""

from __future__ import annotations

import numpy as np
import scipy.signal

from flexarm.errors import FlexarmError


def welch_frf(data, nperseg: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(f, G)``: frequencies [Hz] (positive, without 0) and the H1 estimate (F, p, m)."""
    u, y = data.u, data.y
    N, m = u.shape
    p = y.shape[1]
    L = int(nperseg) if nperseg else int(min(N, max(64, 2 ** int(np.log2(max(N // 8, 2))))))
    if L < 8 or L > N:
        raise FlexarmError(f"nperseg must be in [8, {N}], got {nperseg}")
    fs = 1.0 / data.dt
    Suu = np.empty((L // 2 + 1, m, m), dtype=complex)
    Syu = np.empty((L // 2 + 1, p, m), dtype=complex)
    for a in range(m):
        for b in range(m):
            f, Suu[:, a, b] = scipy.signal.csd(u[:, b], u[:, a], fs=fs, nperseg=L)
        for i in range(p):
            f, Syu[:, i, a] = scipy.signal.csd(u[:, a], y[:, i], fs=fs, nperseg=L)
    keep = f > 0
    G = np.empty((int(keep.sum()), p, m), dtype=complex)
    for k, idx in enumerate(np.flatnonzero(keep)):
        G[k] = np.linalg.lstsq(Suu[idx].T, Syu[idx].T, rcond=None)[0].T
    return f[keep], G


def model_frf(model, f: np.ndarray) -> np.ndarray:
    """Frequency response (F, p, m) of the model's deterministic part at ``f`` [Hz]
    (input delays included): ``C (z I - A)^{-1} B + D`` at ``z = exp(2 pi j f dt)``."""
    A, B, C, D = model.A, model.B, model.C, model.D
    n = A.shape[0]
    z = np.exp(2j * np.pi * np.asarray(f, float) * model.dt)
    out = np.stack([C @ np.linalg.solve(zk * np.eye(n) - A, B) + D for zk in z])
    if np.any(model.input_delay):
        out = out * (z[:, None, None] ** (-model.input_delay[None, None, :]))
    return out


def plot_bode(model, path, data=None, nperseg: int | None = None):
    """PNG: magnitude [dB] and phase [deg] of every input/output pair; with ``data`` the
    Welch estimate is overlaid (dots)."""
    from matplotlib.figure import Figure

    from flexarm.io import save_figure

    fN = 0.5 / model.dt
    f = np.logspace(np.log10(fN) - 3, np.log10(fN), 400)
    G = model_frf(model, f)
    est = welch_frf(data, nperseg) if data is not None else None
    p, m = G.shape[1:]
    fig = Figure(figsize=(3.6 * m, 2.4 * p))
    axs = fig.subplots(2 * p, m, squeeze=False, sharex=True)
    for i in range(p):
        for j in range(m):
            am, ap = axs[2 * i, j], axs[2 * i + 1, j]
            am.semilogx(f, 20 * np.log10(np.abs(G[:, i, j]) + 1e-300), label="model")
            ap.semilogx(f, np.degrees(np.unwrap(np.angle(G[:, i, j]))))
            if est is not None:
                fe, Ge = est
                am.semilogx(fe, 20 * np.log10(np.abs(Ge[:, i, j]) + 1e-300), ".", ms=2,
                            label="Welch estimate")
                ap.semilogx(fe, np.degrees(np.unwrap(np.angle(Ge[:, i, j]))), ".", ms=2)
            out = model.output_names[i] if model.output_names else f"y{i + 1}"
            inp = model.input_names[j] if model.input_names else f"u{j + 1}"
            am.set_title(f"{inp} -> {out}", fontsize=8)
            am.set_ylabel("dB")
            ap.set_ylabel("deg")
            am.grid(True, alpha=0.3)
            ap.grid(True, alpha=0.3)
    axs[0, 0].legend(fontsize=7)
    for j in range(m):
        axs[-1, j].set_xlabel("frequency [Hz]")
    fig.tight_layout()
    return save_figure(fig, path)
