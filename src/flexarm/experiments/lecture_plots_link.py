"""Figures of the lecture experiment's single-link items: the zeros of the link
(:mod:`flexarm.experiments.lecture_zeros`) and the DMA link
(:mod:`flexarm.experiments.lecture_dma`). Each ``plot_*`` takes the item's
:class:`~flexarm.experiments.result.ExperimentPart` and returns a Figure (no pyplot)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from flexarm.experiments.lecture_zeros import LINK, N_MAX
from flexarm.link import link_modes, transfer_zeros


def plot_link_zeros(items) -> Figure:
    """P_c's zeros against its poles (ladder over n), the tip's, and the centre of mass."""
    fig = Figure(figsize=(13, 3.8), layout="constrained")
    axes = fig.subplots(1, 3)
    for n in range(1, N_MAX + 1):
        m = link_modes(LINK, n)
        zc = np.abs(transfer_zeros(m, "clamped"))[::2]
        zt = transfer_zeros(m, "tip")
        axes[0].plot(m.omega, np.full(n, n), "kx", ms=6)
        axes[0].plot(np.sort(zc), np.full(zc.size, n), "o", mfc="none", color="C0", ms=6)
        real = zt[(np.abs(zt.imag) < 1e-9 * np.abs(zt)) & (zt.real > 0)]
        cplx = zt[(np.abs(zt.imag) >= 1e-9 * np.abs(zt)) & (zt.real > 0) & (zt.imag > 0)]
        axes[1].plot(m.omega, np.full(n, n), "kx", ms=6)
        axes[1].plot(real.real, np.full(real.size, n), "o", color="C3", ms=5)
        axes[1].plot(np.abs(cplx), np.full(cplx.size, n), "s", mfc="none", color="C2", ms=5)
    axes[0].set(xscale="log", xlabel="|s| [rad/s]", ylabel="modes n",
                title="P_c: zeros (o) before poles (x)")
    axes[1].set(xscale="log", xlabel="|s| [rad/s]", ylabel="modes n",
                title="P_t: real zeros (●), quadruplets (□)")
    com = items["centre_of_mass"].metrics
    axes[2].semilogy(com["n_modes"], np.maximum(com["zero_pole_distance_rel"], 1e-17), "o-",
                     label="max |zero - pole| / ω_n")
    axes[2].semilogy(com["n_modes"], np.maximum(com["gain_error_rel"], 1e-17), "s--",
                     label="|gain J - 1| after cancellation")
    axes[2].set(xlabel="modes n", title="centre of mass: P = 1/(J s²)")
    axes[2].legend(fontsize=7)
    for a in axes:
        a.grid(alpha=0.3, which="both")
    return fig


def plot_zero_free_point(item) -> Figure:
    """|zeros| of P_x along the link for n = 1..10, and the escape points against n."""
    xs, loci, crossings = item.data["xs"], item.data["loci"], item.data["crossings"]
    fig = Figure(figsize=(16, 6.4), layout="constrained")
    axes = fig.subplots(2, 6)
    for n in range(1, N_MAX + 1):
        ax = axes.flat[n - 1]
        u = loci[n]
        mag = np.sqrt(np.abs(u))
        imag = np.isfinite(u) & (np.abs(u.imag) <= 1e-9 * np.abs(u)) & (u.real < 0)
        real = np.isfinite(u) & (np.abs(u.imag) <= 1e-9 * np.abs(u)) & (u.real > 0)
        cplx = np.isfinite(u) & (np.abs(u.imag) > 1e-9 * np.abs(u))
        X = np.broadcast_to(xs[:, None], u.shape)
        ax.semilogy(X[imag], mag[imag], ".", ms=2, color="C0")
        ax.semilogy(X[real], mag[real], ".", ms=2, color="C3")
        ax.semilogy(X[cplx], mag[cplx], ".", ms=2, color="C2")
        for x in crossings[n - 1]:
            ax.axvline(x, color="0.5", lw=0.6, ls="--")
        ax.set_title(f"n = {n}", fontsize=9)
        ax.tick_params(labelsize=7)
        if n > 5:
            ax.set_xlabel("x [m]", fontsize=8)
    axes.flat[0].set_ylabel("|z| [rad/s]", fontsize=8)
    from matplotlib.lines import Line2D

    axes.flat[0].legend([Line2D([], [], ls="", marker="o", color=c) for c in ("C0", "C3", "C2")],
                        ["imaginary pair", "real pair (± σ)", "quadruplet"], fontsize=6,
                        loc="upper left")
    ax = axes.flat[10]
    for n, zc in enumerate(crossings, start=1):
        ax.plot(zc, np.full(len(zc), n), "o", ms=3, color="C1")
    ax.plot(item.data["fit_x"], range(1, N_MAX + 1), "k+")
    ax.set(xlabel="x [m]", ylabel="n")
    ax.set_title("escape points (o), closest\npoint to the design output (+)", fontsize=8)
    ax = axes.flat[11]
    ax.semilogy(range(1, N_MAX + 1), np.maximum(item.data["fit_res"], 1e-16), "o-")
    ax.axhline(0.01, color="0.5", ls="--", lw=0.8)
    ax.set(xlabel="n", ylabel="misfit")
    ax.set_title("design output vs its\nclosest point output", fontsize=8)
    for a in axes.flat:
        a.grid(alpha=0.3)
    fig.suptitle("Zeros of P_x(s) as the output point x moves along the link "
                 "(lecture link, J0 = 0.002)", fontsize=10)
    return fig


def plot_dma(items) -> Figure:
    """DMA link: calibration residuals over J0, torque (with the PD) and tip deformation of
    the two slews."""
    cal, r2r = items["dma_calibration"], items["dma_rest_to_rest"]
    fig = Figure(figsize=(13, 6.6), layout="constrained")
    axes = fig.subplots(2, 3)
    ax = axes[0, 0]
    J0s, rel = cal.data["sweep_J0"], cal.data["sweep_rel"]
    for k in range(3):
        ax.plot(J0s * 1e3, 100 * rel[:, k],
                label=f"f{k + 1} (measured {cal.metrics['measured_hz'][k]} Hz)")
    ax.axhspan(-1, 1, color="0.85", zorder=0)
    ax.axvline(cal.metrics["J0_kg_m2"] * 1e3, color="k", lw=0.8, ls="--", label="calibrated J0")
    ax.set(xscale="log", xlabel="hub inertia J0 [g m²]", ylabel="model / measured - 1 [%]",
           title="DMA link: frequency match (1 % band)")
    ax.legend(fontsize=7)
    ax = axes[1, 0]
    ax.bar(np.arange(3) - 0.15, cal.metrics["measured_hz"], 0.3, label="measured")
    ax.bar(np.arange(3) + 0.15, cal.metrics["model_hz"], 0.3, label="model (calibrated)")
    ax.set(xticks=range(3), xticklabels=["f1", "f2", "f3"], ylabel="[Hz]",
           title="resonances")
    ax.legend(fontsize=7)
    for col, (key, d) in enumerate(r2r.data.items(), start=1):
        plan = d["plan"]
        t, _, _, tau = d["converged"]
        axes[0, col].plot(t, tau, label="τ (with PD), 10-mode link")
        axes[0, col].plot(t, plan.tau(t), "--", label="τ_d feedforward")
        tn, _, _, taun = d["nonlinear"]
        axes[0, col].plot(tn, taun, ":", label="τ, nonlinear arm")
        axes[0, col].set(xlabel="t [s]", ylabel="[N m]", title=f"control torque, {key}")
        pd_ax = axes[0, col].twinx()  # the PD part, invisible at the scale of τ
        pd_ax.plot(t, tau - plan.tau(t), color="C3", lw=0.8, label="PD part, 10-mode link")
        pd_ax.plot(tn, taun - plan.tau(tn), color="C4", lw=0.8, ls=":",
                   label="PD part, nonlinear arm")
        pd_ax.set_ylabel("PD part τ - τ_d [N m]", fontsize=8)
        pd_ax.legend(fontsize=7, loc="lower right")
        for name, sty in (("design", "-"), ("converged", "--"), ("nonlinear", ":")):
            tt, _, tip, _ = d[name]
            axes[1, col].plot(tt, np.degrees(tip), sty, label=name)
        axes[1, col].axvline(plan.T, color="0.5", lw=0.8)
        axes[1, col].set(xlabel="t [s]", ylabel="[deg]", title=f"tip angle deformation, {key}")
        axes[0, col].legend(fontsize=7)
        axes[1, col].legend(fontsize=7)
    for a in axes.flat:
        a.grid(alpha=0.3)
    return fig
