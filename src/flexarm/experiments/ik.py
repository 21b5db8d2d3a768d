"""Experiment 1 of the paper: circle by inverse kinematics and joint P control.

The tip of the simulated gifu-3dof arm traces the paper's circle with joint references from
the rigid-arm IK (eq. 3.13) and P control with gain 3 through the speed-control servos
(velocity command [rad/s]); the motion-capture path is compared with the ideal circle
(Fig. 4a) and its spectra searched for the resonance (Fig. 4b).

References
----------
Paper (Maeno et al.), section 2 (set-up, P gain 3) and section 3 (IK, Fig. 4: "The error
of the radius of the circle and the deviation from the center was less than 1 cm";
"The resonance frequency was observed at around 3 Hz in all axial directions").
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flexarm.analysis.circle_run import CircleMetrics
from flexarm.control import JointPController
from flexarm.experiments import circle_setup
from flexarm.experiments.config import CircleConfig, config_record
from flexarm.experiments.result import ExperimentResult, Finding, output_dir
from flexarm.io import save_figure, write_json
from flexarm.sim.loop import LoopLog

SOURCE = "paper, section 3, Fig. 4"
LABEL = "IK + P"


@dataclass(frozen=True)
class IKConfig(CircleConfig):
    """Experiment 1: the circle set-up (:class:`~flexarm.experiments.config.CircleConfig`)
    and ``feedforward``: add the reference joint rate to the command (paper: no)."""

    feedforward: bool = False


@dataclass(frozen=True)
class IKRun:
    """The run of experiment 1: its set-up, loop log and metrics."""

    setup: circle_setup.CircleSetup
    log: LoopLog
    metrics: CircleMetrics


def simulate(config: IKConfig) -> IKRun:
    """IK references and P control on the circle."""
    s = circle_setup.setup(config)
    ctrl = JointPController(s.reference, kp=config.kp, feedforward=config.feedforward)
    sens = s.sensors()
    log = s.run(ctrl, sens)
    return IKRun(s, log, s.metrics(log, sens))


def run(config: IKConfig | None = None, out: str | Path | None = None) -> ExperimentResult:
    """Run experiment 1; figures (``fig4_ik.png``) and ``metrics.json`` into ``out``."""
    config = IKConfig() if config is None else config
    r = simulate(config)
    metrics = {"experiment": "ik", "kp": config.kp, "feedforward": config.feedforward,
               "periods": r.setup.revolutions,
               "encoder_gear_ratio": np.asarray(r.setup.encoder_gear_ratio).tolist(),
               "strain_amplifier": r.setup.strain_range, **r.metrics.to_dict(),
               "controllers": {LABEL: r.metrics.summary()}, "config": config_record(config)}
    findings = findings_ik(metrics)
    figures, views = {}, {}
    d = output_dir(out)
    if d is not None:
        views = r.setup.views({LABEL: r.log})
        figures["Fig. 4: tip path of IK + P joint control against the ideal circle (x-z), "
                "and the x, y, z tip spectra"] = save_figure(plot_ik(r), d / "fig4_ik.png")
        write_json(d / "metrics.json", metrics)
    return ExperimentResult("ik", metrics, figures, findings, views)


def plot_ik(r: IKRun):
    """Fig. 4 of the paper for the run: tip path vs the ideal circle, tip spectra."""
    from flexarm.analysis.plots import figure_ik

    tail = r.log.after(r.setup.settle)
    return figure_ik(tail.measurements["mocap"], r.setup.circle, r.log.fs)


def findings_ik(m: dict) -> list[Finding]:
    """The paper's claims of experiment 1 beside our numbers."""
    r = m["resonance_hz"]
    res_ok = all(abs(r[ax] - 3.0) <= 0.5 for ax in "xyz")  # NaN (no peak above noise) fails
    return [
        Finding.check("radius error of the circle < 1 cm", f"{m['radius_error_m'] * 1e3:.2f} mm",
                m["radius_error_m"] < 0.01, SOURCE + "a"),
        Finding.check("deviation of the centre < 1 cm", f"{m['centre_deviation_m'] * 1e3:.2f} mm",
                m["centre_deviation_m"] < 0.01, SOURCE + "a"),
        Finding.check("resonance at about 3 Hz in x, y and z (3.0 +- 0.5 Hz)",
                ", ".join(f"{ax}: {r[ax]:.2f} Hz" if r[ax] == r[ax] else _no_peak(m, ax)
                          for ax in "xyz"), res_ok, SOURCE + "b"),
    ]


def _no_peak(m: dict, ax: str) -> str:
    """Why an axis shows no resonance: its 3 Hz band maximum and the noise-free tip's
    against the motion-capture noise floor (a peak needs 5x)."""
    floor = m["tip_noise_floor_m"][ax]
    if not floor > 0:
        return f"{ax}: no peak above the noise floor"
    return (f"{ax}: no peak above the noise floor (3 Hz band maximum "
            f"{m['tip_peak_3hz_m'][ax] / floor:.1f}x the floor; the noise-free tip's "
            f"{m['true_tip_peak_3hz_axes_m'][ax] * 1e6:.2g} um is "
            f"{m['true_tip_peak_3hz_axes_m'][ax] / floor:.2f}x the {floor * 1e6:.3g} um floor)")
