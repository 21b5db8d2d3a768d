"""The lecture's two-link items: a rigid upper arm with a flexible forearm and the
assumed-modes planar preset.

- :func:`two_link_flat` — rest-to-rest on the flat outputs of
  :class:`~flexarm.dynamics.ForearmArm` from (0, 0) to (pi/2, pi/2) in 2 s, checked on the
  nonlinear model ("Rest-to-rest motion — numerical results on FLEXARM");
- :func:`multilink_iteration` — the iterated FFT inversion (frozen inertia, the lecture's
  iteration) of the lecture's two motions, bang-bang accelerations to (90, 90) deg and
  sinusoidal accelerations to (90, -90) deg, and its convergence ("Inversion in the
  frequency domain — application to the two-link FLEXARM");
- :func:`multilink_iteration_preset` — the same motions on flexarm's assumed-modes
  planar-2link-horizontal arm (the lecture's two modes per link), by the Newton iteration
  that re-linearises along the current trajectory and by the frozen one; and the limit of
  faster motions ("Inversion in the frequency domain — remarks").
"""

from __future__ import annotations

import numpy as np

from flexarm.dynamics.forearm import ForearmArm
from flexarm.experiments.result import ExperimentPart, Finding
from flexarm.inversion.flat_two_link import plan_forearm_rest_to_rest
from flexarm.inversion.frequency_multilink import multilink_frequency_inversion
from flexarm.trajectory import CycloidalTrajectory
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


def lecture_motions(T: float, scale: float = 1.0) -> dict[str, tuple]:
    """The lecture's two motions of the FLEXARM inversion slide as ``(y, y', y'')``
    callables: bang-bang accelerations (smoothed, phases of 10 % of T) from (0, 0) to
    (90, 90) deg and sinusoidal accelerations (cycloid) from (0, 0) to (90, -90) deg, in
    ``T`` s; ``scale`` multiplies the displacements."""
    amp = scale * np.pi / 2
    prof = [bang_bang_profile(0.0, amp, T, 2, 0.1) for _ in range(2)]
    cyc = CycloidalTrajectory([0.0, 0.0], [amp, -amp], T)
    return {
        "bang_bang": _profile_callables(prof, T),
        "sinusoidal": tuple((lambda t, k=k: cyc.sample(t)[k].T) for k in range(3)),
    }


def _log_linear(residuals) -> bool:
    """Converging 'linearly in log scale': every iteration lowers the residual."""
    r = np.asarray(residuals, dtype=float)
    return bool(r.size >= 2 and np.all(np.isfinite(r)) and np.all(np.diff(np.log(r)) < 0))


def _run_record(it) -> dict:
    return {"converged": bool(it.converged), "iterations": len(it.eom_residual),
            "eom_residual": list(it.eom_residual), "torque_change": list(it.torque_change),
            "rate": it.rate, "peak_torque": np.max(np.abs(it.tau), axis=1)}


def multilink_iteration(arm, quick: bool):
    """Iterated FFT inversion (frozen inertia: the lecture's iteration) of both of the
    lecture's motions in 1.5 s on both tip angles of ``arm`` (None:
    :class:`~flexarm.dynamics.ForearmArm`, a FLEXARM stand-in: rigid upper arm, flexible
    forearm with one mode at 4.7 Hz)."""
    arm = ForearmArm() if arm is None else arm
    Tm = 1.5
    runs, its = {}, {}
    for name, ev in lecture_motions(Tm).items():
        it = multilink_frequency_inversion(arm, arm.tip_angle_matrix, *ev, (0.0, Tm),
                                           n_samples=512 if quick else 2048, max_iter=30,
                                           tol=1e-11)
        runs[name] = _run_record(it)
        its[name] = it
    m = {"T_s": Tm, "outputs": "joint 1 angle, forearm tip angle",
         "motions": "bang-bang to (90, 90) deg; sinusoidal to (90, -90) deg", **runs}
    parts = [runs[k]["converged"] and _log_linear(runs[k]["eom_residual"]) for k in runs]
    text = "; ".join(
        f"{k.replace('_', '-')}: {r['iterations']} iterations, residual "
        f"{r['eom_residual'][0]:.1e} -> {r['eom_residual'][-1]:.1e} N m, ratio {r['rate']:.1e}"
        for k, r in runs.items())
    findings = [Finding.check(
        "iterations along the nominal trajectory (from the rigid motion) converge "
        "exponentially, linear in log scale, for bang-bang (90, 90) deg and sinusoidal "
        "(90, -90) deg motions",
        text + " (FLEXARM stand-in: one forearm mode)", parts,
        f"{SRC}, 'Inversion in the frequency domain — application to the two-link FLEXARM'",
        key="multilink_iteration",
        reason="a motion whose residual did not fall at every iteration: "
               + ", ".join(k for k, p in zip(runs, parts) if not p),
    )]
    return ExperimentPart("multilink_iteration", m, findings, {"its": its})
