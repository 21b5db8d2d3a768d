"""Excitation signals for identification experiments: multisine, PRBS and chirp.

Each returns ``(t, u)`` with ``t`` (N,) [s] and ``u`` (N, m) joint references [rad]
``= operating_point + signal``; channel j gets its own frequencies, phases or sequence so
that the inputs are mutually uncorrelated (needed for MIMO identification). All randomness
comes from ``seed`` (:func:`numpy.random.default_rng`).

References: seed 000, section 5 (joint-angle inputs about the working pose).
"""

from __future__ import annotations

import numpy as np
import scipy.signal

from flexarm.errors import FlexarmError, require_positive
from flexarm.ident.data import plain


def _setup(duration, dt, n_channels, amplitude, operating_point):
    duration = require_positive("duration", duration)
    dt = require_positive("dt", dt)
    m = int(n_channels)
    if m < 1:
        raise FlexarmError(f"n_channels must be >= 1, got {plain(n_channels)}")
    N = int(round(duration / dt))
    if N < 2:
        raise FlexarmError(f"duration {duration} s is shorter than two samples of {dt} s")
    amp = np.broadcast_to(np.asarray(amplitude, dtype=float), (m,)).copy()
    if np.any(~np.isfinite(amp)) or np.any(amp <= 0):
        raise FlexarmError(f"amplitude must be positive, got {plain(amplitude)}")
    op = np.zeros(m) if operating_point is None else np.asarray(operating_point, dtype=float)
    if op.shape != (m,) or not np.all(np.isfinite(op)):
        raise FlexarmError(f"operating_point must be {m} finite angles [rad], got {plain(op)}")
    return N, dt, m, amp, op


def multisine(duration: float, dt: float, n_channels: int = 3, amplitude=0.05,
              f_min: float = 0.1, f_max: float | None = None, operating_point=None,
              seed: int = 0, period: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Periodic multisine with Schroeder phases, peak ``amplitude`` [rad] per channel.

    ``period`` [s] (default ``duration``) sets the frequency grid ``1/period``; the record
    repeats it. A Schroeder multisine sweeps its band once per period like a chirp, so
    identify on whole periods (e.g. ``period = duration / 4`` and hold out one period):
    a fraction of a period covers only part of the band.

    ``f_max`` defaults to the last harmonic below the Nyquist frequency: subspace
    identification needs the input to be persistently exciting over the whole horizon, and
    a band ending below Nyquist leaves the input block Hankel matrix nearly singular for
    long horizons (Szegő: a fraction of its eigenvalues ~ the empty fraction of the band
    tends to zero), so ``identify`` warns or refuses.

    The harmonics of ``1/duration`` in ``[f_min, f_max]`` [Hz] are dealt to the channels in
    turn (zippered), so the channels share no frequency. Phases
    ``phi_k = -pi k (k - 1) / K`` (Schroeder, low crest factor) plus a seeded random offset
    per channel.
    """
    N, dt, m, amp, op = _setup(duration, dt, n_channels, amplitude, operating_point)
    T = N * dt if period is None else int(round(require_positive("period", period) / dt)) * dt
    if T < 2 * dt:
        raise FlexarmError(f"period {period} s is shorter than two samples of {dt} s")
    f_min = require_positive("f_min", f_min)
    f_max = 0.5 / dt - 1.0 / T if f_max is None else require_positive("f_max", f_max)
    if f_max <= f_min or f_max >= 0.5 / dt:
        raise FlexarmError(f"need f_min < f_max < Nyquist {0.5 / dt} Hz, got {f_min}, {f_max}")
    harmonics = np.arange(int(np.ceil(f_min * T)), int(np.floor(f_max * T)) + 1)
    harmonics = harmonics[harmonics > 0]
    if harmonics.size < m:
        raise FlexarmError(f"period {T} s too short for {m} channels in [{f_min}, {f_max}] Hz")
    rng = np.random.default_rng(seed)
    t = np.arange(N) * dt
    u = np.empty((N, m))
    for j in range(m):
        h = harmonics[j::m]
        K = h.size
        k = np.arange(1, K + 1)
        phase = -np.pi * k * (k - 1) / K + rng.uniform(0, 2 * np.pi)
        s = np.cos(2 * np.pi * np.outer(t, h / T) + phase).sum(axis=1)
        u[:, j] = op[j] + amp[j] * s / np.max(np.abs(s))
    return t, u


def shaped_multisine(duration: float, dt: float, amplitude, operating_point, period: float,
                     f_band: float = 2.0, floor: float = 0.2, seed: int = 0):
    """Joint references ``q0 + a * (w_low + floor * w_full) / max|.|`` [rad].

    ``w_low`` is a Schroeder multisine over ``[1/period, f_band]`` Hz, ``w_full`` one over
    ``[1/period, Nyquist)`` (independent phases, :func:`multisine`), so most of the power
    lies where the system responds (the paper's P-controlled arm, experiment 3: joint loops
    of ~0.5 Hz bandwidth) while the full-band floor keeps the input block Hankel matrix well
    conditioned for a horizon of 30 block rows (a band-limited input alone is not
    persistently exciting: ``identify`` refuses it). Peak per channel: ``amplitude``.

    Returns ``(t, u)`` with t (N,) [s] and u (N, m) [rad]; periodic with ``period``.
    """
    amp = np.asarray(amplitude, dtype=float)
    q0 = np.asarray(operating_point, dtype=float)
    m = q0.size
    f_band = require_positive("f_band", f_band)
    t, w1 = multisine(duration, dt, m, amplitude=1.0, f_min=1.0 / period, f_max=f_band,
                      seed=seed, period=period)
    w = w1
    if floor > 0:
        _, w2 = multisine(duration, dt, m, amplitude=1.0, f_min=1.0 / period,
                          seed=seed + 1, period=period)
        w = w1 + float(floor) * w2
    return t, q0 + amp * w / np.max(np.abs(w), axis=0)


def prbs(duration: float, dt: float, n_channels: int = 3, amplitude=0.05, hold: int = 1,
         operating_point=None, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Pseudo-random binary sequences of levels ``+-amplitude`` [rad], held ``hold`` samples.

    Maximum-length sequences (:func:`scipy.signal.max_len_seq`) long enough to cover the
    record, one seeded random circular shift per channel.
    """
    N, dt, m, amp, op = _setup(duration, dt, n_channels, amplitude, operating_point)
    hold = int(hold)
    if hold < 1:
        raise FlexarmError(f"hold must be >= 1 sample, got {hold}")
    n_bits = max(4, int(np.ceil(np.log2(N / hold + 1))))
    seq = scipy.signal.max_len_seq(n_bits)[0].astype(float) * 2.0 - 1.0
    rng = np.random.default_rng(seed)
    t = np.arange(N) * dt
    u = np.empty((N, m))
    L = seq.size
    for j in range(m):
        shift = int(rng.integers(0, L)) + j * (L // max(m, 1))
        bits = np.roll(seq, -shift)
        v = np.repeat(bits, hold)
        v = np.resize(v, N)
        u[:, j] = op[j] + amp[j] * v
    return t, u


def chirp(duration: float, dt: float, n_channels: int = 3, amplitude=0.05, f0: float = 0.1,
          f1: float = 10.0, method: str = "logarithmic", operating_point=None,
          seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Swept sines from ``f0`` to ``f1`` [Hz], amplitude [rad].

    Even channels sweep up, odd ones down; channels 2k and 2k+1 are shifted by k quarter
    periods (cos / sin pairs) on top of one seeded random start phase, so that up to four
    channels are nearly uncorrelated.
    """
    N, dt, m, amp, op = _setup(duration, dt, n_channels, amplitude, operating_point)
    f0 = require_positive("f0", f0)
    f1 = require_positive("f1", f1)
    if max(f0, f1) >= 0.5 / dt:
        raise FlexarmError(f"chirp frequencies must stay below Nyquist {0.5 / dt} Hz")
    rng = np.random.default_rng(seed)
    t = np.arange(N) * dt
    T = t[-1]
    u = np.empty((N, m))
    base = float(rng.uniform(0, 360))
    for j in range(m):
        a, b = (f0, f1) if j % 2 == 0 else (f1, f0)
        phi = base + 90.0 * (j // 2)
        u[:, j] = op[j] + amp[j] * scipy.signal.chirp(t, a, T, b, method=method, phi=phi)
    return t, u
