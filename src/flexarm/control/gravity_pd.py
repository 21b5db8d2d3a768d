"""Regulation under gravity by joint PD + gravity feedforward, and its gain condition.

References
----------
Lecture "Robots with flexible links: modeling and control", section "Regulation with joint
PD + feedforward" (theorem, sketch of analysis, numerical results); A. De Luca and
B. Siciliano, "Regulation of flexible arms under gravity", IEEE T-RA 9(4), 1993.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexarm.control.base import ControllerBase, VelocityEstimator, gain_vector
from flexarm.dynamics.statics import gravity_jacobian, linear_static_deflection
from flexarm.errors import FlexarmError, require_finite_array, require_positive


def desired_deflection(model, theta_d, linear: bool = False) -> np.ndarray:
    """Steady link deflection at ``theta_d``: ``delta_d = -K^-1 g_delta(theta_d)``.

    ``linear=False`` (default) solves the nonlinear equilibrium
    ``K delta + g_delta(theta_d, delta) = 0`` (``model.static_deflection``); ``linear=True``
    uses ``g_delta(theta_d, 0)`` as in the lecture's formula
    (:func:`flexarm.dynamics.statics.linear_static_deflection`). Modal coordinates [model
    units].
    """
    theta_d = np.asarray(theta_d, dtype=float)
    if linear:
        return linear_static_deflection(model, theta_d)
    return np.asarray(model.static_deflection(theta_d), dtype=float)


class PDGravityRegulator(ControllerBase):
    """``tau = K_P (theta_d - theta) - K_D theta_dot + g_theta(theta_d, delta_d)``.

    Parameters
    ----------
    model : multi-link model (``flexarm.dynamics``)
        Used once, at construction, for the feedforward ``g_theta(theta_d, delta_d)``.
    theta_d : (N,) desired joint angles [rad].
    kp, kd : scalar or (N,)
        Joint stiffness [N m/rad] and damping [N m s/rad] gains (diagonal).
    position_sensor : str
        Joint angle reading (default ``"encoder"``).
    velocity_sensor : str or None
        Joint rate reading (``"tacho"``); None: backward difference of the positions.
    linear_deflection : bool
        Use the linear formula for ``delta_d`` (see :func:`desired_deflection`).

    Notes
    -----
    Only joint quantities are fed back (partial state feedback). By the lecture's theorem
    the equilibrium ``(theta_d, delta_d, 0, 0)`` is globally asymptotically stable if
    ``lambda_min(diag(K_P, K)) > alpha >= ||dg/dq||`` — see :func:`check_regulation_gains`.
    Output: joint torques [N m].
    """

    def __init__(self, model, theta_d, kp, kd, position_sensor: str = "encoder",
                 velocity_sensor: str | None = "tacho", linear_deflection: bool = False) -> None:
        n = int(model.n_joints)
        self.theta_d = require_finite_array("theta_d", theta_d).reshape(-1)
        if self.theta_d.shape != (n,):
            raise FlexarmError(f"theta_d must have {n} joint angles, got {self.theta_d.size}")
        self.kp = gain_vector("kp", kp, n)
        self.kd = gain_vector("kd", kd, n)
        if np.any(self.kp <= 0) or np.any(self.kd <= 0):
            raise FlexarmError("kp and kd must be positive (the theorem needs K_P, K_D > 0)")
        self.delta_d = desired_deflection(model, self.theta_d, linear=linear_deflection)
        g = np.asarray(model.gravity_forces(np.r_[self.theta_d, self.delta_d]), dtype=float)
        self.g_ff = g[:n]
        self.position_sensor = position_sensor
        self.velocity_sensor = velocity_sensor
        self._vel = VelocityEstimator()

    def reset(self) -> None:
        self._vel.reset()

    def step(self, t, measurement):
        th = self.read(measurement, self.position_sensor)
        if self.velocity_sensor is None:
            thd = self._vel.update(float(t), th)
        else:
            thd = self.read(measurement, self.velocity_sensor)
        return self.kp * (self.theta_d - th) - self.kd * thd + self.g_ff


@dataclass(frozen=True)
class GravityBound:
    """Result of :func:`gravity_gradient_bound`.

    alpha0 : max ||dg/dq|| over the sampled joint space at delta = 0 [N m/rad].
    alpha1 : max rate of growth of ||dg/dq|| with ||delta|| [N m/rad per modal unit].
    delta_max : bound on ||delta|| used [modal units].
    alpha : alpha0 + alpha1 * delta_max.
    u_max : elastic energy bound U_e,max used [J].
    """

    alpha0: float
    alpha1: float
    delta_max: float
    alpha: float
    u_max: float


def gravity_gradient_bound(model, n_samples: int = 200, seed: int = 0, u_max: float | None = None,
                           theta_low=None, theta_high=None, energy_margin: float = 4.0,
                           use_lambda_min: bool = False,
                           small_deformation: bool = False) -> GravityBound:
    """Estimate ``alpha >= ||dg/dq||`` over the workspace by sampling (lecture's bound).

    ``||dg/dq|| <= alpha0 + alpha1 ||delta|| <= alpha0 + alpha1 sqrt(2 U_e,max / lambda_max(K))``.

    Parameters
    ----------
    model : multi-link model.
    n_samples : int
        Joint configurations drawn uniformly in ``[theta_low, theta_high]`` (default
        ``[-pi, pi]`` for each joint) from ``numpy.random.default_rng(seed)``.
    u_max : float, optional
        Elastic energy bound U_e,max [J]. Default: ``energy_margin`` times the largest static
        elastic energy ``0.5 delta_e^T K delta_e`` found over the samples.
    use_lambda_min : bool
        The lecture writes ``lambda_max(K)``; the strict implication
        ``0.5 delta^T K delta <= U => ||delta||^2 <= 2 U / lambda_min(K)`` needs
        ``lambda_min``. True uses the strict (larger) bound.
    small_deformation : bool
        The lecture's model ("Some model simplifications": small deformations imply
        ``g_delta = g_delta(theta)``): leave out the ``delta delta`` block of ``dg/dq``,
        the geometric stiffness of gravity (axial loads acting on the axial shortening),
        which the full model carries. False: the full Jacobian.

    Notes
    -----
    The 2-norm (largest singular value) of the finite-difference gravity Jacobian
    (:func:`flexarm.dynamics.statics.gravity_jacobian`, the symmetric Hessian of U_g) is
    used.
    ``alpha1`` is estimated as the largest ``(||dg/dq(theta, delta)|| - ||dg/dq(theta, 0)||)
    / ||delta||`` over random deflections of norm ``delta_max``.
    """
    n_samples = int(require_positive("n_samples", n_samples))
    rng = np.random.default_rng(seed)
    N, M = int(model.n_joints), int(model.n_modes)
    lo = np.full(N, -np.pi) if theta_low is None else np.asarray(theta_low, float)
    hi = np.full(N, np.pi) if theta_high is None else np.asarray(theta_high, float)
    K = np.asarray(model.stiffness, dtype=float)
    lam = np.linalg.eigvalsh(0.5 * (K + K.T))
    thetas = rng.uniform(lo, hi, size=(n_samples, N))
    if u_max is None:
        energies = []
        for th in thetas[: min(n_samples, 50)]:
            de = np.asarray(model.static_deflection(th), dtype=float)
            energies.append(0.5 * de @ K @ de)
        u_max = energy_margin * max(max(energies), 1e-300)
    u_max = float(u_max)
    delta_max = float(np.sqrt(2 * u_max / (lam.min() if use_lambda_min else lam.max())))
    a0 = 0.0
    a1 = 0.0
    def jac(q):
        G = gravity_jacobian(model, q)
        if small_deformation:
            G[N:, N:] = 0.0
        return G

    for th in thetas:
        n0 = np.linalg.norm(jac(np.r_[th, np.zeros(M)]), 2)
        a0 = max(a0, n0)
        if M and delta_max > 0:
            d = rng.standard_normal(M)
            d *= delta_max / np.linalg.norm(d)
            n1 = np.linalg.norm(jac(np.r_[th, d]), 2)
            a1 = max(a1, (n1 - n0) / delta_max)
    return GravityBound(alpha0=a0, alpha1=a1, delta_max=delta_max, alpha=a0 + a1 * delta_max,
                        u_max=u_max)


def check_regulation_gains(model, kp, alpha: float) -> tuple[bool, float]:
    """The theorem's condition ``lambda_min(diag(K_P, K)) > alpha``.

    Returns ``(ok, lambda_min)``; ``kp`` scalar or (N,) [N m/rad].
    """
    kp = gain_vector("kp", kp, int(model.n_joints))
    K = np.asarray(model.stiffness, dtype=float)
    lam = float(min(kp.min(), np.linalg.eigvalsh(0.5 * (K + K.T)).min()))
    return lam > float(alpha), lam
