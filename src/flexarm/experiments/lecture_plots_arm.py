"""Figures of the lecture experiment's multi-link items: the model's structure
(:mod:`flexarm.experiments.lecture_structure`), regulation and tracking
(:mod:`flexarm.experiments.lecture_gravity`, :mod:`flexarm.experiments.lecture_tracking`).
Each ``plot_*`` takes the item's :class:`~flexarm.experiments.result.ExperimentPart` and
returns a Figure (no pyplot)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure


def _grid(axes):
    for a in np.ravel(axes):
        a.grid(alpha=0.3)
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=7)


def plot_skew_symmetry(item) -> Figure:
    """Per preset, along its random motion: the model's c against S q̇, the passivity
    identity, M-dot against dM/dt, and the skew residual of M-dot - 2S (relative)."""
    t, rows = item.data["times"], item.data["rows"]
    fig = Figure(figsize=(13, 3.8), layout="constrained")
    axes = fig.subplots(1, len(rows), squeeze=False)[0]
    tol = item.metrics["fd_tolerance"]
    for ax, (name, r) in zip(axes, rows.items()):
        for key, label, sty in (("coriolis", "|c - S q̇| / |c|", "o-"),
                                ("passivity", "|q̇ᵀ(M-dot - 2S)q̇| with the model's c", "s-"),
                                ("mdot_time", "|M-dot - dM/dt| / |M-dot|", "^-"),
                                ("skew", "|N + Nᵀ| / |M-dot|, N = M-dot - 2S", "x--")):
            ax.semilogy(t, np.maximum(r[key], 1e-17), sty, ms=4, label=label)
        ax.axhline(tol, color="0.5", ls=":", lw=0.8, label="finite-difference margin")
        ax.set(xlabel="t [s]", ylabel="relative", title=name, ylim=(1e-17, 1e-4))
    _grid(axes[:1])
    for a in axes[1:]:
        a.grid(alpha=0.3)
    return fig


def plot_pd_gravity(item) -> Figure:
    """The lecture's regulation case (joints, deflections, torques) and a start held by a
    spurious equilibrium when the gain condition fails."""
    run, reg, trap = item.data["run"], item.data["reg"], item.data["trap"]
    N = reg.theta_d.size
    fig = Figure(figsize=(13, 6.4), layout="constrained")
    axes = fig.subplots(2, 2)
    for i in range(N):
        axes[0, 0].plot(run.t, np.degrees(run.q[i]), label=f"θ_{i + 1}")
        axes[0, 0].axhline(np.degrees(reg.theta_d[i]), color="0.5", ls="--", lw=0.8)
    axes[0, 0].set(xlabel="t [s]", ylabel="[deg]",
                   title=f"PD + gravity: (-90, 0) → (-45, 0) deg, α = "
                         f"{item.metrics['alpha_small_deformation']:.1f} < K_P = 18")
    for k in range(run.q.shape[0] - N):
        axes[0, 1].plot(run.t, run.q[N + k], label=f"δ_{k + 1}")
        axes[0, 1].axhline(reg.delta_d[k], color="0.6", ls=":", lw=0.8)
    axes[0, 1].set(xlabel="t [s]", ylabel="modal coordinates",
                   title="deflections → δ_d (dotted)")
    for i in range(N):
        axes[1, 0].plot(run.t, run.tau[i], label=f"τ_{i + 1}")
    axes[1, 0].set(xlabel="t [s]", ylabel="[N m]", title="joint torques")
    if trap is not None:
        r = trap["run"]
        for i in range(N):
            axes[1, 1].plot(r.t, np.degrees(r.q[i]), label=f"θ_{i + 1}")
            axes[1, 1].axhline(np.degrees(reg.theta_d[i]), color="0.5", ls="--", lw=0.8)
        axes[1, 1].set(title=f"condition failing: K_P = {trap['kp']:.1f}, held by a "
                             f"spurious equilibrium")
    else:
        axes[1, 1].set(title="condition failing: no spurious stable equilibrium found")
    axes[1, 1].set(xlabel="t [s]", ylabel="[deg]")
    _grid(axes)
    return fig


def plot_joint_tracking(item) -> Figure:
    """Joint trajectories, joint and tip errors, torques (two-mode and converged models)."""
    fig = Figure(figsize=(13, 6.4), layout="constrained")
    axes = fig.subplots(2, 2)
    lm = item.data["lecture_model"]
    run = lm["run"]
    for i in range(2):
        axes[0, 0].plot(run.t, np.degrees(run.q[i]), label=f"θ_{i + 1}")
        axes[0, 0].plot(run.t, np.degrees(lm["th_d"][:, i]), "--", color="0.4")
    axes[0, 0].set(xlabel="t [s]", ylabel="[deg]", title="joint trajectories (dashed: desired)")
    for key, sty in (("lecture_model", "-"), ("converged_model", "--")):
        d = item.data[key]
        for i in range(2):
            axes[0, 1].plot(d["run"].t, d["e_joint"][i], sty,
                            label=f"θ_{i + 1} - θ_d{i + 1}, {key}")
        axes[1, 0].plot(d["run"].t, d["e_tip"], sty, label=f"y_t2 - θ_d2, {key}")
        for i in range(2):
            axes[1, 1].plot(d["run"].t, d["run"].tau[i], sty, label=f"τ_{i + 1}, {key}")
    axes[0, 1].set(xlabel="t [s]", ylabel="[deg]", title="joint errors")
    axes[1, 0].axhspan(-0.3, 0.3, color="0.9", zorder=0)
    axes[1, 0].set(xlabel="t [s]", ylabel="[deg]", title="second link tip vs θ_d2 (band ±0.3°)")
    axes[1, 1].set(xlabel="t [s]", ylabel="[N m]", title="torques")
    _grid(axes)
    return fig


def plot_nonlinear_regulation(item) -> Figure:
    """Desired and actual outputs (θ_1, y_t2), their errors and the torques, per case."""
    keys = list(item.data)
    fig = Figure(figsize=(13, 3.4 * len(keys)), layout="constrained")
    axes = fig.subplots(len(keys), 3, squeeze=False)
    for r, key in enumerate(keys):
        d = item.data[key]
        t = d["run"].t
        for i, name in enumerate(("θ_1", "y_t2")):
            axes[r, 0].plot(t, np.degrees(d["y"][i]), label=f"{name}")
            axes[r, 0].plot(t, np.degrees(d["yd"][i]), "--", color="0.4")
            axes[r, 1].plot(t, np.degrees(d["y"][i] - d["yd"][i]), label=f"{name} error")
            axes[r, 2].plot(t, d["tau"][i], label=f"τ_{i + 1}")
        axes[r, 0].set(xlabel="t [s]", ylabel="[deg]",
                       title=f"{key}: desired (dashed) and actual outputs")
        axes[r, 1].set(xlabel="t [s]", ylabel="[deg]", title="output errors")
        axes[r, 2].set(xlabel="t [s]", ylabel="[N m]", title="torques")
    _grid(axes)
    return fig
