"""Figures of the inverse-system experiment in the style of the paper's Figs. 5, 9, 10, 12-14.

Every ``plot_*`` function takes the experiment's :class:`~flexarm.experiments.inverse.
InverseRuns` and returns a :class:`matplotlib.figure.Figure` (no pyplot, no backend);
:func:`save_all` writes them as PNG files.

References
----------
Paper (Maeno et al.), section 5: Fig. 5 (validation), Fig. 9 (pole-zero maps), Fig. 10
(Bode of the identified and inverse models), Fig. 12 (Bode of the filtered inverse system
G G^-1 F), Fig. 13 (x, y, z errors of inverse + model), Fig. 14 (tip path and spectra).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from flexarm.io import save_figure
from flexarm.lti import freqresp

NAMES = {"paper": "paper's model", "deviation": "deviation model"}


def plot_validation(r) -> Figure:
    """Fig. 5: each identified model against its validation data."""
    from flexarm.ident.validation import compare

    kinds = list(r.models)
    fig = Figure(figsize=(6 * len(kinds), 6.5))
    axs = fig.subplots(3, len(kinds), sharex=True, squeeze=False)
    for j, kind in enumerate(kinds):
        ident = r.models[kind].identified
        c = compare(ident.model, ident.validation)
        t = c.time - c.time[0]
        for i, ax_name in enumerate(ident.validation.output_names):
            ax = axs[i, j]
            ax.plot(t, c.y[:, i] * 1e3, color="0.3", lw=1.0, label="measured (motion capture)")
            ax.plot(t, c.y_model[:, i] * 1e3, lw=0.9, label=f"model (fit {c.fit_percent[i]:.1f} %)")
            ax.set_ylabel(f"{ax_name} - {ax_name}0 [mm]")
            ax.grid(True, alpha=0.3)
            ax.legend(loc="upper right", fontsize=7)
        axs[0, j].set_title(f"validation data, {NAMES.get(kind, kind)}")
        axs[-1, j].set_xlabel("time [s]")
    fig.tight_layout()
    return fig


def plot_pole_zero(r, kind: str = "paper") -> Figure:
    """Fig. 9: poles and zeros of the identified model and of its inverse."""
    pz = r.models[kind].pole_zero
    fig = Figure(figsize=(10, 4.2))
    axs = fig.subplots(1, 2)
    for ax, (p, z, title) in zip(axs, (
            (pz.model_poles, pz.model_zeros, "(a) identified model"),
            (pz.inverse_poles, pz.inverse_zeros, "(b) inverse system"))):
        ax.plot(np.real(p), np.imag(p), "x", ms=8, label="poles")
        ax.plot(np.real(z), np.imag(z), "o", mfc="none", ms=8, label="zeros")
        ax.axvline(0, color="k", lw=0.6)
        ax.axhline(0, color="k", lw=0.6)
        ax.set_xscale("symlog", linthresh=1.0)
        pts = np.concatenate([np.atleast_1d(p), np.atleast_1d(z)])
        re, im = np.abs(np.real(pts)).max(), np.abs(np.imag(pts)).max()
        ax.set_xlim(-2 * re, 2 * re)
        ax.set_ylim(-1.15 * im, 1.15 * im)
        ax.set_xlabel("real axis [1/s]")
        ax.set_ylabel("imaginary axis [rad/s]")
        ax.set_title(title)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def _bode(axm, axp, w, H, label, style="-"):
    f = w / (2 * np.pi)
    for i, ax_name in enumerate("xyz"):
        h = H[:, i, i]
        axm.loglog(f, np.abs(h), style, lw=1.0, label=f"{label} {i + 1}{i + 1} ({ax_name})")
        axp.semilogx(f, np.degrees(np.unwrap(np.angle(h))), style, lw=1.0)


def plot_bode(r, kind: str = "paper") -> Figure:
    """Fig. 10: diagonal channels of the identified model G(jw) and of G(jw)^-1."""
    w = 2 * np.pi * np.geomspace(0.01, 50, 400)
    G = freqresp(r.models[kind].design.continuous, w)
    Gi = np.linalg.inv(G)
    fig = Figure(figsize=(8, 6.5))
    axs = fig.subplots(2, 1, sharex=True)
    _bode(axs[0], axs[1], w, G, "model G")
    _bode(axs[0], axs[1], w, Gi, "inverse G^-1", "--")
    axs[0].set_ylabel("magnitude")
    axs[1].set_ylabel("phase [deg]")
    axs[1].set_xlabel("frequency [Hz]")
    axs[0].set_title("(a) magnitude, (b) phase of the identified and inverse models")
    axs[0].legend(fontsize=7, ncol=2)
    for ax in axs:
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return fig


def plot_filtered_bode(r, kind: str = "paper") -> Figure:
    """Fig. 12: G(jw) H(jw) with H = G^-1 F the filtered inverse: diagonal and the largest
    off-diagonal channel."""
    design = r.models[kind].design
    fi = design.filtered
    w = 2 * np.pi * np.geomspace(0.01, 200, 500)
    GH = freqresp(design.continuous, w) @ freqresp(fi.system, w)
    f = w / (2 * np.pi)
    fig = Figure(figsize=(8, 6.5))
    axs = fig.subplots(2, 1, sharex=True)
    for i, a in enumerate("xyz"):
        axs[0].loglog(f, np.abs(GH[:, i, i]), lw=1.0, label=f"{a} -> {a}")
        axs[1].semilogx(f, np.degrees(np.unwrap(np.angle(GH[:, i, i]))), lw=1.0)
    off = np.abs(GH.copy())
    for i in range(3):
        off[:, i, i] = 0
    axs[0].loglog(f, off.max(axis=(1, 2)), "k:", lw=1.0, label="largest off-diagonal")
    axs[0].axvline(fi.cutoff_hz, color="0.5", lw=0.8, ls="--")
    axs[0].set_ylabel("magnitude")
    axs[1].set_ylabel("phase [deg]")
    axs[1].set_xlabel("frequency [Hz]")
    axs[0].set_title(f"filtered inverse system G G^-1 F ({fi.cutoff_hz:g} Hz low-pass)")
    axs[0].legend(fontsize=8)
    for ax in axs:
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return fig


def plot_sim_error(r) -> Figure:
    """Fig. 13: each identified model driven by its filtered inverse, error to the circle."""
    fig = Figure(figsize=(8, 6.5))
    axs = fig.subplots(3, 1, sharex=True)
    for kind, mi in r.models.items():
        for i in range(3):
            axs[i].plot(mi.tracking.t, mi.tracking.e[:, i] * 1e3, lw=0.9,
                        label=NAMES.get(kind, kind))
    for i, a in enumerate("xyz"):
        axs[i].axhline(5, color="r", lw=0.6, ls="--")
        axs[i].axhline(-5, color="r", lw=0.6, ls="--")
        axs[i].set_ylabel(f"error {a} [mm]")
        axs[i].grid(True, alpha=0.3)
    axs[0].legend(fontsize=8)
    axs[0].set_title("identified model driven by its filtered inverse: error to the circle")
    axs[-1].set_xlabel("time from the start of the circle [s]")
    fig.tight_layout()
    return fig


def plot_inverse_tip(r, labels: dict) -> Figure:
    """Fig. 14: tip paths and spectra of IK + P and the inverses' runs on the arm."""
    from flexarm.analysis.plots import figure_dsfb_tip

    tips = {labels[k]: log.after(r.setup.settle).measurements["mocap"]
            for k, log in r.logs.items()}
    return figure_dsfb_tip(tips, r.setup.circle, r.logs["ik"].fs)


def save_all(r, d: Path, labels: dict) -> dict[str, Path]:
    """Write every figure into ``d``; returns name -> path."""
    figs = {"fig5_validation": plot_validation(r), "fig9_pole_zero": plot_pole_zero(r),
            "fig10_bode": plot_bode(r), "fig12_filtered_bode": plot_filtered_bode(r),
            "fig13_sim_error": plot_sim_error(r), "fig14_inverse_tip": plot_inverse_tip(r, labels)}
    return {CAPTIONS[name]: save_figure(fig, Path(d) / f"{name}.png")
            for name, fig in figs.items()}


#: What each figure shows (its caption in the report), by file name.
CAPTIONS = {
    "fig5_validation": "Fig. 5: each identified model's output against its validation data",
    "fig9_pole_zero": "Fig. 9: poles and zeros of the identified model and of its inverse",
    "fig10_bode": "Fig. 10: diagonal channels of the identified model G(jω) and of its "
                  "inverse G(jω)⁻¹",
    "fig12_filtered_bode": "Fig. 12: G(jω) H(jω) with the filtered inverse H = G⁻¹ F: the "
                           "diagonal and the largest off-diagonal channel",
    "fig13_sim_error": "Fig. 13: each identified model driven by its filtered inverse: the "
                       "error to the circle",
    "fig14_inverse_tip": "Fig. 14: tip paths and spectra of IK + P and of the filtered "
                         "inverses' runs on the arm",
}
