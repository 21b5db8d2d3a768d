"""Figures of the lecture experiment, one ``plot_*`` per item (over its
:class:`~flexarm.experiments.result.ExperimentPart`); each returns a
:class:`matplotlib.figure.Figure` (no pyplot, no backend), :func:`save_all` writes them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from flexarm.io import save_figure


def _grid(axes, legend=True):
    for a in axes:
        a.grid(alpha=0.3)
        if legend:
            a.legend(fontsize=7)


def plot_worked_example(item) -> Figure:
    """Non-causal input and bounded state of the worked example, per alpha."""
    fig = Figure(figsize=(10, 3.6))
    axes = fig.subplots(1, 2)
    for r in item.data["rows"]:
        res = r["result"]
        m = (res.t >= -5) & (res.t <= 8)
        axes[0].plot(res.t[m], res.u[0, m], label=f"α = {r['alpha']}")
        axes[1].plot(res.t[m], res.x[0, m], label=f"x1, α = {r['alpha']}")
    axes[0].set(xlabel="t [s]", ylabel="u_d", title="Worked example: non-causal input")
    axes[1].set(xlabel="t [s]", ylabel="x_1", title="bounded state (pre-actuation for t < 0)")
    _grid(axes)
    return fig


def plot_tip_inversion(item) -> Figure:
    """Stable-inversion vs FFT torque, tip angle and modal coordinates."""
    si, fi = item.data["si"], item.data["fi"]
    fig = Figure(figsize=(13, 3.6))
    axes = fig.subplots(1, 3)
    axes[0].plot(si.t, si.u[0], label="stable inversion")
    axes[0].plot(fi.t, fi.tau, "--", label="FFT inversion")
    axes[0].set(xlabel="t [s]", ylabel="τ_d [N m]", title="Tip inversion torque")
    axes[1].plot(si.t, item.data["yref"], label="desired tip")
    axes[1].plot(si.t, item.data["ys"][0], "--", label="simulated tip")
    axes[1].set(xlabel="t [s]", ylabel="θ_t [rad]", title="Tip angle")
    for i in range(3):
        axes[2].plot(si.t, si.x[1 + i], label=f"δ_{i + 1}")
    axes[2].set(xlabel="t [s]", title="modal coordinates")
    _grid(axes)
    return fig


def plot_regulation(item) -> Figure:
    """Tip tracking by regulation: angles, deflections and the tip error."""
    reg = item.data
    fig = Figure(figsize=(13, 3.6))
    axes = fig.subplots(1, 3)
    axes[0].plot(reg["t"], reg["clamped"], label="clamped joint θ_c")
    axes[0].plot(reg["t"], reg["yd"], "--", label="desired tip")
    axes[0].plot(reg["t"], reg["tip"], ":", label="tip")
    axes[0].set(xlabel="t [s]", ylabel="[rad]", title="Regulation: tip tracking")
    for i, sty in enumerate(["-", "--", ":"]):
        axes[1].plot(reg["t"], reg["x"][1 + i], sty, label=f"δ_{i + 1}")
    axes[1].set(xlabel="t [s]", title="deflections")
    axes[2].semilogy(reg["t"], np.abs(reg["tip"] - reg["yd"]) + 1e-18)
    axes[2].set(xlabel="t [s]", ylabel="|e| [rad]", title="tip error")
    _grid(axes, legend=False)
    axes[0].legend(fontsize=7)
    axes[1].legend(fontsize=7)
    return fig


def plot_rest_to_rest(item) -> Figure:
    """Rest-to-rest torques (polynomial, bang-bang), joint angle and modal coordinates."""
    plan, chk3, bb = item.data["plan"], item.data["chk3"], item.data["bb"]
    t = chk3.t
    fig = Figure(figsize=(13, 3.6))
    axes = fig.subplots(1, 3)
    axes[0].plot(t, plan.tau(t), label="19th-degree polynomial")
    axes[0].plot(t, bb.tau(t), "--", label="smoothed bang-bang")
    axes[0].set(xlabel="t [s]", ylabel="τ_d [N m]", title="Rest-to-rest torque (90° in 2 s)")
    axes[1].plot(t, np.degrees(chk3.x[0]), label="θ")
    axes[1].plot(t, np.degrees(plan.clamped(t)), "--", label="θ_c,d")
    axes[1].set(xlabel="t [s]", ylabel="[deg]", title="joint")
    for i in range(3):
        axes[2].plot(t, chk3.x[1 + i], label=f"δ_{i + 1}")
    axes[2].set(xlabel="t [s]", title="modal coordinates (zero after T)")
    _grid(axes)
    return fig


def plot_bang_bang_fft(item) -> Figure:
    """Bang-bang tip acceleration and its FFT-inversion torque with the support."""
    fb = item.data["fb"]
    fig = Figure(figsize=(10, 3.6))
    axes = fig.subplots(1, 2)
    axes[0].plot(fb.t, fb.ydd)
    axes[0].set(xlabel="t [s]", ylabel="ÿ_d [rad/s²]", title="Bang-bang tip acceleration")
    axes[1].plot(fb.t, fb.tau)
    for s in fb.support:
        axes[1].axvline(s, color="0.5", ls="--", lw=0.8)
    axes[1].set(xlabel="t [s]", ylabel="τ_d [N m]",
                title=f"FFT-inversion torque, support {fb.support[1] - fb.support[0]:.2f} s")
    for a in axes:
        a.grid(alpha=0.3)
        a.set_xlim(-0.6, 1.1)
    return fig


def plot_two_link_flat(item) -> Figure:
    """Joint angles, torques and forearm deflection of the two-link flat-output plan."""
    two = item.data
    fig = Figure(figsize=(13, 3.6))
    axes = fig.subplots(1, 3)
    axes[0].plot(two["t"], np.degrees(two["x"][0]), label="θ_1")
    axes[0].plot(two["t"], np.degrees(two["x"][1]), label="θ_2")
    axes[0].set(xlabel="t [s]", ylabel="[deg]", title="Two-link flat-output rest-to-rest")
    axes[1].plot(two["tau_t"], two["tau"][0], label="τ_1")
    axes[1].plot(two["tau_t"], two["tau"][1], label="τ_2")
    axes[1].set(xlabel="t [s]", ylabel="[N m]", title="control torques")
    axes[2].plot(two["t"], two["x"][2])
    axes[2].set(xlabel="t [s]", title="forearm deflection δ")
    _grid(axes, legend=False)
    axes[0].legend(fontsize=7)
    axes[1].legend(fontsize=7)
    return fig


def plot_iterations(item) -> Figure:
    """Torques of the iterated FFT inversion of both motions and its convergence."""
    its = item.data["its"]
    fig = Figure(figsize=(13, 3.6))
    axes = fig.subplots(1, 3)
    for ax, (name, it) in zip(axes[:2], its.items()):
        ax.plot(it.t, it.tau[0], label="τ_1")
        ax.plot(it.t, it.tau[1], label="τ_2")
        ax.set(xlabel="t [s]", ylabel="[N m]", title=f"FLEXARM stand-in, {name}: torques")
    for name, it in its.items():
        k = np.arange(1, len(it.eom_residual) + 1)
        axes[2].semilogy(k, it.eom_residual, "o-", label=f"{name}: EOM residual [N m]")
    axes[2].set(xlabel="iteration", title="convergence (frozen-inertia iteration)")
    _grid(axes)
    return fig


def plot_iterations_preset(item) -> Figure:
    """Newton and frozen iterations on the assumed-modes two-link arm, and the torques."""
    its, itf, fast = item.data["its"], item.data["frozen"], item.data["fast"]
    fig = Figure(figsize=(13, 3.6))
    axes = fig.subplots(1, 3)
    for ax, (name, it) in zip(axes[:2], its.items()):
        ax.plot(it.t, it.tau[0], label="τ_1")
        ax.plot(it.t, it.tau[1], label="τ_2")
        ax.set(xlabel="t [s]", ylabel="[N m]", title=f"two-link arm, {name} 90°: torques")
    for name, it in its.items():
        k = np.arange(len(it.eom_residual))
        axes[2].semilogy(k, it.eom_residual, "o-", label=f"Newton, {name}")
    axes[2].semilogy(np.arange(1, len(itf.eom_residual) + 1), itf.eom_residual, "s--", ms=3,
                     label="frozen inertia, bang-bang")
    f90 = fast["frozen_90deg"]["eom_residual"]
    axes[2].semilogy(np.arange(1, len(f90) + 1), f90, "x:", label="frozen, 90° in 2 s")
    axes[2].set(xlabel="iteration", ylabel="EOM residual [N m]", title="convergence")
    _grid(axes)
    return fig


def _more_figures():
    from flexarm.experiments import lecture_plots_arm as arm
    from flexarm.experiments import lecture_plots_link as link

    return (
        ("Zeros of the single link: the joint-clamped transfer P_c against its poles, the tip "
         "and the centre of mass", None, "lecture_link_zeros.png", link.plot_link_zeros),
        ("Zeros of P_x along the link for n = 1..10 modes and the zero-free point",
         "zero_free_point", "lecture_zero_free_point.png", link.plot_zero_free_point),
        ("The DMA link: calibration residuals and its rest-to-rest slews", None, "lecture_dma.png",
         link.plot_dma),
        ("M-dot - 2S along random motions of each preset: the model's c against S q̇ from "
         "the Christoffel symbols of M, and the skew residual", "skew_symmetry",
         "lecture_skew_symmetry.png", arm.plot_skew_symmetry),
        ("PD + gravity regulation with the gain condition failing (alpha = 17)", "pd_gravity",
         "lecture_pd_gravity.png", arm.plot_pd_gravity),
        ("Joint tracking by inversion on the two- and three-mode arms", "joint_tracking",
         "lecture_joint_tracking.png", arm.plot_joint_tracking),
        ("Nonlinear regulation of (θ_1, y_t2): outputs, errors, torques", "nonlinear_regulation",
         "lecture_nonlinear_regulation.png", arm.plot_nonlinear_regulation),
    )


FIGURES = (
    ("Worked example of stable inversion: the non-causal input and the bounded state, per α",
     "worked_example", "lecture_worked_example.png", plot_worked_example),
    ("Stable inversion against FFT inversion of the tip: torque, tip angle and modal "
     "coordinates", "stable_inversion_tip", "lecture_tip_inversion.png", plot_tip_inversion),
    ("Tip tracking by output regulation: joint angle, deflections and tip error",
     "regulation", "lecture_regulation.png", plot_regulation),
    ("Rest-to-rest motion: polynomial and bang-bang torques, joint angle and modal "
     "coordinates", "rest_to_rest", "lecture_rest_to_rest.png", plot_rest_to_rest),
    ("Bang-bang tip acceleration and the torque of its FFT inversion, with the support",
     "bang_bang_frequency", "lecture_bang_bang_fft.png",
     plot_bang_bang_fft),
    ("Two-link arm planned by flat outputs: joint angles, torques and forearm deflection",
     "two_link_flat", "lecture_two_link_flat.png", plot_two_link_flat),
    ("Iterated FFT inversion of the multi-link arm: torques per iteration and the "
     "convergence", "multilink_iteration", "lecture_iterations.png", plot_iterations),
    ("Newton and frozen-inertia iterations on the assumed-modes two-link arm: torques and "
     "the equation-of-motion residual", "multilink_iteration_preset",
     "lecture_iterations_two_link.png", plot_iterations_preset),
)
"""(figure name, item key, file name, plot function) of the lecture's inversion figures;
:func:`figures` adds those of the other items (a key None: the function takes every item
by key)."""


def figures() -> tuple:
    """Every lecture figure: (name, item key or None, file name, plot function)."""
    return FIGURES + _more_figures()


def save_all(items: dict, d: Path) -> dict[str, Path]:
    """Write every figure into ``d`` (items by key); returns name -> path."""
    return {name: save_figure(fn(items if key is None else items[key]), Path(d) / fname)
            for name, key, fname, fn in figures()}
