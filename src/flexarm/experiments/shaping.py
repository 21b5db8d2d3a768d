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

from pathlib import Path

import numpy as np

from flexarm.control import PAPER_KP, JointPController
from flexarm.control.shaping import ShapedTrajectory, residual_vibration, shaper_for_modes
from flexarm.experiments import circle_setup
from flexarm.experiments.result import ExperimentResult, Finding
from flexarm.experiments.summary import controller_summary
from flexarm.io import write_json

SOURCE = "extension (paper ref. [10]: input shaping)"
LABELS = {"p": "IK + P", "zv": "IK + P, ZV-shaped", "zvd": "IK + P, ZVD-shaped"}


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


def run(robot="gifu-3dof", out: str | Path | None = None, seed: int = 0, quick: bool = False,
        kp: float = PAPER_KP, modes: int = 1, **opts) -> ExperimentResult:
    """Unshaped, ZV-shaped and ZVD-shaped IK references with P control on the circle.

    Parameters
    ----------
    robot, out, seed, quick : as :func:`flexarm.experiments.ik.run`.
    kp : joint P gain [(rad/s)/rad] (paper: 3).
    modes : how many of the arm's lowest modes the shapers cancel (default 1: the 3 Hz one).
    """
    from flexarm.trajectory import DelayedTrajectory, inverse_kinematics

    s = circle_setup.setup(robot, seed=seed, quick=quick, **opts)
    pose = inverse_kinematics(s.circle.centre, elbow=circle_setup.ELBOW)
    freqs, zetas = design_modes(s.model, pose, kp=kp, count=modes)
    shapers = {k: shaper_for_modes(freqs, zetas, kind=k) for k in ("zv", "zvd")}
    base = s.reference.reference if isinstance(s.reference, DelayedTrajectory) else None
    res, logs = {}, {}
    for i, name in enumerate(("p", "zv", "zvd")):
        ref = s.reference
        if name != "p":
            inner = base if base is not None else s.reference
            shaped = ShapedTrajectory(inner, shapers[name])
            ref = DelayedTrajectory(shaped, s.settle) if base is not None else shaped
        sens = circle_setup.sensors(s, seed_offset=i)
        logs[name] = circle_setup.simulate(s, JointPController(ref, kp=kp), sens)
        res[name] = circle_setup.analyse(s, logs[name], circle_setup.gauge_of(sens))
    metrics = {
        "experiment": "shaping",
        "design_frequencies_hz": freqs,
        "design_damping": zetas,
        "shaper_delay_s": {k: sh.duration for k, sh in shapers.items()},
        "residual_vibration_design": {
            k: [residual_vibration(sh, f, z) for f, z in zip(freqs, zetas)]
            for k, sh in shapers.items()},
        "runs": {n: {**circle_setup.trajectory_keys(res[n]),
                     "tip_peak_3hz_m": res[n]["tip_peak_3hz_m"],
                     "tip_peak_7hz_m": res[n]["tip_peak_7hz_m"]} for n in res},
        "controllers": {LABELS[n]: controller_summary(res[n]) for n in res},
    }
    p3 = {n: start_vibration(logs[n], s.settle, float(freqs[0])) for n in res}
    metrics["start_vibration_rms_m"] = p3
    how = "mm (simulated tip, RMS near the mode, first 4 s)"
    findings = [
        Finding(f"ZV shaping lowers the tip vibration at the {freqs[0]:.2f} Hz mode",
                f"{p3['zv'] * 1e3:.4f} vs {p3['p'] * 1e3:.4f} {how}", p3["zv"] < p3["p"], SOURCE),
        Finding(f"ZVD shaping lowers the tip vibration at the {freqs[0]:.2f} Hz mode",
                f"{p3['zvd'] * 1e3:.4f} vs {p3['p'] * 1e3:.4f} {how}", p3["zvd"] < p3["p"],
                SOURCE),
    ]
    figures = {}
    d = circle_setup.out_dir(out)
    if d is not None:
        from flexarm.analysis.plots import figure_dsfb_tip

        tails = {LABELS[n]: logs[n].after(s.settle).measurements["mocap"] for n in logs}
        figure_dsfb_tip(tails, s.circle, logs["p"].fs, path=d / "shaping_tip.png")
        figures["shaping_tip"] = d / "shaping_tip.png"
        write_json(d / "metrics.json", metrics)
    return ExperimentResult("shaping", metrics, figures, findings)
