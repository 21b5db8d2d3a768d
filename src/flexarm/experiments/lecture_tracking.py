"""The lecture's two-link tracking results, in continuous time.

- :func:`joint_tracking` — "Joint trajectory tracking — numerical results": the horizontal
  two-link arm (two modes per link at 0.48 / 1.8 and 2.18 / 15.9 Hz), inversion control
  (input-output linearisation from the joints) with K_P = (1, 4), K_D = (2, 4), a
  rest-to-rest sinusoidal trajectory from (0, 0) to (45, 45) deg in T = 8 s; on the
  lecture's two-mode model and on the converged model (the preset's three modes per link);
- :func:`nonlinear_regulation` — "End-effector trajectory tracking by nonlinear
  regulation — experimental results on FLEXARM": the outputs (theta_1, y_t2) of the
  FLEXARM stand-in (:class:`~flexarm.dynamics.ForearmArm`, one forearm mode at 4.7 Hz; the
  lecture's forearm has two) follow 7th-order rest-to-rest polynomials from (0, 0) to
  (pi/4, pi/2) in T = 2 s and to (pi/4, pi/4) in T = 1.5 s. The state trajectory of the
  nonlinear regulator equations for this reference (the bounded solution, with its
  feedforward) is computed by the Newton frequency-domain inversion; the regulator is
  ``tau = tau_d(t) + F (x - x_d(t))`` with an LQR gain ``F`` of the arm linearised at
  rest (:func:`regulator_feedback`), started from rest at t = 0 (causal: the pre-action
  before 0 is left out and the feedback absorbs it).
"""

from __future__ import annotations

import control
import numpy as np

from flexarm.dynamics.forearm import ForearmArm
from flexarm.experiments.lecture_multilink import lecture_arm
from flexarm.experiments.lecture_sim import simulate_law, spline_of
from flexarm.experiments.lecture_two_link import _profile_callables
from flexarm.experiments.result import ExperimentPart, Finding
from flexarm.inversion.frequency_multilink import model_terms
from flexarm.inversion.frequency_newton import multilink_newton_inversion
from flexarm.lti import second_order_system
from flexarm.trajectory import CycloidalTrajectory
from flexarm.trajectory.rest_to_rest import rest_to_rest_bernstein

SRC = "lecture seeds/002"
JT_KP, JT_KD = (1.0, 4.0), (2.0, 4.0)
JT_T, JT_FINAL_DEG = 8.0, 45.0
JT_BOUND_DEG = 0.3


def _link2_tip_angle(model, q) -> np.ndarray:
    """``y_t2 = theta_2 + w_2(l_2)/l_2`` along a run (lecture's tip angle of link 2)."""
    N = model.n_joints
    return q[1] + model.tip_angle_matrix[1] @ q[N:]


def _track(model, ref, t_end, n_out):
    """The inversion law of :func:`flexarm.control.tracking.inversion_torque` (one kernel
    evaluation per call), ``a = theta_d'' + K_D e' + K_P e``, in continuous time."""
    N = model.n_joints
    kp, kd = np.asarray(JT_KP), np.asarray(JT_KD)
    terms = model_terms(model, model.create_data())
    K = np.asarray(model.stiffness, dtype=float)
    D = np.asarray(model.damping, dtype=float)

    def law(t, q, qd):
        th, thd, thdd = ref.sample(t)
        a = thdd + kd * (thd - qd[:N]) + kp * (th - q[:N])
        M, h = terms(q, qd)
        X = np.linalg.solve(M[N:, N:], np.c_[M[N:, :N], h[N:] + K @ q[N:] + D @ qd[N:]])
        S = M[:N, :N] - M[:N, N:] @ X[:, :N]
        return S @ a + h[:N] - M[:N, N:] @ X[:, N]

    return simulate_law(model, law, np.zeros(2 * model.nq), t_end, n_out=n_out, rtol=1e-8,
                        atol=1e-11)


def joint_tracking(quick: bool) -> ExperimentPart:
    """Inversion control of the horizontal two-link arm (module docstring)."""
    ref = CycloidalTrajectory([0.0, 0.0], np.radians([JT_FINAL_DEG] * 2), T=JT_T)
    t_end = JT_T + 2.0
    out = {}
    runs = {}
    for key, modes in (("lecture_model", 2), ("converged_model", None)):
        model = lecture_arm("planar-2link-horizontal", modes=modes)
        run = _track(model, ref, t_end, 501 if quick else 1001)
        th_d, _, acc = ref.sample(run.t)
        e_joint = np.degrees(run.q[:2] - th_d.T)
        e_tip = np.degrees(_link2_tip_angle(model, run.q) - th_d[:, 1])
        moving = np.abs(acc[:, 1]) > 0.5 * np.max(np.abs(acc[:, 1]))
        opposite = float(np.mean(np.sign(e_tip[moving]) == -np.sign(acc[moving, 1])))
        out[key] = {
            "modes_per_link": model.n_modes // 2, "status": run.status,
            "joint_error_max_deg": np.max(np.abs(e_joint), axis=1),
            "tip2_error_max_deg": float(np.max(np.abs(e_tip))),
            "tip2_opposite_to_acceleration": opposite,
            "peak_torque": np.max(np.abs(run.tau), axis=1),
        }
        runs[key] = {"run": run, "e_joint": e_joint, "e_tip": e_tip, "th_d": th_d}
    lm, cm = out["lecture_model"], out["converged_model"]
    m = {"kp": list(JT_KP), "kd": list(JT_KD), "T_s": JT_T, "final_deg": JT_FINAL_DEG, **out}
    findings = [
        Finding.check(
            "joint tracking by inversion (K_P = (1, 4), K_D = (2, 4)), (0, 0) -> (45, 45) deg "
            "in T = 8 s: perfect tracking on both joints, less than 0.3 deg error at the "
            "second joint (and the second link's tip within 0.3 deg of it)",
            f"two modes per link: joint errors {lm['joint_error_max_deg'][0]:.0e}, "
            f"{lm['joint_error_max_deg'][1]:.0e} deg; tip of link 2 "
            f"{lm['tip2_error_max_deg']:.3f} deg from theta_d2; torques up to "
            f"{lm['peak_torque'][0]:.3f}, {lm['peak_torque'][1]:.3f} N m",
            [bool(np.all(lm["joint_error_max_deg"] < JT_BOUND_DEG)),
             lm["tip2_error_max_deg"] < JT_BOUND_DEG],
            f"{SRC}, 'Joint trajectory tracking — numerical results'", key="joint_tracking",
            reason="an error above 0.3 deg on the lecture's two-mode model",
        ),
        Finding.check(
            "non-minimum phase behaviour of the second link's tip: its error y_t2 - theta_d2 "
            "is opposite to the joint's motion (> 90 % of the accelerating and braking time)",
            f"opposite to the joint acceleration {lm['tip2_opposite_to_acceleration']:.0%} of "
            f"the time (the joint error itself is {lm['joint_error_max_deg'][1]:.0e} deg: "
            f"exact inversion, its sign is rounding)",
            lm["tip2_opposite_to_acceleration"] > 0.9,
            f"{SRC}, 'Joint trajectory tracking — numerical results'",
            key="joint_tracking_tip_nmp",
            reason="the tip error does not oppose the joint acceleration",
        ),
        Finding.check(
            "the same on the converged model (three modes per link): errors below 0.3 deg",
            f"joint errors {cm['joint_error_max_deg'][0]:.0e}, {cm['joint_error_max_deg'][1]:.0e} "
            f"deg; tip of link 2 {cm['tip2_error_max_deg']:.3f} deg (two modes: "
            f"{lm['tip2_error_max_deg']:.3f})",
            [bool(np.all(cm["joint_error_max_deg"] < JT_BOUND_DEG)),
             cm["tip2_error_max_deg"] < JT_BOUND_DEG],
            f"{SRC}, 'Joint trajectory tracking — numerical results'",
            key="joint_tracking_converged_model",
            reason="the converged model's tip deviates more than 0.3 deg",
        ),
    ]
    return ExperimentPart("joint_tracking", m, findings, runs)


def _linearised(arm, theta):
    """``(A, B)`` of the arm linearised at rest at joint angles ``theta``."""
    N, n = arm.n_joints, arm.nq
    M = arm.mass_matrix(np.r_[theta, np.zeros(n - N)])
    K = np.zeros((n, n))
    K[N:, N:] = arm.stiffness
    D = np.zeros((n, n))
    D[N:, N:] = arm.damping
    sys = second_order_system(M, D, K, arm.input_matrix, np.eye(n))
    return np.asarray(sys.A), np.asarray(sys.B)


def regulator_feedback(arm) -> tuple[np.ndarray, float]:
    """``F`` (``A + B F`` Hurwitz): LQR on the arm linearised at rest at home with
    ``Q = diag(100 on the joint angles, 1 on the rest)``, ``R = I`` (the lecture gives no
    gains for FLEXARM); and the largest real part of the frozen closed-loop eigenvalues
    over theta_2 in [0, pi] (negative: stable at every configuration of the motion)."""
    N, n = arm.n_joints, arm.nq
    A, B = _linearised(arm, np.zeros(N))
    Q = np.diag(np.r_[np.full(N, 100.0), np.ones(2 * n - N)])
    K, _, _ = control.lqr(A, B, Q, np.eye(N))
    F = -np.asarray(K)
    worst = -np.inf
    for th in np.linspace(0.0, np.pi, 19):
        At, Bt = _linearised(arm, np.array([0.0, th]))
        worst = max(worst, float(np.max(np.linalg.eigvals(At + Bt @ F).real)))
    return F, worst


def nonlinear_regulation(quick: bool) -> ExperimentPart:
    """Tracking of (theta_1, y_t2) on the FLEXARM stand-in by the nonlinear regulator
    (module docstring)."""
    arm = ForearmArm()
    C_e = arm.tip_angle_matrix
    F, worst = regulator_feedback(arm)
    cases = {"pi4_pi2_2s": ((np.pi / 4, np.pi / 2), 2.0),
             "pi4_pi4_1.5s": ((np.pi / 4, np.pi / 4), 1.5)}
    out, data = {}, {}
    for key, (yf, T) in cases.items():
        prof = [rest_to_rest_bernstein(0.0, v, T, 3) for v in yf]  # degree 7
        ev = _profile_callables(prof, T)
        inv = multilink_newton_inversion(arm, C_e, *ev, (0.0, T), n_samples=512 if quick
                                         else 1024, tol=1e-11)
        xd = np.vstack([inv.q, inv.qd])
        per = inv.t[-1] - inv.t[0] + (inv.t[1] - inv.t[0])
        tt = np.r_[inv.t, inv.t[0] + per]
        ref = spline_of(tt, np.hstack([np.vstack([xd, inv.tau]),
                                       np.vstack([xd, inv.tau])[:, :1]]))

        def law(t, q, qd, ref=ref):
            r = ref(t)
            return r[2 * arm.nq:] + F @ (np.r_[q, qd] - r[: 2 * arm.nq])

        t_end = T + 1.0
        run = simulate_law(arm, law, np.zeros(2 * arm.nq), t_end, n_out=401 if quick else 801,
                           rtol=1e-9, atol=1e-12)
        y = run.q[:2] + C_e @ run.q[2:]
        yd = ev[0](run.t)
        e = np.degrees(y - yd)
        stroke = np.degrees(np.max(np.abs(yf)))
        x0_dev = np.abs(ref(0.0)[: 2 * arm.nq])
        out[key] = {
            "T_s": T, "final_rad": list(yf), "polynomial_degree": int(prof[0].c.shape[0] - 1),
            "inversion_iterations": len(inv.eom_residual) - 1,
            "inversion_residual": inv.eom_residual[-1],
            "desired_state_at_0_max": float(np.max(x0_dev)),
            "output_error_max_deg": np.max(np.abs(e), axis=1),
            "output_error_after_T_deg": np.max(np.abs(e[:, run.t >= T]), axis=1),
            "error_over_stroke": float(np.max(np.abs(e)) / stroke),
            "status": run.status,
        }
        data[key] = {"run": run, "y": y, "yd": yd, "tau": run.tau, "inv": inv}
    m = {"model": "ForearmArm (rigid upper arm, forearm mode 4.7 Hz)",
         "feedback": "LQR at home, Q = diag(100, 100, 1, 1, 1, 1), R = I",
         "frozen_max_real_eig": worst, "cases": out}
    keys = list(out)
    findings = [Finding.check(
        "nonlinear regulation of (theta_1, y_t2), 7th-order rest-to-rest polynomials to "
        "(pi/4, pi/2) in 2 s and (pi/4, pi/4) in 1.5 s: actual outputs follow the desired "
        "(error < 1 % of the stroke)",
        "; ".join(f"{k}: largest error {out[k]['output_error_max_deg'].max():.1e} deg "
                  f"({out[k]['error_over_stroke']:.0e} of the stroke), after T "
                  f"{out[k]['output_error_after_T_deg'].max():.1e} deg" for k in keys)
        + " (FLEXARM stand-in, one forearm mode; started at rest: the pre-action of the "
          "bounded solution is left to the feedback)",
        [out[k]["error_over_stroke"] < 0.01 for k in keys],
        f"{SRC}, 'End-effector trajectory tracking by nonlinear regulation — experimental "
        "results on FLEXARM'", key="nonlinear_regulation",
        reason="an output error above 1 % of the stroke",
    )]
    return ExperimentPart("nonlinear_regulation", m, findings, data)
