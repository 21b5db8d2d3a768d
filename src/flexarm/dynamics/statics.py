"""Static equilibrium under gravity with the joints held: K δ + g_δ(θ, δ) = 0.

Lecture seed, "Regulation with joint PD + feedforward": δ_d = -K⁻¹ g_δ(θ_d) is the linear
(small-deflection) prediction; here the full nonlinear g_δ(θ, δ) is used and solved by
Newton's method started from that prediction (Jacobian K + ∂g_δ/∂δ by central differences).
"""

from __future__ import annotations

import numpy as np

from flexarm.errors import FlexarmError, require_finite_array


def gravity_jacobian(model, q: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    """∂g/∂q (nq, nq) at public q by central differences [N m per unit q]."""
    n = model.nq
    Jg = np.empty((n, n))
    for k in range(n):
        dq = np.zeros(n)
        dq[k] = eps
        Jg[:, k] = (model.gravity_forces(q + dq) - model.gravity_forces(q - dq)) / (2 * eps)
    return 0.5 * (Jg + Jg.T)  # Hessian of U_g: symmetric


def linear_static_deflection(model, theta) -> np.ndarray:
    """Small-load prediction δ = -K⁻¹ g_δ(θ, 0) (lecture: δ_d = -K⁻¹ g_δ(θ_d))."""
    q = model.join(theta)
    g = model.gravity_forces(q)[model.n_joints :]
    if model.n_modes == 0:
        return np.zeros(0)
    return -np.linalg.solve(model.stiffness, g)


def static_deflection(model, theta, tol: float = 1e-12, max_iter: int = 50) -> np.ndarray:
    """Nonlinear δ_e with K δ_e + g_δ(θ, δ_e) = 0 at joint angles θ [rad].

    Raises :class:`FlexarmError` if Newton's method does not converge (the arm buckles
    or the load is beyond the small-deflection model).
    """
    theta = require_finite_array("theta", theta)
    N = model.n_joints
    if model.n_modes == 0:
        return np.zeros(0)
    K = model.stiffness
    delta = linear_static_deflection(model, theta)
    scale = max(1.0, float(np.max(np.abs(np.diag(K)))) * 1e-12)
    for _ in range(max_iter):
        q = model.join(theta, delta)
        r = K @ delta + model.gravity_forces(q)[N:]
        if np.max(np.abs(r)) <= tol * scale * max(1.0, np.max(np.abs(K @ delta))):
            return delta
        Jg = gravity_jacobian(model, q)[N:, N:]
        step = np.linalg.solve(K + Jg, -r)
        delta = delta + step
        if not np.all(np.isfinite(delta)):
            break
        if np.max(np.abs(step)) < 1e-15 * max(1.0, np.max(np.abs(delta))):
            return delta
    q = model.join(theta, delta)
    r = K @ delta + model.gravity_forces(q)[N:]
    if np.all(np.isfinite(r)) and np.max(np.abs(r)) < 1e-8 * max(1.0, np.max(np.abs(K @ delta))):
        return delta
    raise FlexarmError(
        f"static equilibrium under gravity not found at theta={np.round(theta, 4).tolist()} rad "
        "(Newton did not converge: load too large for the small-deflection model?)"
    )
