"""Tip-circle metrics: fitted circle, radius error, centre deviation, distance to the ideal.

References
----------
Paper (Maeno et al.), section 3 (Fig. 4a: "the error of the radius of the circle and the
deviation from the center was less than 1 cm") and section 4 (Fig. 8a).
"""

from __future__ import annotations

import numpy as np

from flexarm.errors import FlexarmError, require_finite_array


def _plane_basis(normal):
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = a - (a @ n) * n
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(n, e1), n


def fit_circle(points, centre_guess=None, normal=(0.0, 1.0, 0.0), e1=None, e2=None) -> dict:
    """Least-squares circle in a known plane.

    Points are projected onto the plane through ``centre_guess`` with ``normal`` (the ideal
    circle's plane); the circle is fitted there (algebraic Kasa fit refined by geometric
    least squares, ``scipy.optimize.least_squares`` on the radial residuals).

    Parameters
    ----------
    points : (K, 3) tip positions [m].
    centre_guess : (3,) a point of the plane (default: mean of the points).
    normal : (3,) plane normal (default e_y: the paper's circle lies in y = const).
    e1, e2 : optional in-plane axes (default: from ``normal``).

    Returns
    -------
    dict with ``centre`` (3,) [m] (in the plane), ``radius`` [m], ``offset`` mean
    out-of-plane offset of the points [m], ``rms_residual`` [m].
    """
    from scipy.optimize import least_squares

    P = require_finite_array("points", points)
    if P.ndim != 2 or P.shape[1] != 3 or P.shape[0] < 3:
        raise FlexarmError(f"points must have shape (K >= 3, 3), got {P.shape}")
    o = P.mean(axis=0) if centre_guess is None else np.asarray(centre_guess, dtype=float)
    if e1 is None or e2 is None:
        e1, e2, n = _plane_basis(normal)
    else:
        e1, e2 = np.asarray(e1, float), np.asarray(e2, float)
        n = np.cross(e1, e2)
    d = P - o
    u, v, h = d @ e1, d @ e2, d @ n
    A = np.c_[2 * u, 2 * v, np.ones_like(u)]
    sol, *_ = np.linalg.lstsq(A, u * u + v * v, rcond=None)
    uc, vc = sol[0], sol[1]
    r0 = np.sqrt(max(sol[2] + uc * uc + vc * vc, 0.0))
    if not np.isfinite(r0) or r0 == 0:
        raise FlexarmError("points do not define a circle (collinear or coincident)")
    res = least_squares(lambda x: np.hypot(u - x[0], v - x[1]) - x[2], [uc, vc, r0])
    uc, vc, r = res.x
    return {"centre": o + uc * e1 + vc * e2, "radius": float(abs(r)),
            "offset": float(h.mean()), "rms_residual": float(np.sqrt(np.mean(res.fun**2)))}


def distance_to_circle(points, centre, radius: float, normal) -> np.ndarray:
    """Euclidean distance [m] of each point to a circle (centre, radius, plane normal) in 3-D."""
    P = np.asarray(points, dtype=float)
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    d = P - np.asarray(centre, dtype=float)
    h = d @ n
    rho = np.linalg.norm(d - h[:, None] * n, axis=1)
    return np.hypot(rho - radius, h)


def circle_metrics(points, circle, t=None) -> dict[str, float]:
    """Metrics of a measured tip path against the ideal circle.

    Parameters
    ----------
    points : (K, 3) tip positions [m].
    circle : :class:`flexarm.trajectory.CircleTrajectory` (ideal radius, centre, plane).
    t : (K,) times [s], optional — adds the errors to the time-synchronised ideal point.

    Returns
    -------
    dict
        ``radius_fit_m``, ``radius_error_m`` (|fit - ideal|), ``radius_error_signed_m``,
        ``centre_fit`` (3,), ``centre_deviation_m`` (in-plane distance of the fitted centre to
        the ideal centre), ``plane_offset_m`` (mean out-of-plane offset), ``rms_error_m`` and
        ``max_error_m`` (3-D distance to the ideal circle), and with ``t``:
        ``sync_rms_error_m``, ``sync_max_error_m`` (distance to ``circle.sample(t)``).
    """
    P = require_finite_array("points", points)
    fit = fit_circle(P, centre_guess=circle.centre, e1=circle.e1, e2=circle.e2)
    d_plane = fit["centre"] - circle.centre
    d_plane = d_plane - (d_plane @ circle.normal) * circle.normal
    dist = distance_to_circle(P, circle.centre, circle.radius, circle.normal)
    out = {
        "radius_fit_m": fit["radius"],
        "radius_error_m": abs(fit["radius"] - circle.radius),
        "radius_error_signed_m": fit["radius"] - circle.radius,
        "centre_fit": fit["centre"].tolist(),
        "centre_deviation_m": float(np.linalg.norm(d_plane)),
        "plane_offset_m": fit["offset"],
        "rms_error_m": float(np.sqrt(np.mean(dist**2))),
        "max_error_m": float(dist.max()),
    }
    if t is not None:
        ideal = circle.sample(np.asarray(t, dtype=float))[0]
        e = np.linalg.norm(P - ideal, axis=1)
        out["sync_rms_error_m"] = float(np.sqrt(np.mean(e**2)))
        out["sync_max_error_m"] = float(e.max())
    return out
