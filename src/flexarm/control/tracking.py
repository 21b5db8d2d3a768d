"""Joint trajectory tracking by inversion (input-output linearisation from the joints).

References
----------
Lecture "Robots with flexible links: modeling and control", section "Joint trajectory
tracking" (system input-output inversion, decoupling and exact linearisation, internal
dynamics, final remarks: nominal feedforward plus local PD).
"""

from __future__ import annotations

import numpy as np

from flexarm.control.base import ControllerBase, gain_vector
from flexarm.errors import FlexarmError
from flexarm.trajectory.base import as_trajectory


def inversion_torque(model, q, qd, a) -> np.ndarray:
    """Torque that imposes the joint acceleration ``a`` [rad/s^2] at state (q, qd).

    ``tau = (M_tt - M_td M_dd^-1 M_td^T) a + c_t + g_t - M_td M_dd^-1 (c_d + g_d + K d + D d_dot)``
    (lecture, "Joint trajectory tracking"); ``q``, ``qd`` are full generalised coordinates
    (joints then modes). Returns joint torques [N m].
    """
    N = int(model.n_joints)
    M = np.asarray(model.mass_matrix(q), dtype=float)
    c = np.asarray(model.bias_forces(q, qd), dtype=float)
    g = np.asarray(model.gravity_forces(q), dtype=float)
    Mtt, Mtd, Mdd = M[:N, :N], M[:N, N:], M[N:, N:]
    if M.shape[0] == N:
        return Mtt @ a + c + g
    d, dd = q[N:], qd[N:]
    K = np.asarray(model.stiffness, dtype=float)
    D = np.asarray(model.damping, dtype=float)
    X = np.linalg.solve(Mdd, np.c_[Mtd.T, c[N:] + g[N:] + K @ d + D @ dd])
    S = Mtt - Mtd @ X[:, :N]
    return S @ a + c[:N] + g[:N] - Mtd @ X[:, N]


class JointTrackingController(ControllerBase):
    """Feedback-linearising joint trajectory tracker (full-state torque control).

    ``tau = inversion_torque(q, qd, a)``, ``a = theta_dd_d + K_D (theta_d_dot - theta_dot)
    + K_P (theta_d - theta)``, giving ``theta_dd = a`` and an exponentially stable joint error
    (the link deflections follow the stable internal dynamics).

    Parameters
    ----------
    model : multi-link model (``flexarm.dynamics``).
    reference : joint Trajectory (rad) — needs position, velocity and acceleration.
    kp, kd : scalar or (N,)
        Error-dynamics gains [1/s^2] and [1/s] (lecture example: K_P = (1, 4), K_D = (2, 4)).
    sensor : str
        Full state reading ``x = [q, q_dot]`` (default ``"state"``,
        :class:`flexarm.sim.sensors.StateSensor`).

    Output: joint torques [N m].
    """

    def __init__(self, model, reference, kp, kd, sensor: str = "state") -> None:
        self.model = model
        self.reference = as_trajectory(reference)
        self.N = int(model.n_joints)
        self.nq = int(model.nq)
        if self.reference.n != self.N:
            raise FlexarmError(f"joint reference has {self.reference.n} joints, the model {self.N}")
        self.kp = gain_vector("kp", kp, self.N)
        self.kd = gain_vector("kd", kd, self.N)
        self.sensor = sensor

    def step(self, t, measurement):
        x = self.read(measurement, self.sensor).reshape(-1)
        if x.size != 2 * self.nq:
            raise FlexarmError(f"state reading has {x.size} entries, expected {2 * self.nq}")
        q, qd = x[: self.nq], x[self.nq:]
        th_d, thd_d, thdd_d = self.reference.sample(float(t))
        a = thdd_d + self.kd * (thd_d - qd[: self.N]) + self.kp * (th_d - q[: self.N])
        return inversion_torque(self.model, q, qd, a)
