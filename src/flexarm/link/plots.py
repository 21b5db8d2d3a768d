"""Figures of the single link: mode shapes, pole–zero maps, Bode plots (lecture figures).

Each ``plot_*`` function returns a :class:`matplotlib.figure.Figure` (made without pyplot:
no backend is chosen here); :func:`plot_all` writes the three as PNG files.
"""

from __future__ import annotations

from pathlib import Path

import control
import numpy as np
from matplotlib.figure import Figure

from flexarm.io import save_figure
from flexarm.link.modes import LinkModes
from flexarm.link.transfer import transfer_function, transfer_zeros


def plot_mode_shapes(m: LinkModes, count: int = 4) -> Figure:
    """The first ``count`` bending modes, each scaled to unit peak (lecture, "Mode shapes")."""
    ell = m.params.length
    x = np.linspace(0.0, ell, 400)
    ph = m.phi(x)
    fig = Figure(figsize=(6.4, 3.6))
    ax = fig.subplots()
    for i in range(min(count, m.n)):
        ax.plot(x, ph[i] / np.max(np.abs(ph[i])), label=f"mode {i + 1}: {m.freq_hz[i]:.4f} Hz")
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("φ_i(x) / max|φ_i|")
    ax.set_title("Bending mode shapes")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return fig


def plot_pole_zero(m: LinkModes) -> Figure:
    """Pole–zero maps of P_c(s) (clamped joint) and P_t(s) (tip), side by side."""
    fig = Figure(figsize=(9.0, 4.0))
    axes = fig.subplots(1, 2)
    poles = np.concatenate(
        [[0.0, 0.0], *[np.roots([1, 2 * z * w, w * w]) for z, w in zip(m.zeta, m.omega)]]
    )
    for ax, out, title in zip(axes, ("clamped", "tip"), ("P_c(s): clamped joint", "P_t(s): tip")):
        z = transfer_zeros(m, out)
        ax.plot(poles.real, poles.imag, "x", ms=8, mew=2, label="poles")
        ax.plot(z.real, z.imag, "o", mfc="none", ms=8, mew=1.5, label="zeros")
        ax.axvline(0.0, color="0.6", lw=0.8)
        ax.axhline(0.0, color="0.6", lw=0.8)
        pts = np.concatenate([poles, z])
        half = max(0.25 * np.max(np.abs(pts.imag)), 1.2 * np.max(np.abs(pts.real)))
        ax.set_xlim(-half, half)
        ax.set_xlabel("Re s [rad/s]")
        ax.set_ylabel("Im s [rad/s]")
        ax.set_title(title)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    return fig


def plot_bode(m: LinkModes) -> Figure:
    """Bode magnitude and phase of P_c and P_t (lecture, "Frequency responses")."""
    w = np.logspace(np.log10(m.omega[0] / 20), np.log10(m.omega[-1] * 3), 2000)
    fig = Figure(figsize=(7.0, 5.5))
    ax_m, ax_p = fig.subplots(2, 1, sharex=True)
    for out, label in (("clamped", "P_c (joint)"), ("tip", "P_t (tip)")):
        resp = control.frequency_response(transfer_function(m, out), w)
        h = np.asarray(resp.complex).ravel()
        ax_m.semilogx(w, 20 * np.log10(np.abs(h) + 1e-300), label=label)
        ax_p.semilogx(w, np.degrees(np.unwrap(np.angle(h))), label=label)
    ax_m.set_ylabel("|P| [dB]")
    ax_p.set_ylabel("phase [deg]")
    ax_p.set_xlabel("ω [rad/s]")
    for ax in (ax_m, ax_p):
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    ax_m.set_title("Torque to joint and tip angle")
    return fig


def plot_all(m: LinkModes, out_dir: str | Path) -> dict[str, Path]:
    """Write the three link figures into ``out_dir``; return caption → path."""
    d = Path(out_dir)
    return {
        "The first bending mode shapes of the link, each scaled to unit peak":
            save_figure(plot_mode_shapes(m), d / "link_mode_shapes.png"),
        "Pole-zero maps of P_c(s) (joint angle) and P_t(s) (tip)":
            save_figure(plot_pole_zero(m), d / "link_pole_zero.png"),
        "Bode magnitude and phase of P_c and P_t":
            save_figure(plot_bode(m), d / "link_bode.png"),
    }
