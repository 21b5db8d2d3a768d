"""Rigid-link kinematics of the paper's 2-link 3-DOF spatial arm.

Forward kinematics from the DH table (paper, section 3, Table 2 and eq. 3.12) and its
closed-form inverse (eq. 3.13), plus the analytic Jacobian.

Conventions (paper, section 2): z is vertical (up), x horizontal left, y forward. Joint 1
turns the arm about z (azimuth, "twisting direction"), joints 2 and 3 rotate in elevation.
Angles in radians, lengths in metres.

References
----------
Maeno et al., "3D trajectory control of a flexible manipulator", section 3, eqs. (3.12),
(3.13) and appendix A.3.
"""

from __future__ import annotations

import numpy as np

from flexarm.errors import FlexarmError, require_finite_array, require_positive

A1 = 0.569
"""Length of link 1 [m] (paper, Table 2)."""
A2 = 0.57
"""Length of link 2 [m] (paper, Table 2)."""

_ELBOWS = ("up", "down")


def arm_link_lengths(description) -> tuple[float, float]:
    """Link lengths (a1, a2) [m] of a 3-joint robot description with the paper's kinematics
    (DH table, Table 2: joint 1 about the vertical, joints 2 and 3 parallel): the DH ``a``
    of joints 2 and 3, or their link lengths where ``a`` is omitted."""
    joints = description.joints
    if len(joints) != 3:
        raise FlexarmError(f"the rigid kinematics of the paper's arm needs 3 joints, "
                           f"got {len(joints)}")
    out = []
    for i, j in enumerate(joints[1:], start=1):
        a = j.dh.a if j.dh is not None and j.dh.a is not None else None
        if a is None and j.link is not None:
            a = j.link.length
        if a is None:
            raise FlexarmError(f"joints[{i}]: neither dh.a nor link.length gives the link "
                               "length the rigid kinematics needs")
        out.append(float(a))
    return out[0], out[1]


def forward_kinematics(q, a1: float = A1, a2: float = A2) -> np.ndarray:
    """Tip position of the rigid arm, paper eq. (3.12).

    Parameters
    ----------
    q : array_like, shape (3,) or (..., 3)
        Joint angles (theta_1, theta_2, theta_3) [rad].
    a1, a2 : float
        Link lengths [m] (defaults: the paper's 0.569 and 0.57).

    Returns
    -------
    numpy.ndarray, shape (3,) or (..., 3)
        Tip position (x, y, z) in the base frame [m].

    Notes
    -----
    ``x = cos t1 (a1 cos t2 + a2 cos(t2+t3))``, ``y = sin t1 (a1 cos t2 + a2 cos(t2+t3))``,
    ``z = a1 sin t2 + a2 sin(t2+t3)``.
    """
    q = _joint_array(q)
    t1, t2, t3 = q[..., 0], q[..., 1], q[..., 2]
    rho = a1 * np.cos(t2) + a2 * np.cos(t2 + t3)
    return np.stack(
        [np.cos(t1) * rho, np.sin(t1) * rho, a1 * np.sin(t2) + a2 * np.sin(t2 + t3)], axis=-1
    )


def inverse_kinematics(p, a1: float = A1, a2: float = A2, elbow: str = "up") -> np.ndarray:
    """Joint angles that put the rigid arm's tip at ``p``, closed form (paper eq. 3.13).

    Parameters
    ----------
    p : array_like, shape (3,) or (..., 3)
        Tip target (x, y, z) [m] in the base frame.
    a1, a2 : float
        Link lengths [m].
    elbow : {"up", "down"}
        Branch of the elbow. ``"up"``: the elbow lies above the line from the shoulder
        to the tip (theta_3 <= 0); ``"down"``: below it (theta_3 >= 0).

    Returns
    -------
    numpy.ndarray, shape (3,) or (..., 3)
        (theta_1, theta_2, theta_3) [rad].

    Raises
    ------
    FlexarmError
        If a target lies outside the annulus ``|a1 - a2| <= |p| <= a1 + a2`` (naming the
        target and the reach), or ``elbow`` is not ``"up"``/``"down"``.

    Notes
    -----
    ``theta_1 = atan2(y, x)``; ``cos theta_3 = (|p|^2 - a1^2 - a2^2) / (2 a1 a2)`` (eq. 3.13);
    ``theta_2 = atan2(z, rho) - atan2(a2 sin theta_3, a1 + a2 cos theta_3)`` with
    ``rho = sqrt(x^2 + y^2)``. Eq. (3.13) as printed gives ``theta_2 = asin(z / L)`` with
    ``L = sqrt(a1^2 + a2^2 + 2 a1 a2 cos theta_3)``; that drops the offset angle
    ``atan2(a2 sin theta_3, a1 + a2 cos theta_3)`` and only satisfies eq. (3.12) for
    ``theta_3 = 0``. The form used here satisfies eq. (3.12) exactly (round trip below
    1e-9 m). On the z axis (x = y = 0) theta_1 is set to 0.
    """
    if elbow not in _ELBOWS:
        raise FlexarmError(f"elbow must be 'up' or 'down', got {elbow!r}")
    a1 = require_positive("a1", a1)
    a2 = require_positive("a2", a2)
    p = require_finite_array("tip target p", p)
    if p.shape[-1:] != (3,):
        raise FlexarmError(f"tip target p must have 3 coordinates (x, y, z), got shape {p.shape}")
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    r2 = x * x + y * y + z * z
    c3 = (r2 - a1 * a1 - a2 * a2) / (2.0 * a1 * a2)
    tol = 1e-12
    bad = (c3 > 1.0 + tol) | (c3 < -1.0 - tol)
    if np.any(bad):
        idx = np.argwhere(np.atleast_1d(bad))[0]
        pt = np.atleast_2d(p.reshape(-1, 3))[idx[0]] if p.ndim > 1 else p
        raise FlexarmError(
            f"tip target {np.round(pt, 6).tolist()} m is unreachable: its distance "
            f"{float(np.sqrt(np.sum(pt**2))):.6f} m from the shoulder is outside the reach "
            f"[{abs(a1 - a2):.6f}, {a1 + a2:.6f}] m"
        )
    c3 = np.clip(c3, -1.0, 1.0)
    s3 = np.sqrt(1.0 - c3 * c3)
    if elbow == "up":
        s3 = -s3
    t3 = np.arctan2(s3, c3)
    rho = np.hypot(x, y)
    t1 = np.where(rho > 0.0, np.arctan2(y, x), 0.0)
    t2 = np.arctan2(z, rho) - np.arctan2(a2 * s3, a1 + a2 * c3)
    return np.stack([t1, t2, t3], axis=-1)


def jacobian(q, a1: float = A1, a2: float = A2) -> np.ndarray:
    """Analytic Jacobian d(tip)/d(q) of eq. (3.12).

    Parameters
    ----------
    q : array_like, shape (3,) or (..., 3)
        Joint angles [rad].

    Returns
    -------
    numpy.ndarray, shape (3, 3) or (..., 3, 3)
        ``J[i, j] = d p_i / d theta_j`` [m/rad].
    """
    q = _joint_array(q)
    t1, t2, t3 = q[..., 0], q[..., 1], q[..., 2]
    c1, s1 = np.cos(t1), np.sin(t1)
    rho = a1 * np.cos(t2) + a2 * np.cos(t2 + t3)
    zz = a1 * np.sin(t2) + a2 * np.sin(t2 + t3)
    d3rho = -a2 * np.sin(t2 + t3)
    d3z = a2 * np.cos(t2 + t3)
    J = np.empty(q.shape[:-1] + (3, 3))
    J[..., 0, 0] = -s1 * rho
    J[..., 1, 0] = c1 * rho
    J[..., 2, 0] = 0.0
    J[..., 0, 1] = -c1 * zz
    J[..., 1, 1] = -s1 * zz
    J[..., 2, 1] = rho
    J[..., 0, 2] = c1 * d3rho
    J[..., 1, 2] = s1 * d3rho
    J[..., 2, 2] = d3z
    return J


def joint_rates(q, v, a1: float = A1, a2: float = A2) -> np.ndarray:
    """Joint velocities [rad/s] that give the tip velocity ``v`` [m/s] at ``q``: J^-1 v.

    Raises :class:`FlexarmError` at a kinematic singularity (stretched/folded arm or tip
    on the z axis).
    """
    J = jacobian(q, a1, a2)
    _check_regular(J)
    return np.linalg.solve(J, np.asarray(v, dtype=float)[..., None])[..., 0]


def _check_regular(J: np.ndarray) -> None:
    det = np.linalg.det(J)
    scale = np.max(np.abs(J), axis=(-2, -1)) ** 3
    if np.any(np.abs(det) <= 1e-10 * np.maximum(scale, 1e-300)):
        raise FlexarmError(
            "the arm is at a kinematic singularity (stretched, folded or tip on the z axis): "
            "joint rates are undefined"
        )


def _joint_array(q) -> np.ndarray:
    q = require_finite_array("joint angles q", q)
    if q.shape[-1:] != (3,):
        raise FlexarmError(f"joint angles q must have 3 entries, got shape {q.shape}")
    return q
