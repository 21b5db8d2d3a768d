"""Input shaping of joint references: ZV and ZVD shapers from the arm's modes.

A shaper is a train of impulses (amplitudes summing to 1 at times starting at 0); the shaped
reference is ``r_s(t) = sum_i A_i r(t - t_i)``, which leaves no residual vibration of the
designed mode (ZV) and is also robust to frequency errors (ZVD). Cascading shapers
(:func:`convolve`) handles several modes.

References
----------
Paper (Maeno et al.), introduction, input shaping [10]; N. C. Singer and W. P. Seering,
"Preshaping command inputs to reduce system vibration", ASME J. Dyn. Sys. Meas. Control,
112(1), 1990.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexarm.errors import FlexarmError, require_nonnegative, require_positive
from flexarm.trajectory.base import as_trajectory


@dataclass(frozen=True)
class Shaper:
    """Impulse train: ``amplitudes`` (sum 1) at ``times`` [s] (first at 0)."""

    amplitudes: np.ndarray
    times: np.ndarray

    @property
    def duration(self) -> float:
        """Delay added by the shaper [s]."""
        return float(self.times[-1])


def _k_td(freq_hz: float, zeta: float) -> tuple[float, float]:
    f = require_positive("freq_hz", freq_hz)
    z = require_nonnegative("zeta", zeta)
    if z >= 1:
        raise FlexarmError(f"zeta must be < 1 (an oscillating mode), got {zeta!r}")
    wd = 2 * np.pi * f * np.sqrt(1 - z * z)
    K = np.exp(-z * np.pi / np.sqrt(1 - z * z))
    return K, 2 * np.pi / wd


def zv_shaper(freq_hz: float, zeta: float = 0.0) -> Shaper:
    """Zero-vibration shaper: ``[1, K] / (1 + K)`` at ``[0, T_d/2]``.

    ``K = exp(-zeta pi / sqrt(1 - zeta^2))``, ``T_d = 1 / (f sqrt(1 - zeta^2))``; ``freq_hz``
    the undamped natural frequency [Hz], ``zeta`` the damping ratio.
    """
    K, Td = _k_td(freq_hz, zeta)
    return Shaper(np.array([1.0, K]) / (1 + K), np.array([0.0, Td / 2]))


def zvd_shaper(freq_hz: float, zeta: float = 0.0) -> Shaper:
    """Zero-vibration-derivative shaper: ``[1, 2K, K^2] / (1 + K)^2`` at ``[0, T_d/2, T_d]``."""
    K, Td = _k_td(freq_hz, zeta)
    return Shaper(np.array([1.0, 2 * K, K * K]) / (1 + K) ** 2, np.array([0.0, Td / 2, Td]))


def convolve(*shapers: Shaper) -> Shaper:
    """Cascade of shapers (one per mode); impulses at equal times are merged."""
    if not shapers:
        raise FlexarmError("convolve needs at least one shaper")
    A, T = np.array([1.0]), np.array([0.0])
    for s in shapers:
        A = (A[:, None] * s.amplitudes[None, :]).ravel()
        T = (T[:, None] + s.times[None, :]).ravel()
    order = np.argsort(T, kind="stable")
    A, T = A[order], T[order]
    keys = np.round(T, 12)
    uniq, inv = np.unique(keys, return_inverse=True)
    return Shaper(np.bincount(inv, weights=A), uniq)


def shaper_for_modes(freqs_hz, zetas=0.0, kind: str = "zv") -> Shaper:
    """Cascade of ZV or ZVD shapers, one per mode (frequencies [Hz], damping ratios)."""
    freqs = np.atleast_1d(np.asarray(freqs_hz, dtype=float))
    zetas = np.broadcast_to(np.asarray(zetas, dtype=float), freqs.shape)
    make = {"zv": zv_shaper, "zvd": zvd_shaper}.get(kind)
    if make is None:
        raise FlexarmError(f"shaper kind must be 'zv' or 'zvd', got {kind!r}")
    return convolve(*[make(f, z) for f, z in zip(freqs, zetas)])


def residual_vibration(shaper: Shaper, freq_hz: float, zeta: float = 0.0) -> float:
    """Residual vibration ratio of ``shaper`` for a mode (0: none left, 1: unshaped step)."""
    K, Td = _k_td(freq_hz, zeta)
    wn = 2 * np.pi * freq_hz
    wd = wn * np.sqrt(1 - zeta * zeta)
    tN = shaper.times[-1]
    e = shaper.amplitudes * np.exp(-zeta * wn * (tN - shaper.times))
    return float(np.hypot(np.sum(e * np.cos(wd * shaper.times)),
                          np.sum(e * np.sin(wd * shaper.times))))


class ShapedTrajectory:
    """A reference convolved with a shaper: ``sum_i A_i r(t - t_i)``; ``r(t < 0) = r(0)``.

    Velocity and acceleration are convolved the same way (zero before the start).
    """

    def __init__(self, reference, shaper: Shaper) -> None:
        self.reference = as_trajectory(reference)
        self.shaper = shaper
        self.n = self.reference.n

    def sample(self, t):
        t = np.asarray(t, dtype=float)
        p = v = a = 0.0
        for Ai, ti in zip(self.shaper.amplitudes, self.shaper.times):
            tau = t - ti
            pi, vi, ai = self.reference.sample(np.maximum(tau, 0.0))
            before = (tau < 0)[..., None] if np.ndim(tau) else bool(tau < 0)
            p = p + Ai * pi
            v = v + Ai * np.where(before, 0.0, vi)
            a = a + Ai * np.where(before, 0.0, ai)
        return p, v, a
