"""Spectra of tip positions and strains, and resonance peak detection.

References
----------
Paper (Maeno et al.), section 3 (Fig. 4b: FFT of x, y, z, resonance near 3 Hz) and section
4 (Figs. 7 and 8b: strain and tip spectra with and without DSFB, peaks near 3 and 7 Hz).
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from flexarm.errors import FlexarmError, require_finite_array, require_positive


def amplitude_spectrum(x, fs: float, detrend: str = "linear", window: str = "hann"):
    """Single-sided amplitude spectrum of ``x`` (detrended, windowed FFT).

    Parameters
    ----------
    x : (K,) or (K, m) signal (columns are channels), e.g. tip position [m].
    fs : sample rate [Hz].
    detrend : "linear", "constant" or "none".
    window : scipy window name (amplitude-corrected: a sinusoid of amplitude A gives a
        peak of about A).

    Returns
    -------
    f : (K//2+1,) frequencies [Hz]; A : amplitudes in the units of ``x``, same trailing shape.
    """
    x = require_finite_array("signal", x)
    fs = require_positive("fs", fs)
    if x.shape[0] < 8:
        raise FlexarmError(f"signal too short for a spectrum ({x.shape[0]} samples)")
    if detrend != "none":
        x = signal.detrend(x, axis=0, type=detrend)
    w1 = signal.get_window(window, x.shape[0])
    w = w1.reshape((-1,) + (1,) * (x.ndim - 1))
    X = np.fft.rfft(x * w, axis=0)
    A = 2.0 * np.abs(X) / w1.sum()
    A[0] /= 2.0
    return np.fft.rfftfreq(x.shape[0], 1.0 / fs), A


def psd(x, fs: float, nperseg: int | None = None, detrend: str = "linear"):
    """Welch power spectral density (``scipy.signal.welch``), [units^2/Hz]; along axis 0."""
    x = require_finite_array("signal", x)
    fs = require_positive("fs", fs)
    nperseg = min(x.shape[0], nperseg or 1024)
    return signal.welch(x, fs=fs, nperseg=nperseg, detrend=detrend, axis=0)


def peak_amplitude(f, P, f0: float, band: float) -> float:
    """Largest value of spectrum ``P`` in ``[f0 - band, f0 + band]`` [Hz].

    ``P`` 1-D (one channel). Raises :class:`FlexarmError` if no bin lies in the band.
    """
    f = np.asarray(f, dtype=float)
    P = np.asarray(P, dtype=float)
    m = (f >= f0 - band) & (f <= f0 + band)
    if not np.any(m):
        raise FlexarmError(f"no spectral line within {f0} +- {band} Hz (resolution "
                           f"{f[1] - f[0] if f.size > 1 else float('nan'):.3g} Hz)")
    return float(P[m].max())


def peak_frequency(f, P, f0: float, band: float) -> float:
    """Frequency [Hz] of the largest value of ``P`` within ``f0 +- band``, refined by a
    parabola through the three bins around it."""
    f = np.asarray(f, dtype=float)
    P = np.asarray(P, dtype=float)
    m = np.flatnonzero((f >= f0 - band) & (f <= f0 + band))
    if m.size == 0:
        raise FlexarmError(f"no spectral line within {f0} +- {band} Hz")
    i = int(m[np.argmax(P[m])])
    if 0 < i < f.size - 1:
        y0, y1, y2 = P[i - 1], P[i], P[i + 1]
        den = y0 - 2 * y1 + y2
        if den < 0:
            return float(f[i] + 0.5 * (y0 - y2) / den * (f[1] - f[0]))
    return float(f[i])


def find_resonances(f, P, fmin: float = 1.0, fmax: float | None = None,
                    rel_prominence: float = 0.1, max_peaks: int = 5,
                    min_snr: float | None = None) -> np.ndarray:
    """Resonance peaks of a spectrum in ``[fmin, fmax]`` (``scipy.signal.find_peaks``).

    A peak must stand out by ``rel_prominence`` times the largest value in the band
    (prominence) and, if ``min_snr`` is given, be at least ``min_snr`` times the median of
    the band (the noise floor). Returns up to ``max_peaks`` frequencies [Hz], strongest
    first (empty if none).
    """
    f = np.asarray(f, dtype=float)
    P = np.asarray(P, dtype=float)
    fmax = f[-1] if fmax is None else fmax
    m = np.flatnonzero((f >= fmin) & (f <= fmax))
    if m.size < 3:
        return np.array([])
    seg = P[m]
    peaks, props = signal.find_peaks(seg, prominence=rel_prominence * seg.max())
    if min_snr is not None:
        peaks = peaks[seg[peaks] >= min_snr * np.median(seg)]
    if peaks.size == 0:
        return np.array([])
    order = np.argsort(seg[peaks])[::-1][:max_peaks]
    return f[m][peaks[order]]


def dominant_resonance(f, P, fmin: float = 1.0, fmax: float | None = None,
                       min_snr: float = 4.0) -> float:
    """The strongest resonance peak in ``[fmin, fmax]`` [Hz]; NaN if no peak reaches
    ``min_snr`` times the band's median (noise floor)."""
    r = find_resonances(f, P, fmin, fmax, min_snr=min_snr)
    return float(r[0]) if r.size else float("nan")
