"""A planar two-link arm with a rigid upper arm and a flexible forearm (one clamped mode).

A simplified stand-in for the lecture's two-link FLEXARM (horizontal plane, no gravity)
written out by hand, with the interface of :class:`flexarm.dynamics.arm.ArmModel`
(``n_joints``, ``n_modes``, ``nq``, ``mass_matrix``, ``bias_forces``, ``gravity_forces``,
``stiffness``, ``damping``, ``joint_viscous``, ``input_matrix``, ``generalized_forces``,
``forward_dynamics``, ``energy``, ``split``/``join``, ``tip_angle_matrix``,
``create_data``), so the algorithms written for the assumed-modes model (e.g.
:func:`flexarm.inversion.frequency_multilink.multilink_frequency_inversion`) run on it unchanged.

References
----------
Lecture "Robots with flexible links: modeling and control" (seeds/002), "Rest-to-rest
motion — numerical results on FLEXARM" and "Inversion in the frequency domain —
application to the two-link FLEXARM".
"""

from __future__ import annotations

import numpy as np

from flexarm.errors import FlexarmError, require_finite_array


class ForearmArm:
    """Planar two-link arm, rigid upper arm and flexible forearm with one clamped mode.

    ``q = (theta_1, theta_2, delta)``, ``theta_2`` relative. The forearm deflection is
    ``w(x, t) = phi(x) delta(t)`` with the first clamped-free Euler-Bernoulli mode
    (``rho int phi^2 = 1``, stiffness ``omega^2``). Kinetic energy (small deflection: the
    ``delta^2`` term of the forearm inertia is neglected)::

        M11 = A1 + 2 h + I2,  M12 = h + I2,  M22 = I2,
        M13 = l1 v cos(theta_2) + w,  M23 = w,  M33 = 1,
        h = l1 (d2 cos(theta_2) - v delta sin(theta_2))

    with ``A1 = I1 + (m2 + m_h2) l1^2``, ``I2 = rho l2^3 / 3 + J_h2``, ``d2 = rho l2^2 / 2``,
    ``v = rho int phi``, ``w = rho int x phi``.

    Parameters
    ----------
    l1 : float
        Upper-arm length [m].
    I1 : float
        Upper-arm inertia about joint 1, motor included [kg m^2].
    m_h2, J_h2 : float
        Elbow motor mass [kg] and hub inertia [kg m^2].
    l2, rho2, EI2 : float
        Forearm length [m], linear density [kg/m], bending stiffness [N m^2].
    zeta : float
        Modal damping ratio of the forearm mode.
    """

    n_joints = 2
    n_modes = 1
    nq = 3

    def __init__(self, l1=0.3, I1=0.2, m_h2=1.0, J_h2=0.005, l2=0.7, rho2=1.0, EI2=17.0,
                 zeta=0.0):
        from flexarm.link import LinkParameters, link_modes

        self.l1, self.l2 = float(l1), float(l2)
        m = link_modes(LinkParameters(length=l2, rho=rho2, EI=EI2, clamped=True), n=1)
        self.modes = m
        x = np.linspace(0.0, l2, 2001)
        phi = m.phi(x)[0]
        wq = np.full(x.size, x[1] - x[0])
        wq[0] = wq[-1] = 0.5 * wq[0]
        self.v = float(rho2 * np.sum(wq * phi))
        self.w = float(rho2 * np.sum(wq * x * phi))
        self.phi_tip = float(m.phiL[0])
        self.omega = float(m.omega[0])
        m2 = rho2 * l2
        self.A1 = float(I1 + (m2 + m_h2) * l1**2)
        self.I2 = float(rho2 * l2**3 / 3.0 + J_h2)
        self.d2 = float(rho2 * l2**2 / 2.0)
        self.L = self.l1 * self.v
        self.stiffness = np.array([[self.omega**2]])
        self.damping = np.array([[2.0 * zeta * self.omega]])
        self.joint_viscous = np.zeros(2)
        self.input_matrix = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])

    def create_data(self) -> None:
        """No evaluation workspace: the closed-form terms allocate their results."""
        return None

    @property
    def tip_angle_matrix(self) -> np.ndarray:
        """``C_e`` of the tip angles ``y = theta + C_e delta`` (``phi(l2)/l2`` on joint 2)."""
        return np.array([[0.0], [self.phi_tip / self.l2]])

    def split(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(θ, δ) parts of q."""
        return q[:2], q[2:]

    def join(self, theta, delta=None) -> np.ndarray:
        """q from joint angles θ [rad] and the modal coordinate δ (zero if None)."""
        theta = require_finite_array("theta", theta)
        if theta.shape != (2,):
            raise FlexarmError(f"theta must have 2 joint angles, got {theta.shape}")
        d = np.zeros(1) if delta is None else require_finite_array("delta", delta).reshape(1)
        return np.concatenate([theta, d])

    def mass_matrix(self, q, data=None) -> np.ndarray:
        """``M(q)`` [kg m^2 and modal units]."""
        th2, dl = q[1], q[2]
        c2, s2 = np.cos(th2), np.sin(th2)
        h = self.l1 * (self.d2 * c2 - self.v * dl * s2)
        m13 = self.L * c2 + self.w
        return np.array(
            [
                [self.A1 + 2 * h + self.I2, h + self.I2, m13],
                [h + self.I2, self.I2, self.w],
                [m13, self.w, 1.0],
            ]
        )

    def _dM(self, q):
        th2, dl = q[1], q[2]
        c2, s2 = np.cos(th2), np.sin(th2)
        h2 = -self.l1 * (self.d2 * s2 + self.v * dl * c2)
        hd = -self.l1 * self.v * s2
        d_th2 = np.array([[2 * h2, h2, -self.L * s2], [h2, 0, 0], [-self.L * s2, 0, 0]])
        d_dl = np.array([[2 * hd, hd, 0], [hd, 0, 0], [0, 0, 0]])
        return [np.zeros((3, 3)), d_th2, d_dl]

    def bias_forces(self, q, qd, data=None) -> np.ndarray:
        """Coriolis/centrifugal ``c(q, q')`` from the Christoffel symbols [N m]."""
        dM = self._dM(q)
        qd = np.asarray(qd, dtype=float)
        Mdot = sum(dM[k] * qd[k] for k in range(3))
        return Mdot @ qd - 0.5 * np.array([qd @ dM[i] @ qd for i in range(3)])

    def gravity_forces(self, q, data=None) -> np.ndarray:
        """Zero: the arm moves in the horizontal plane."""
        return np.zeros(3)

    def generalized_forces(self, q, qd, data=None) -> np.ndarray:
        """All non-inertial terms ``h = c + g + [0; D delta' + K delta]`` (3,)."""
        h = self.bias_forces(q, qd) + self.gravity_forces(q)
        h[2] += self.stiffness[0, 0] * q[2] + self.damping[0, 0] * qd[2]
        return h

    def forward_dynamics(self, q, qd, tau, data=None) -> np.ndarray:
        """``q''`` for joint torques ``tau`` [N m]."""
        K = np.zeros(3)
        K[2] = self.stiffness[0, 0] * q[2] + self.damping[0, 0] * qd[2]
        rhs = np.array([tau[0], tau[1], 0.0]) - self.bias_forces(q, qd) - K
        return np.linalg.solve(self.mass_matrix(q), rhs)

    def energy(self, q, qd, data=None) -> dict[str, float]:
        """Kinetic and elastic energy [J] (no gravity in the horizontal plane)."""
        qd = np.asarray(qd, dtype=float)
        T = 0.5 * qd @ self.mass_matrix(q) @ qd
        Ue = 0.5 * self.stiffness[0, 0] * float(q[2]) ** 2
        return {"kinetic": float(T), "gravity": 0.0, "elastic": float(Ue),
                "total": float(T + Ue)}
