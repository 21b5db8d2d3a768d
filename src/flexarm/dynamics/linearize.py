"""Linearisation about a static equilibrium and modal analysis of the linearised arm.

About (θ_e, δ_e, 0, 0) with the equilibrium joint torque τ_e = g_θ(θ_e, δ_e), the
deviations x = (Δq, Δq̇) obey (c is quadratic in q̇, so it drops out)

    M_e Δq̈ + (D̄ + B Kv Bᵀ) Δq̇ + (K̄ + ∂g/∂q) Δq = B Δτ  (or B Kv Δu with the servo),

K̄ = blockdiag(0, K), D̄ = blockdiag(F_v + F_c / v_s, D) (the regularised Coulomb friction
F_c tanh(θ̇ / v_s) is, about rest, the viscous term of its slope F_c / v_s: small motions of
a joint with Coulomb friction are those of a joint held by it, as in the simulation); a PI
velocity loop adds Ki (Δψ − Δθ) with
the amplifier integrators Δψ̇ = Δu as states. Lecture seed, "Dynamic model: planar robots
with multiple flexible links" and "Regulation with joint PD + feedforward" (equilibrium
δ_d). Outputs: joint angles [rad], tip position [m] (∂tip/∂q), root strains [-].
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from flexarm.dynamics.statics import gravity_jacobian
from flexarm.errors import FlexarmError

OUTPUTS = ("joints", "tip", "strain", "delta")


def _matrices(model, q):
    N = model.n_joints
    M = model.mass_matrix(q)
    Kt = gravity_jacobian(model, q)
    Kt[N:, N:] += model.stiffness
    Dt = np.zeros((model.nq, model.nq))
    Dt[N:, N:] = model.damping
    Dt[:N, :N] += np.diag(model.joint_rest_damping)
    return M, Kt, Dt


def linearize(model, theta, inputs: str | None = None, outputs=("joints", "tip", "strain"),
              delta=None) -> control.StateSpace:
    """``control.StateSpace`` of the arm linearised at the static equilibrium of θ [rad].

    Parameters
    ----------
    inputs : {"torque", "velocity"} or None
        Joint torques [N m], or velocity commands [rad/s] through the servo amplifiers
        τ = Kv (u - θ̇) (unsaturated). None: ``"velocity"`` for a servo model, else torque.
    outputs : sequence of {"joints", "tip", "strain", "delta"}
        Blocks of y in this order: joint angles (N) [rad], tip position (3) [m], root
        strains (3 per link) [-], modal coordinates (M).
    delta : array_like or None
        Modal coordinates of the operating point; None: the gravity equilibrium δ_e.

    State x = (Δq, Δq̇) in public order, followed with velocity inputs to PI servos by the
    amplifiers' integrators Δψ (N): Δτ = Kv (Δu − Δθ̇) + Ki (Δψ − Δθ), Δψ̇ = Δu;
    ``y`` are deviations from the operating point.
    """
    if inputs is None:
        inputs = "velocity" if model.actuator == "servo" else "torque"
    if inputs not in ("torque", "velocity"):
        raise FlexarmError(f"inputs must be 'torque' or 'velocity', got {inputs!r}")
    outputs = (outputs,) if isinstance(outputs, str) else tuple(outputs)
    for o in outputs:
        if o not in OUTPUTS:
            raise FlexarmError(f"unknown output {o!r} (choose from {', '.join(OUTPUTS)})")
    theta = np.asarray(theta, dtype=float)
    d = model.static_deflection(theta) if delta is None else np.asarray(delta, float)
    q = model.join(theta, d)
    n, N = model.nq, model.n_joints
    M, Kt, Dt = _matrices(model, q)
    B = model.input_matrix
    Minv = np.linalg.inv(M)
    integral = inputs == "velocity" and bool(np.any(model.data.Ki > 0))
    if inputs == "velocity":
        Kv = np.diag(model.data.Kv)
        Dt = Dt + B @ Kv @ B.T
        Bu = B @ Kv
    else:
        Bu = B
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ Kt, -Minv @ Dt]])
    Bs = np.vstack([np.zeros((n, N)), Minv @ Bu])
    if integral:
        # PI velocity loop: Δτ = Kv (Δu − Δθ̇) + Ki (Δψ − Δθ), Δψ̇ = Δu
        Ki = np.diag(model.data.Ki)
        A[n:, :n] -= Minv @ B @ Ki @ B.T
        A = np.block([[A, np.vstack([np.zeros((n, N)), Minv @ B @ Ki])],
                      [np.zeros((N, 2 * n + N))]])
        Bs = np.vstack([Bs, np.eye(N)])
    rows = []
    names = []
    for o in outputs:
        if o == "joints":
            C = np.zeros((N, n))
            C[:, :N] = np.eye(N)
            names += [f"theta{i + 1}" for i in range(N)]
        elif o == "tip":
            C = model.tip_jacobian(q)
            names += ["tip_x", "tip_y", "tip_z"]
        elif o == "strain":
            C = np.zeros((3 * model.n_links, n))
            C[:, N:] = model.strain_matrix
            names += [f"strain{j + 1}_{k}" for j in range(model.n_links)
                      for k in ("in", "out", "tors")]
        else:
            C = np.zeros((model.n_modes, n))
            C[:, N:] = np.eye(model.n_modes)
            names += [f"delta{i + 1}" for i in range(model.n_modes)]
        rows.append(np.hstack([C, np.zeros_like(C)]))
    n_x = A.shape[0]
    C = np.vstack(rows) if rows else np.zeros((0, 2 * n))
    C = np.hstack([C, np.zeros((C.shape[0], n_x - 2 * n))])
    states = [f"q{i + 1}" for i in range(n)] + [f"qd{i + 1}" for i in range(n)]
    states += [f"psi{i + 1}" for i in range(n_x - 2 * n)]
    in_names = [("tau" if inputs == "torque" else "u") + str(i + 1) for i in range(N)]
    return control.ss(A, Bs, C, np.zeros((C.shape[0], N)), states=states, inputs=in_names,
                      outputs=names)


@dataclass(frozen=True)
class ModalResult:
    """Modes of the linearised arm, sorted by frequency.

    Attributes
    ----------
    frequencies_hz : (m,) natural frequencies |λ|/2π [Hz]
    damping : (m,) damping ratios -Re λ / |λ| [-]
    shapes : (nq, m) mode shapes (public coordinates, real part, unit max entry)
    pose : (N,) joint angles [rad]; delta_e : (M,) equilibrium modal coordinates
    joints : "held" or "free"
    """

    frequencies_hz: np.ndarray
    damping: np.ndarray
    shapes: np.ndarray
    pose: np.ndarray
    delta_e: np.ndarray
    joints: str


def modal_analysis(model, theta, joints: str = "held") -> ModalResult:
    """Frequencies [Hz], damping ratios and mode shapes at the equilibrium of θ [rad].

    ``joints="held"``: joint angles fixed (what stiff joint servos holding the pose see,
    as on the paper's arm); ``"free"``: torque-free joints with the equilibrium torque
    applied (rigid-body modes appear at 0 Hz, gravity may make some unstable).
    """
    if joints not in ("held", "free"):
        raise FlexarmError(f"joints must be 'held' or 'free', got {joints!r}")
    theta = np.asarray(theta, dtype=float)
    d = model.static_deflection(theta)
    q = model.join(theta, d)
    M, Kt, Dt = _matrices(model, q)
    N = model.n_joints
    sel = np.arange(N, model.nq) if joints == "held" else np.arange(model.nq)
    Ms, Ks, Ds = (X[np.ix_(sel, sel)] for X in (M, Kt, Dt))
    m = sel.size
    if m == 0:
        z = np.zeros(0)
        return ModalResult(z, z, np.zeros((model.nq, 0)), theta, d, joints)
    Minv = np.linalg.inv(Ms)
    A = np.block([[np.zeros((m, m)), np.eye(m)], [-Minv @ Ks, -Minv @ Ds]])
    lam, V = np.linalg.eig(A)
    keep = []
    for k, lk in enumerate(lam):
        if lk.imag > 1e-9 or (abs(lk.imag) <= 1e-9 and lk.real <= 0 and not any(
                abs(lam[j] - lk) < 1e-9 * max(1.0, abs(lk)) for j in keep)):
            keep.append(k)
    keep = sorted(keep, key=lambda k: abs(lam[k]))[:m]
    lam_k = lam[keep]
    w = np.abs(lam_k)
    zeta = np.where(w > 0, -lam_k.real / np.where(w > 0, w, 1.0), 1.0)
    shapes = np.zeros((model.nq, len(keep)))
    for j, k in enumerate(keep):
        v = V[:m, k]
        v = v * np.exp(-1j * np.angle(v[np.argmax(np.abs(v))]))
        v = v.real / np.max(np.abs(v.real)) if np.max(np.abs(v.real)) > 0 else v.real
        shapes[sel, j] = v
    return ModalResult(w / (2 * np.pi), zeta, shapes, theta, d, joints)


def static_tip_deflection(model, theta) -> float:
    """|tip(θ, δ_e) - tip(θ, 0)| [m]: the static tip sag under gravity at θ."""
    theta = np.asarray(theta, dtype=float)
    d = model.static_deflection(theta)
    return float(np.linalg.norm(model.tip_position(model.join(theta, d))
                                - model.tip_position(model.join(theta))))
