"""The lecture's PD + gravity regulation of a two-link flexible arm in the vertical plane.

"Regulation with joint PD + feedforward — numerical results": two bending modes per link
at 1.4 / 5.1 and 5.3 / 32.4 Hz, alpha ~ 17 < K_P = 18, K_D = (10, 2), from the downward
vertical (-90, 0) deg to (-45, 0) deg.

The lecture gives the frequencies and alpha, not the masses. flexarm's planar-2link preset
matches the frequencies (the clamped-mass link frequencies) but not alpha; :func:`lecture_arm`
scales all its masses and inertias by one factor (and EI with them, which keeps every
frequency) until alpha, computed as the lecture does on its small-deformation gravity
(``g_delta = g_delta(theta)``), is 17. :func:`pd_gravity` then runs the lecture's case in
continuous time, checks global convergence from random starts, and shows what happens when
the gain condition fails.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq, fsolve

from flexarm.control.gravity_pd import (
    PDGravityRegulator,
    check_regulation_gains,
    gravity_gradient_bound,
)
from flexarm.dynamics import load_model
from flexarm.dynamics.statics import gravity_jacobian
from flexarm.experiments.lecture_sim import simulate_law
from flexarm.experiments.result import ExperimentPart, Finding
from flexarm.robot import load_robot
from flexarm.robot.paths import with_values

SRC = "lecture seeds/002"
ALPHA_LECTURE = 17.0
KP = (18.0, 18.0)
KD = (10.0, 2.0)
THETA0_DEG = (-90.0, 0.0)
THETA_D_DEG = (-45.0, 0.0)
BOUND_SAMPLES = 60
"""Joint configurations sampled for alpha (:func:`gravity_gradient_bound`, seed 0)."""


def _scaled(desc, s: float):
    """Every mass, inertia and EI of ``desc`` times ``s`` (frequencies unchanged)."""
    vals = {}
    for i, j in enumerate(desc.joints):
        vals[f"joints[{i}].hub.mass"] = j.hub.mass * s
        vals[f"joints[{i}].hub.inertia[2]"] = j.hub.inertia[2] * s
        sec = j.link.section
        vals[f"joints[{i}].link.section.rhoA"] = sec.rhoA * s
        vals[f"joints[{i}].link.section.EI_in"] = sec.EI_in * s
        vals[f"joints[{i}].link.section.EI_out"] = sec.EI_out * s
        vals[f"joints[{i}].link.payload.mass"] = j.link.payload.mass * s
        vals[f"joints[{i}].link.payload.inertia[2]"] = j.link.payload.inertia[2] * s
    return with_values(desc, vals)


def _with_modes(desc, modes: int):
    joints = [j.model_copy(update={"link": j.link.model_copy(update={
        "modes": j.link.modes.model_copy(update={"in_plane": int(modes)})})})
        for j in desc.joints]
    return desc.model_copy(update={"joints": joints})


def lecture_alpha(model) -> float:
    """alpha of the lecture's bound on its small-deformation gravity [N m/rad]."""
    return float(gravity_gradient_bound(model, n_samples=BOUND_SAMPLES, seed=0,
                                        small_deformation=True).alpha)


def lecture_arm(alpha: float = ALPHA_LECTURE):
    """The planar-2link preset with its masses scaled so that the lecture's alpha is
    ``alpha``; returns ``(description, scale)``."""
    base = load_robot("planar-2link")
    s = brentq(lambda s: lecture_alpha(load_model(_scaled(base, s))) - alpha, 0.05, 2.0,
               xtol=1e-4)
    return _scaled(base, s), float(s)


def closed_loop_equilibria(model, theta_d, kp, starts: int = 4) -> np.ndarray:
    """Joint angles of the equilibria of the PD + gravity loop, ``K_P (theta_d - theta) +
    g_theta(theta_d, delta_d) = g_theta(theta, delta_e(theta))`` with the arm's static
    deflection ``delta_e``, found by ``fsolve`` from ``theta_d`` and a grid of ``starts``
    angles per joint over [-pi, pi), distinct to 1e-6 rad [rad]."""
    N = model.n_joints
    reg = PDGravityRegulator(model, theta_d, kp, 1.0)
    kp = np.broadcast_to(np.asarray(kp, float), (N,))

    def res(th):
        q = model.join(th, model.static_deflection(th))
        return kp * (reg.theta_d - th) + reg.g_ff - model.gravity_forces(q)[:N]

    grid = np.linspace(-np.pi, np.pi, starts + 1)[:-1]
    guesses = [reg.theta_d] + [np.array(g) for g in np.stack(
        np.meshgrid(*[grid] * N), axis=-1).reshape(-1, N)]
    found: list[np.ndarray] = []
    for g in guesses:
        th, info, ok, _ = fsolve(res, g, full_output=True, xtol=1e-12)
        if ok != 1 or np.max(np.abs(res(th))) > 1e-8:
            continue
        if all(np.max(np.abs(th - f)) > 1e-6 for f in found):
            found.append(th)
    return np.array(found)


def _run(model, th0, th_d, kp, kd, t_end, n_out=801):
    reg = PDGravityRegulator(model, th_d, kp, kd)
    N = model.n_joints

    def law(t, q, qd):
        return reg.kp * (reg.theta_d - q[:N]) - reg.kd * qd[:N] + reg.g_ff

    x0 = np.r_[th0, model.static_deflection(th0), np.zeros(model.nq)]
    gains = np.zeros((2, N, model.nq))
    gains[0, :, :N] = np.diag(reg.kp)
    gains[1, :, :N] = np.diag(reg.kd)
    return simulate_law(model, law, x0, t_end, n_out=n_out, method="LSODA", rtol=1e-7,
                        atol=1e-10, law_gains=gains), reg


def _settled(run, theta_d, N, tol_deg=0.01):
    """(joint error at the end below ``tol_deg`` with joint rates below 0.01 rad/s, the
    error [deg])."""
    if run.status != 0:
        return False, float("inf")
    e = float(np.degrees(np.max(np.abs(run.q[:N, -1] - theta_d))))
    return bool(e < tol_deg and np.max(np.abs(run.qd[:N, -1])) < 1e-2), e


def _potential_hessian(model, kp, theta):
    """diag(K_P, K) + dg/dq at joint angles ``theta`` and their static deflection: the
    Hessian of the closed-loop potential (positive definite: a stable equilibrium)."""
    N = model.n_joints
    H = np.zeros((model.nq, model.nq))
    H[:N, :N] = np.diag(np.broadcast_to(np.asarray(kp, float), (N,)))
    H[N:, N:] = model.stiffness
    return H + gravity_jacobian(model, model.join(theta, model.static_deflection(theta)))


def _convexity(model, kp, samples: int = 40, seed: int = 0) -> float:
    """min over sampled joint angles of lambda_min(diag(K_P, K) + dg/dq) on the full model
    (the closed-loop potential is strictly convex where it is positive)."""
    rng = np.random.default_rng(seed)
    return float(min(np.linalg.eigvalsh(_potential_hessian(model, kp, th))[0]
                     for th in rng.uniform(-np.pi, np.pi, size=(samples, model.n_joints))))


def sampled_spectral_radius(model, theta_d, kp, kd, period: float) -> float:
    """Spectral radius of the PD + gravity loop linearised at ``theta_d`` and sampled with
    a zero-order hold every ``period`` s (joint angles and rates read at the samples):
    ``x+ = (Phi - Gamma [K_P C_theta, K_D C_theta']) x`` (< 1: the sampled loop is stable)."""
    import scipy.linalg as sla

    N, n = model.n_joints, model.nq
    q = model.join(theta_d, model.static_deflection(theta_d))
    M = model.mass_matrix(q)
    Ks = np.zeros((n, n))
    Ks[N:, N:] = model.stiffness
    Ks += gravity_jacobian(model, q)
    Ds = np.zeros((n, n))
    Ds[N:, N:] = model.damping
    Ds[:N, :N] = np.diag(model.joint_viscous)
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ Ks, -Mi @ Ds]])
    B = np.vstack([np.zeros((n, N)), Mi[:, :N]])
    E = sla.expm(np.block([[A, B], [np.zeros((N, 2 * n + N))]]) * period)
    Phi, Gam = E[: 2 * n, : 2 * n], E[: 2 * n, 2 * n:]
    F = np.zeros((N, 2 * n))
    F[:, :N] = np.diag(np.broadcast_to(np.asarray(kp, float), (N,)))
    F[:, n: n + N] = np.diag(np.broadcast_to(np.asarray(kd, float), (N,)))
    return float(np.max(np.abs(np.linalg.eigvals(Phi - Gam @ F))))


def pd_gravity(quick: bool) -> ExperimentPart:
    """The lecture's regulation case and the failing gain condition (module docstring)."""
    desc, scale = lecture_arm()
    model = load_model(desc)
    N = model.n_joints
    th0, th_d = np.radians(THETA0_DEG), np.radians(THETA_D_DEG)
    alpha = lecture_alpha(model)
    alpha_full = float(gravity_gradient_bound(model, n_samples=BOUND_SAMPLES, seed=0).alpha)
    ok, lam = check_regulation_gains(model, KP, alpha)
    t_end = 10.0
    run, reg = _run(model, th0, th_d, KP, KD, t_end)
    settled, err = _settled(run, th_d, N)
    d_err = float(np.max(np.abs(run.q[N:, -1] - reg.delta_d)) / np.max(np.abs(reg.delta_d)))
    # steady deflection: the second mode's share of each link's tip deflection
    psi = model.tip_angle_matrix
    share = []
    for i, link in enumerate(model.built.links):
        idx = [k - N for k in link.public_in]
        contrib = np.abs(psi[i, idx] * reg.delta_d[idx])
        share.append(float(contrib[1] / contrib[0]))
    # global asymptotic stability: random starts at rest in static equilibrium
    starts = np.random.default_rng(0).uniform(-np.pi, np.pi, size=(1 if quick else 3, N))
    glob = [_settled(_run(model, st, th_d, KP, KD, t_end, 101)[0], th_d, N)[0]
            for st in starts]
    # the condition failing: K_P below alpha, equilibria and their stability
    fail, trap = {}, None
    for f in (0.1, 0.2, 0.5):
        kp = f * alpha
        eq = closed_loop_equilibria(model, th_d, kp)
        stable = [bool(np.linalg.eigvalsh(_potential_hessian(model, kp, e))[0] > 0) for e in eq]
        spurious = [e for e, st in zip(eq, stable) if st and np.max(np.abs(e - th_d)) > 1e-3]
        fail[f"{f:g}alpha"] = {"kp": kp, "equilibria_deg": np.degrees(eq),
                               "stable": stable, "stable_spurious": len(spurious)}
        if spurious and trap is None:
            start = spurious[0] + np.radians(5.0)
            r, _ = _run(model, start, th_d, kp, KD, t_end, 201)
            trap = {"kp": kp, "start_deg": np.degrees(start),
                    "final_deg": np.degrees(r.q[:N, -1]),
                    "reached_theta_d": _settled(r, th_d, N)[0], "run": r}
    preset = load_model(load_robot("planar-2link"))
    alpha_preset = lecture_alpha(preset)
    run_p, _ = _run(preset, th0, th_d, KP, KD, t_end, 201)
    conv_model = load_model(_with_modes(desc, 3))
    run_c, _ = _run(conv_model, th0, th_d, KP, KD, t_end, 201)
    sampled = {f"{k}_modes": sampled_spectral_radius(mm, th_d, KP, KD, 1e-3)
               for k, mm in ((2, model), (3, conv_model))}
    m = {
        "description": "planar-2link preset, masses and inertias x scale, EI x scale",
        "mass_scale": scale, "frequencies_hz": np.sqrt(np.diag(model.stiffness)) / (2 * np.pi),
        "alpha_small_deformation": alpha, "alpha_full_model": alpha_full,
        "alpha_preset_small_deformation": alpha_preset,
        "kp": list(KP), "kd": list(KD), "lambda_min": lam, "condition_holds": bool(ok),
        "convexity_min_eig_full_model": _convexity(model, KP, 20 if quick else 40),
        "final_joint_error_deg": err, "final_deflection_error_rel": d_err,
        "second_mode_share_of_tip_deflection": share,
        "random_starts_converged": int(sum(glob)), "random_starts": len(glob),
        "preset_final_joint_error_deg": _settled(run_p, th_d, N)[1],
        "condition_failing": fail,
        "spurious_trap": None if trap is None else {k: v for k, v in trap.items()
                                                     if k != "run"},
        "converged_model_modes": 3,
        "converged_model_final_joint_error_deg": _settled(run_c, th_d, N)[1],
        "sampled_1ms_spectral_radius": sampled,
    }
    trap_txt = ("no stable spurious equilibrium found" if trap is None else
                f"K_P = {trap['kp']:.1f} ({trap['kp'] / alpha:.1f} alpha): a stable spurious "
                f"equilibrium at ({trap['start_deg'][0] - 5:.0f}, {trap['start_deg'][1] - 5:.0f}) "
                f"deg, the arm started 5 deg from it ends at ({trap['final_deg'][0]:.0f}, "
                f"{trap['final_deg'][1]:.0f}) deg")
    findings = [
        Finding.check(
            "alpha ~ 17 < K_P = (18, 18), K_D = (10, 2): from (-90, 0) deg to (-45, 0) deg "
            "the regulation converges (globally asymptotically stable equilibrium)",
            f"arm with the lecture's frequencies and alpha = {alpha:.1f} (preset masses x "
            f"{scale:.3f}); lambda_min(K_P, K) = {lam:.0f}: joint error after {t_end:g} s "
            f"{err:.1e} deg, deflection {d_err:.0e} of delta_d; {sum(glob)} of {len(glob)} "
            f"random starts converge",
            [ok, settled, d_err < 1e-3, all(glob)],
            f"{SRC}, 'Regulation with joint PD + feedforward — theorem, numerical results'",
            key="pd_gravity_lecture",
            reason=f"the condition holds: {ok}; lecture case settled: {settled}; random "
                   f"starts converged: {sum(glob)} of {len(glob)}",
        ),
        Finding.check(
            "steady-state deflections due to gravity: negligible for the second mode of "
            "both links (second-mode share of the tip deflection < 10 %)",
            f"second mode's share of the tip deflection: link 1 {share[0]:.1%}, link 2 "
            f"{share[1]:.1%}",
            [v < 0.1 for v in share],
            f"{SRC}, 'Regulation with joint PD + feedforward — numerical results'",
            key="pd_gravity_second_mode",
            reason="the second mode carries more than 10 % of a link's steady tip deflection",
        ),
        Finding.check(
            "the gain condition lambda_min(diag(K_P, K)) > alpha is sufficient for global "
            "convergence; without it a spurious stable equilibrium can hold the arm",
            "; ".join(f"K_P = {k.replace('alpha', ' alpha')}: {len(v['stable'])} equilibria, "
                      f"{v['stable_spurious']} spurious stable" for k, v in fail.items())
            + f"; {trap_txt}. The preset (alpha = {alpha_preset:.1f} > 18 with K_P = 18) "
              f"still reaches (-45, 0) from (-90, 0) ({m['preset_final_joint_error_deg']:.0e} "
              f"deg). Full model (gravity's geometric stiffness kept): alpha = "
              f"{alpha_full:.0f} > 18 for any masses with these frequencies, yet "
              f"lambda_min(diag(K_P, K) + dg/dq) >= {m['convexity_min_eig_full_model']:.1f} "
              f"> 0, the convexity the proof uses",
            [all(glob), trap is not None and not trap["reached_theta_d"]],
            f"{SRC}, 'Regulation with joint PD + feedforward — theorem, sketch of analysis'",
            key="pd_gravity_condition",
            reason="no K_P below alpha tried gave a spurious stable equilibrium that holds "
                   "the arm (the condition is only sufficient)",
        ),
        Finding.check(
            "the lecture's two-mode case on the converged model (three modes per link): "
            "the regulation converges as on the lecture's model",
            f"continuous time: joint error after {t_end:g} s "
            f"{m['converged_model_final_joint_error_deg']:.1e} deg (two modes: {err:.1e}); "
            f"sampled at 1 kHz (zero-order hold, joint angle and rate at the samples): "
            f"spectral radius {sampled['2_modes']:.3f} (two modes), {sampled['3_modes']:.3f} "
            f"(three)",
            [m["converged_model_final_joint_error_deg"] < 0.01],
            f"{SRC}, 'Regulation with joint PD + feedforward — numerical results'",
            key="pd_gravity_converged_model",
            reason="the converged model does not settle at theta_d in continuous time",
        ),
    ]
    data = {"run": run, "reg": reg, "trap": trap, "model": model, "fail": fail}
    return ExperimentPart("pd_gravity", m, findings, data)
