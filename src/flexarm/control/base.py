"""The one shape every controller has: ``reset()`` and ``step(t, measurement) -> command``.

A controller sees only what sensors give (a dict name -> reading, plus ``"t"``), never the
simulator's state, so the same object can drive the rig: call ``reset()`` once, then
``step`` every sample period with the freshly read sensors and write the returned
command to the D/A converter. See :func:`flexarm.sim.loop.run_loop`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Protocol, runtime_checkable

import numpy as np

from flexarm.errors import FlexarmError


@runtime_checkable
class Controller(Protocol):
    """A sampled-data feedback law."""

    def reset(self) -> None:
        """Clear the internal state (filters, previous samples) before a run."""

    def step(self, t: float, measurement: Mapping[str, np.ndarray]) -> np.ndarray:
        """Command for the next sample period from the readings at time ``t`` [s]."""


class ControllerBase:
    """Helpers shared by flexarm's controllers (reading sensors with clear errors)."""

    def reset(self) -> None:
        """Default: no internal state."""

    @staticmethod
    def read(measurement: Mapping[str, np.ndarray], key: str) -> np.ndarray:
        """The reading of sensor ``key`` as a float array, or a FlexarmError naming it."""
        try:
            return np.asarray(measurement[key], dtype=float)
        except KeyError:
            raise FlexarmError(
                f"controller needs the sensor {key!r}; the loop provides {sorted(measurement)}"
            ) from None


def gain_vector(name: str, value, n: int) -> np.ndarray:
    """A gain given as scalar or length-``n`` sequence, as a float array of length ``n``."""
    g = np.asarray(value, dtype=float)
    if g.ndim == 0:
        g = np.full(n, float(g))
    if g.shape != (n,):
        raise FlexarmError(f"{name} must be a scalar or have {n} entries, got shape {g.shape}")
    if not np.all(np.isfinite(g)):
        raise FlexarmError(f"{name} contains NaN or infinite values")
    return g


class VelocityEstimator:
    """Backward-difference joint velocity from sampled positions: ``(q_k - q_{k-1}) / dt``
    [rad/s]; zero at the first sample. Optional first-order low-pass with time constant
    ``tau`` [s]."""

    def __init__(self, tau: float = 0.0) -> None:
        self.tau = float(tau)
        self.reset()

    def reset(self) -> None:
        self._q = None
        self._t = None
        self._v = None

    def update(self, t: float, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if self._q is None or t <= self._t:
            v = np.zeros_like(q)
        else:
            dt = t - self._t
            raw = (q - self._q) / dt
            if self.tau > 0 and self._v is not None:
                a = dt / (self.tau + dt)
                v = self._v + a * (raw - self._v)
            else:
                v = raw
        self._q, self._t, self._v = q.copy(), t, v
        return v
