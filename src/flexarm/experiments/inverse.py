"""Experiment 3 of the paper: subspace identification and the filtered inverse, end to end.

Pipeline (paper, section 5) on the simulated gifu-3dof arm, same P loop (gain 3, speed
servos, T = 0.01 s) and sensors (1000 pulse/rev encoders, root strain gauges, 100 Hz motion
capture) as experiment 1:

1. **IK + P** (experiment 1): the rigid-arm IK references of the paper's circle.
2. **Data** (:mod:`flexarm.experiments.inverse_data`): joint references about the
   circle-centre pose (a shaped multisine by default) and the motion-capture tip; the last
   period is held out.
3. **Identification** (:mod:`flexarm.experiments.inverse_models`; CVA, ``order`` = 10
   states, D = 0, horizon 30, data detrended about their means) of two models, the
   paper's (joint angles -> tip) and the deviation model (rigid-kinematics target -> tip
   in a cylindrical frame); with ``refit`` (default) B is then re-estimated for the least
   simulation error on the estimation data, A and C kept (MATLAB's ``Focus =
   "simulation"``). The arm with its PI servos and P loops has ~15 closed-loop states
   below 17 Hz; CVA's projection estimate of B puts the truncation error of a 10-state
   model anywhere in frequency, the simulation-error fit puts it where the record has its
   power. ``input_kind="commanded"`` (default): u is the joint *reference* the P loop
   receives, the quantity the inverse's output replaces, so the model (and its inverse)
   include the P loop's lag (Kp/(s + Kp): at the circle's 1.25 rad/s gain 0.92, phase
   -23 deg) and the links' gravity sag; ``"measured"``: the encoder angles, as the paper.

   **Operating point** (``operating_point="circle"``, default): the inverted models work
   about the means of the IK + P run over its whole revolutions (the paper identified from
   the IK circle run), not about the excitation's means. Over whole revolutions the two
   means are related by the DC gain only, so this is an operating point of the same linear
   model, and it carries the circle's mean sag and kinematic curvature.
4. **Inverse** (:func:`flexarm.inversion.design.build_inverse`): ZOH equivalent in
   continuous time, Silverman inverse (eqs. 2-6) and the filtered inverse ``H = G^-1 F``
   with a ``cutoff_hz`` = 50 Hz Butterworth low-pass (Fig. 11). The identified models have
   unstable zeros (the continuous images of the sampling zeros of a plant of relative
   degree > 1). The paper inverts the closest minimum-phase model instead
   (``nmp="mirror"``), whose all-pass factors lag the 0.2 Hz circle; since the circle is
   known in advance we run the exact inverse non-causally (``nmp="stable"``, default).
5. **References off line** (:func:`flexarm.experiments.inverse_models.references`).
6. **Checks**: identified model + inverse reproduce the circle (Fig. 13); the references run
   on the nonlinear arm (Fig. 14), tip path and spectra against IK + P. The three circle
   runs see the same sensor noise sequence (common random numbers), so their spectra
   differ by the motion only.

Circle start: the paper's rate step (``ramp_time`` = 0), as experiments 1 and 2. Results
per seed and the design choices behind the defaults: ``docs/experiments.md``.

References
----------
Paper (Maeno et al.), section 5: CVA identification, 10 states, D = 0 (eq. 1, Fig. 5);
Silverman inverse (eqs. 2-6, Fig. 9: poles and zeros interchanged); filtered inverse with a
50 Hz LPF (Figs. 10-12); "the error from the ideal trajectory is within 5 mm in all the
directions" (Fig. 13); the inverse "tracks the trajectory with higher accuracy than ...
inverse kinematics" and "suppressed the resonance frequency component near 3 Hz" (Fig. 14).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from flexarm.analysis.circle_run import F1, CircleMetrics
from flexarm.control import JointPController
from flexarm.experiments import circle_setup
from flexarm.experiments.config import CircleConfig, check_choice, config_record
from flexarm.experiments.findings import PEAK_FLOOR_FACTOR, peak_detected
from flexarm.experiments.inverse_data import EXCITATIONS, LoopRecord, collect, excitation_references
from flexarm.experiments.inverse_models import (
    MODELS,
    IdentifiedRecord,
    ModelTracking,
    circle_operating_point,
    identify_model,
    model_tracking,
    references,
)
from flexarm.experiments.result import ExperimentResult, Finding, output_dir
from flexarm.inversion.design import (
    NMP,
    InverseDesign,
    PoleZeroCheck,
    build_inverse,
    pole_zero_check,
)
from flexarm.io import write_json
from flexarm.sim.loop import LoopLog
from flexarm.sim.sensors import motor_encoder_gear_ratio
from flexarm.trajectory.cylindrical import FRAMES

SOURCE = "paper, section 5"
RUNS = ("ik", "paper", "deviation")
LABELS = {"ik": "IK + P", "paper": "filtered inverse (paper model)",
          "deviation": "filtered inverse (deviation model)"}
INPUT_KINDS = ("commanded", "measured")
OPERATING_POINTS = ("circle", "data")
FIT_MIN = 90.0
"""Validation fit the finding asks of the identified model [%]."""
SIM_ERROR_MAX = 5e-3
"""Paper, Fig. 13: error of identified model + inverse within 5 mm in x, y and z [m]."""
QUANTISATION_NOTE = (
    "encoder quantisation: with the 1000 pulse/rev (x4) encoders read at the joint, each "
    "1.57 mrad count steps the P loop's velocity command by Kp r = 4.7 mrad/s and excites "
    "the arm's modes during the whole circle, in every run alike; a feedforward cannot "
    "remove it, only the part the references excite")
"""The share of the 3 Hz tip peaks that no reference changes (joint-side encoders)."""


@dataclass(frozen=True)
class InverseConfig(CircleConfig):
    """Experiment 3: the circle set-up (:class:`~flexarm.experiments.config.CircleConfig`;
    quick: 1.5 circle periods and a shorter excitation, 3 periods of 20 s instead of 4 of
    40 s) and:

    Attributes
    ----------
    order, method, horizon : identification (paper: 10 states, CVA; horizon 30 block rows).
    input_kind : ``"commanded"`` (joint references, default) or ``"measured"`` (encoder).
    excitation : ``"multisine"`` (default), ``"prbs"`` or ``"circle"``
        (:mod:`~flexarm.experiments.inverse_data`); ``amplitude`` (fraction of the
        circle's joint half-ranges), ``f_band`` [Hz], ``floor`` (relative full-band part)
        and ``dither`` [rad] shape it.
    cutoff_hz : low-pass cutoff of the filtered inverse [Hz] (paper: 50).
    filter_order : order of the Butterworth low-pass (None: the relative degree).
    nmp : unstable zeros: ``"stable"`` (default) runs the filtered inverse of the identified
        model non-causally, ``"mirror"`` inverts the closest minimum-phase model as the
        paper.
    fine_dt : grid of the off-line filtered inverse [s].
    hold_advance : average the reference over a loop period and sample it half a period
        ahead.
    refit : re-estimate B of the subspace model for the least simulation error.
    operating_point : ``"circle"`` (default): the inverted models work about the means of
        the IK run over its whole revolutions; ``"data"``: about the identification data's
        means (the centre pose).
    quantisation_check : rerun the three circles with the encoders on the motor shafts
        (:func:`flexarm.sim.sensors.motor_encoder_gear_ratio`; 31 urad for gifu-3dof's 50:1
        gears) and report their 3 Hz tip peaks (``runs[...]["quantisation_free"]``): the
        share of the 3 Hz component set by the encoder quantisation, which no feedforward
        removes (:data:`QUANTISATION_NOTE`). Skipped when the encoders already are there.
    frame : coordinates of the deviation model, ``"cylindrical"`` about joint 1's axis
        (default) or ``"cartesian"`` (:mod:`flexarm.trajectory.cylindrical`).
    """

    order: int = 10
    method: str = "cva"
    horizon: int = 30
    input_kind: str = "commanded"
    excitation: str = "multisine"
    amplitude: float = 0.3
    f_band: float = 1.0
    floor: float = 0.2
    dither: float = 0.01
    cutoff_hz: float = 50.0
    filter_order: int | None = None
    nmp: str = "stable"
    fine_dt: float = 1e-3
    hold_advance: bool = True
    refit: bool = True
    operating_point: str = "circle"
    quantisation_check: bool = True
    frame: str = "cylindrical"

    def __post_init__(self) -> None:
        super().__post_init__()
        check_choice("input_kind", self.input_kind, INPUT_KINDS)
        check_choice("frame", self.frame, FRAMES)
        check_choice("operating_point", self.operating_point, OPERATING_POINTS)
        check_choice("excitation", self.excitation, EXCITATIONS)
        check_choice("nmp", self.nmp, NMP)


@dataclass(frozen=True)
class ModelInverse:
    """One model's identification, inverse and checks."""

    identified: IdentifiedRecord
    circle_model: object
    design: InverseDesign
    pole_zero: PoleZeroCheck
    tracking: ModelTracking
    other_nmp: str
    other_sim_error_max_m: float


@dataclass(frozen=True)
class InverseRuns:
    """Everything experiment 3 computed: the set-up, the identification record, per model
    (:data:`MODELS`) the identification and inverse, per circle run (:data:`RUNS`) the
    joint reference, log and metrics, and the quantisation-free reruns."""

    setup: circle_setup.CircleSetup
    data: LoopRecord
    n_periods: int
    models: dict[str, ModelInverse]
    references: dict[str, object]
    logs: dict[str, LoopLog]
    metrics: dict[str, CircleMetrics]
    quantisation_free: dict


def quantisation_free_peaks(s, refs: dict, kp: float) -> dict:
    """The three circle runs (IK + P, both inverses' ``refs``) once more with the encoders
    on the motor shafts (:func:`flexarm.sim.sensors.motor_encoder_gear_ratio`), same sensor
    noise sequence.

    Returns ``{run: {"encoder_gear_ratio", "encoder_resolution_rad", "tip_peak_3hz_m",
    "true_tip_peak_3hz_m", "rms_error_m"}}`` (peaks: largest over x, y, z of the motion
    capture / noise-free tip spectra, as the main runs), or {} when the setup's encoders
    already are on the motor shafts.
    """
    g = motor_encoder_gear_ratio(s.model)
    if np.array_equal(np.broadcast_to(s.encoder_gear_ratio, g.shape), g):
        return {}
    sq = s.with_encoder_gear_ratio(g)
    out = {}
    for kind in RUNS:
        ref = s.reference if kind == "ik" else refs[kind]
        si = sq.with_reference(ref)
        sens = si.sensors(seed_offset=0)
        r = si.metrics(si.run(JointPController(ref, kp=kp), sens), sens)
        out[kind] = {"encoder_gear_ratio": g.tolist(),
                     "encoder_resolution_rad": np.broadcast_to(sens[0].resolution,
                                                               g.shape).tolist(),
                     "tip_peak_3hz_m": r.peak_3hz,
                     "true_tip_peak_3hz_m": r.true_tip_peak_3hz,
                     "rms_error_m": r.tip.rms_error_m}
    return out


def simulate(config: InverseConfig) -> InverseRuns:
    """IK + P, identification, inverses and the inverses' references on the arm."""
    c = config
    s = circle_setup.setup(c)
    logs, res = {}, {}
    # 1. IK + P (experiment 1)
    sens = s.sensors(seed_offset=0)
    logs["ik"] = s.run(JointPController(s.reference, kp=c.kp), sens)
    res["ik"] = s.metrics(logs["ik"], sens)
    # 2. identification data
    t, q, n_per = excitation_references(s, c.excitation, c.quick, c.amplitude, c.f_band,
                                        c.floor, c.dither, seed=c.seed)
    data = collect(s, t, q, kp=c.kp)
    # 3.-5. models, inverses, references
    models, refs = {}, {}
    for kind in MODELS:
        ident = identify_model(data, kind, c.input_kind, c.order, c.method, c.horizon, n_per,
                               c.refit, c.frame, s.link_lengths)
        model = ident.model
        op = (circle_operating_point(s, logs["ik"], kind, c.frame)
              if c.operating_point == "circle" else None)
        if op is not None:  # the same dynamics about the circle's operating point
            model = replace(model, u_offset=op[0], y_offset=op[1])
        design = build_inverse(model, c.cutoff_hz, c.nmp, c.filter_order)
        pz = pole_zero_check(design.inverted, design.inverse)
        refs[kind] = references(s, kind, model, design.filtered, c.fine_dt, c.hold_advance,
                                frame=c.frame)
        track = model_tracking(s, kind, model, refs[kind], c.frame)
        other = "mirror" if c.nmp == "stable" else "stable"  # the other treatment, metrics
        fi_o = build_inverse(model, c.cutoff_hz, other, c.filter_order).filtered
        e_o = model_tracking(s, kind, model, references(s, kind, model, fi_o, c.fine_dt,
                                                        c.hold_advance, frame=c.frame),
                             c.frame).e
        models[kind] = ModelInverse(ident, model, design, pz, track, other,
                                    float(np.max(np.abs(e_o))))
    # 6. the references on the nonlinear arm
    for kind in MODELS:
        si = s.with_reference(refs[kind])
        sens = si.sensors(seed_offset=0)  # common random numbers, see the module notes
        logs[kind] = si.run(JointPController(refs[kind], kp=c.kp), sens)
        res[kind] = si.metrics(logs[kind], sens)
    fine = quantisation_free_peaks(s, refs, c.kp) if c.quantisation_check else {}
    return InverseRuns(s, data, n_per, models, refs, logs, res, fine)


def run(config: InverseConfig | None = None, out: str | Path | None = None) -> ExperimentResult:
    """Run experiment 3 (identification, filtered inverse, three circle runs).

    Outputs in ``out``: ``fig5_validation.png``, ``fig9_pole_zero.png``,
    ``fig10_bode.png``, ``fig12_filtered_bode.png``, ``fig13_sim_error.png``,
    ``fig14_inverse_tip.png`` and ``metrics.json``.
    """
    config = InverseConfig() if config is None else config
    t_start = time.perf_counter()
    r = simulate(config)
    metrics = _metrics(r, config)
    figures = {}
    d = output_dir(out)
    if d is not None:
        from flexarm.experiments import inverse_plots

        figures = inverse_plots.save_all(r, d, LABELS)
    metrics["runtime_s"] = time.perf_counter() - t_start
    findings = findings_inverse(metrics)
    if d is not None:
        write_json(d / "metrics.json", metrics)
    return ExperimentResult("inverse", metrics, figures, findings)


def _c(z) -> list:
    return [[float(np.real(v)), float(np.imag(v))] for v in np.atleast_1d(z)]


def _metrics(r: InverseRuns, c: InverseConfig) -> dict:
    from flexarm.ident.validation import compare

    s = r.setup
    m = {"experiment": "inverse", "order": c.order, "method": c.method, "horizon": c.horizon,
         "input_kind": c.input_kind, "excitation": c.excitation, "amplitude": c.amplitude,
         "cutoff_hz": c.cutoff_hz, "filter_order": c.filter_order, "nmp": c.nmp, "kp": c.kp,
         "n_periods": r.n_periods, "hold_advance": c.hold_advance, "refit": c.refit,
         "operating_point": c.operating_point, "ramp_time": c.ramp_time,
         "ramp_step_excitation_3hz": float(s.circle.start_excitation(F1)),
         "frame": c.frame, "encoder_gear_ratio": np.asarray(s.encoder_gear_ratio).tolist(),
         "periods": s.revolutions,
         "identification_samples": int(r.data.t.size),
         "input_reason": ("commanded joint references: the inverse's output replaces them as "
                          "the P loop's reference, so the model must include the loop's lag "
                          "and the links' gravity sag" if c.input_kind == "commanded"
                          else "measured encoder angles, as the paper")}
    models = {}
    for kind in MODELS:
        mi = r.models[kind]
        mod, val, est = mi.identified.model, mi.identified.validation, mi.identified.estimation
        cv = compare(mod, val)
        ce = compare(mod, est)
        e = mi.tracking.e
        pz = mi.pole_zero
        fi = mi.design.filtered
        gc = mi.design.continuous
        models[kind] = {
            "fit_percent": cv.fit_percent.tolist(),
            "input_names": list(val.input_names),
            "output_names": list(val.output_names),
            "fit_percent_estimation": ce.fit_percent.tolist(),
            "vaf_percent": cv.vaf_percent.tolist(),
            "poles_discrete": _c(mod.poles),
            "poles": _c(np.linalg.eigvals(np.asarray(gc.A))),
            "pole_frequencies_hz": sorted(float(v) for v in
                                          np.abs(np.linalg.eigvals(np.asarray(gc.A)))
                                          / (2 * np.pi)),
            "zeros": _c(mi.design.inverse.zeros),
            "unstable_zeros": mi.design.n_unstable,
            "relative_degree": list(mi.design.inverse.relative_degree),
            "inverse_poles": _c(pz.inverse_poles),
            "inverse_poles_vs_model_zeros": pz.poles_vs_zeros,
            "inverse_zeros_vs_model_poles": pz.zeros_vs_poles,
            "filtered_inverse_poles_max_real": float(np.max(np.real(fi.poles))),
            "sim_error_max_m": float(np.max(np.abs(e))),
            "sim_error_axis_max_m": dict(zip("xyz", np.max(np.abs(e), axis=0).tolist())),
            "sim_error_norm_max_m": float(np.max(np.linalg.norm(e, axis=1))),
            "sim_error_rms_m": float(np.sqrt(np.mean(np.sum(e**2, axis=1)))),
            "sim_error_other_nmp": {"nmp": mi.other_nmp,
                                    "sim_error_max_m": mi.other_sim_error_max_m},
            "u_offset": mod.u_offset.tolist(), "y_offset": mod.y_offset.tolist(),
            "circle_u_offset": mi.circle_model.u_offset.tolist(),
            "circle_y_offset": mi.circle_model.y_offset.tolist(),
            "singular_values": mod.singular_values[:20].tolist(),
        }
    p = models["paper"]
    m.update({"fit_percent": p["fit_percent"], "sim_error_max_m": p["sim_error_max_m"],
              "poles": p["poles"], "zeros": p["zeros"],
              "unstable_zeros": p["unstable_zeros"], "models": models})
    runs = {}
    for kind in RUNS:
        cm = r.metrics[kind]
        runs[kind] = {**cm.trajectory(), "tip_peak_3hz_m": dict(cm.tip_peak_3hz_m),
                      "tip_peak_7hz_m": dict(cm.tip_peak_7hz_m),
                      "resonance_hz": dict(cm.resonance_hz),
                      "true_tip": cm.true_tip.lengths(),
                      "true_tip_peak_3hz_m": cm.true_tip_peak_3hz,
                      "true_tip_peak_7hz_m": cm.true_tip_peak_7hz,
                      "tip_noise_floor_max_m": max(cm.tip_noise_floor_m.values())}
        if kind in r.quantisation_free:
            runs[kind]["quantisation_free"] = r.quantisation_free[kind]
    if r.quantisation_free:
        m["quantisation_note"] = QUANTISATION_NOTE
    m["runs"] = runs
    m["sensor_noise"] = ("the three circle runs see the same sensor noise sequence (common "
                         "random numbers): their spectra differ by the motion only")
    m["controllers"] = {LABELS[k]: r.metrics[k].summary() for k in RUNS}
    m["config"] = config_record(c)
    return m


def _ratio_text(g) -> str:
    g = np.atleast_1d(g)
    return f"{g[0]:g}:1" if np.all(g == g[0]) else "(" + ", ".join(f"{v:g}" for v in g) + "):1"


def findings_inverse(m: dict) -> list[Finding]:
    """The paper's claims of section 5 beside our numbers. The 3 Hz comparison (Fig. 14b)
    needs IK + P's peak to be a peak (:func:`~flexarm.experiments.findings.peak_detected`:
    at least 5x the noise floor of its band), else the inverse has nothing to suppress."""
    c = m["controllers"]
    ik = c[LABELS["ik"]]
    out = []
    for kind, name in (("paper", "paper's model"), ("deviation", "deviation model")):
        fit = m["models"][kind]["fit_percent"]
        out.append(Finding.check(f"identified model ({name}) fits the validation data (>= 90 %)",
                           ", ".join(f"{a}: {v:.1f} %" for a, v in
                                     zip(m["models"][kind]["output_names"], fit)),
                           min(fit) >= FIT_MIN, SOURCE + ", Fig. 5"))
    for kind, name in (("paper", "paper's model"), ("deviation", "deviation model")):
        ax = m["models"][kind]["sim_error_axis_max_m"]
        out.append(Finding.check(f"filtered inverse + identified model ({name}) reproduce the "
                           "circle within 5 mm in x, y and z",
                           ", ".join(f"{a}: {v * 1e3:.2f} mm" for a, v in ax.items()),
                           max(ax.values()) <= SIM_ERROR_MAX, SOURCE + ", Fig. 13"))
    for kind in ("paper", "deviation"):
        r = c[LABELS[kind]]
        out.append(Finding.check(f"{LABELS[kind]} on the arm: RMS error at most half of IK's",
                           f"{r['rms_error_m'] * 1e3:.2f} mm vs {ik['rms_error_m'] * 1e3:.2f} mm",
                           r["rms_error_m"] <= 0.5 * ik["rms_error_m"], SOURCE + ", Fig. 14a"))
        run = m["runs"][kind]
        floor = run.get("tip_noise_floor_max_m", float("nan"))
        ours = (f"{r['peak_3hz'] * 1e3:.3f} mm vs {ik['peak_3hz'] * 1e3:.3f} mm "
                f"(spectrum noise floor {floor * 1e3:.3f} mm; noise-free tip "
                f"{run['true_tip_peak_3hz_m'] * 1e3:.3f} vs "
                f"{m['runs']['ik']['true_tip_peak_3hz_m'] * 1e3:.3f} mm)")
        if "quantisation_free" in run:
            qf, qi = run["quantisation_free"], m["runs"]["ik"]["quantisation_free"]
            ours += (f"; encoders on the {_ratio_text(qf['encoder_gear_ratio'])} motor "
                     f"shafts ({max(qf['encoder_resolution_rad']) * 1e6:.0f} urad or finer, "
                     f"quantisation negligible): {qf['tip_peak_3hz_m'] * 1e3:.3f} vs "
                     f"{qi['tip_peak_3hz_m'] * 1e3:.3f} mm")
        ik_floor = m["runs"]["ik"].get("tip_noise_floor_max_m", float("nan"))
        seen = peak_detected(ik["peak_3hz"], ik_floor)
        out.append(Finding.check(
            f"{LABELS[kind]} on the arm: 3 Hz tip peak below IK's", ours,
            seen and r["peak_3hz"] < ik["peak_3hz"], SOURCE + ", Fig. 14b",
            reason="" if seen else (
                f"IK + P shows no 3 Hz tip peak to suppress: {ik['peak_3hz'] * 1e3:.3f} mm is "
                f"{ik['peak_3hz'] / ik_floor:.1f}x the noise floor of its band (a peak needs "
                f"{PEAK_FLOOR_FACTOR:g}x)")))
    mp = m["models"]["paper"]
    ok = mp["inverse_poles_vs_model_zeros"] < 1e-3 and mp["inverse_zeros_vs_model_poles"] < 1e-3
    out.append(Finding.check("the inverse's poles are the model's zeros (and its zeros the poles)",
                       f"relative mismatch {mp['inverse_poles_vs_model_zeros']:.1e} / "
                       f"{mp['inverse_zeros_vs_model_poles']:.1e}", ok, SOURCE + ", Fig. 9"))
    return out
