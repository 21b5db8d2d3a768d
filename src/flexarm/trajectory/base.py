"""What every trajectory offers: position, velocity and acceleration at a time.

A trajectory is any object with ``sample(t) -> (p, v, a)`` (arrays of shape ``(n,)`` for a
scalar ``t``, ``(len(t), n)`` for an array of times) and ``n`` (the dimension). Joint
trajectories are in rad, rad/s, rad/s^2; tip paths in m, m/s, m/s^2.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from flexarm.errors import FlexarmError


@runtime_checkable
class Trajectory(Protocol):
    """A smooth reference: ``sample(t)`` returns position, velocity and acceleration."""

    n: int

    def sample(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity, acceleration at time(s) ``t`` [s]."""


class ConstantTrajectory:
    """A set point held for ever: velocity and acceleration zero.

    Parameters
    ----------
    value : array_like, shape (n,)
        The held position.
    """

    def __init__(self, value) -> None:
        self.value = np.atleast_1d(np.asarray(value, dtype=float))
        if not np.all(np.isfinite(self.value)):
            raise FlexarmError("set point contains NaN or infinite values")
        self.n = self.value.size

    def sample(self, t):
        t = np.asarray(t, dtype=float)
        p = np.broadcast_to(self.value, t.shape + (self.n,)).copy()
        return p, np.zeros_like(p), np.zeros_like(p)


def as_trajectory(ref) -> Trajectory:
    """Turn a trajectory, a constant vector or a callable ``t -> position`` into a trajectory.

    A callable is differentiated numerically (central differences, step 1e-5 s).
    """
    if hasattr(ref, "sample"):
        return ref
    if callable(ref):
        return _CallableTrajectory(ref)
    return ConstantTrajectory(ref)


class _CallableTrajectory:
    def __init__(self, f, h: float = 1e-5) -> None:
        self.f = f
        self.h = h
        self.n = np.atleast_1d(np.asarray(f(0.0), dtype=float)).size

    def sample(self, t):
        t = np.asarray(t, dtype=float)
        if t.ndim:
            out = [self.sample(float(ti)) for ti in t]
            return tuple(np.array([o[k] for o in out]) for k in range(3))
        h = self.h
        p0 = np.atleast_1d(np.asarray(self.f(t), dtype=float))
        pp = np.atleast_1d(np.asarray(self.f(t + h), dtype=float))
        pm = np.atleast_1d(np.asarray(self.f(t - h), dtype=float))
        return p0, (pp - pm) / (2 * h), (pp - 2 * p0 + pm) / (h * h)


class DelayedTrajectory:
    """``reference`` started ``t_start`` seconds late: it rests at its t = 0 point before.

    ``sample(t) = reference.sample(t - t_start)`` for ``t >= t_start``; before, the start
    position with zero velocity and acceleration (e.g. to let the arm settle at the first
    point of the circle before tracing it).
    """

    def __init__(self, reference, t_start: float) -> None:
        self.reference = as_trajectory(reference)
        self.t_start = float(t_start)
        if not np.isfinite(self.t_start) or self.t_start < 0:
            raise FlexarmError(f"t_start must be >= 0, got {t_start!r}")
        self.n = self.reference.n

    def sample(self, t):
        t = np.asarray(t, dtype=float)
        tau = t - self.t_start
        p, v, a = self.reference.sample(np.maximum(tau, 0.0))
        before = (tau < 0)[..., None] if tau.ndim else bool(tau < 0)
        return p, np.where(before, 0.0, v), np.where(before, 0.0, a)
