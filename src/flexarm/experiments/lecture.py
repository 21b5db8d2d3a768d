"""The lecture's end-effector tracking and rest-to-rest results as one experiment.

Reproduces, on flexarm's models (lecture seed "Robots with flexible links: modeling and
control", second half):

1. the worked example ``P(s) = (s - 1)/(s (s + 2))``, ``y_d = 1 - exp(-alpha t)``: bounded
   initial state and input by stable inversion, and ``Pi``, ``Gamma`` by the regulator
   equations ("Stable inversion of non-minimum phase system", "Output regulation by
   state feedback");
2. stable inversion of the single link's tip (J0 = 0.002, l = 1, rho = 0.5, EI = 1,
   three modes) and its agreement with the FFT inversion ("Inversion in the frequency
   domain");
3. tip tracking of ``(pi/2) sin(2 pi t/3)`` by regulation, gains placing the closed-loop
   eigenvalues near -10 ("End-effector trajectory tracking by regulation");
4. rest-to-rest 90 deg in 2 s on the flat output with three modes, the truncation residual
   on a five-mode model, and a smoothed bang-bang variant ("Rest-to-rest motion");
5. a 0.5 s bang-bang rest-to-rest by FFT inversion: the torque starts before and ends
   after the motion ("Inversion in the frequency domain");
6. the two-link arm with a flexible forearm (one mode): rest-to-rest on the flat outputs
   from (0, 0) to (pi/2, pi/2) in 2 s, and the iterated FFT inversion with its
   convergence ("Rest-to-rest motion — numerical results on FLEXARM", "Application to the
   two-link FLEXARM").
"""

from __future__ import annotations

from pathlib import Path

import control
import numpy as np
import scipy.linalg as sla

from flexarm.control.output_regulator import RegulatorController
from flexarm.dynamics.forearm import ForearmArm
from flexarm.experiments.result import ExperimentResult, Finding
from flexarm.inversion.flat import plan_rest_to_rest, simulate_rest_to_rest
from flexarm.inversion.flat_two_link import plan_forearm_rest_to_rest
from flexarm.inversion.frequency import frequency_inversion, multilink_frequency_inversion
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
from flexarm.lti import second_order_system, simulate_exact
from flexarm.trajectory.rest_to_rest import (
    bang_bang_acceleration,
    bang_bang_profile,
    profile_values,
    rest_to_rest_bernstein,
    rest_to_rest_derivatives,
)

SRC = "lecture seeds/002"
LINK = LinkParameters(length=1.0, rho=0.5, EI=1.0, J0=0.002)
WORKED = control.ss([[0.0, 1.0], [0.0, -2.0]], [[0.0], [1.0]], [[-1.0, 1.0]], [[0.0]])


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


# --------------------------------------------------------------------------- parts


def _worked_example(alphas, h):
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
                "_res": res,
            }
        )
    return rows


def _regulation(m3, h, t_end):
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


# --------------------------------------------------------------------------- run


def run(
    robot=None, out: str | Path | None = None, seed: int = 0, quick: bool = False, **_: object
) -> ExperimentResult:
    """Reproduce the lecture's inversion, regulation and rest-to-rest results.

    Parameters
    ----------
    robot : ignored unless it is a multi-link model object with the
        ``flexarm.dynamics`` interface and a ``tip_output_matrix`` (then used for the
        iterated FFT inversion instead of the built-in two-link arm with flexible forearm).
    out : folder for the figures (PNG), or None for no figures.
    seed : unused (deterministic); accepted for the uniform signature.
    quick : coarser grids (same metrics keys).
    """
    h = 2e-3 if quick else 1e-3
    n_fft = 2**13 if quick else 2**14
    m3 = link_modes(LINK, n=3)
    m5 = link_modes(LINK, n=5)
    metrics: dict = {}
    findings: list[Finding] = []

    # 1. worked example -------------------------------------------------------------
    alphas = (0.5, 1.0, 3.0) if quick else (0.5, 1.0, 2.0, 3.0, 5.0)
    rows = _worked_example(alphas, 2e-3 if quick else 1e-3)
    we = {
        "alpha": [r["alpha"] for r in rows],
        "x0_error_max": max(r["x0_error"] for r in rows),
        "u_error_max": max(r["u_error"] for r in rows),
        "Pi_error_max": max(r["Pi_error"] for r in rows),
        "Gamma_error_max": max(r["Gamma_error"] for r in rows),
    }
    metrics["worked_example"] = we
    findings.append(Finding(
        "bounded x(0) = (-a/(a+1), -a/(a+1)), u_d = a(a-2)/(a+1) exp(-a t)",
        f"max error {max(we['x0_error_max'], we['u_error_max']):.1e} over a = {list(alphas)}",
        max(we["x0_error_max"], we["u_error_max"]) < 1e-8,
        f"{SRC}, 'Stable inversion of non-minimum phase system'",
    ))
    findings.append(Finding(
        "Pi = [[-1, 1/(a+1)], [0, -a/(a+1)]], Gamma = (0, a(a-2)/(a+1))",
        f"max error {max(we['Pi_error_max'], we['Gamma_error_max']):.1e}",
        max(we["Pi_error_max"], we["Gamma_error_max"]) < 1e-8,
        f"{SRC}, 'Output regulation by state feedback'",
    ))

    # 2. stable inversion of the link tip, and FFT inversion of the same problem ------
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
    metrics["stable_inversion_tip"] = {
        "tip_zeros": si.normal_form.zeros,
        "pre_s": si.pre,
        "post_s": si.post,
        "tip_reproduction_error_rel": tip_err,
        "state_max": float(np.max(np.abs(si.x))),
        "causal_state_max": float(np.max(np.abs(Xc))),
        "freq_vs_time_rel": fvt,
    }
    findings.append(Finding(
        "stable inversion: bounded state, exact tip trajectory (non-causal: pre/post action)",
        f"tip error {tip_err:.1e} (rel), |x| <= {np.max(np.abs(si.x)):.2f}; causal inverse "
        f"|x| reaches {np.max(np.abs(Xc)):.1e}",
        tip_err < 1e-6 and np.max(np.abs(Xc)) > 1e3 * np.max(np.abs(si.x)),
        f"{SRC}, 'End-effector trajectory tracking', 'Stable inversion'",
    ))
    findings.append(Finding(
        "frequency-domain inversion recast in the time domain (stable/antistable dynamics)",
        f"FFT vs time-domain torque: {fvt:.1e} (rel)",
        fvt < 1e-4,
        f"{SRC}, 'Inversion in the frequency domain — remarks'",
    ))

    # 3. regulation ------------------------------------------------------------------
    reg = _regulation(m3, 0.005 if quick else 0.002, 8.0)
    after5 = reg["t"] >= 5.0
    err5 = float(np.max(np.abs(reg["tip"][after5] - reg["yd"][after5])))
    ctl = reg["ctl"]
    metrics["regulation"] = {
        "mode_freq_hz": m3.freq_hz,
        "poles_requested": reg["poles"],
        "poles_achieved": np.sort(ctl.closed_loop_poles.real),
        "gain_method": "place, near-repeated poles -10 (1 + 0.05 k), k = 0..7",
        "tip_error_after_5s": err5,
        "tip_error_max": float(np.max(np.abs(reg["tip"] - reg["yd"]))),
        "Gamma": ctl.Gamma,
    }
    findings.append(Finding(
        "single link (3.2, 8.9, 16.1 Hz) tracks (pi/2) sin(2 pi t/3) at the tip, "
        "eigenvalues at -10",
        f"modes {', '.join(f'{f:.2f}' for f in m3.freq_hz)} Hz; tip error after 5 s "
        f"{err5:.1e} rad (poles -10..-13.5: an 8-fold pole is ill-conditioned)",
        err5 < 1e-6,
        f"{SRC}, 'End-effector trajectory tracking by regulation — numerical results'",
    ))

    # 4. rest-to-rest on the flat output ---------------------------------------------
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
    metrics["rest_to_rest"] = {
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
    rr = metrics["rest_to_rest"]
    findings.append(Finding(
        "rest-to-rest 90 deg in T = 2 s, 3 modes, 19th-degree polynomial: no residual "
        "vibration",
        f"residual {rr['residual_designed_max']:.1e}, joint error "
        f"{rr['theta_final_error_rad']:.1e} rad; unmodelled modes 4-5 on a 0.5 s slew: "
        f"{np.max(fast5.residual[3:]):.1e}",
        rr["residual_designed_max"] < 1e-6 and rr["theta_final_error_rad"] < 1e-6,
        f"{SRC}, 'Rest-to-rest motion — numerical results'",
    ))
    findings.append(Finding(
        "feedforward made more robust by a PD action on the clamped-joint reference",
        f"hub 10x heavier than designed: tip error after T {ff.tip_error:.2e} rad "
        f"(feedforward) vs {pdr.tip_error:.2e} rad (with PD {kp:g}, {kd:g})",
        pdr.tip_error < 0.2 * ff.tip_error,
        f"{SRC}, 'Rest-to-rest motion — remarks'",
    ))

    # 5. bang-bang by FFT inversion ----------------------------------------------------
    Tb = 0.5
    fb = frequency_inversion(M, D, K, B, c_tip, bang_bang_acceleration(4 * (np.pi / 2) / Tb**2,
                                                                         Tb), (0.0, Tb),
                             n_samples=n_fft)
    s0, s1 = fb.support
    metrics["bang_bang_frequency"] = {
        "T_s": Tb,
        "support_start_s": s0,
        "support_end_s": s1,
        "support_length_s": s1 - s0,
        "support_threshold": "1% of peak |tau|",
        "period_s": fb.period,
        "peak_torque": float(np.max(np.abs(fb.tau))),
    }
    findings.append(Finding(
        "bang-bang 0.5 s profile: torque lasts about 0.95 s, starting before and ending after",
        f"support [{s0:.3f}, {s1:.3f}] s = {s1 - s0:.2f} s on the J0 = 0.002 link (the "
        f"lecture's link is not specified; slowest tip zero here "
        f"{np.min(np.abs(si.normal_form.zeros.real)):.1f} 1/s); match: before/after and "
        f"length within 30 %",
        s0 < 0.0 and s1 > Tb and abs((s1 - s0) / 0.95 - 1.0) < 0.3,
        f"{SRC}, 'Inversion in the frequency domain — computational procedure'",
    ))

    # 6. two-link arm with flexible forearm -------------------------------------------
    arm = robot if (robot is not None and hasattr(robot, "tip_angle_matrix")) else ForearmArm()
    fplan = plan_forearm_rest_to_rest(ForearmArm(), (0.0, 0.0), (np.pi / 2, np.pi / 2), 2.0)
    two = _two_link_sim(fplan, quick)
    metrics["two_link_flat"] = two["metrics"]
    findings.append(Finding(
        "two flat outputs (relative degrees 4 + 4 after dynamic extension, state dim 6); "
        "11th-order polynomials (0,0) -> (pi/2, pi/2) in T = 2 s",
        f"residual deflection after T {two['metrics']['residual_deflection']:.1e}, joint "
        f"error {two['metrics']['final_joint_error_rad']:.1e} rad (flexible-forearm model)",
        two["metrics"]["residual_deflection"] < 1e-6
        and two["metrics"]["final_joint_error_rad"] < 1e-6,
        f"{SRC}, 'Rest-to-rest motion — numerical results on FLEXARM'",
    ))
    Tm = 1.5
    prof = [bang_bang_profile(0.0, np.pi / 2, Tm, 2, 0.1) for _ in range(2)]
    ev = _profile_callables(prof, Tm)
    it = multilink_frequency_inversion(arm, arm.tip_angle_matrix, *ev, (0.0, Tm),
                                       n_samples=512 if quick else 2048, max_iter=30, tol=1e-11)
    metrics["multilink_iteration"] = {
        "T_s": Tm,
        "outputs": "joint 1 angle, forearm tip angle",
        "torque_change": it.torque_change,
        "eom_residual": it.eom_residual,
        "rate": it.rate,
        "converged": it.converged,
        "iterations": len(it.torque_change),
        "peak_torque": np.max(np.abs(it.tau), axis=1),
    }
    findings.append(Finding(
        "iterations along the nominal trajectory converge exponentially (linear in log scale)",
        f"{len(it.eom_residual)} iterations, residual {it.eom_residual[0]:.1e} -> "
        f"{it.eom_residual[-1]:.1e}, ratio {it.rate:.1e}",
        bool(it.converged and np.all(np.diff(np.log(it.eom_residual)) < 0)),
        f"{SRC}, 'Inversion in the frequency domain — application to the two-link FLEXARM'",
    ))

    metrics["multilink_iteration_preset"] = _preset_iteration(quick)
    pre = metrics["multilink_iteration_preset"]
    if pre["available"]:
        findings.append(Finding(
            "iterated FFT inversion on the multi-link assumed-modes model",
            f"planar-2link-horizontal (zeta = {pre['added_damping']} added), "
            f"{pre['amplitude_deg']:.0f} deg in {pre['T_s']:.0f} s: "
            f"{'converged' if pre['converged'] else 'not converged'} in "
            f"{pre['iterations']} iterations (residual {pre['eom_residual'][-1]:.1e}); "
            f"90 deg: {'converged' if pre['large_motion_converged'] else 'not converged'} "
            f"(residual {pre['large_motion_eom_residual'][0]:.1e} -> "
            f"{pre['large_motion_eom_residual'][-1]:.1e} after "
            f"{len(pre['large_motion_eom_residual'])} iterations)",
            bool(pre["converged"]),
            f"{SRC}, 'Inversion in the frequency domain — remarks'",
        ))

    figures: dict[str, Path] = {}
    if out is not None:
        figures = _figures(Path(out), rows, si, ys, yref, fi, tau_si, reg, plan, chk3, fast5,
                           bb, fb, fplan, two, it)
    return ExperimentResult("lecture", metrics, figures, findings)


def _linear_tip_zeros(model, C_e) -> np.ndarray:
    """Transmission zeros of the model linearised at rest at home, tip-angle outputs."""
    from flexarm.inversion.stable_inversion import normal_form

    N, n = model.n_joints, model.nq
    Mq = model.mass_matrix(np.zeros(n))
    K = np.zeros((n, n))
    K[N:, N:] = model.stiffness
    D = np.zeros((n, n))
    D[N:, N:] = model.damping
    sys = second_order_system(Mq, D, K, model.input_matrix, np.hstack([np.eye(N), C_e]))
    z = normal_form(sys).zeros
    return z[np.argsort(np.abs(z))]


def _preset_iteration(quick: bool) -> dict:
    """The iterated FFT inversion on flexarm.dynamics' planar-2link-horizontal preset."""
    keys = {
        "available": False, "robot": "planar-2link-horizontal", "reason": "",
        "added_damping": 0.05, "amplitude_deg": 10.0, "T_s": 2.0, "anderson": 5,
        "tip_zeros_undamped": [], "converged": False, "iterations": 0, "eom_residual": [],
        "torque_change": [], "rate": None, "large_motion_deg": 90.0,
        "large_motion_converged": False, "large_motion_eom_residual": [],
    }
    try:
        from flexarm.dynamics.arm import ArmModel
        from flexarm.robot.description import load_robot

        desc = load_robot("planar-2link-horizontal")
        undamped = ArmModel(desc)
        joints = [
            j.model_copy(update={"link": j.link.model_copy(update={"damping": 0.05})})
            for j in desc.joints
        ]
        model = ArmModel(desc.model_copy(update={"joints": joints}))
        C_e = model.tip_angle_matrix
    except Exception as exc:  # the preset or the dynamics may be absent
        keys["reason"] = f"{type(exc).__name__}: {exc}"
        return keys
    keys["available"] = True
    keys["tip_zeros_undamped"] = _linear_tip_zeros(undamped, undamped.tip_angle_matrix)
    keys["reason"] = (
        "the undamped preset's tip outputs have zeros on the imaginary axis (r(omega) has "
        "poles on the frequency axis): modal damping 0.05 added"
    )
    T = keys["T_s"]
    amp = np.radians(keys["amplitude_deg"])
    prof = [bang_bang_profile(0.0, amp, T, 2, 0.1) for _ in range(2)]
    it = multilink_frequency_inversion(
        model, C_e, *_profile_callables(prof, T), (0.0, T), period=20.0,
        n_samples=512 if quick else 1024, max_iter=40, tol=1e-9, anderson=keys["anderson"],
    )
    keys.update(
        converged=it.converged, iterations=len(it.eom_residual), eom_residual=it.eom_residual,
        torque_change=it.torque_change, rate=it.rate,
    )
    big = [bang_bang_profile(0.0, np.pi / 2, T, 2, 0.1) for _ in range(2)]
    itb = multilink_frequency_inversion(
        model, C_e, *_profile_callables(big, T), (0.0, T), period=20.0, n_samples=512,
        max_iter=10, tol=1e-9, anderson=keys["anderson"],
    )
    keys.update(large_motion_deg=90.0, large_motion_converged=itb.converged,
                large_motion_eom_residual=itb.eom_residual)
    return keys


def _profile_callables(prof, T):
    """``(y, y', y'')`` of the profiles ``prof`` on ``[0, T]`` as callables of t."""
    return tuple((lambda t, k=k: profile_values(prof, T, t, k)) for k in range(3))


def _two_link_sim(fplan, quick):
    from scipy.integrate import solve_ivp
    from scipy.interpolate import CubicSpline

    arm = fplan.arm
    T = fplan.T
    tg = np.linspace(0.0, T, 1001 if quick else 4001)
    tau = fplan.tau(tg)
    sp = CubicSpline(tg, tau, axis=1)

    def f(t, x):
        u = sp(t) if t <= T else np.zeros(2)
        return np.concatenate([x[3:], arm.forward_dynamics(x[:3], x[3:], u)])

    sol = solve_ivp(f, (0.0, T + 1.0), np.zeros(6), method="DOP853", rtol=1e-10, atol=1e-12,
                    dense_output=True)
    ts = np.linspace(0.0, T + 1.0, 601)
    X = sol.sol(ts)
    after = ts >= T
    qd = fplan.q(ts)
    return {
        "t": ts, "x": X, "tau_t": tg, "tau": tau, "q_plan": qd,
        "metrics": {
            "T_s": T,
            "polynomial_degree": int(fplan.profiles[0].c.shape[0] - 1),
            "forearm_mode_hz": arm.omega / (2 * np.pi),
            "peak_torque": np.max(np.abs(tau), axis=1),
            "max_deflection": float(np.max(np.abs(qd[2]))),
            "residual_deflection": float(np.max(np.abs(X[2, after]))),
            "final_joint_error_rad": float(
                np.max(np.abs(X[:2, after] - np.pi / 2))
            ),
            "tracking_error_rad": float(np.max(np.abs(X[:3] - qd))),
            "model": "rigid upper arm + flexible forearm, one clamped mode, horizontal",
        },
    }


# --------------------------------------------------------------------------- figures


def _figures(out, rows, si, ys, yref, fi, tau_si, reg, plan, chk3, fast5, bb, fb, fplan, two,
             it) -> dict[str, Path]:
    from flexarm.io import save_figure

    plt = _plt()
    out.mkdir(parents=True, exist_ok=True)
    figs: dict[str, Path] = {}

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    for r in rows:
        res = r["_res"]
        m = (res.t >= -5) & (res.t <= 8)
        axes[0].plot(res.t[m], res.u[0, m], label=f"α = {r['alpha']}")
        axes[1].plot(res.t[m], res.x[0, m], label=f"x1, α = {r['alpha']}")
    axes[0].set(xlabel="t [s]", ylabel="u_d", title="Worked example: non-causal input")
    axes[1].set(xlabel="t [s]", ylabel="x_1", title="bounded state (pre-actuation for t < 0)")
    for a in axes:
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    figs["worked_example"] = save_figure(fig, out / "lecture_worked_example.png")

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    axes[0].plot(si.t, si.u[0], label="stable inversion")
    axes[0].plot(fi.t, fi.tau, "--", label="FFT inversion")
    axes[0].set(xlabel="t [s]", ylabel="τ_d [N m]", title="Tip inversion torque")
    axes[1].plot(si.t, yref, label="desired tip")
    axes[1].plot(si.t, ys[0], "--", label="simulated tip")
    axes[1].set(xlabel="t [s]", ylabel="θ_t [rad]", title="Tip angle")
    for i in range(3):
        axes[2].plot(si.t, si.x[1 + i], label=f"δ_{i + 1}")
    axes[2].set(xlabel="t [s]", title="modal coordinates")
    for a in axes:
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    figs["tip_inversion"] = save_figure(fig, out / "lecture_tip_inversion.png")

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    axes[0].plot(reg["t"], reg["clamped"], label="clamped joint θ_c")
    axes[0].plot(reg["t"], reg["yd"], "--", label="desired tip")
    axes[0].plot(reg["t"], reg["tip"], ":", label="tip")
    axes[0].set(xlabel="t [s]", ylabel="[rad]", title="Regulation: tip tracking")
    for i, sty in enumerate(["-", "--", ":"]):
        axes[1].plot(reg["t"], reg["x"][1 + i], sty, label=f"δ_{i + 1}")
    axes[1].set(xlabel="t [s]", title="deflections")
    axes[2].semilogy(reg["t"], np.abs(reg["tip"] - reg["yd"]) + 1e-18)
    axes[2].set(xlabel="t [s]", ylabel="|e| [rad]", title="tip error")
    for a in axes:
        a.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    axes[1].legend(fontsize=7)
    figs["regulation"] = save_figure(fig, out / "lecture_regulation.png")

    t = chk3.t
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    axes[0].plot(t, plan.tau(t), label="19th-degree polynomial")
    axes[0].plot(t, bb.tau(t), "--", label="smoothed bang-bang")
    axes[0].set(xlabel="t [s]", ylabel="τ_d [N m]", title="Rest-to-rest torque (90° in 2 s)")
    axes[1].plot(t, np.degrees(chk3.x[0]), label="θ")
    axes[1].plot(t, np.degrees(plan.clamped(t)), "--", label="θ_c,d")
    axes[1].set(xlabel="t [s]", ylabel="[deg]", title="joint")
    for i in range(3):
        axes[2].plot(t, chk3.x[1 + i], label=f"δ_{i + 1}")
    axes[2].set(xlabel="t [s]", title="modal coordinates (zero after T)")
    for a in axes:
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    figs["rest_to_rest"] = save_figure(fig, out / "lecture_rest_to_rest.png")

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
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
    figs["bang_bang_frequency"] = save_figure(fig, out / "lecture_bang_bang_fft.png")

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    axes[0].plot(two["t"], np.degrees(two["x"][0]), label="θ_1")
    axes[0].plot(two["t"], np.degrees(two["x"][1]), label="θ_2")
    axes[0].set(xlabel="t [s]", ylabel="[deg]", title="Two-link flat-output rest-to-rest")
    axes[1].plot(two["tau_t"], two["tau"][0], label="τ_1")
    axes[1].plot(two["tau_t"], two["tau"][1], label="τ_2")
    axes[1].set(xlabel="t [s]", ylabel="[N m]", title="control torques")
    axes[2].plot(two["t"], two["x"][2])
    axes[2].set(xlabel="t [s]", title="forearm deflection δ")
    for a in axes:
        a.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    axes[1].legend(fontsize=7)
    figs["two_link_flat"] = save_figure(fig, out / "lecture_two_link_flat.png")

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    axes[0].plot(it.t, it.tau[0], label="τ_1")
    axes[0].plot(it.t, it.tau[1], label="τ_2")
    axes[0].set(xlabel="t [s]", ylabel="[N m]", title="Iterated FFT inversion: torques")
    axes[0].legend(fontsize=7)
    k = np.arange(1, len(it.eom_residual) + 1)
    axes[1].semilogy(k, it.eom_residual, "o-", label="EOM residual [N m]")
    axes[1].semilogy(k, it.torque_change, "s--", label="torque change (rel)")
    axes[1].set(xlabel="iteration", title="convergence")
    axes[1].legend(fontsize=7)
    for a in axes:
        a.grid(alpha=0.3)
    figs["multilink_iteration"] = save_figure(fig, out / "lecture_iterations.png")
    return figs
