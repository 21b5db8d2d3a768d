"""A tabulated steady-strain model: the static gravity strain signal as a spline of the pose.

The compensated DSFB of the paper (end of section 4: "feed back the amount obtained by
subtracting the magnitude of steady strain when the manipulator was tilted") subtracts,
every sample, the amplifier output the static gravity deflection gives at the measured
pose. :func:`flexarm.experiments.dsfb.steady_strain_model` solves the statics
(``model.equilibrium``) at each call, about 10 ms a sample; the gain-vs-speed sweep and the
adaptive DSFB run call it tens of thousands of times. :func:`tabulated_steady_strain_model`
solves it once on a grid of the two elevation joints and interpolates with a bicubic
spline (``scipy.interpolate.RectBivariateSpline``); the azimuth joint 1 turns about the
vertical, so gravity does not depend on it (checked when the table is built).
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import RectBivariateSpline

from flexarm.errors import FlexarmError

GRID_MARGIN_RAD = 0.15
"""Margin added on each side of the poses' range of joints 2 and 3 [rad]."""


def tabulated_steady_strain_model(exact, poses, n: int = 9, margin: float = GRID_MARGIN_RAD,
                                  q1_tol: float = 1e-9):
    """``q -> signal`` [V]: the bicubic spline of ``exact(q)`` (the steady strain signal of
    all gauge channels, e.g. :func:`~flexarm.experiments.dsfb.steady_strain_model`) over an
    ``n`` x ``n`` grid of joints 2 and 3 spanning ``poses`` (K, 3) [rad] plus ``margin``
    [rad] each side (outside the grid the spline is clamped to its edge).

    Raises :class:`FlexarmError` when ``exact`` changes with joint 1 by more than
    ``q1_tol`` times its size (then gravity is not about the joint-1 axis and a table over
    joints 2, 3 would be wrong).
    """
    P = np.atleast_2d(np.asarray(poses, dtype=float))
    if P.ndim != 2 or P.shape[1] != 3:
        raise FlexarmError(f"poses must have shape (K, 3), got {P.shape}")
    if n < 4:
        raise FlexarmError(f"a bicubic table needs n >= 4 points per joint, got {n}")
    q0 = P[0].copy()
    s0 = np.asarray(exact(q0), dtype=float).reshape(-1)
    turned = np.asarray(exact(q0 + np.array([0.7, 0.0, 0.0])), dtype=float).reshape(-1)
    if np.max(np.abs(turned - s0)) > q1_tol * max(np.max(np.abs(s0)), 1e-300):
        raise FlexarmError("the steady strain depends on joint 1: gravity is not along its "
                           "axis, so it cannot be tabulated over joints 2 and 3")
    g2 = np.linspace(P[:, 1].min() - margin, P[:, 1].max() + margin, int(n))
    g3 = np.linspace(P[:, 2].min() - margin, P[:, 2].max() + margin, int(n))
    V = np.empty((g2.size, g3.size, s0.size))
    for i, a in enumerate(g2):
        for j, b in enumerate(g3):
            V[i, j] = np.asarray(exact(np.array([q0[0], a, b])), dtype=float).reshape(-1)
    splines = [RectBivariateSpline(g2, g3, V[:, :, c]) for c in range(s0.size)]

    def model(q):
        q = np.asarray(q, dtype=float)
        a = float(np.clip(q[1], g2[0], g2[-1]))
        b = float(np.clip(q[2], g3[0], g3[-1]))
        return np.array([float(sp.ev(a, b)) for sp in splines])

    return model
