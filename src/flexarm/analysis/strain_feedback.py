"""What strain feedback does to the tip: slow path error, root-to-tip delay, steady strain.

Three measurements behind the claims of the paper's section 4:

- :func:`low_frequency_error`: the tip path's error content below 2 Hz ("the increase in
  the frequency component below 2 Hz was considered to be due to the effect of gravity on
  the feedback steady strain signal", Fig. 8b), as the band RMS (:func:`band_rms`) of the
  tip's geometric error to the ideal circle (:func:`circle_path_error`);
- :func:`root_to_tip_delay`: the lag of the tip motion behind the root strain at the 3 Hz
  mode, from the phase of their cross-spectrum ("there was a delay before the vibration
  generated at the root was transmitted to the tip"), with coherence and the random
  error of the phase; :func:`strain_tip_direction` gives the direction along which a
  positive root strain moves the tip (the sign of the relation);
- :func:`steady_strain_removal`: how much of the measured steady strain the compensated
  DSFB signal still carries ("feed back the amount obtained by subtracting the magnitude
  of steady strain when the manipulator was tilted").

References
----------
Paper (Maeno et al.), section 4 (Figs. 7, 8). Bendat & Piersol, *Random Data*, 4th ed.,
sections 9.2-9.3 (cross-spectral phase and its random error ``sqrt(1 - g2) /
(sqrt(g2) sqrt(2 n_d))`` rad for coherence g2 over n_d averages).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass

import numpy as np
from scipy import signal

from flexarm.errors import FlexarmError, require_finite_array, require_positive

LOW_BAND_HZ = 2.0
"""Upper edge of the paper's "frequency component below 2 Hz" [Hz]."""


def band_rms(x, fs: float, f_lo: float, f_hi: float, detrend: str | bool = "constant",
             window: str = "hann") -> np.ndarray:
    """RMS of the part of ``x`` between ``f_lo`` and ``f_hi`` [Hz], in the units of ``x``.

    ``sqrt(sum_{f_lo <= f_k <= f_hi} P(f_k) df)`` with ``P`` the periodogram (power
    spectral density, ``scipy.signal.periodogram``, ``window``, density scaling) along
    axis 0: by Parseval the band's share of the mean square (a sinusoid of amplitude A
    inside the band gives ``A / sqrt(2)``; its window leakage stays within a few bins).
    ``detrend`` ("constant": the mean removed, so the band starts above 0 Hz; False: the
    mean counts in the 0 Hz bin). Returns one value per column (a float for 1-D ``x``).
    """
    x = require_finite_array("signal", x)
    fs = require_positive("fs", fs)
    if x.shape[0] < 8:
        raise FlexarmError(f"signal too short for a band RMS ({x.shape[0]} samples)")
    if not 0.0 <= f_lo < f_hi:
        raise FlexarmError(f"band must satisfy 0 <= f_lo < f_hi, got [{f_lo}, {f_hi}]")
    f, P = signal.periodogram(x, fs=fs, window=window, detrend=detrend, axis=0,
                              scaling="density")
    m = (f >= f_lo) & (f <= f_hi)
    if not np.any(m):
        raise FlexarmError(f"no spectral line within [{f_lo}, {f_hi}] Hz (resolution "
                           f"{f[1] - f[0]:.3g} Hz)")
    return np.sqrt(np.sum(P[m], axis=0) * (f[1] - f[0]))


def circle_path_error(points, circle) -> np.ndarray:
    """Geometric error of tip ``points`` (K, 3) [m] to the ideal circle: columns radial
    error ``rho - R`` and out-of-plane offset ``h`` [m] (``rho`` the in-plane distance to
    the circle's centre, ``h`` along its normal). The error along the circle (a lag) does
    not enter, as in the paper's radius error and centre deviation (section 3)."""
    P = require_finite_array("points", points)
    if P.ndim != 2 or P.shape[1] != 3:
        raise FlexarmError(f"points must have shape (K, 3), got {P.shape}")
    d = P - np.asarray(circle.centre, dtype=float)
    n = np.asarray(circle.normal, dtype=float)
    n = n / np.linalg.norm(n)
    h = d @ n
    rho = np.linalg.norm(d - h[:, None] * n, axis=1)
    return np.c_[rho - float(circle.radius), h]


def low_frequency_error(points, circle, fs: float, f_max: float = LOW_BAND_HZ) -> float:
    """Tip path error content below ``f_max`` [Hz]: ``sqrt(sum_c band_rms(e_c)^2)`` [m]
    over the radial and out-of-plane errors (:func:`circle_path_error`) with their means
    removed, band ``(0, f_max]``.

    A centre offset of the traced circle shows in the radial error at the circle's
    frequency (0.2 Hz at 1.25 rad/s), a pose-dependent sag at its harmonics; the constant
    radius error (the mean) is left out, so the measure is the varying part of the slow
    error, not the tip positions' own spectrum (which below 2 Hz is the commanded 0.15 m
    circle itself).
    """
    e = circle_path_error(points, circle)
    return float(np.sqrt(np.sum(band_rms(e, fs, 0.0, f_max, detrend="constant") ** 2)))


@dataclass(frozen=True)
class DelayEstimate:
    """Lag of ``y`` behind ``x`` at one frequency, from their cross-spectrum.

    Attributes
    ----------
    frequency_hz : where ``|P_xy|`` peaks in the searched band [Hz].
    phase_rad : ``arg P_xy`` there, in (-pi, pi] (negative: y lags x).
    delay_s : ``-phase / (2 pi f)`` [s] (positive: y after x; unique within +-half a
        period).
    coherence : magnitude-squared coherence at that frequency [0, 1].
    phase_std_rad, delay_std_s : random error of the phase estimate
        ``sqrt(1 - g2) / (sqrt(g2) sqrt(2 n_d))`` and of the delay.
    segments : number of averaged segments n_d (50 % overlap counted as
        ``(K - L) / (L / 2) + 1``).
    """

    frequency_hz: float
    phase_rad: float
    delay_s: float
    coherence: float
    phase_std_rad: float
    delay_std_s: float
    segments: int

    def to_dict(self) -> dict:
        """The fields by name (for ``metrics.json``)."""
        return asdict(self)


def root_to_tip_delay(strain, tip, fs: float, f0: float = 3.0, band: float = 1.0,
                      nperseg: int = 256) -> DelayEstimate:
    """Delay of the tip motion behind the root strain near ``f0`` [Hz].

    ``P_xy = scipy.signal.csd(strain, tip)`` (Welch, Hann segments of ``nperseg``
    samples, 50 % overlap, linear detrend; ``P_xy = conj(X) Y``, so ``y(t) = x(t - d)``
    gives ``arg P_xy = -2 pi f d``); the frequency is the bin of largest ``|P_xy|`` in
    ``f0 +- band``, the delay ``-arg P_xy / (2 pi f)``, the coherence
    ``scipy.signal.coherence`` at that bin.

    Parameters
    ----------
    strain : (K,) root strain signal (e.g. gauge output [V] times its polarity).
    tip : (K,) tip displacement along one direction [m] (e.g. the motion capture
        projected on :func:`strain_tip_direction`, so that a positive strain and a
        positive tip displacement belong together).
    fs : sample rate [Hz].
    """
    x = require_finite_array("strain", strain).reshape(-1)
    y = require_finite_array("tip", tip).reshape(-1)
    if x.shape != y.shape:
        raise FlexarmError(f"strain and tip must have the same length, got {x.size} and "
                           f"{y.size}")
    nperseg = int(min(nperseg, x.size))
    if nperseg < 16:
        raise FlexarmError(f"signals too short for a cross-spectrum ({x.size} samples)")
    kw = dict(fs=require_positive("fs", fs), nperseg=nperseg, detrend="linear")
    f, Pxy = signal.csd(x, y, **kw)
    _, Cxy = signal.coherence(x, y, **kw)
    m = np.flatnonzero((f >= f0 - band) & (f <= f0 + band))
    if m.size == 0:
        raise FlexarmError(f"no spectral line within {f0} +- {band} Hz (resolution "
                           f"{f[1] - f[0]:.3g} Hz)")
    k = int(m[np.argmax(np.abs(Pxy[m]))])
    fk, ph, g2 = float(f[k]), float(np.angle(Pxy[k])), float(Cxy[k])
    n_d = int((x.size - nperseg) // (nperseg // 2) + 1)
    sd = float(np.sqrt(max(1.0 - g2, 0.0)) / (np.sqrt(max(g2, 1e-300)) * np.sqrt(2 * n_d)))
    w = 2 * np.pi * fk
    return DelayEstimate(fk, ph, -ph / w, g2, sd, sd / w, n_d)


def strain_tip_direction(model, theta, link: int, component: int = 0,
                         h: float = 1e-6) -> np.ndarray:
    """Unit vector (3,) along which a positive root strain of ``link`` (``component``
    0 in-plane, 1 out-of-plane bending, 2 torsion) moves the tip, at the static
    equilibrium of pose ``theta`` [rad]: ``sign(dS/d delta_i) dtip/d delta_i`` for the
    modal coordinate ``delta_i`` that strains the gauge most (the tip Jacobian by
    central differences of step ``h``)."""
    theta = np.asarray(theta, dtype=float)
    N = int(model.n_joints)
    row = np.asarray(model.strain_matrix)[3 * int(link) + int(component)]
    if not np.any(row):
        raise FlexarmError(f"no modal coordinate strains link {link} component {component}")
    i = int(np.argmax(np.abs(row)))
    q0 = np.asarray(model.equilibrium(theta), dtype=float)
    e = np.zeros(q0.size)
    e[N + i] = h
    d = (np.asarray(model.tip_position(q0 + e)) - np.asarray(model.tip_position(q0 - e))) / (2 * h)
    nrm = float(np.linalg.norm(d))
    if nrm == 0.0:
        raise FlexarmError(f"the mode that strains link {link} does not move the tip")
    return np.sign(row[i]) * d / nrm


def steady_strain_removal(strain, q, strain_model: Callable[[np.ndarray], np.ndarray],
                          channels: Mapping[str, int], to_microstrain=None) -> dict:
    """How much of the steady strain a compensated DSFB signal still carries.

    ``strain`` (K, n_ch) the gauge readings [V] of a run, ``q`` (K, N) the joint angles
    the controller measured [rad], ``strain_model(q)`` the steady (static gravity) signal
    it subtracts [V] (as :class:`~flexarm.control.DSFBController` does). Per channel:
    ``raw_mean`` (mean reading), ``compensated_mean`` (mean of reading minus model),
    ``removed_fraction = 1 - |compensated_mean| / |raw_mean|`` and the RMS of the
    compensated signal; in microstrain when ``to_microstrain`` (e.g.
    ``gauge.to_microstrain``) is given, else volts.
    """
    S = require_finite_array("strain", strain)
    Q = require_finite_array("q", q)
    if S.ndim != 2 or Q.ndim != 2 or S.shape[0] != Q.shape[0]:
        raise FlexarmError(f"strain (K, n_ch) and q (K, N) must have the same length, got "
                           f"{S.shape} and {Q.shape}")
    model = np.array([np.asarray(strain_model(qk), dtype=float).reshape(-1) for qk in Q])
    comp = S - model
    if to_microstrain is not None:
        S, comp = to_microstrain(S), to_microstrain(comp)
    out = {}
    for name, ch in channels.items():
        raw = float(np.mean(S[:, ch]))
        cm = float(np.mean(comp[:, ch]))
        out[name] = {"raw_mean": raw, "compensated_mean": cm,
                     "removed_fraction": 1.0 - abs(cm) / abs(raw) if raw else float("nan"),
                     "compensated_rms": float(np.sqrt(np.mean(comp[:, ch] ** 2)))}
    return out
