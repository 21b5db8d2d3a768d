"""The paper's tip circle and the joint path that traces it by inverse kinematics.

Paper, section 3: radius 0.15 m, centre at y = 0.8 m, z = 0.5 m (x = 0), traced at
1.25 rad/s; figures 4a and 8a show it in the xz-plane, so the circle lies in the plane
y = 0.8 m. Our first point is ``centre + radius * e_x`` (phase 0) and the direction of
travel is from +x towards +z (counter-clockwise seen from -y); the paper does not state
either.
"""

from __future__ import annotations

import numpy as np

from flexarm.errors import FlexarmError, require_finite_array, require_nonnegative, require_positive
from flexarm.trajectory.rigid_kinematics import A1, A2, inverse_kinematics, jacobian

PAPER_RADIUS = 0.15
"""Circle radius [m] (paper, section 3)."""
PAPER_CENTRE = (0.0, 0.8, 0.5)
"""Circle centre (x, y, z) [m] (paper, section 3)."""
PAPER_OMEGA = 1.25
"""Angular rate along the circle [rad/s] (paper, section 3)."""

_PLANES = {"xz": ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
           "xy": ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
           "yz": ((0.0, 1.0, 0.0), (0.0, 0.0, 1.0))}


class CircleTrajectory:
    """Tip circle with analytic velocity, acceleration and jerk.

    Parameters
    ----------
    radius : float
        Radius [m] (paper: 0.15).
    centre : array_like, shape (3,)
        Centre [m] (paper: (0, 0.8, 0.5)).
    omega : float
        Angular rate along the circle [rad/s] (paper: 1.25).
    plane : {"xz", "xy", "yz"}
        Plane of the circle; its first axis gives the first point.
    phase0 : float
        Phase [rad] of the first point.
    ramp_time : float
        0 (default, as the paper): the angular rate jumps from 0 to ``omega`` at t = 0, the
        arm starting at rest at the first point. > 0: the rate ramps in smoothly,
        ``phi_dot = omega * s(t / ramp_time)`` with the quintic blend
        ``s = 10 tau^3 - 15 tau^4 + 6 tau^5`` (continuous acceleration and jerk).

    Notes
    -----
    ``p(t) = c + R (cos phi(t) e1 + sin phi(t) e2)``, ``phi(t) = phase0 + omega t``
    without ramp; with ramp ``phi = phase0 + omega Tr (2.5 tau^4 - 3 tau^5 + tau^6)`` for
    ``t < Tr`` and ``phase0 + omega (t - Tr/2)`` after.
    """

    def __init__(self, radius: float = PAPER_RADIUS, centre=PAPER_CENTRE,
                 omega: float = PAPER_OMEGA, plane: str = "xz", phase0: float = 0.0,
                 ramp_time: float = 0.0) -> None:
        self.radius = require_positive("radius", radius)
        self.centre = require_finite_array("centre", centre)
        if self.centre.shape != (3,):
            raise FlexarmError(f"centre must have 3 coordinates, got shape {self.centre.shape}")
        self.omega = float(omega)
        if not np.isfinite(self.omega) or self.omega == 0:
            raise FlexarmError(f"omega must be finite and non-zero, got {omega!r}")
        if plane not in _PLANES:
            raise FlexarmError(f"plane must be one of {sorted(_PLANES)}, got {plane!r}")
        self.plane = plane
        self.e1, self.e2 = (np.array(v) for v in _PLANES[plane])
        self.normal = np.cross(self.e1, self.e2)
        self.phase0 = float(phase0)
        self.ramp_time = require_nonnegative("ramp_time", ramp_time)
        self.n = 3

    @property
    def period(self) -> float:
        """Time of one revolution at full rate [s]: 2 pi / |omega|."""
        return 2 * np.pi / abs(self.omega)

    def phase(self, t):
        """``(phi, phi_dot, phi_ddot, phi_dddot)`` at times ``t`` [rad, rad/s, ...]."""
        t = np.maximum(np.asarray(t, dtype=float), 0.0)
        w, Tr = self.omega, self.ramp_time
        if Tr == 0.0:
            z = np.zeros_like(t)
            return self.phase0 + w * t, w + z, z, z
        tau = np.minimum(t / Tr, 1.0)
        ramp = t < Tr
        phi = np.where(ramp, w * Tr * (2.5 * tau**4 - 3 * tau**5 + tau**6),
                       w * (t - Tr / 2)) + self.phase0
        phid = w * np.where(ramp, 10 * tau**3 - 15 * tau**4 + 6 * tau**5, 1.0)
        phidd = w / Tr * np.where(ramp, 30 * tau**2 - 60 * tau**3 + 30 * tau**4, 0.0)
        phiddd = w / Tr**2 * np.where(ramp, 60 * tau - 180 * tau**2 + 120 * tau**3, 0.0)
        return phi, phid, phidd, phiddd

    def start_excitation(self, f_hz) -> np.ndarray:
        """How strongly the start of the circle excites an undamped mode at ``f_hz`` [Hz]
        (scalar or array; the result has its shape), relative to the paper's rate step:
        ``|integral phi_ddot(t) exp(-2 pi i f t) dt| / omega`` over the ramp-in (the mode's
        residual amplitude after the ramp is this factor times the step's). 1 for
        ``ramp_time = 0`` and for f << 1 / ramp_time; it falls with f ramp_time (0.94 at
        0.3, 0.31 at 1.2): a ramp of about a mode period works as an input shaper on that
        mode."""
        f = np.asarray(f_hz, dtype=float)
        if self.ramp_time == 0.0:
            return np.ones_like(f)
        t = np.linspace(0.0, self.ramp_time, 4001)
        acc = self.phase(t)[2] / self.omega
        x = np.trapezoid(acc * np.exp(-2j * np.pi * f[..., None] * t), t, axis=-1)
        return np.abs(x)

    def _derivs(self, t):
        phi, pd, pdd, pddd = self.phase(t)
        c, s = np.cos(phi)[..., None], np.sin(phi)[..., None]
        pd, pdd, pddd = pd[..., None], pdd[..., None], pddd[..., None]
        R, e1, e2 = self.radius, self.e1, self.e2
        u = c * e1 + s * e2          # radial unit vector
        v = -s * e1 + c * e2         # tangent unit vector
        p = self.centre + R * u
        vel = R * pd * v
        acc = R * (pdd * v - pd**2 * u)
        jerk = R * (pddd * v - 3 * pd * pdd * u - pd**3 * v)
        return p, vel, acc, jerk

    def sample(self, t):
        """Tip position [m], velocity [m/s] and acceleration [m/s^2] at ``t`` [s]."""
        return self._derivs(t)[:3]

    def jerk(self, t):
        """Tip jerk [m/s^3] at ``t``."""
        return self._derivs(t)[3]

    def points(self, n: int = 361) -> np.ndarray:
        """``n`` points of the ideal circle, shape (n, 3) [m] (for plots)."""
        a = np.linspace(0, 2 * np.pi, n)
        return self.centre + self.radius * (np.cos(a)[:, None] * self.e1
                                            + np.sin(a)[:, None] * self.e2)


class IKJointTrajectory:
    """Joint trajectory that makes the *rigid* arm's tip follow a tip path (paper, section 3).

    ``q = IK(p)`` (eq. 3.13), ``q_dot = J^-1 p_dot``, ``q_ddot = J^-1 (p_ddot - J_dot q_dot)``,
    with ``J_dot q_dot`` from a central difference of J along ``q_dot`` (relative error ~1e-8).

    Parameters
    ----------
    tip_path : Trajectory
        Tip reference (positions in m), e.g. :class:`CircleTrajectory`.
    a1, a2 : float
        Link lengths [m] used by the IK.
    elbow : {"up", "down"}
        IK branch.
    """

    def __init__(self, tip_path, a1: float = A1, a2: float = A2, elbow: str = "up") -> None:
        self.tip_path = tip_path
        self.a1, self.a2, self.elbow = a1, a2, elbow
        self.n = 3
        self.sample(0.0)  # fail early on an unreachable start

    def sample(self, t):
        p, v, a = self.tip_path.sample(t)
        q = inverse_kinematics(p, self.a1, self.a2, self.elbow)
        J = jacobian(q, self.a1, self.a2)
        qd = np.linalg.solve(J, v[..., None])[..., 0]
        h = 1e-6
        Jd = (jacobian(q + h * qd, self.a1, self.a2) - jacobian(q - h * qd, self.a1, self.a2))
        Jdqd = (Jd @ qd[..., None])[..., 0] / (2 * h)
        qdd = np.linalg.solve(J, (a - Jdqd)[..., None])[..., 0]
        return q, qd, qdd
