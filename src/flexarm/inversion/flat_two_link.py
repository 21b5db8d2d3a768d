"""Rest-to-rest motion of a two-link arm with a flexible forearm on its flat outputs.

For :class:`flexarm.dynamics.forearm.ForearmArm` (one clamped forearm mode, state
dimension 6) the outputs ``y_1 = theta_1`` and ``y_2 = theta_2 + delta / w``
(``w = int rho x phi dx``) are flat: they have relative degrees 4 + 4 after a dynamic
extension with two integrators, and the whole state and the torques follow from ``y`` up
to its 4th derivative.

References
----------
Lecture "Robots with flexible links: modeling and control" (seeds/002), "Rest-to-rest
motion — numerical results on FLEXARM".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexarm.dynamics.forearm import ForearmArm
from flexarm.errors import FlexarmError, require_positive
from flexarm.trajectory.rest_to_rest import profile_values, rest_to_rest_bernstein

__all__ = ["ForearmRestToRest", "plan_forearm_rest_to_rest"]


@dataclass
class ForearmRestToRest:
    """Rest-to-rest plan of :class:`ForearmArm` on its flat outputs.

    Flat outputs ``y_1 = theta_1``, ``y_2 = theta_2 + delta / w``. The deflection equation
    becomes algebraic in ``delta``::

        omega^2 delta + (l1 v cos(theta_2) + w) y_1'' + w y_2'' + l1 v sin(theta_2) y_1'^2 = 0,
        theta_2 = y_2 - delta / w

    (solved by Newton at each time), so ``q`` depends on ``y`` up to its 2nd derivative,
    ``q''`` and the torques ``tau = [M q'' + c + K q]_(1,2)`` up to the 4th: relative
    degrees 4 + 4 after a dynamic extension with two integrators on the torques (state
    dimension 6 + 2 = 8). ``delta(t)`` is represented by a Chebyshev interpolant on
    ``[0, T]`` (spectrally accurate derivatives).
    """

    arm: ForearmArm
    T: float
    y0: np.ndarray
    yf: np.ndarray
    profiles: list
    delta_cheb: object

    def y(self, t, k: int = 0) -> np.ndarray:
        """Flat outputs' ``k``-th derivative, shape ``(2, len(t))``."""
        return profile_values(self.profiles, self.T, t, k)

    def delta(self, t, k: int = 0) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        f = self.delta_cheb.deriv(k) if k else self.delta_cheb
        out = f(np.clip(t, 0.0, self.T))
        out[(t < 0) | (t > self.T)] = 0.0
        return out

    def q(self, t, k: int = 0) -> np.ndarray:
        """Joint/modal trajectory ``q^(k)(t)``, shape ``(3, len(t))``."""
        Y = self.y(t, k)
        d = self.delta(t, k)
        return np.vstack([Y[0], Y[1] - d / self.arm.w, d])

    def tau(self, t) -> np.ndarray:
        """Joint torques [N m], shape ``(2, len(t))``."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        Q, Qd, Qdd = self.q(t), self.q(t, 1), self.q(t, 2)
        out = np.zeros((2, t.size))
        for j in range(t.size):
            f = self.arm.mass_matrix(Q[:, j]) @ Qdd[:, j] + self.arm.bias_forces(Q[:, j], Qd[:, j])
            out[:, j] = f[:2]
        return out

    def deflection_residual(self, t) -> float:
        """max |third equation of motion| along ``t`` (checks the Chebyshev representation)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        Q, Qd, Qdd = self.q(t), self.q(t, 1), self.q(t, 2)
        worst = 0.0
        for j in range(t.size):
            f = self.arm.mass_matrix(Q[:, j]) @ Qdd[:, j] + self.arm.bias_forces(Q[:, j], Qd[:, j])
            r = f[2] + self.arm.stiffness[0, 0] * Q[2, j] + self.arm.damping[0, 0] * Qd[2, j]
            worst = max(worst, abs(r))
        return float(worst)


def plan_forearm_rest_to_rest(
    arm: ForearmArm, y0=(0.0, 0.0), yf=(np.pi / 2, np.pi / 2), T: float = 2.0,
    n_zero: int = 5, cheb_degree: int = 120,
) -> ForearmRestToRest:
    """Rest-to-rest motion of the two-link arm on its flat outputs.

    ``y_i`` are rest-to-rest polynomials of degree ``2 n_zero + 1`` (11 for the lecture's
    ``n_zero = 5``: the torques and their first derivative are continuous), from ``y0`` to
    ``yf`` [rad] in ``T`` [s]; at rest ``delta = 0`` so ``y = (theta_1, theta_2)``.

    Requires an undamped forearm (with modal damping ``delta'`` enters the algebraic
    relation and the outputs are no longer flat in this form).

    References
    ----------
    Lecture seeds/002, "Rest-to-rest motion — numerical results on FLEXARM".
    """
    if arm.damping[0, 0] != 0.0:
        raise FlexarmError("the forearm flat outputs assume an undamped mode (zeta = 0)")
    T = require_positive("T", T)
    y0 = np.asarray(y0, dtype=float)
    yf = np.asarray(yf, dtype=float)
    profiles = [rest_to_rest_bernstein(a, b, T, n_zero) for a, b in zip(y0, yf)]
    k = arm.stiffness[0, 0]
    w, L = arm.w, arm.L

    def delta_of_t(t):
        t = np.asarray(t, dtype=float)
        y1d = profiles[0].derivative(1)(t)
        y1dd = profiles[0].derivative(2)(t)
        y2 = profiles[1](t)
        y2dd = profiles[1].derivative(2)(t)
        d = np.zeros_like(t)
        for _ in range(50):
            th2 = y2 - d / w
            G = k * d + (L * np.cos(th2) + w) * y1dd + w * y2dd + L * np.sin(th2) * y1d**2
            dG = k + (L * np.sin(th2) / w) * y1dd - (L * np.cos(th2) / w) * y1d**2
            step = G / dG
            d = d - step
            if np.max(np.abs(step)) < 1e-15:
                break
        return d

    cheb = np.polynomial.Chebyshev.interpolate(delta_of_t, cheb_degree, domain=[0.0, T])
    return ForearmRestToRest(arm=arm, T=T, y0=y0, yf=yf, profiles=profiles, delta_cheb=cheb)
