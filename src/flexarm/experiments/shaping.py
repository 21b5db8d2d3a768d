"""Input shaping of the joint references on the paper's circle (an extension of the paper).

The paper cites input shaping as a vibration-control method (introduction, ref. [10]); here
the IK joint references of experiment 1 are convolved with ZV and ZVD shapers designed for
the lightly damped modes of the arm as it is operated — linearised at the circle-centre pose
with its servo amplifiers and the P position loop closed (:func:`design_modes`) — and run
with the same P control, sensors and circle as experiment 1. The residual vibration is
judged on the simulated (noise-free) tip, whose 3 Hz content is close to the motion-capture
noise floor.

References
----------
N. C. Singer, W. P. Seering, "Preshaping command inputs to reduce system vibration",
ASME J. Dyn. Sys. Meas. Control 112(1), 1990; paper (Maeno et al.), sections 1 and 3.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flexarm.analysis.circle_run import CircleMetrics
from flexarm.control import PAPER_KP, JointPController
from flexarm.control.shaping import ShapedTrajectory, Shaper, residual_vibration, shaper_for_modes
from flexarm.experiments import circle_setup
from flexarm.experiments.config import CircleConfig, config_record
from flexarm.experiments.result import ExperimentResult, Finding, output_dir
from flexarm.io import save_figure, write_json
from flexarm.sim.loop import LoopLog
from flexarm.trajectory import DelayedTrajectory

SOURCE = "extension (paper ref. [10]: input shaping)"
RUNS = ("p", "zv", "zvd")
LABELS = {"p": "IK + P", "zv": "IK + P, ZV-shaped", "zvd": "IK + P, ZVD-shaped"}


@dataclass(frozen=True)
class ShapingConfig(CircleConfig):
    """Input shaping: the circle set-up (:class:`~flexarm.experiments.config.CircleConfig`)
    and ``modes``, how many of the arm's lowest modes the shapers cancel (default 1: the
    3 Hz one)."""

    modes: int = 1


@dataclass(frozen=True)
class ShapingRuns:
    """The unshaped, ZV- and ZVD-shaped runs (keys of :data:`RUNS`) and the design."""

    setup: circle_setup.CircleSetup
    frequencies_hz: np.ndarray
    damping: np.ndarray
    shapers: dict[str, Shaper]
    logs: dict[str, LoopLog]
    metrics: dict[str, CircleMetrics]


def design_modes(model, pose, kp: float = PAPER_KP, count: int = 1, max_damping: float = 0.3):
    """Frequencies [Hz] and damping ratios of the ``count`` lowest lightly damped modes
    (ζ < ``max_damping``) of the arm at ``pose`` [rad] in closed loop: the linearised arm
    with its actuators (:meth:`ArmModel.linearize`) under u = Kp (θ_ref − θ)."""
    lin = model.linearize(pose, outputs=("joints",))
    A = lin.A - lin.B @ (kp * lin.C)
    ev = np.linalg.eigvals(A)
    ev = ev[ev.imag > 1e-6]
    ev = ev[np.argsort(np.abs(ev))]
    zeta = -ev.real / np.abs(ev)
    keep = ev[zeta < max_damping][:count]
    return np.abs(keep) / (2 * np.pi), -keep.real / np.abs(keep)


def start_vibration(log, settle: float, f0: float, window: float = 4.0) -> float:
    """RMS [m] of the simulated tip's vibration near the mode ``f0`` [Hz] in the first
    ``window`` seconds of the circle: the norm over x, y, z of the tip band-passed to
    [f0/1.5, 1.5 f0] (zero-phase 4th-order Butterworth), the transient the start of the
    motion excites (what input shaping is for)."""
    from scipy.signal import butter, sosfiltfilt

    sos = butter(4, [f0 / 1.5, 1.5 * f0], btype="band", fs=log.fs, output="sos")
    vib = sosfiltfilt(sos, log.tip, axis=0)
    m = (log.t >= settle) & (log.t < settle + window)
    return float(np.sqrt(np.mean(np.sum(vib[m] ** 2, axis=1))))


def simulate(config: ShapingConfig) -> ShapingRuns:
    """Shapers designed on the closed-loop modes at the circle centre, three runs."""
    s = circle_setup.setup(config)
    pose = s.ik(s.circle.centre)
    freqs, zetas = design_modes(s.model, pose, kp=config.kp, count=config.modes)
    shapers = {k: shaper_for_modes(freqs, zetas, kind=k) for k in ("zv", "zvd")}
    base = s.reference.reference if isinstance(s.reference, DelayedTrajectory) else None
    res, logs = {}, {}
    for i, name in enumerate(RUNS):
        ref = s.reference
        if name != "p":
            inner = base if base is not None else s.reference
            shaped = ShapedTrajectory(inner, shapers[name])
            ref = DelayedTrajectory(shaped, s.settle) if base is not None else shaped
        sens = s.sensors(seed_offset=i)
        logs[name] = s.run(JointPController(ref, kp=config.kp), sens)
        res[name] = s.metrics(logs[name], sens)
    return ShapingRuns(s, freqs, zetas, shapers, logs, res)


def run(config: ShapingConfig | None = None, out: str | Path | None = None) -> ExperimentResult:
    """Unshaped, ZV-shaped and ZVD-shaped IK references with P control on the circle;
    ``shaping_tip.png`` and ``metrics.json`` into ``out``."""
    config = ShapingConfig() if config is None else config
    r = simulate(config)
    res, freqs, zetas = r.metrics, r.frequencies_hz, r.damping
    metrics = {
        "experiment": "shaping",
        "design_frequencies_hz": freqs,
        "design_damping": zetas,
        "shaper_delay_s": {k: sh.duration for k, sh in r.shapers.items()},
        "residual_vibration_design": {
            k: [residual_vibration(sh, f, z) for f, z in zip(freqs, zetas)]
            for k, sh in r.shapers.items()},
        "runs": {n: {**res[n].trajectory(), "tip_peak_3hz_m": dict(res[n].tip_peak_3hz_m),
                     "tip_peak_7hz_m": dict(res[n].tip_peak_7hz_m)} for n in res},
        "controllers": {LABELS[n]: res[n].summary() for n in res},
    }
    p3 = {n: start_vibration(r.logs[n], r.setup.settle, float(freqs[0])) for n in res}
    metrics["start_vibration_rms_m"] = p3
    metrics["config"] = config_record(config)
    how = "mm (simulated tip, RMS near the mode, first 4 s)"
    findings = [
        Finding.check(f"ZV shaping lowers the tip vibration at the {freqs[0]:.2f} Hz mode",
                f"{p3['zv'] * 1e3:.4f} vs {p3['p'] * 1e3:.4f} {how}", p3["zv"] < p3["p"], SOURCE),
        Finding.check(f"ZVD shaping lowers the tip vibration at the {freqs[0]:.2f} Hz mode",
                f"{p3['zvd'] * 1e3:.4f} vs {p3['p'] * 1e3:.4f} {how}", p3["zvd"] < p3["p"],
                SOURCE),
    ]
    figures = {}
    d = output_dir(out)
    if d is not None:
        figures["Tip paths and tip spectra of IK + P with unshaped, ZV- and ZVD-shaped joint "
                "references"] = save_figure(plot_shaping_tip(r), d / "shaping_tip.png")
        write_json(d / "metrics.json", metrics)
    return ExperimentResult("shaping", metrics, figures, findings)


def plot_shaping_tip(r: ShapingRuns):
    """Tip paths and spectra of the unshaped and shaped runs."""
    from flexarm.analysis.plots import figure_dsfb_tip

    tails = {LABELS[n]: r.logs[n].after(r.setup.settle).measurements["mocap"] for n in r.logs}
    return figure_dsfb_tip(tails, r.setup.circle, r.logs["p"].fs)
