"""Rest-to-rest polynomial and via-point paths as trajectories (``sample(t) -> (p, v, a)``).

A rest-to-rest polynomial of odd degree ``2k + 1`` moves from ``p0`` to ``p1`` in time
``T`` with the first ``k`` derivatives zero at both ends (degree 5: velocity and
acceleration; degree 7: also jerk); its blend is
:func:`flexarm.trajectory.rest_to_rest.blend_coefficients`. The lecture's "rest-to-rest
sinusoidal trajectory" (joint trajectory tracking example) is :class:`CycloidalTrajectory`.

References
----------
Lecture "Robots with flexible links", sections "Joint trajectory tracking" (rest-to-rest
0 -> 45 deg in T = 8 s) and "rest-to-rest motion"; paper, section 3 (trajectory generation).
"""

from __future__ import annotations

import numpy as np
from numpy.polynomial import polynomial as npoly

from flexarm.errors import FlexarmError, require_finite_array, require_positive
from flexarm.trajectory.rest_to_rest import blend_coefficients


def _endpoints(p0, p1, T: float, t0: float):
    """Validated rest-to-rest end points (same shape), duration T > 0 [s] and start t0 [s]."""
    a = np.atleast_1d(require_finite_array("p0", p0))
    b = np.atleast_1d(require_finite_array("p1", p1))
    if a.shape != b.shape:
        raise FlexarmError(f"p0 and p1 differ in shape: {a.shape} vs {b.shape}")
    return a, b, require_positive("T", T), float(t0)


class PolynomialTrajectory:
    """Rest-to-rest polynomial from ``p0`` (at ``t0``) to ``p1`` (at ``t0 + T``).

    Parameters
    ----------
    p0, p1 : array_like, shape (n,)
        Start and end positions (rad for joints, m for tips).
    T : float
        Duration [s].
    degree : int
        Odd degree (5 = quintic, 7 = septic, ...); all derivatives up to ``(degree-1)/2``
        vanish at both ends.
    t0 : float
        Start time [s]; before it the path rests at ``p0``, after ``t0 + T`` at ``p1``.
    """

    def __init__(self, p0, p1, T: float, degree: int = 5, t0: float = 0.0) -> None:
        self.p0, self.p1, self.T, self.t0 = _endpoints(p0, p1, T, t0)
        self.degree = int(degree)
        self.coef = blend_coefficients(degree)
        self._d = [self.coef]
        for _ in range(3):
            self._d.append(npoly.polyder(self._d[-1]))
        self.n = self.p0.size

    def blend(self, t, order: int = 0) -> np.ndarray:
        """``d^order s / dt^order`` of the normalised blend at times ``t`` [1/s^order]."""
        t = np.asarray(t, dtype=float)
        tau = np.clip((t - self.t0) / self.T, 0.0, 1.0)
        val = npoly.polyval(tau, self._d[order]) / self.T**order
        if order > 0:
            val = np.where((t < self.t0) | (t > self.t0 + self.T), 0.0, val)
        return val

    def derivative(self, t, order: int):
        """``order``-th time derivative of the path, shape ``t.shape + (n,)``."""
        d = self.p1 - self.p0
        b = self.blend(t, order)[..., None]
        return (self.p0 if order == 0 else 0.0) + b * d

    def sample(self, t):
        return self.derivative(t, 0), self.derivative(t, 1), self.derivative(t, 2)


class CycloidalTrajectory:
    """Rest-to-rest sinusoidal (cycloidal) path: ``p0 + (p1 - p0)(tau - sin(2 pi tau)/(2 pi))``.

    Velocity and acceleration are zero at both ends (acceleration ``~ sin(2 pi tau)``), as
    the lecture's joint trajectory tracking example (0 -> 45 deg in 8 s).
    """

    def __init__(self, p0, p1, T: float, t0: float = 0.0) -> None:
        self.p0, self.p1, self.T, self.t0 = _endpoints(p0, p1, T, t0)
        self.n = self.p0.size

    def sample(self, t):
        t = np.asarray(t, dtype=float)
        tau = np.clip((t - self.t0) / self.T, 0.0, 1.0)
        inside = ((t >= self.t0) & (t <= self.t0 + self.T))[..., None]
        w = 2 * np.pi
        s = tau - np.sin(w * tau) / w
        sd = (1 - np.cos(w * tau)) / self.T
        sdd = w * np.sin(w * tau) / self.T**2
        d = self.p1 - self.p0
        return (
            self.p0 + s[..., None] * d,
            np.where(inside, sd[..., None] * d, 0.0),
            np.where(inside, sdd[..., None] * d, 0.0),
        )


class ViaPointTrajectory:
    """A path through via points at given times.

    Parameters
    ----------
    times : array_like, shape (m,)
        Strictly increasing times [s] of the via points.
    points : array_like, shape (m, n)
        The via points.
    method : {"rest", "spline"}
        ``"rest"``: a rest-to-rest polynomial of ``degree`` between consecutive points (the
        path stops at each via point). ``"spline"``: one quintic interpolating spline through
        all points (C^4), starting and ending at rest (zero velocity and acceleration).
    degree : int
        Odd degree of the segments for ``method="rest"``.
    """

    def __init__(self, times, points, method: str = "rest", degree: int = 5) -> None:
        self.times = np.asarray(require_finite_array("times", times), dtype=float)
        pts = require_finite_array("points", points)
        if pts.ndim == 1:
            pts = pts[:, None]
        if self.times.ndim != 1 or self.times.size < 2 or pts.shape[0] != self.times.size:
            raise FlexarmError(
                f"need at least 2 via points with one time each, got {self.times.size} times "
                f"and {pts.shape[0]} points"
            )
        if np.any(np.diff(self.times) <= 0):
            raise FlexarmError("via-point times must be strictly increasing")
        if method not in ("rest", "spline"):
            raise FlexarmError(f"method must be 'rest' or 'spline', got {method!r}")
        self.points = pts
        self.method = method
        self.n = pts.shape[1]
        if method == "rest":
            self._segs = [
                PolynomialTrajectory(pts[i], pts[i + 1], self.times[i + 1] - self.times[i],
                                     degree, t0=self.times[i])
                for i in range(len(self.times) - 1)
            ]
        else:
            from scipy.interpolate import make_interp_spline

            if len(self.times) < 2:
                raise FlexarmError("spline needs at least 2 via points")
            bc = ([(1, np.zeros(self.n)), (2, np.zeros(self.n))],
                  [(1, np.zeros(self.n)), (2, np.zeros(self.n))])
            self._spl = make_interp_spline(self.times, pts, k=5, bc_type=bc)

    def sample(self, t):
        t = np.asarray(t, dtype=float)
        if self.method == "spline":
            tc = np.clip(t, self.times[0], self.times[-1])
            outside = ((t < self.times[0]) | (t > self.times[-1]))[..., None]
            p = self._spl(tc)
            v = np.where(outside, 0.0, self._spl(tc, 1))
            a = np.where(outside, 0.0, self._spl(tc, 2))
            return p, v, a
        idx = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self._segs) - 1)
        if t.ndim == 0:
            return self._segs[int(idx)].sample(t)
        out = [np.empty(t.shape + (self.n,)) for _ in range(3)]
        for i, seg in enumerate(self._segs):
            m = idx == i
            if np.any(m):
                for k, arr in enumerate(seg.sample(t[m])):
                    out[k][m] = arr
        return tuple(out)
