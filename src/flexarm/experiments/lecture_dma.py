"""The lecture's DMA - Sapienza flexible link: frequency identification and rest-to-rest.

- :func:`dma_calibration` — the link (l = 0.655 m, rho = 0.7733 kg/m, EI = 6.22 N m^2, a
  hub inertia the lecture does not give) calibrated by :func:`flexarm.calibrate.calibrate`
  to the measured 14.4 / 34.2 / 69.3 Hz ("Frequency identification: single flexible
  link": "matching (within 1 %)");
- :func:`dma_rest_to_rest` — on the calibrated link, the lecture's rest-to-rest slews of
  pi/2 in T = 1 s and pi in T = 2 s by a 19th-order polynomial for the design output of
  its three modes, with a PD on the clamped-joint reference ("Rest-to-rest motion —
  experimental results on DMA Sapienza flexible link"), simulated on the design model
  (three exact modes), a converged linear model (ten exact modes) and flexarm's nonlinear
  assumed-modes arm built from the calibrated description.

The description and the targets are those of ``examples/dma_link.yaml`` and
``examples/dma_link_targets.yaml`` (the tests check that they agree).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize_scalar

from flexarm.experiments.result import ExperimentPart, Finding
from flexarm.inversion.flat import plan_rest_to_rest, simulate_rest_to_rest
from flexarm.link import LinkParameters, link_modes, output_row

SRC = "lecture seeds/002"
LENGTH, RHO, EI = 0.655, 0.7733, 6.22
MEASURED_HZ = (14.4, 34.2, 69.3)
TOLERANCE = 0.01
HUB = "joints[0].hub.inertia[2]"
TIP_MASS = "joints[0].link.payload.mass"
TIP_MASS_RANGE_KG = (0.0, 0.1)
"""The tip mass freed with the hub inertia (the lecture lists no payload): 0 to 100 g,
about a fifth of the link's 0.51 kg."""
PRINTED_STEP_HZ = 0.1
"""The measured frequencies are printed to 0.1 Hz (14.4, 34.2, 69.3)."""
DMA_LINK = {
    "name": "dma-link",
    "description": "DMA Sapienza one-link flexible arm (lecture seed), pinned hub with inertia J0",
    "planar": {"gravity": False},
    "actuator": "torque",
    "joints": [{
        "name": "hub",
        "dh": {"alpha": 0.0, "d": 0.0},
        "hub": {"mass": 0.0, "inertia": [0.0, 0.0, 0.001]},
        "motor": {"rotor_inertia": 0.0, "gear_ratio": 1},
        "link": {"length": LENGTH,
                 "section": {"shape": "raw", "rhoA": RHO, "EI_in": EI, "EI_out": EI},
                 "modes": {"in_plane": 5, "out_of_plane": 0, "torsion": 0}},
    }],
}
"""``examples/dma_link.yaml`` as a mapping (the hub inertia a first guess)."""
DMA_TARGETS = [{"name": "dma", "pose": [0.0], "loop": "free", "tolerance": TOLERANCE,
                "frequencies_hz": list(MEASURED_HZ)}]
"""``examples/dma_link_targets.yaml``: the measured resonances, torque-free joint, 1 %."""
SLEWS = ((np.pi / 2, 1.0), (np.pi, 2.0))
"""The lecture's slews: (displacement [rad], T [s])."""
DESIGN_MODES = 3
CONVERGED_MODES = 10
PD_BANDWIDTH_FRACTION = 0.2
"""The PD on the clamped-joint reference (the lecture gives no gains): a rigid-body loop
J s^2 + K_D s + K_P with natural frequency 0.2 omega_1 and damping 0.7, well below the
first mode."""


def _exact_hz(J0: float, mp: float = 0.0) -> np.ndarray:
    """The first three frequencies [Hz] of the exact pinned link with hub inertia ``J0``
    [kg m^2] and tip mass ``mp`` [kg] (:func:`flexarm.link.link_modes`)."""
    return link_modes(LinkParameters(length=LENGTH, rho=RHO, EI=EI, J0=J0, mp=mp), 3).freq_hz


def _min_worst(dist, J0: float) -> tuple[float, float]:
    """``(min over J0 of dist(J0), its J0)`` on [J0/3, 3 J0] (bounded, log J0)."""
    r = minimize_scalar(lambda lj: dist(float(np.exp(lj))), bounds=(np.log(J0 / 3),
                        np.log(3 * J0)), method="bounded", options={"xatol": 1e-10})
    return float(r.fun), float(np.exp(r.x))


def _exact_ls_cost(mp: float, J0: float) -> tuple[float, np.ndarray]:
    """Sum of squared relative frequency errors of the exact link with tip mass ``mp``,
    J0 refitted by least squares (from ``J0``), and the relative errors."""
    from scipy.optimize import least_squares

    f = np.array(MEASURED_HZ)
    r = least_squares(lambda x: _exact_hz(float(np.exp(x[0])), mp) / f - 1, [np.log(J0)],
                      xtol=1e-12, ftol=1e-12)
    return float(2 * r.cost), np.asarray(r.fun, float)


def dma_calibration() -> tuple[ExperimentPart, float]:
    """Fit the hub inertia to the three resonances; the same with a tip mass freed too; the
    J0 that minimises the largest of the three errors (exact link), against the printed
    values and against the intervals their 0.1 Hz digits stand for. Returns the item and
    the calibrated J0 [kg m^2]."""
    from flexarm.calibrate import calibrate
    from flexarm.robot import parse_robot

    res = calibrate(parse_robot(DMA_LINK), DMA_TARGETS, HUB)
    J0 = float(res.parameters[HUB])
    resid = [float(t.residual) for t in res.targets]
    f_meas = np.array(MEASURED_HZ)
    lo, hi = TIP_MASS_RANGE_KG
    both = calibrate(parse_robot(DMA_LINK), DMA_TARGETS, [HUB, f"{TIP_MASS}={lo}:{hi}"])
    mp = float(both.parameters[TIP_MASS])
    # the exact link: how the best least-squares fit moves as a tip mass is added
    tip_masses = (0.0, 0.001, 0.01)
    ls_cost = [_exact_ls_cost(m, J0) for m in tip_masses]
    best_fun, best_J0 = _min_worst(lambda j: float(np.max(np.abs(_exact_hz(j) / f_meas - 1))),
                                   J0)
    half = PRINTED_STEP_HZ / 2

    def off_interval(j):  # distance from [f - 0.05, f + 0.05], relative to f
        fm = _exact_hz(j)
        return float(np.max(np.maximum(np.maximum(f_meas - half - fm, fm - f_meas - half), 0.0)
                            / f_meas))

    printed_fun, printed_J0 = _min_worst(off_interval, J0)
    exact = _exact_hz(J0)
    sweep_j0 = J0 * np.geomspace(0.5, 2.0, 25)
    sweep = np.array([_exact_hz(j) / f_meas - 1 for j in sweep_j0])
    metrics = {
        "measured_hz": list(MEASURED_HZ), "free": HUB, "J0_kg_m2": J0,
        "model_hz": [float(t.model) for t in res.targets], "exact_link_hz": exact,
        "residual_rel": resid, "within_tolerance": [bool(t.within_tolerance)
                                                    for t in res.targets],
        "calibration_success": bool(res.success), "condition_number": res.condition_number,
        "best_worst_case_rel": best_fun, "best_worst_case_J0_kg_m2": best_J0,
        "tip_mass_free_kg": mp, "tip_mass_at_bound": TIP_MASS in both.at_bounds,
        "tip_mass_free_J0_kg_m2": float(both.parameters[HUB]),
        "tip_mass_free_residual_rel": [float(t.residual) for t in both.targets],
        "exact_ls_by_tip_mass": {f"{m:g}kg": {"cost": c, "residual_rel": r}
                                 for m, (c, r) in zip(tip_masses, ls_cost)},
        "best_worst_case_vs_printed_interval_rel": printed_fun,
        "best_worst_case_vs_printed_interval_J0_kg_m2": printed_J0,
    }
    parts = [abs(r) <= TOLERANCE for r in resid]
    reason = (
        f"with the lecture's l, rho, EI and the hub inertia free, f1 stays "
        f"{100 * abs(resid[0]):.2f} % off; even the J0 that minimises the largest error "
        f"({best_J0:.4g} kg m^2) leaves {100 * best_fun:.2f} %. A tip mass freed too "
        f"({1e3 * lo:g}-{1e3 * hi:g} g) ends at {1e3 * mp:g} g: on the exact link every tip "
        f"mass fits worse (sum of squared errors {ls_cost[0][0]:.2e} at 0, "
        f"{ls_cost[1][0]:.2e} at 1 g, {ls_cost[2][0]:.2e} at 10 g; f1 "
        f"{100 * ls_cost[0][1][0]:+.2f}, {100 * ls_cost[1][1][0]:+.2f}, "
        f"{100 * ls_cost[2][1][0]:+.2f} %). Against the intervals the printed 0.1 Hz digits "
        f"stand for, the best J0 ({printed_J0:.4g} kg m^2) is {100 * printed_fun:.2f} % off "
        f"at worst: " + ("the miss lies within the precision of the printed data" if
                         printed_fun <= TOLERANCE else "still above 1 %"))
    findings = [Finding.check(
        "model and experiment match within 1 % at the resonances f1 = 14.4, f2 = 34.2, "
        "f3 = 69.3 Hz (l = 0.655 m, rho = 0.7733 kg/m, EI = 6.22 N m^2)",
        f"hub inertia fitted (flexarm calibrate, least squares): J0 = {J0:.4g} kg m^2, "
        f"model {', '.join(f'{t.model:.2f}' for t in res.targets)} Hz: "
        f"{', '.join(f'{100 * r:+.2f} %' for r in resid)}",
        parts, f"{SRC}, 'Frequency identification: single flexible link (DMA - Sapienza)'",
        key="dma_frequencies", value=max(abs(r) for r in resid), unit="%",
        reason=reason,
    )]
    return ExperimentPart("dma_calibration", metrics, findings,
                          {"result": res, "sweep_J0": sweep_j0, "sweep_rel": sweep}), J0


def _pd_gains(J: float, omega1: float) -> tuple[float, float]:
    wc = PD_BANDWIDTH_FRACTION * omega1
    return J * wc**2, 2 * 0.7 * J * wc


def _nonlinear_run(model, plan, kp, kd, t_after, n_out=1500):
    """The plan with the clamped-joint PD on flexarm's nonlinear arm (RK45, rtol 1e-8;
    the feedforward and references sampled every 0.1 ms into cubic splines)."""
    from flexarm.experiments.lecture_sim import simulate_law, spline_of

    T = plan.T
    tg = np.linspace(0.0, T, int(round(T / 1e-4)) + 1)
    ref = spline_of(tg, np.vstack([plan.tau(tg), plan.clamped(tg), plan.clamped(tg, 1)]))
    yf = float(plan.y(T))

    def law(t, q, qd):
        tau_d, th, thd = ref(t) if t <= T else (0.0, yf, 0.0)
        return np.array([tau_d + kp * (th - q[0]) + kd * (thd - qd[0])])

    x0 = np.zeros(2 * model.nq)
    x0[0] = float(plan.y(0.0))
    run = simulate_law(model, law, x0, T + t_after, n_out=n_out, method="LSODA")
    return run.t, run.q[0], model.tip_angle_matrix[0] @ run.q[1:], run.tau[0]


def _linear_run(modes, plan, kp, kd, t_after, h):
    chk = simulate_rest_to_rest(modes, plan, h=h, t_after=t_after, kp=kp, kd=kd)
    n = modes.n
    qc = output_row(modes, "clamped") @ chk.x[: n + 1]
    qcd = output_row(modes, "clamped") @ chk.x[n + 1:]
    tip_def = (output_row(modes, "tip") - output_row(modes, "clamped")) @ chk.x[: n + 1]
    tau = plan.tau(chk.t) + kp * (plan.clamped(chk.t) - qc) + kd * (plan.clamped(chk.t, 1) - qcd)
    return chk.t, qc, tip_def, tau


def _residual_ratio(t, tip_def, T, t_after):
    during = np.max(np.abs(tip_def[t <= T]))
    after = np.max(np.abs(tip_def[(t > T + 1e-9) & (t <= T + t_after)]))
    return float(after / during), float(during)


def dma_rest_to_rest(J0: float, description, quick: bool) -> ExperimentPart:
    """The two slews on the calibrated link (module docstring); ``description``: the
    calibrated :class:`~flexarm.robot.RobotDescription` (for the nonlinear arm)."""
    from flexarm.dynamics import load_model

    p = LinkParameters(length=LENGTH, rho=RHO, EI=EI, J0=J0)
    design = link_modes(p, DESIGN_MODES)
    conv = link_modes(p, CONVERGED_MODES)
    arm = load_model(description)
    kp, kd = _pd_gains(design.J, design.omega[0])
    h = 5e-4 if quick else 2.5e-4
    t_after = 0.5
    runs, data = {}, {}
    for amp, T in SLEWS:
        plan = plan_rest_to_rest(design, 0.0, amp, T, extra_smoothness=2)
        key = f"{np.degrees(amp):.0f}deg_{T:g}s"
        sims = {"design": _linear_run(design, plan, kp, kd, t_after, h),
                "converged": _linear_run(conv, plan, kp, kd, t_after, h),
                "nonlinear": _nonlinear_run(arm, plan, kp, kd, t_after,
                                            n_out=600 if quick else 1500)}
        rec = {"T_s": T, "displacement_rad": amp,
               "polynomial_degree": int(plan.profile.c.shape[0] - 1),
               "peak_feedforward_torque": float(np.max(np.abs(plan.tau(sims["design"][0]))))}
        for name, (t, qc, tip_def, tau) in sims.items():
            ratio, peak = _residual_ratio(t, tip_def, T, t_after)
            rec[name] = {"residual_over_peak_deformation": ratio,
                         "peak_tip_deformation_rad": peak,
                         "final_joint_error_rad": float(abs(qc[-1] - amp)),
                         "peak_torque": float(np.max(np.abs(tau)))}
        runs[key] = rec
        data[key] = {"plan": plan, **sims}
    metrics = {"J0_kg_m2": J0, "design_modes": DESIGN_MODES,
               "converged_modes": CONVERGED_MODES, "nonlinear_modes": arm.n_modes,
               "pd_gains": [kp, kd], "pd_rule": "rigid loop at 0.2 omega_1, damping 0.7",
               "slews": runs}
    keys = list(runs)
    findings = [
        Finding.check(
            "rest-to-rest slews of pi/2 in T = 1 s and pi in T = 2 s, 19th-order polynomial "
            "for the design output of three modes, torque with a PD: the tip deformation "
            "vanishes at T (residual < 1 % of its peak)",
            "; ".join(f"{k}: residual/peak "
                      f"{runs[k]['design']['residual_over_peak_deformation']:.0e} "
                      f"(design model, degree {runs[k]['polynomial_degree']})" for k in keys),
            [runs[k]["design"]["residual_over_peak_deformation"] < 0.01 for k in keys],
            f"{SRC}, 'Rest-to-rest motion — experimental results on DMA Sapienza flexible link'",
            key="dma_rest_to_rest",
            reason="residual deformation after T on the design model",
        ),
        Finding.check(
            "the same slews on the converged link (ten exact modes) and on flexarm's "
            "nonlinear arm of the calibrated description: residual < 1 % of the peak",
            "; ".join(f"{k}: {runs[k]['converged']['residual_over_peak_deformation']:.1e} "
                      f"(10 modes), {runs[k]['nonlinear']['residual_over_peak_deformation']:.1e} "
                      f"(nonlinear, {arm.n_modes} assumed modes)" for k in keys),
            [runs[k][m]["residual_over_peak_deformation"] < 0.01 for k in keys
             for m in ("converged", "nonlinear")],
            f"{SRC}, 'Rest-to-rest motion — remarks' (PD action for robustness)",
            key="dma_rest_to_rest_converged",
            reason="unmodelled modes (or the nonlinear terms) leave a residual vibration "
                   "above 1 % of the peak deformation",
        ),
    ]
    return ExperimentPart("dma_rest_to_rest", metrics, findings, data)
