"""Geometric stiffness of the assumed-modes arm (axial shortening of the links).

- energy consistency: the held-joint stiffness used by ``modes``/``linearize`` is the
  Hessian of the potential U_g + ½ δᵀKδ computed from the energy alone;
- centrifugal stiffening of a spinning cantilever (Southwell): ω² = ω₀² + 1.193 Ω² for
  bending out of the plane of rotation and ω₀² + 0.193 Ω² in it (uniform beam, axis at the
  root; Meirovitch, "Principles and Techniques of Vibrations", sec. 8.14; the first
  mode's Southwell coefficient).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from flexarm.dynamics import load_model
from flexarm.dynamics.linearize import _matrices
from flexarm.robot import load_robot, parse_robot


def test_linearised_stiffness_is_the_hessian_of_the_potential():
    model = load_model("gifu-3dof")
    th = np.array([0.4, -0.3, 1.1])
    q = model.equilibrium(th)
    N = model.n_joints

    def V(qq):
        d = qq[N:]
        return model.energy(qq, np.zeros(model.nq))["gravity"] + 0.5 * d @ model.stiffness @ d

    n = model.nq
    h = 1e-4
    H = np.zeros((n, n))
    for a in range(n):
        for b in range(a, n):
            ea = np.zeros(n)
            eb = np.zeros(n)
            ea[a] = h
            eb[b] = h
            H[a, b] = H[b, a] = (V(q + ea + eb) - V(q + ea - eb) - V(q - ea + eb)
                                 + V(q - ea - eb)) / (4 * h * h)
    _, Kt, _ = _matrices(model, q)
    scale = np.abs(Kt).max()
    assert np.allclose(Kt, H, atol=2e-6 * scale)
    # and the geometric part is really there: gravity's Hessian on the modes is not zero
    Kg = Kt[N:, N:] - model.stiffness
    assert np.abs(Kg).max() > 0.01 * np.diag(model.stiffness).min()


def _spinning_link():
    return load_model(parse_robot({"name": "spin", "gravity": False, "joints": [
        {"dh": {"alpha": 0.0}, "link": {
            "length": 1.0, "section": {"shape": "raw", "rhoA": 1.0, "EI_in": 1.0,
                                       "EI_out": 1.0},
            "modes": {"in_plane": 4, "out_of_plane": 4, "torsion": 0}}}]}))


def _spinning_frequencies(model, Omega):
    """Frequencies [rad/s] of the modes about the steady spin θ̇ = Ω (joint rate held):
    M_δδ δ̈ + ∂h/∂δ̇ δ̇ + ∂h/∂δ δ = 0 with h = c + g + Kδ by central differences."""
    n, N = model.nq, model.n_joints
    q0 = np.zeros(n)
    qd0 = np.zeros(n)
    qd0[0] = Omega

    def h(q, qd):
        return (model.bias_forces(q, qd) + model.gravity_forces(q))[N:] + model.stiffness @ q[N:]

    eps = 1e-6
    m = n - N
    Kq = np.zeros((m, m))
    Cq = np.zeros((m, m))
    for k in range(m):
        dq = np.zeros(n)
        dq[N + k] = eps
        Kq[:, k] = (h(q0 + dq, qd0) - h(q0 - dq, qd0)) / (2 * eps)
        Cq[:, k] = (h(q0, qd0 + dq) - h(q0, qd0 - dq)) / (2 * eps)
    M = model.mass_matrix(q0)[N:, N:]
    A = np.block([[np.zeros((m, m)), np.eye(m)], [-np.linalg.solve(M, Kq),
                                                  -np.linalg.solve(M, Cq)]])
    lam = np.linalg.eigvals(A)
    assert np.all(np.abs(lam.real) < 1e-6 * np.abs(lam).max())  # conservative, gyroscopic
    return np.sort(np.abs(lam.imag[lam.imag > 0]))


def test_centrifugal_stiffening_of_a_spinning_cantilever():
    model = _spinning_link()
    w0 = 1.875104**2  # EI = rhoA = L = 1
    Omega = 2.0
    w = _spinning_frequencies(model, Omega)
    w_static = _spinning_frequencies(model, 0.0)
    assert w_static[0] == pytest.approx(w0, rel=1e-6)
    # the two lowest: in-plane (chordwise) 0.193, out-of-plane (flapwise) 1.193
    chord, flap = w[0], w[1]
    assert (chord**2 - w0**2) / Omega**2 == pytest.approx(0.193, abs=0.01)
    assert (flap**2 - w0**2) / Omega**2 == pytest.approx(1.193, abs=0.01)
    assert math.isclose(flap**2 - chord**2, Omega**2, rel_tol=0.02)


def _nearly_locked_planar(gravity: bool):
    """planar-2link with a 1e6 kg m² rotor on each joint: the joints all but locked (the
    rotor adds to the joint's own inertia only), so the links vibrate as on held joints."""
    d = load_robot("planar-2link").model_dump()
    for j in d["joints"]:
        j["motor"]["rotor_inertia"] = 1e6
    if not gravity:
        d["gravity"] = False
    return load_model(parse_robot(d))


def _simulated_first_frequency(model, theta) -> float:
    """First locked frequency [Hz] measured on the compiled default integration: released
    at the equilibrium of θ with a 1 mm-tip-scale deflection along the first held mode,
    torques held at their rest values; the mode's coordinate φ₁ᵀ M δ crosses zero every
    half period (crossings linearly interpolated)."""
    from flexarm.sim.simulator import ArmSimulator

    N = model.n_joints
    modes = model.modal_analysis(theta)
    phi = modes.shapes[:, 0]
    q_e = model.equilibrium(theta)
    q0 = q_e + 1e-3 * phi / np.max(np.abs(phi[N:]))
    sim = ArmSimulator(model)
    sim.reset(np.concatenate([q0, np.zeros(model.nq)]))
    dt = 0.01
    S = int(round(8.0 / modes.frequencies_hz[0] / dt))
    log = sim.run(np.tile(model.rest_input(q_e), (S, 1)), dt)
    assert np.max(np.abs(log.theta - theta)) < 1e-4  # the joints stayed put
    M = model.mass_matrix(q_e)[N:, N:]
    eta = (log.q[:, N:] - q_e[N:]) @ M @ phi[N:]
    k = np.flatnonzero(np.sign(eta[:-1]) != np.sign(eta[1:]))
    t = (k + eta[k] / (eta[k] - eta[k + 1])) * dt
    return 0.5 / np.mean(np.diff(t))


def test_gravity_stiffening_is_in_the_compiled_dynamics():
    """planar-2link's first locked frequency measured in time on the compiled stepper:
    hanging 1.323 Hz (the independent geometrically exact reference; 1.178 Hz without
    gravity), standing up the FE frame's value; gravity moves it by 12-14 %, 50x the
    tolerance."""
    from flexarm.fem import reference_modes

    hang = np.array([-math.pi / 2, 0.0])
    stand = np.array([math.pi / 2, 0.0])
    f_hang = _simulated_first_frequency(_nearly_locked_planar(True), hang)
    f_stand = _simulated_first_frequency(_nearly_locked_planar(True), stand)
    f_none = _simulated_first_frequency(_nearly_locked_planar(False), hang)
    assert f_hang == pytest.approx(1.323, rel=2.5e-3)
    assert f_none == pytest.approx(1.178, rel=2.5e-3)
    fe_stand = reference_modes("planar-2link", stand, 24).frequencies_hz[0]
    assert f_stand == pytest.approx(fe_stand, rel=2.5e-3)
    assert f_hang / f_none - 1 > 0.1 and 1 - f_stand / f_none > 0.1
