"""The lecture's results as one experiment ("Robots with flexible links: modeling and
control", lecture seed 002), in the lecture's order, one item per result:

- the DMA link's frequency identification, calibrated with :func:`flexarm.calibrate.calibrate`
  (:mod:`~flexarm.experiments.lecture_dma`);
- the single link's zeros: P_c's interlacing, the centre-of-mass output, the zero-free
  point x* for n = 1..10 (:mod:`~flexarm.experiments.lecture_zeros`);
- the multi-link model's M-dot - 2S along random motions of each preset
  (:mod:`~flexarm.experiments.lecture_structure`);
- PD + gravity regulation of the vertical two-link arm, with the gain condition holding and
  failing (:mod:`~flexarm.experiments.lecture_gravity`); joint tracking by inversion on the
  horizontal arm (:mod:`~flexarm.experiments.lecture_tracking`);
- this module: :func:`worked_example` — ``P(s) = (s - 1)/(s (s + 2))``, ``y_d = 1 -
  exp(-alpha t)``, stable inversion and the regulator equations; :func:`tip_inversion` —
  the single link's tip (J0 = 0.002, l = 1, rho = 0.5, EI = 1, three modes) by stable and
  FFT inversion; :func:`bang_bang_fft` — the 0.5 s bang-bang by FFT inversion;
- the iterated frequency-domain inversion of the two-link arm
  (:mod:`~flexarm.experiments.lecture_two_link`, :mod:`~flexarm.experiments.lecture_multilink`);
- :func:`regulation` — tip tracking of ``(pi/2) sin(2 pi t/3)`` by output regulation; the
  nonlinear regulation of (theta_1, y_t2) on the FLEXARM stand-in
  (:mod:`~flexarm.experiments.lecture_tracking`);
- :func:`rest_to_rest` — 90 deg in 2 s on the flat output with three modes, the truncation
  residual on a five-mode model, a smoothed bang-bang variant and a clamped-joint PD on a
  mismatched link; the DMA link's slews; the two-link flat outputs.

Every item is an :class:`~flexarm.experiments.result.ExperimentPart` with its metrics, its
findings (verdicts computed from the data with the margin stated in the claim) and what its
figure needs.

Figures: :mod:`flexarm.experiments.lecture_plots`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import control
import numpy as np
import scipy.linalg as sla

from flexarm.control.output_regulator import RegulatorController
from flexarm.experiments.config import RunConfig, config_record
from flexarm.experiments.result import ExperimentPart, ExperimentResult, Finding, output_dir
from flexarm.inversion.flat import plan_rest_to_rest, simulate_rest_to_rest
from flexarm.inversion.frequency import frequency_inversion
from flexarm.inversion.output_regulation import (
    exo_exponential,
    exo_sinusoid,
    regulator_gain,
    solve_regulator_equations,
)
from flexarm.inversion.stable_inversion import (
    causal_inversion,
    exponential_trajectory,
    stable_inversion,
)
from flexarm.link import LinkParameters, link_modes, modal_model, output_row, state_space
from flexarm.lti import simulate_exact
from flexarm.trajectory.rest_to_rest import (
    bang_bang_acceleration,
    rest_to_rest_bernstein,
    rest_to_rest_derivatives,
)

SRC = "lecture seeds/002"
LINK = LinkParameters(length=1.0, rho=0.5, EI=1.0, J0=0.002)
WORKED = control.ss([[0.0, 1.0], [0.0, -2.0]], [[0.0], [1.0]], [[-1.0, 1.0]], [[0.0]])


@dataclass(frozen=True)
class LectureConfig(RunConfig):
    """The lecture experiment (deterministic: ``seed`` is recorded but unused; ``quick``:
    coarser grids, same metrics keys). ``arm``: a two-link model with the
    :class:`~flexarm.dynamics.ArmModel` interface and a ``tip_angle_matrix`` for the
    iterated FFT inversion (None: :class:`~flexarm.dynamics.ForearmArm`)."""

    arm: object | None = None


# --------------------------------------------------------------------------- 1. worked example


def worked_example(quick: bool) -> ExperimentPart:
    """Stable inversion and the regulator equations of the lecture's worked example."""
    alphas = (0.5, 1.0, 3.0) if quick else (0.5, 1.0, 2.0, 3.0, 5.0)
    h = 2e-3 if quick else 1e-3
    rows = []
    for a in alphas:
        t = np.arange(0.0, 40.0 / a + h / 2, h)
        res = stable_inversion(WORKED, t, exponential_trajectory(a, t, 1))
        after = res.t >= 0
        e = np.exp(-a * res.t[after])
        x0 = -a / (a + 1)
        sol = solve_regulator_equations(WORKED, exo_exponential(a))
        Pi = np.array([[-1.0, 1 / (a + 1)], [0.0, -a / (a + 1)]])
        Gm = np.array([[0.0, a * (a - 2) / (a + 1)]])
        rows.append(
            {
                "alpha": a,
                "x0": res.x_start,
                "x0_error": float(np.max(np.abs(res.x_start - x0))),
                "u_error": float(np.max(np.abs(res.u[0, after] - a * (a - 2) / (a + 1) * e))),
                "Pi_error": float(np.max(np.abs(sol.Pi - Pi))),
                "Gamma_error": float(np.max(np.abs(sol.Gamma - Gm))),
                "result": res,
            }
        )
    we = {
        "alpha": [r["alpha"] for r in rows],
        "x0_error_max": max(r["x0_error"] for r in rows),
        "u_error_max": max(r["u_error"] for r in rows),
        "Pi_error_max": max(r["Pi_error"] for r in rows),
        "Gamma_error_max": max(r["Gamma_error"] for r in rows),
    }
    findings = [
        Finding.check(
            "bounded x(0) = (-a/(a+1), -a/(a+1)), u_d = a(a-2)/(a+1) exp(-a t)",
            f"max error {max(we['x0_error_max'], we['u_error_max']):.1e} over a = "
            f"{list(alphas)}",
            max(we["x0_error_max"], we["u_error_max"]) < 1e-8,
            f"{SRC}, 'Stable inversion of non-minimum phase system'",
        ),
        Finding.check(
            "Pi = [[-1, 1/(a+1)], [0, -a/(a+1)]], Gamma = (0, a(a-2)/(a+1))",
            f"max error {max(we['Pi_error_max'], we['Gamma_error_max']):.1e}",
            max(we["Pi_error_max"], we["Gamma_error_max"]) < 1e-8,
            f"{SRC}, 'Output regulation by state feedback'",
        ),
    ]
    return ExperimentPart("worked_example", we, findings, {"rows": rows})


# --------------------------------------------------------------------------- 2. tip inversion


def tip_inversion(m3, h: float, n_fft: int) -> ExperimentPart:
    """Stable inversion of the link's tip, its causal counterpart, and the FFT inversion
    of the same rest-to-rest motion."""
    sys_tip = state_space(m3, ("tip",))
    T1 = 1.0
    t1 = np.arange(0.0, T1 + h / 2, h)
    Y1 = rest_to_rest_derivatives(0.0, np.pi / 2, T1, t1, 2, n_zero=4)
    si = stable_inversion(sys_tip, t1, Y1)
    Xs, ys = simulate_exact(sys_tip, si.t, si.u, si.x0)
    yref = np.interp(si.t, t1, Y1[0], left=0.0, right=np.pi / 2)
    tip_err = float(np.max(np.abs(ys[0] - yref)) / (np.pi / 2))
    Xc, _ = causal_inversion(sys_tip, np.arange(0.0, 2.0, h),
                             rest_to_rest_derivatives(0.0, np.pi / 2, T1,
                                                      np.arange(0.0, 2.0, h), 2, n_zero=4))
    M, D, K, B = modal_model(m3)
    c_tip = output_row(m3, "tip")
    acc1 = rest_to_rest_bernstein(0.0, np.pi / 2, T1, 4).derivative(2)

    def ydd1(t):
        return np.where((t >= 0) & (t <= T1), acc1(np.clip(t, 0.0, T1)), 0.0)

    fi = frequency_inversion(M, D, K, B, c_tip, ydd1, (0.0, T1), n_samples=n_fft)
    tau_si = np.interp(fi.t, si.t, si.u[0], left=0.0, right=0.0)
    fvt = float(np.max(np.abs(fi.tau - tau_si)) / np.max(np.abs(tau_si)))
    metrics = {
        "tip_zeros": si.normal_form.zeros,
        "pre_s": si.pre,
        "post_s": si.post,
        "tip_reproduction_error_rel": tip_err,
        "state_max": float(np.max(np.abs(si.x))),
        "causal_state_max": float(np.max(np.abs(Xc))),
        "freq_vs_time_rel": fvt,
    }
    findings = [
        Finding.check(
            "stable inversion: bounded state, exact tip trajectory (non-causal: pre/post "
            "action)",
            f"tip error {tip_err:.1e} (rel), |x| <= {np.max(np.abs(si.x)):.2f}; causal inverse "
            f"|x| reaches {np.max(np.abs(Xc)):.1e}",
            tip_err < 1e-6 and np.max(np.abs(Xc)) > 1e3 * np.max(np.abs(si.x)),
            f"{SRC}, 'End-effector trajectory tracking', 'Stable inversion'",
        ),
        Finding.check(
            "frequency-domain inversion recast in the time domain (stable/antistable "
            "dynamics)",
            f"FFT vs time-domain torque: {fvt:.1e} (rel)",
            fvt < 1e-4,
            f"{SRC}, 'Inversion in the frequency domain — remarks'",
        ),
    ]
    return ExperimentPart("stable_inversion_tip", metrics, findings,
                {"si": si, "ys": ys, "yref": yref, "fi": fi, "tau_si": tau_si,
                 "modal": (M, D, K, B), "c_tip": c_tip})


# --------------------------------------------------------------------------- 3. regulation


def _regulated_tip(m3, h, t_end):
    sys = state_space(m3, ("tip",))
    exo = exo_sinusoid(np.pi / 2, 2 * np.pi / 3)
    poles = -10.0 * (1.0 + 0.05 * np.arange(8))
    F = regulator_gain(sys, poles)
    ctl = RegulatorController(sys, exo, F)
    cl = ctl.closed_loop(sys)
    A = np.asarray(cl.A)
    z = np.concatenate([np.zeros(8), exo.w0])
    P = sla.expm(A * h)
    t = h * np.arange(int(round(t_end / h)) + 1)
    Z = np.empty((A.shape[0], t.size))
    for k in range(t.size):
        Z[:, k] = z
        z = P @ z
    x = Z[:8]
    yd = (-exo.Q @ Z[8:])[0]
    tip = (np.asarray(sys.C) @ x)[0]
    clamped = output_row(m3, "clamped") @ x[:4]
    return {
        "t": t, "x": x, "tip": tip, "yd": yd, "clamped": clamped, "ctl": ctl, "poles": poles,
    }


def regulation(m3, quick: bool) -> ExperimentPart:
    """Tip tracking of a sinusoid by output regulation (exact closed-loop propagation)."""
    reg = _regulated_tip(m3, 0.005 if quick else 0.002, 8.0)
    after5 = reg["t"] >= 5.0
    err5 = float(np.max(np.abs(reg["tip"][after5] - reg["yd"][after5])))
    ctl = reg["ctl"]
    metrics = {
        "mode_freq_hz": m3.freq_hz,
        "poles_requested": reg["poles"],
        "poles_achieved": np.sort(ctl.closed_loop_poles.real),
        "gain_method": "place, near-repeated poles -10 (1 + 0.05 k), k = 0..7",
        "tip_error_after_5s": err5,
        "tip_error_max": float(np.max(np.abs(reg["tip"] - reg["yd"]))),
        "Gamma": ctl.Gamma,
    }
    findings = [Finding.check(
        "single link (3.2, 8.9, 16.1 Hz) tracks (pi/2) sin(2 pi t/3) at the tip, "
        "eigenvalues at -10",
        f"modes {', '.join(f'{f:.2f}' for f in m3.freq_hz)} Hz; tip error after 5 s "
        f"{err5:.1e} rad (poles -10..-13.5: an 8-fold pole is ill-conditioned)",
        err5 < 1e-6,
        f"{SRC}, 'End-effector trajectory tracking by regulation — numerical results'",
    )]
    return ExperimentPart("regulation", metrics, findings, reg)


# --------------------------------------------------------------------------- 4. rest-to-rest


def rest_to_rest(m3, m5, quick: bool) -> ExperimentPart:
    """Flat-output rest-to-rest: residuals on the design and a five-mode model, a fast
    slew, a bang-bang profile, and feedforward vs clamped-joint PD on a heavier hub."""
    hr = 1e-3 if quick else 2.5e-4
    plan = plan_rest_to_rest(m3, 0.0, np.pi / 2, 2.0, extra_smoothness=2)
    chk3 = simulate_rest_to_rest(m3, plan, h=hr)
    chk5 = simulate_rest_to_rest(m5, plan, h=hr)
    fast = plan_rest_to_rest(m3, 0.0, np.pi / 2, 0.5)
    fast5 = simulate_rest_to_rest(m5, fast, h=hr)
    bb = plan_rest_to_rest(m3, 0.0, np.pi / 2, 2.0, profile="bang-bang")
    chkbb = simulate_rest_to_rest(m3, bb, h=hr)
    # robustness: feedforward alone vs. with PD on the clamped-joint reference, on a link
    # whose hub is ten times heavier than designed for (J about 10 % larger)
    mism = link_modes(LinkParameters(length=1.0, rho=0.5, EI=1.0, J0=0.02), n=5)
    kp, kd = 20.0, 2.0
    ff = simulate_rest_to_rest(mism, plan, h=hr, t_after=2.0)
    pdr = simulate_rest_to_rest(mism, plan, h=hr, t_after=2.0, kp=kp, kd=kd)
    tt = np.linspace(0.0, 2.0, 2001)
    rr = {
        "T_s": 2.0,
        "displacement_deg": 90.0,
        "n_modes_designed": 3,
        "polynomial_degree": int(plan.profile.c.shape[0] - 1),
        "c": plan.c,
        "residual_designed_max": float(np.max(chk3.residual)),
        "theta_final_error_rad": chk3.theta_error,
        "residual_5mode_model": chk5.residual,
        "fast_T_s": 0.5,
        "fast_residual_unmodelled": fast5.residual[3:],
        "fast_residual_designed_max": float(np.max(fast5.residual[:3])),
        "peak_torque_polynomial": float(np.max(np.abs(plan.tau(tt)))),
        "peak_torque_bang_bang": float(np.max(np.abs(bb.tau(tt)))),
        "bang_bang_residual_max": float(np.max(chkbb.residual)),
        "mismatch_J0": 0.02,
        "pd_gains": [kp, kd],
        "mismatch_tip_error_ff": ff.tip_error,
        "mismatch_tip_error_pd": pdr.tip_error,
    }
    findings = [
        Finding.check(
            "rest-to-rest 90 deg in T = 2 s, 3 modes, 19th-degree polynomial: no residual "
            "vibration",
            f"residual {rr['residual_designed_max']:.1e}, joint error "
            f"{rr['theta_final_error_rad']:.1e} rad; unmodelled modes 4-5 on a 0.5 s slew: "
            f"{np.max(fast5.residual[3:]):.1e}",
            rr["residual_designed_max"] < 1e-6 and rr["theta_final_error_rad"] < 1e-6,
            f"{SRC}, 'Rest-to-rest motion — numerical results'",
        ),
        Finding.check(
            "feedforward made more robust by a PD action on the clamped-joint reference",
            f"hub 10x heavier than designed: tip error after T {ff.tip_error:.2e} rad "
            f"(feedforward) vs {pdr.tip_error:.2e} rad (with PD {kp:g}, {kd:g})",
            pdr.tip_error < 0.2 * ff.tip_error,
            f"{SRC}, 'Rest-to-rest motion — remarks'",
        ),
    ]
    return ExperimentPart("rest_to_rest", rr, findings, {"plan": plan, "chk3": chk3, "bb": bb})


# --------------------------------------------------------------------------- 5. bang-bang FFT


def bang_bang_fft(tip: ExperimentPart, n_fft: int) -> ExperimentPart:
    """A 0.5 s bang-bang tip motion by FFT inversion of the same link (``tip``: the item
    of :func:`tip_inversion`, for its modal model and tip zeros)."""
    M, D, K, B = tip.data["modal"]
    Tb = 0.5
    fb = frequency_inversion(M, D, K, B, tip.data["c_tip"],
                             bang_bang_acceleration(4 * (np.pi / 2) / Tb**2, Tb), (0.0, Tb),
                             n_samples=n_fft)
    s0, s1 = fb.support
    metrics = {
        "T_s": Tb,
        "support_start_s": s0,
        "support_end_s": s1,
        "support_length_s": s1 - s0,
        "support_threshold": "1% of peak |tau|",
        "period_s": fb.period,
        "peak_torque": float(np.max(np.abs(fb.tau))),
    }
    zeros = tip.metrics["tip_zeros"]
    findings = [Finding.check(
        "bang-bang 0.5 s profile: torque lasts about 0.95 s, starting before and ending after",
        f"support [{s0:.3f}, {s1:.3f}] s = {s1 - s0:.2f} s on the J0 = 0.002 link (the "
        f"lecture's link is not specified; slowest tip zero here "
        f"{np.min(np.abs(zeros.real)):.1f} 1/s); match: before/after and "
        f"length within 30 %",
        s0 < 0.0 and s1 > Tb and abs((s1 - s0) / 0.95 - 1.0) < 0.3,
        f"{SRC}, 'Inversion in the frequency domain — computational procedure'",
    )]
    return ExperimentPart("bang_bang_frequency", metrics, findings, {"fb": fb})


# --------------------------------------------------------------------------- run


def compute(config: LectureConfig) -> list[ExperimentPart]:
    """Every item of the lecture, in the lecture's order: the single link's frequencies and
    zeros, the multi-link model's structure, regulation and tracking, end-effector tracking
    (inversion, regulation), rest-to-rest."""
    from flexarm.experiments import lecture_dma as dma
    from flexarm.experiments import lecture_gravity as grav
    from flexarm.experiments import lecture_multilink as multi
    from flexarm.experiments import lecture_structure as structure
    from flexarm.experiments import lecture_tracking as track
    from flexarm.experiments import lecture_two_link as two
    from flexarm.experiments import lecture_zeros as zeros

    quick = config.quick
    h = 2e-3 if quick else 1e-3
    n_fft = 2**13 if quick else 2**14
    m3 = link_modes(LINK, n=3)
    m5 = link_modes(LINK, n=5)
    cal, J0 = dma.dma_calibration()
    tip = tip_inversion(m3, h, n_fft)
    return [
        cal, zeros.interlacing(), zeros.centre_of_mass(), zeros.zero_free_point(),
        structure.skew_symmetry(quick), grav.pd_gravity(quick), track.joint_tracking(quick),
        worked_example(quick), tip, bang_bang_fft(tip, n_fft),
        two.multilink_iteration(config.arm, quick), multi.multilink_iteration_preset(quick),
        regulation(m3, quick), track.nonlinear_regulation(quick),
        rest_to_rest(m3, m5, quick),
        dma.dma_rest_to_rest(J0, cal.data["result"].description, quick),
        two.two_link_flat(quick),
    ]


def run(config: LectureConfig | None = None, out: str | Path | None = None) -> ExperimentResult:
    """Reproduce the lecture's inversion, regulation and rest-to-rest results; figures
    (PNG) into ``out`` when given."""
    from flexarm.experiments import lecture_plots

    config = LectureConfig() if config is None else config
    items = compute(config)
    metrics = {it.key: it.metrics for it in items}
    metrics["config"] = config_record(config)
    findings = [f for it in items for f in it.findings]
    figures: dict[str, Path] = {}
    d = output_dir(out)
    if d is not None:
        figures = lecture_plots.save_all({it.key: it for it in items}, d)
    return ExperimentResult("lecture", metrics, figures, findings)
