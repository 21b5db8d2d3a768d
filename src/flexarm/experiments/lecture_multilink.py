"""The lecture's iterated frequency-domain inversion on flexarm's assumed-modes two-link arm.

:func:`multilink_iteration_preset` inverts both tip angles of the planar-2link-horizontal
arm (the lecture's two bending modes per link: :func:`lecture_arm`) for the lecture's two
90 deg motions ("Inversion in the frequency domain — application to the two-link
FLEXARM"), by the Newton iteration that re-linearises the equations along the current
trajectory (:func:`flexarm.inversion.frequency_newton.multilink_newton_inversion`) and by
the frozen-inertia iteration
(:func:`flexarm.inversion.frequency_multilink.multilink_frequency_inversion`), and
measures how far faster motions can go (amplitude continuation).
"""

from __future__ import annotations

import numpy as np

from flexarm.dynamics.arm import ArmModel
from flexarm.experiments.lecture_two_link import _log_linear, _run_record, lecture_motions
from flexarm.experiments.result import ExperimentPart, Finding
from flexarm.inversion.frequency_multilink import multilink_frequency_inversion
from flexarm.inversion.frequency_newton import multilink_newton_inversion
from flexarm.lti import second_order_system
from flexarm.robot.description import load_robot

SRC = "lecture seeds/002"
LECTURE_MODES = 2
"""The lecture's two-link examples: "two bending modes for each link"."""
ADDED_DAMPING = 0.05
"""Modal damping added for the frequency-domain inversion: the undamped arm's tip outputs
have zeros on the imaginary axis (``r(omega)`` would have poles on the frequency axis)."""
TIME_SCALE = 8.0
"""Transfer time of the 90 deg motions [s]: the lecture's own time scale for this arm (its
joint-tracking example moves 45 deg in T = 8 s; the lecture gives no T for the inversion
slide). The first period of the arm is 2.1 s (0.48 Hz)."""


def lecture_arm(name: str, modes: int | None = LECTURE_MODES, damping: float | None = None):
    """The preset ``name`` with ``modes`` bending modes per link in the plane (None: the
    preset's) and modal damping ``damping`` (None: the preset's), as an
    :class:`~flexarm.dynamics.ArmModel`."""
    desc = load_robot(name)
    joints = []
    for j in desc.joints:
        upd = {}
        if modes is not None:
            upd["modes"] = j.link.modes.model_copy(update={"in_plane": int(modes)})
        if damping is not None:
            upd["damping"] = float(damping)
        joints.append(j.model_copy(update={"link": j.link.model_copy(update=upd)}))
    return ArmModel(desc.model_copy(update={"joints": joints}))


def linear_tip_zeros(model, C_e) -> np.ndarray:
    """Transmission zeros [1/s] of the model linearised at rest at home (joint angles 0),
    tip-angle outputs ``theta + C_e delta``, sorted by magnitude."""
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


def embedding_period(zeros, T: float, decay: float = 1e-3) -> float:
    """Period [s] that embeds a ``T``-second motion with room for the pre- and
    post-actions: ``T + 2 ln(1/decay) / sigma``, ``sigma`` the slowest decay rate
    ``min |Re z|`` of the tip zeros (the inverse's transients), rounded up to 1 s."""
    sigma = float(np.min(np.abs(np.real(zeros))))
    return float(np.ceil(T + 2.0 * np.log(1.0 / decay) / sigma))


def _tip_deflection_deg(model, it) -> np.ndarray:
    """Largest deflection angle ``w_i(l_i)/l_i`` of each link's tip over the period [deg]."""
    N = model.n_joints
    return np.degrees(np.max(np.abs(model.tip_angle_matrix @ it.q[N:]), axis=1))


def fast_motion_limit(model, T: float = 2.0, amplitudes=(10, 20, 30, 40, 50, 60, 70, 80, 90),
                      n_samples: int = 512, period: float = 20.0) -> dict:
    """Continuation in the amplitude of the bang-bang motion in ``T`` s by the Newton
    iteration (each amplitude starts from the previous solution, scaled): the largest
    amplitude with a solution and the tip deflections it needs; and the frozen iteration
    at 10 and 90 deg."""
    C_e = model.tip_angle_matrix
    reached, defl, prev = 0.0, [0.0, 0.0], None
    for a in amplitudes:
        ev = lecture_motions(T, a / 90.0)["bang_bang"]
        guess = None if prev is None else prev[1] * (a / prev[0])
        it = multilink_newton_inversion(model, C_e, *ev, (0.0, T), period=period,
                                        n_samples=n_samples, tol=1e-9, delta0=guess)
        if not it.converged:
            break
        reached, defl, prev = float(a), list(_tip_deflection_deg(model, it)), (a, it.q[2:])
    frozen = {}
    for a in (10, 90):
        ev = lecture_motions(T, a / 90.0)["bang_bang"]
        itf = multilink_frequency_inversion(model, C_e, *ev, (0.0, T), period=period,
                                            n_samples=n_samples, max_iter=12, tol=1e-9)
        frozen[f"frozen_{a}deg"] = _run_record(itf)
    return {"T_s": T, "amplitudes_tried_deg": list(amplitudes),
            "newton_largest_amplitude_deg": reached,
            "tip_deflection_at_largest_deg": defl, **frozen}


def multilink_iteration_preset(quick: bool) -> ExperimentPart:
    """The lecture's 90 deg motions on the assumed-modes two-link arm (module docstring)."""
    name = "planar-2link-horizontal"
    undamped = lecture_arm(name)
    model = lecture_arm(name, damping=ADDED_DAMPING)
    C_e = model.tip_angle_matrix
    zeros = linear_tip_zeros(model, C_e)
    T = TIME_SCALE
    period = embedding_period(zeros, T)
    n = 512 if quick else 1024
    motions = lecture_motions(T)
    newton, its = {}, {}
    for k, ev in motions.items():
        it = multilink_newton_inversion(model, C_e, *ev, (0.0, T), period=period, n_samples=n,
                                        tol=1e-10)
        newton[k] = {**_run_record(it), "gmres_iterations": list(it.linear_iterations),
                     "tip_deflection_deg": _tip_deflection_deg(model, it)}
        its[k] = it
    itf = multilink_frequency_inversion(model, C_e, *motions["bang_bang"], (0.0, T),
                                        period=period, n_samples=n, max_iter=60, tol=1e-9)
    frozen = _run_record(itf)
    tau_diff = float(np.max(np.abs(itf.tau - its["bang_bang"].tau))
                     / np.max(np.abs(its["bang_bang"].tau)))
    fast = fast_motion_limit(model, amplitudes=(10, 30, 50, 70, 90) if quick else
                             tuple(range(10, 91, 10)))
    m = {
        "robot": name, "modes_per_link": LECTURE_MODES, "added_damping": ADDED_DAMPING,
        "tip_zeros_undamped": linear_tip_zeros(undamped, undamped.tip_angle_matrix),
        "tip_zeros": zeros, "T_s": T, "period_s": period, "n_samples": n,
        "newton": newton, "frozen_bang_bang": frozen,
        "frozen_vs_newton_torque_rel": tau_diff, "fast": fast,
    }
    parts = [newton["bang_bang"]["converged"], newton["sinusoidal"]["converged"],
             frozen["converged"] and _log_linear(frozen["eom_residual"]),
             fast["newton_largest_amplitude_deg"] >= 90.0]
    nb, ns = newton["bang_bang"], newton["sinusoidal"]
    ours = (
        f"{name}, {LECTURE_MODES} modes per link, zeta = {ADDED_DAMPING} added, T = {T:g} s: "
        f"Newton (re-linearised along the trajectory) bang-bang (90, 90) "
        f"{nb['eom_residual'][0]:.1e} -> {nb['eom_residual'][-1]:.1e} N m in "
        f"{nb['iterations'] - 1} steps, sinusoidal (90, -90) {ns['eom_residual'][0]:.1e} -> "
        f"{ns['eom_residual'][-1]:.1e} in {ns['iterations'] - 1}; frozen-inertia iteration "
        f"(bang-bang) {frozen['eom_residual'][0]:.1e} -> {frozen['eom_residual'][-1]:.1e} in "
        f"{frozen['iterations']} iterations, ratio {frozen['rate']:.2f}, torque within "
        f"{tau_diff:.0e} of Newton's. In T = {fast['T_s']:g} s (the arm's first period): "
        f"Newton reaches {fast['newton_largest_amplitude_deg']:.0f} deg, where link 1's tip "
        f"deflects {fast['tip_deflection_at_largest_deg'][0]:.0f} deg from its chord; the "
        f"frozen iteration at 90 deg: {fast['frozen_90deg']['eom_residual'][0]:.1e} -> "
        f"{fast['frozen_90deg']['eom_residual'][-1]:.1e} N m"
    )
    findings = [Finding.check(
        "iterated linear approximations along the nominal trajectory (from the rigid motion) "
        "converge for the 90 deg motions of a two-link arm with two flexible links: "
        "bang-bang (90, 90) and sinusoidal (90, -90) deg; the lecture's (frozen) iteration "
        "exponentially; also in the arm's first period (T = 2 s)",
        ours, parts, f"{SRC}, 'Inversion in the frequency domain — remarks', 'application "
        "to the two-link FLEXARM'", key="multilink_iteration_preset",
        reason="not converged: " + ", ".join(
            k for k, p in zip(("Newton bang-bang", "Newton sinusoidal", "frozen bang-bang",
                               f"Newton in T = {fast['T_s']:g} s beyond "
                               f"{fast['newton_largest_amplitude_deg']:.0f} deg"),
                              parts) if not p),
    )]
    return ExperimentPart("multilink_iteration_preset", m, findings,
                          {"its": its, "frozen": itf, "fast": fast})
