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

from pathlib import Path

from flexarm.control import PAPER_KP, JointPController
from flexarm.experiments import circle_setup
from flexarm.experiments.result import ExperimentResult, Finding
from flexarm.experiments.summary import controller_summary
from flexarm.io import write_json

SOURCE = "paper, section 3, Fig. 4"


def run(robot="gifu-3dof", out: str | Path | None = None, seed: int = 0, quick: bool = False,
        kp: float = PAPER_KP, feedforward: bool = False, **opts) -> ExperimentResult:
    """Run experiment 1 and return its metrics, figures and findings.

    Parameters
    ----------
    robot : preset name, YAML path or model (default the paper's arm ``"gifu-3dof"``).
    out : folder for ``fig4_ik.png`` and ``metrics.json`` (None: write nothing).
    seed : noise seed of the sensors.
    quick : 1.5 circle periods instead of 3.
    kp : joint P gain [(rad/s)/rad] (paper: 3).
    feedforward : add the reference joint rate to the command (paper: no).
    opts : passed to :func:`flexarm.experiments.circle_setup.setup` (``periods``, ``settle``,
        ``ramp_time``, ``period``, ``plant_factory``, ``elbow``).
    """
    s = circle_setup.setup(robot, seed=seed, quick=quick, **opts)
    ctrl = JointPController(s.reference, kp=kp, feedforward=feedforward)
    sens = circle_setup.sensors(s)
    log = circle_setup.simulate(s, ctrl, sens)
    m = circle_setup.analyse(s, log, circle_setup.gauge_of(sens))
    metrics = {"experiment": "ik", "kp": kp, "feedforward": feedforward,
               "periods": (s.duration - s.settle) / s.circle.period, **m,
               "controllers": {"IK + P": controller_summary(m)}}
    findings = findings_ik(metrics)
    figures = {}
    d = circle_setup.out_dir(out)
    if d is not None:
        from flexarm.analysis.plots import figure_ik

        tail = log.after(s.settle)
        figure_ik(tail.measurements["mocap"], s.circle, log.fs, path=d / "fig4_ik.png")
        figures["fig4_ik"] = d / "fig4_ik.png"
        write_json(d / "metrics.json", metrics)
    return ExperimentResult("ik", metrics, figures, findings)


def findings_ik(m: dict) -> list[Finding]:
    """The paper's claims of experiment 1 beside our numbers."""
    r = m["resonance_hz"]
    res_ok = all(abs(r[ax] - 3.0) <= 0.5 for ax in "xyz")  # NaN (no peak above noise) fails
    return [
        Finding("radius error of the circle < 1 cm", f"{m['radius_error_m'] * 1e3:.2f} mm",
                m["radius_error_m"] < 0.01, SOURCE + "a"),
        Finding("deviation of the centre < 1 cm", f"{m['centre_deviation_m'] * 1e3:.2f} mm",
                m["centre_deviation_m"] < 0.01, SOURCE + "a"),
        Finding("resonance at about 3 Hz in x, y and z (3.0 +- 0.5 Hz)",
                ", ".join(f"{ax}: {r[ax]:.2f} Hz" if r[ax] == r[ax] else f"{ax}: no peak above "
                          "the noise floor" for ax in "xyz"), res_ok, SOURCE + "b"),
    ]
