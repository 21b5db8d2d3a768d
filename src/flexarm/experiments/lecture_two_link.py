"""The lecture's two-link items: a rigid upper arm with a flexible forearm and the
assumed-modes planar preset.

- :func:`two_link_flat` — rest-to-rest on the flat outputs of
  :class:`~flexarm.dynamics.ForearmArm` from (0, 0) to (pi/2, pi/2) in 2 s, checked on the
  nonlinear model ("Rest-to-rest motion — numerical results on FLEXARM");
- :func:`multilink_iteration` — the iterated FFT inversion of a smoothed bang-bang tip
  motion and its convergence ("Inversion in the frequency domain — application to the
  two-link FLEXARM");
- :func:`multilink_iteration_preset` — the same iteration on flexarm's assumed-modes
  planar-2link-horizontal preset ("Inversion in the frequency domain — remarks").
"""

from __future__ import annotations

import numpy as np

from flexarm.dynamics.arm import ArmModel
from flexarm.dynamics.forearm import ForearmArm
from flexarm.experiments.result import ExperimentPart, Finding
from flexarm.inversion.flat_two_link import plan_forearm_rest_to_rest
from flexarm.inversion.frequency_multilink import multilink_frequency_inversion
from flexarm.lti import second_order_system
from flexarm.robot.description import load_robot
from flexarm.trajectory.rest_to_rest import bang_bang_profile, profile_values

SRC = "lecture seeds/002"


def _profile_callables(prof, T):
    """``(y, y', y'')`` of the profiles ``prof`` on ``[0, T]`` as callables of t."""
    return tuple((lambda t, k=k: profile_values(prof, T, t, k)) for k in range(3))


def two_link_flat(quick: bool):
    """The flat-output plan of the forearm arm, applied to its nonlinear model
    (:func:`scipy.integrate.solve_ivp`, DOP853, cubic-spline torque)."""
    from scipy.integrate import solve_ivp
    from scipy.interpolate import CubicSpline

    fplan = plan_forearm_rest_to_rest(ForearmArm(), (0.0, 0.0), (np.pi / 2, np.pi / 2), 2.0)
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
    m = {
        "T_s": T,
        "polynomial_degree": int(fplan.profiles[0].c.shape[0] - 1),
        "forearm_mode_hz": arm.omega / (2 * np.pi),
        "peak_torque": np.max(np.abs(tau), axis=1),
        "max_deflection": float(np.max(np.abs(qd[2]))),
        "residual_deflection": float(np.max(np.abs(X[2, after]))),
        "final_joint_error_rad": float(np.max(np.abs(X[:2, after] - np.pi / 2))),
        "tracking_error_rad": float(np.max(np.abs(X[:3] - qd))),
        "model": "rigid upper arm + flexible forearm, one clamped mode, horizontal",
    }
    findings = [Finding.check(
        "two flat outputs (relative degrees 4 + 4 after dynamic extension, state dim 6); "
        "11th-order polynomials (0,0) -> (pi/2, pi/2) in T = 2 s",
        f"residual deflection after T {m['residual_deflection']:.1e}, joint "
        f"error {m['final_joint_error_rad']:.1e} rad (flexible-forearm model)",
        m["residual_deflection"] < 1e-6 and m["final_joint_error_rad"] < 1e-6,
        f"{SRC}, 'Rest-to-rest motion — numerical results on FLEXARM'",
    )]
    return ExperimentPart("two_link_flat", m, findings,
                 {"t": ts, "x": X, "tau_t": tg, "tau": tau, "q_plan": qd})


def multilink_iteration(arm, quick: bool):
    """Iterated FFT inversion of a 1.5 s smoothed bang-bang on both tip angles of ``arm``
    (None: :class:`~flexarm.dynamics.ForearmArm`)."""
    arm = ForearmArm() if arm is None else arm
    Tm = 1.5
    prof = [bang_bang_profile(0.0, np.pi / 2, Tm, 2, 0.1) for _ in range(2)]
    ev = _profile_callables(prof, Tm)
    it = multilink_frequency_inversion(arm, arm.tip_angle_matrix, *ev, (0.0, Tm),
                                       n_samples=512 if quick else 2048, max_iter=30, tol=1e-11)
    m = {
        "T_s": Tm,
        "outputs": "joint 1 angle, forearm tip angle",
        "torque_change": it.torque_change,
        "eom_residual": it.eom_residual,
        "rate": it.rate,
        "converged": it.converged,
        "iterations": len(it.torque_change),
        "peak_torque": np.max(np.abs(it.tau), axis=1),
    }
    findings = [Finding.check(
        "iterations along the nominal trajectory converge exponentially (linear in log scale)",
        f"{len(it.eom_residual)} iterations, residual {it.eom_residual[0]:.1e} -> "
        f"{it.eom_residual[-1]:.1e}, ratio {it.rate:.1e}",
        bool(it.converged and np.all(np.diff(np.log(it.eom_residual)) < 0)),
        f"{SRC}, 'Inversion in the frequency domain — application to the two-link FLEXARM'",
    )]
    return ExperimentPart("multilink_iteration", m, findings, {"it": it})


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


def multilink_iteration_preset(quick: bool):
    """The iterated FFT inversion on flexarm.dynamics' planar-2link-horizontal preset
    (modal damping 0.05 added: the undamped preset's tip outputs have zeros on the
    imaginary axis)."""
    keys = {
        "available": True, "robot": "planar-2link-horizontal", "reason": "",
        "added_damping": 0.05, "amplitude_deg": 10.0, "T_s": 2.0, "anderson": 5,
        "tip_zeros_undamped": [], "converged": False, "iterations": 0, "eom_residual": [],
        "torque_change": [], "rate": None, "large_motion_deg": 90.0,
        "large_motion_converged": False, "large_motion_eom_residual": [],
    }
    desc = load_robot("planar-2link-horizontal")
    undamped = ArmModel(desc)
    joints = [
        j.model_copy(update={"link": j.link.model_copy(update={"damping": 0.05})})
        for j in desc.joints
    ]
    model = ArmModel(desc.model_copy(update={"joints": joints}))
    C_e = model.tip_angle_matrix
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
    pre = keys
    findings = [Finding.check(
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
    )]
    return ExperimentPart("multilink_iteration_preset", keys, findings)
