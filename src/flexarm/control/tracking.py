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
    hold_compensation : bool
        Sampled-data correction (default True). A zero-order hold applies the torque
        computed at ``t_k`` over ``[t_k, t_k + T)``, on average half a period late, which
        leaves a joint error proportional to T. With the correction the law is evaluated at
        the mid-interval prediction ``q + T/2 q_dot``, ``q_dot + T/2 q_ddot`` (``q_ddot`` from
        ``model.forward_dynamics`` with the uncorrected torque) and reference
        ``theta_d(t_k + T/2)``, leaving an O(T^2) error. ``T`` is taken from ``period`` or
        from the spacing of successive calls.
    period : float, optional
        Sample period [s] for the correction.

    Output: joint torques [N m].
    """

    def __init__(self, model, reference, kp, kd, sensor: str = "state",
                 hold_compensation: bool = True, period: float | None = None) -> None:
        self.model = model
        self.reference = as_trajectory(reference)
        self.N = int(model.n_joints)
        self.nq = int(model.nq)
        if self.reference.n != self.N:
            raise FlexarmError(f"joint reference has {self.reference.n} joints, the model {self.N}")
        self.kp = gain_vector("kp", kp, self.N)
        self.kd = gain_vector("kd", kd, self.N)
        self.sensor = sensor
        self.hold_compensation = bool(hold_compensation)
        self.period = period
        self._t_prev = None

    def reset(self) -> None:
        self._t_prev = None

    def _torque(self, t, q, qd):
        th_d, thd_d, thdd_d = self.reference.sample(float(t))
        a = thdd_d + self.kd * (thd_d - qd[: self.N]) + self.kp * (th_d - q[: self.N])
        return inversion_torque(self.model, q, qd, a)

    def step(self, t, measurement):
        x = self.read(measurement, self.sensor).reshape(-1)
        if x.size != 2 * self.nq:
            raise FlexarmError(f"state reading has {x.size} entries, expected {2 * self.nq}")
        q, qd = x[: self.nq], x[self.nq:]
        T = self.period
        if T is None and self._t_prev is not None:
            T = float(t) - self._t_prev
        self._t_prev = float(t)
        tau = self._torque(t, q, qd)
        if not self.hold_compensation or not T or not hasattr(self.model, "forward_dynamics"):
            return tau
        qdd = np.asarray(self.model.forward_dynamics(q, qd, tau), dtype=float)
        h = 0.5 * T
        return self._torque(float(t) + h, q + h * qd + 0.5 * h * h * qdd, qd + h * qdd)


class NominalJointFeedforward:
    """Nominal torque ``tau_d(t)`` for a joint trajectory by integrating the flexible dynamics.

    Lecture, "Joint trajectory tracking — final remarks": along ``theta_d(t)`` integrate
    ``delta_dd = -M_dd^-1 (c_d + g_d + D delta_d + K delta + M_td^T theta_dd_d)`` from
    ``delta(0) = delta0``, ``delta_dot(0) = 0`` (RK45 on a grid of step ``dt``), then
    ``tau_d = inversion_torque(q_d, qd_d, theta_dd_d)``. Evaluated by linear interpolation.

    Parameters
    ----------
    model : multi-link model; reference : joint trajectory; duration : [s];
    dt : grid step [s]; delta0 : initial deflection (default: static deflection at
    ``theta_d(0)``, i.e. starting at rest in equilibrium).
    """

    def __init__(self, model, reference, duration: float, dt: float = 1e-3, delta0=None) -> None:
        from scipy.integrate import solve_ivp

        self.model = model
        self.reference = as_trajectory(reference)
        N, nq = int(model.n_joints), int(model.nq)
        K = np.asarray(model.stiffness, dtype=float)
        D = np.asarray(model.damping, dtype=float)
        th0 = self.reference.sample(0.0)[0]
        d0 = (np.asarray(model.static_deflection(th0), dtype=float) if delta0 is None
              else np.asarray(delta0, dtype=float))
        M_ = nq - N

        def rhs(t, z):
            th, thd, thdd = self.reference.sample(t)
            q = np.r_[th, z[:M_]]
            qd = np.r_[thd, z[M_:]]
            Mq = np.asarray(model.mass_matrix(q), dtype=float)
            h = (np.asarray(model.bias_forces(q, qd)) + np.asarray(model.gravity_forces(q)))[N:]
            dd = -np.linalg.solve(Mq[N:, N:], h + D @ z[M_:] + K @ z[:M_] + Mq[N:, :N] @ thdd)
            return np.r_[z[M_:], dd]

        self.t = np.arange(0.0, float(duration) + dt / 2, dt)
        sol = solve_ivp(rhs, (0.0, self.t[-1]), np.r_[d0, np.zeros(M_)], t_eval=self.t,
                        rtol=1e-9, atol=1e-12)
        if not sol.success:
            raise FlexarmError(f"nominal feedforward integration failed: {sol.message}")
        self.delta = sol.y[:M_].T
        self.delta_dot = sol.y[M_:].T
        th, thd, thdd = self.reference.sample(self.t)
        self.tau = np.array([inversion_torque(model, np.r_[th[k], self.delta[k]],
                                              np.r_[thd[k], self.delta_dot[k]], thdd[k])
                             for k in range(self.t.size)])

    def __call__(self, t: float) -> np.ndarray:
        """Nominal torque at ``t`` [N m] (held at the end values beyond the grid)."""
        return np.array([np.interp(t, self.t, self.tau[:, j]) for j in range(self.tau.shape[1])])


class FeedforwardPDController(ControllerBase):
    """Local tracking: ``tau = tau_d(t) + K_D (theta_d_dot - theta_dot) + K_P (theta_d - theta)``.

    Lecture, "Joint trajectory tracking — final remarks". ``tau_d`` is a callable (e.g.
    :class:`NominalJointFeedforward`); only joint positions and rates are measured
    (``position_sensor``, ``velocity_sensor``; gains in N m/rad and N m s/rad).
    """

    def __init__(self, reference, tau_d, kp, kd, position_sensor: str = "encoder",
                 velocity_sensor: str = "tacho") -> None:
        self.reference = as_trajectory(reference)
        self.tau_d = tau_d
        self.kp = gain_vector("kp", kp, self.reference.n)
        self.kd = gain_vector("kd", kd, self.reference.n)
        self.position_sensor, self.velocity_sensor = position_sensor, velocity_sensor

    def step(self, t, measurement):
        th = self.read(measurement, self.position_sensor)
        thd = self.read(measurement, self.velocity_sensor)
        r, rd, _ = self.reference.sample(float(t))
        return np.asarray(self.tau_d(float(t))) + self.kd * (rd - thd) + self.kp * (r - th)


class StateFeedbackController(ControllerBase):
    """Full-state torque control ``u = u_ff + K (x_d - x)`` (e.g. an LQR gain from
    ``model.linearize``); ``x_d``, ``u_ff`` constants or callables of t. Reads ``sensor``
    (default ``"state"``)."""

    def __init__(self, gain, x_d, u_ff=0.0, sensor: str = "state") -> None:
        self.K = np.atleast_2d(np.asarray(gain, dtype=float))
        self.x_d = x_d
        self.u_ff = u_ff
        self.sensor = sensor

    def step(self, t, measurement):
        x = self.read(measurement, self.sensor).reshape(-1)
        xd = np.asarray(self.x_d(t) if callable(self.x_d) else self.x_d, dtype=float)
        uff = np.asarray(self.u_ff(t) if callable(self.u_ff) else self.u_ff, dtype=float)
        if x.size != self.K.shape[1]:
            raise FlexarmError(f"state reading has {x.size} entries, the gain expects "
                               f"{self.K.shape[1]}")
        return uff + self.K @ (xd - x)
