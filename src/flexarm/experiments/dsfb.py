"""Experiment 2 of the paper: direct strain feedback (DSFB) added to IK + P control.

Three runs on the same circle (paper, section 4): P control alone (experiment 1), P control
plus DSFB with K_S = 0.4 on joints 2 and 3 (root in-plane bending strain of link 1 to joint
2, of link 2 to joint 3), and DSFB with the static gravity strain predicted at the measured
pose subtracted (the compensation the paper proposes at the end of section 4).

Scaling: the strain signal is the amplifier output in volts, the command a joint rate
[rad/s], so K_S = 0.4 (rad/s)/V. The paper does not give the amplifier setting, without
which K_S has no meaning; all runs use one fixed range,
:data:`~flexarm.experiments.config.STRAIN_RANGE_UE` (2000 indicated ue at 5 V: 0.0025 V
per indicated ue, 0.005 V per ue of surface bending strain with the 2-gauge bridge,
:class:`flexarm.sim.sensors.StrainGauge`), recorded under ``metrics["strain_amplifier"]``
(``strain_range="auto"`` chooses a range per arm instead). The gauge polarity is wired so
that the feedback adds damping (:func:`flexarm.control.dsfb_polarity`, from the
linearised closed loop).

References
----------
Paper (Maeno et al.), section 4 (Figs. 6-8): "strain feedback significantly suppressed
vibration at the resonant frequency of 3 Hz with little suppression of the higher harmonics
at 7 Hz"; "The error of the displacement of the drawn circle is larger than in Figure 4a ...
the effect of steady strain due to self-weight"; "it is necessary to feed back the amount
obtained by subtracting the magnitude of steady strain".
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flexarm.analysis.circle_run import STRAIN_CHANNELS, CircleMetrics
from flexarm.control import PAPER_KS, DSFBController, JointPController
from flexarm.experiments import circle_setup
from flexarm.experiments import dsfb_section4 as section4
from flexarm.experiments.config import CircleConfig, config_record
from flexarm.experiments.findings import PEAK_FLOOR_FACTOR, peak_detected
from flexarm.experiments.result import ExperimentResult, Finding, output_dir
from flexarm.io import save_figure, write_json
from flexarm.sim.loop import LoopLog
from flexarm.sim.rig import strain_gauge

SOURCE = "paper, section 4"
RUNS = ("p", "dsfb", "dsfb_comp")
LABELS = {"p": "IK + P", "dsfb": "IK + P + DSFB",
          "dsfb_comp": "IK + P + DSFB, steady strain removed"}


@dataclass(frozen=True)
class DSFBConfig(CircleConfig):
    """Experiment 2: the circle set-up (:class:`~flexarm.experiments.config.CircleConfig`,
    whose ``strain_range`` sets the amplifiers) and ``ks``, the strain feedback gain
    [(rad/s)/V] on joints 2 and 3 (paper: 0.4)."""

    ks: float = PAPER_KS


@dataclass(frozen=True)
class DSFBRuns:
    """The three runs of experiment 2 (keys of :data:`RUNS`): logs and metrics."""

    setup: circle_setup.CircleSetup
    logs: dict[str, LoopLog]
    metrics: dict[str, CircleMetrics]


def steady_strain_model(model, gauge):
    """``q -> gauge.ideal(root_strains(theta, delta_e(theta)))``: the amplifier output [V]
    the static gravity deflection gives at joint angles ``q`` [rad]."""

    def strain_model(q):
        return gauge.ideal(model.root_strains(model.equilibrium(np.asarray(q, dtype=float))))

    return strain_model


def simulate(config: DSFBConfig) -> DSFBRuns:
    """P control alone, with DSFB, and with DSFB on the steady-strain-compensated signal."""
    s = circle_setup.setup(config)
    logs, res = {}, {}
    for i, name in enumerate(RUNS):
        sens = s.sensors(seed_offset=i)
        gauge = strain_gauge(sens)
        if name == "p":
            ctrl = JointPController(s.reference, kp=config.kp)
        else:
            model_fn = steady_strain_model(s.model, gauge) if name == "dsfb_comp" else None
            ctrl = DSFBController(s.reference, kp=config.kp, ks=config.ks, joints=(1, 2),
                                  channels=tuple(STRAIN_CHANNELS.values()),
                                  strain_model=model_fn)
        logs[name] = s.run(ctrl, sens)
        res[name] = s.metrics(logs[name], sens)
    return DSFBRuns(s, logs, res)


def run(config: DSFBConfig | None = None, out: str | Path | None = None) -> ExperimentResult:
    """Run experiment 2 (three runs); figures (``fig7_strain_spectra.png``,
    ``fig8_dsfb_tip.png``) and ``metrics.json`` into ``out``."""
    config = DSFBConfig() if config is None else config
    r = simulate(config)
    s, res = r.setup, r.metrics
    metrics = {"experiment": "dsfb", "kp": config.kp, "ks": config.ks,
               "controllers": {LABELS[n]: res[n].summary() for n in RUNS if n != "p"},
               "periods": s.revolutions,
               "encoder_gear_ratio": np.asarray(s.encoder_gear_ratio).tolist(),
               "gauge_polarity": s.gauge_polarity.tolist(), "strain_amplifier": s.strain_range,
               **res["dsfb"].trajectory(),
               "resonance_hz": dict(res["dsfb"].resonance_hz),
               "runs": {n: {**res[n].trajectory(),
                            "resonance_hz": dict(res[n].resonance_hz),
                            "tip_peak_3hz_m": dict(res[n].tip_peak_3hz_m),
                            "tip_peak_7hz_m": dict(res[n].tip_peak_7hz_m),
                            "strain_resonance_hz": dict(res[n].strain_resonance_hz),
                            "strain_noise_floor_v": dict(res[n].strain_noise_floor_v),
                            "tip_noise_floor_m": dict(res[n].tip_noise_floor_m),
                            "strain_mean_ue": dict(res[n].strain_mean_ue)} for n in RUNS}}
    for link in STRAIN_CHANNELS:
        for fk, key in (("3hz", "strain_peak_3hz_v"), ("7hz", "strain_peak_7hz_v")):
            for n in RUNS:
                metrics[f"strain_{fk}_{link}_{n}_v"] = getattr(res[n], key)[link]
            p = getattr(res["p"], key)[link]
            metrics[f"strain_{fk}_{link}_ratio_dsfb"] = getattr(res["dsfb"], key)[link] / p
            metrics[f"strain_{fk}_{link}_ratio_dsfb_comp"] = (getattr(res["dsfb_comp"], key)[link]
                                                              / p)
    metrics["config"] = config_record(config)
    extra, objs = section4.metrics(r, config.ks, config.quick)
    metrics["controllers"].update(extra.pop("controllers"))
    metrics.update(extra)
    findings = findings_dsfb(metrics) + section4.findings(metrics)
    figures, views = {}, {}
    d = output_dir(out)
    if d is not None:
        from flexarm.experiments.gain_speed import plot_gain_vs_speed

        views = s.views({**{LABELS[n]: r.logs[n] for n in RUNS if n != "p"},
                         section4.ADAPTIVE_LABEL: objs["adaptive_log"]})
        figures = {"Fig. 7: root-strain spectra of both links, with and without direct "
                   "strain feedback": save_figure(plot_strain_spectra(r),
                                                  d / "fig7_strain_spectra.png"),
                   "Fig. 8: tip paths (x-z) and tip spectra with and without direct strain "
                   "feedback": save_figure(plot_dsfb_tip(r), d / "fig8_dsfb_tip.png"),
                   "Gain vs speed: 3 Hz tip peak and RMS path error against the DSFB gain "
                   "K_S at each circle speed (steady strain removed), and the best gains "
                   "against speed": save_figure(plot_gain_vs_speed(objs["gain_vs_speed"]),
                                                d / "gain_vs_speed.png")}
        write_json(d / "metrics.json", metrics)
    return ExperimentResult("dsfb", metrics, figures, findings, views)


def plot_strain_spectra(r: DSFBRuns):
    """Fig. 7: root-strain spectra of the three runs, one panel per link."""
    from flexarm.analysis.plots import figure_strain_spectra

    chans = list(STRAIN_CHANNELS.values())
    return figure_strain_spectra(
        {LABELS[n]: r.logs[n].after(r.setup.settle).measurements["strain"][:, chans]
         for n in RUNS}, r.logs["p"].fs)


def plot_dsfb_tip(r: DSFBRuns):
    """Fig. 8: tip paths and tip spectra of the three runs."""
    from flexarm.analysis.plots import figure_dsfb_tip

    return figure_dsfb_tip({LABELS[n]: r.logs[n].after(r.setup.settle).measurements["mocap"]
                            for n in RUNS}, r.setup.circle, r.logs["p"].fs)


def findings_dsfb(m: dict) -> list[Finding]:
    """The paper's claims of experiment 2 beside our numbers. A suppression claim needs the
    P run's peak to be a peak (:func:`~flexarm.experiments.findings.peak_detected`: at least
    5x the noise floor of its band), else there is nothing to suppress."""
    r3 = [m[f"strain_3hz_{k}_ratio_dsfb"] for k in STRAIN_CHANNELS]
    r7 = [m[f"strain_7hz_{k}_ratio_dsfb"] for k in STRAIN_CHANNELS]
    r3c = [m[f"strain_3hz_{k}_ratio_dsfb_comp"] for k in STRAIN_CHANNELS]
    runs = m["runs"]
    floor = runs["p"]["strain_noise_floor_v"]
    snr = {fk: [m[f"strain_{fk}_{k}_p_v"] / floor[k] for k in STRAIN_CHANNELS]
           for fk in ("3hz", "7hz")}
    seen = {fk: [peak_detected(m[f"strain_{fk}_{k}_p_v"], floor[k]) for k in STRAIN_CHANNELS]
            for fk in ("3hz", "7hz")}

    def why(fks) -> str:
        miss = [f"{fk[0]} Hz at link {i + 1} ({snr[fk][i]:.1f}x its floor)"
                for fk in fks for i, ok in enumerate(seen[fk]) if not ok]
        return ("no peak in the P run's strain spectrum at " + ", ".join(miss)
                + f" (a peak needs {PEAK_FLOOR_FACTOR:g}x)") if miss else ""

    worse = runs["dsfb"]["rms_error_m"] > runs["p"]["rms_error_m"]
    comp_track = all(abs(runs["dsfb_comp"][k] - runs["p"][k]) <= 2e-3
                     for k in ("radius_error_m", "centre_deviation_m", "rms_error_m"))
    keeps = all(d < 1 and (1 - c) >= 0.5 * (1 - d) for c, d in zip(r3c, r3))  # a reduction to keep
    fmt = lambda v: ", ".join(f"link {i + 1}: {x:.2f}" for i, x in enumerate(v))
    peaks = lambda fks: "; P-run peak / floor " + ", ".join(
        f"{fk[0]} Hz link {i + 1}: {x:.1f}" for fk in fks for i, x in enumerate(snr[fk]))
    return [
        Finding.check("DSFB at least halves the ~3 Hz root-strain peaks (ratio <= 0.5)",
                fmt(r3) + peaks(["3hz"]),
                [s_ and x <= 0.5 for s_, x in zip(seen["3hz"], r3)], SOURCE + ", Fig. 7",
                reason=why(["3hz"])),
        Finding.check("the ~7 Hz peak is reduced much less than the 3 Hz peak",
                fmt(r7) + peaks(["3hz", "7hz"]),
                [s3 and s7 and b > a for s3, s7, a, b in zip(seen["3hz"], seen["7hz"], r3, r7)],
                SOURCE + ", Fig. 7", reason=why(["3hz", "7hz"])),
        Finding.check("the tip path is worse than with IK alone (steady strain fed back)",
                f"rms {runs['dsfb']['rms_error_m'] * 1e3:.2f} mm vs "
                f"{runs['p']['rms_error_m'] * 1e3:.2f} mm", worse, SOURCE + ", Fig. 8a"),
        Finding.check("compensated DSFB keeps >= half the 3 Hz reduction",
                fmt(r3c), keeps and all(seen["3hz"]), SOURCE + " (steady-strain subtraction)",
                reason=why(["3hz"])),
        Finding.check("compensated DSFB tracks within 2 mm of the IK run",
                "radius/centre/rms differences " + ", ".join(
                    f"{abs(runs['dsfb_comp'][k] - runs['p'][k]) * 1e3:.2f}"
                    for k in ("radius_error_m", "centre_deviation_m", "rms_error_m")) + " mm",
                comp_track, SOURCE + " (steady-strain subtraction)"),
    ]
