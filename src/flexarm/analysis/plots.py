"""Figures in the style of the paper's Figs. 4, 7 and 8.

Every ``figure_*`` function returns a :class:`matplotlib.figure.Figure` (made without
pyplot, so no backend is chosen here) and also writes a PNG with
:func:`flexarm.io.save_figure` when ``path`` is given; ``plot_*`` draw on given axes.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure

from flexarm.analysis.spectra import amplitude_spectrum
from flexarm.io import save_figure


def _finish(fig, path):
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def plot_tip_circle(paths: Mapping[str, np.ndarray], circle, ax=None, axes: str = "xz"):
    """Tip paths (dict label -> (K, 3) [m]) against the ideal circle, in a coordinate plane."""
    idx = {"x": 0, "y": 1, "z": 2}
    i, j = idx[axes[0]], idx[axes[1]]
    ax = ax if ax is not None else Figure().subplots()
    ideal = circle.points()
    ax.plot(ideal[:, i], ideal[:, j], "k--", lw=1.2, label="ideal")
    for label, P in paths.items():
        ax.plot(P[:, i], P[:, j], lw=1.0, label=label)
    ax.set_xlabel(f"{axes[0]} [m]")
    ax.set_ylabel(f"{axes[1]} [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    return ax


def plot_spectra(ax, signals: Mapping[str, np.ndarray], fs: float, fmax: float = 15.0,
                 unit: str = "", logy: bool = True):
    """Amplitude spectra of 1-D signals (dict label -> (K,)) on ``ax``."""
    for label, x in signals.items():
        f, A = amplitude_spectrum(np.asarray(x, dtype=float), fs)
        m = (f > 0) & (f <= fmax)
        ax.plot(f[m], A[m], lw=1.0, label=label)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(f"amplitude [{unit}]" if unit else "amplitude")
    if logy:
        ax.set_yscale("log")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return ax


def figure_ik(tip, circle, fs: float, path=None):
    """Fig. 4 of the paper: (a) tip path vs ideal circle (xz), (b) FFT of x, y, z."""
    fig = Figure(figsize=(10, 4.2))
    axs = fig.subplots(1, 2)
    plot_tip_circle({"IK + P": tip}, circle, ax=axs[0])
    axs[0].set_title("(a) tip trajectory, xz-plane")
    plot_spectra(axs[1], {"x": tip[:, 0], "y": tip[:, 1], "z": tip[:, 2]}, fs, unit="m")
    axs[1].set_title("(b) FFT of the tip position")
    return _finish(fig, path)


def figure_strain_spectra(strains: Mapping[str, np.ndarray], fs: float, labels=("link 1", "link 2"),
                          unit: str = "V", path=None):
    """Fig. 7 of the paper: root-strain spectra with and without DSFB, one panel per link.

    ``strains``: dict run label -> (K, n_links) strain signals (one column per link).
    """
    n = len(labels)
    fig = Figure(figsize=(5 * n, 4))
    axs = fig.subplots(1, n)
    axs = np.atleast_1d(axs)
    for k in range(n):
        plot_spectra(axs[k], {lab: s[:, k] for lab, s in strains.items()}, fs, unit=unit)
        axs[k].set_title(f"({chr(97 + k)}) root strain, {labels[k]}")
    return _finish(fig, path)


def figure_dsfb_tip(tips: Mapping[str, np.ndarray], circle, fs: float, path=None):
    """Fig. 8 of the paper: (a) xz tip paths with/without DSFB, (b) tip spectra (|x,z| axes)."""
    fig = Figure(figsize=(14, 4.2))
    axs = fig.subplots(1, 3)
    plot_tip_circle(tips, circle, ax=axs[0])
    axs[0].set_title("(a) tip trajectory, xz-plane")
    plot_spectra(axs[1], {k: v[:, 0] for k, v in tips.items()}, fs, unit="m")
    axs[1].set_title("(b) FFT of tip x")
    plot_spectra(axs[2], {k: v[:, 2] for k, v in tips.items()}, fs, unit="m")
    axs[2].set_title("(c) FFT of tip z")
    return _finish(fig, path)
