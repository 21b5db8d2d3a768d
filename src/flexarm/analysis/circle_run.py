"""Metrics of one run on the paper's circle: the tip path against the ideal circle, the tip
and root-strain spectra near the 3 Hz and 7 Hz peaks, joint rates and commands.

:func:`circle_run_metrics` analyses a :class:`~flexarm.sim.loop.LoopLog` after its settling
phase into a typed :class:`CircleMetrics`; :meth:`CircleMetrics.to_dict` gives the layout
written to ``metrics.json``. The tip metrics and spectra use the motion-capture data
(:class:`~flexarm.sim.sensors.MotionCapture`), the noise-free tip is reported beside them,
the strain spectra use the amplifier outputs [V].

References
----------
Paper (Maeno et al.), section 3 (Fig. 4: radius error, centre deviation, the resonance at
about 3 Hz in x, y and z), section 4 (Fig. 7: root-strain spectra at 3 and 7 Hz; Fig. 8).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields

import numpy as np

from flexarm.analysis.circle_fit import circle_metrics
from flexarm.analysis.spectra import (
    amplitude_spectrum,
    dominant_resonance,
    peak_amplitude,
    peak_frequency,
)

RESONANCE_BAND = (1.5, 15.0)
"""Band searched for resonance peaks [Hz] (above the circle's 0.2 Hz and its harmonics)."""
F1, BAND1 = 3.0, 1.0
"""The paper's first resonance [Hz] and the half-band used for its peak amplitude."""
F2, BAND2 = 7.0, 1.5
"""The paper's second peak [Hz] and half-band."""
STRAIN_CHANNELS = {"link1": 0, "link2": 3}
"""Channels (in-plane bending at the root of links 1 and 2) of the default gauge wiring."""
AXES = "xyz"

TRAJECTORY_KEYS = ("radius_error_m", "radius_error_signed_m", "centre_deviation_m",
                   "plane_offset_m", "rms_error_m", "max_error_m", "sync_rms_error_m",
                   "sync_max_error_m", "peak_joint_velocity_rad_s")
"""The headline trajectory metrics of one run (:meth:`CircleMetrics.trajectory`)."""
SUMMARY_KEYS = ("radius_error_m", "centre_deviation_m", "rms_error_m", "max_error_m",
                "peak_3hz", "peak_7hz", "peak_joint_velocity_rad_s")
"""Keys of one controller's summary (:meth:`CircleMetrics.summary`; SI units: m, rad/s)."""


@dataclass(frozen=True)
class PathMetrics:
    """A tip path against the ideal circle (:func:`flexarm.analysis.circle_metrics`) [m]."""

    radius_fit_m: float
    radius_error_m: float
    radius_error_signed_m: float
    centre_fit: list
    centre_deviation_m: float
    plane_offset_m: float
    rms_error_m: float
    max_error_m: float
    sync_rms_error_m: float | None = None
    sync_max_error_m: float | None = None

    def to_dict(self) -> dict:
        """The metrics under their names (sync errors only when computed)."""
        return {f.name: getattr(self, f.name) for f in fields(self)
                if getattr(self, f.name) is not None}

    def lengths(self) -> dict:
        """The metrics in metres (all but the fitted centre)."""
        return {k: v for k, v in self.to_dict().items() if k.endswith("_m")}


@dataclass(frozen=True)
class CircleMetrics:
    """Everything measured on one circle run (after the settling phase).

    Per-axis values are mappings ``{"x", "y", "z"} -> value`` of the tip position's
    amplitude spectrum [m] (``tip_*``: motion capture; ``true_tip_*``: the noise-free
    tip); per-channel values map the gauge channels (:data:`STRAIN_CHANNELS`) to the
    amplifier output's spectrum [V] or mean strain [microstrain]; frequencies in Hz (NaN:
    no peak above the noise floor).
    """

    tip: PathMetrics
    true_tip: PathMetrics
    resonance_hz: Mapping[str, float]
    resonance_true_tip_hz: Mapping[str, float]
    true_tip_peak_3hz_axes_m: Mapping[str, float]
    true_tip_peak_7hz_axes_m: Mapping[str, float]
    tip_peak_3hz_m: Mapping[str, float]
    tip_peak_7hz_m: Mapping[str, float]
    tip_noise_floor_m: Mapping[str, float]
    strain_peak_3hz_v: Mapping[str, float]
    strain_peak_7hz_v: Mapping[str, float]
    strain_resonance_hz: Mapping[str, list]
    strain_noise_floor_v: Mapping[str, float]
    strain_mean_ue: Mapping[str, float]
    peak_joint_velocity_rad_s: float
    peak_joint_velocity_per_joint_rad_s: list
    peak_command: float
    duration_s: float

    @property
    def peak_3hz(self) -> float:
        """Largest motion-capture tip peak near 3 Hz over x, y, z [m]."""
        return max(self.tip_peak_3hz_m.values())

    @property
    def peak_7hz(self) -> float:
        """Largest motion-capture tip peak near 7 Hz over x, y, z [m]."""
        return max(self.tip_peak_7hz_m.values())

    @property
    def true_tip_peak_3hz(self) -> float:
        """Largest noise-free tip peak near 3 Hz over x, y, z [m]."""
        return max(self.true_tip_peak_3hz_axes_m.values())

    @property
    def true_tip_peak_7hz(self) -> float:
        """Largest noise-free tip peak near 7 Hz over x, y, z [m]."""
        return max(self.true_tip_peak_7hz_axes_m.values())

    def to_dict(self) -> dict:
        """The ``metrics.json`` layout: the motion-capture path metrics at the top level,
        ``true_tip`` (its lengths), then the spectra, rates and commands."""
        out = self.tip.to_dict()
        out["true_tip"] = self.true_tip.lengths()
        for f in fields(self)[2:]:
            v = getattr(self, f.name)
            out[f.name] = dict(v) if isinstance(v, Mapping) else v
        return out

    def trajectory(self) -> dict:
        """The headline trajectory metrics (:data:`TRAJECTORY_KEYS`)."""
        d = self.tip.to_dict()
        d["peak_joint_velocity_rad_s"] = self.peak_joint_velocity_rad_s
        return {k: d[k] for k in TRAJECTORY_KEYS}

    def summary(self) -> dict:
        """The per-controller summary of the report's side-by-side table
        (:data:`SUMMARY_KEYS`): path errors, largest 3 Hz / 7 Hz motion-capture tip peak."""
        return {"radius_error_m": self.tip.radius_error_m,
                "centre_deviation_m": self.tip.centre_deviation_m,
                "rms_error_m": self.tip.rms_error_m,
                "max_error_m": self.tip.max_error_m,
                "peak_3hz": self.peak_3hz,
                "peak_7hz": self.peak_7hz,
                "peak_joint_velocity_rad_s": self.peak_joint_velocity_rad_s}


def _per_axis(f, A, fn) -> dict[str, float]:
    return {ax: fn(f, A[:, k]) for k, ax in enumerate(AXES)}


def circle_run_metrics(log, circle, settle: float, gauge,
                       channels: Mapping[str, int] = STRAIN_CHANNELS) -> CircleMetrics:
    """Analyse one circle run after its first ``settle`` seconds (the hold at the start).

    Parameters
    ----------
    log : :class:`flexarm.sim.loop.LoopLog` with the ``"mocap"`` and ``"strain"`` readings.
    circle : :class:`flexarm.trajectory.CircleTrajectory`, the ideal path (time from the
        end of the settling phase).
    settle : float
        Length of the initial hold [s].
    gauge : :class:`flexarm.sim.sensors.StrainGauge` that produced ``"strain"`` (for the
        conversion to microstrain).
    channels : mapping name -> strain channel analysed.
    """
    tail = log.after(settle)
    t = tail.t - settle
    tip = tail.measurements["mocap"]
    f, A = amplitude_spectrum(tip, log.fs)
    ft, At = amplitude_spectrum(tail.tip, log.fs)
    band = (f >= RESONANCE_BAND[0]) & (f <= RESONANCE_BAND[1])
    strain = tail.measurements["strain"]
    fs_, As = amplitude_spectrum(strain, log.fs)
    bs = (fs_ >= RESONANCE_BAND[0]) & (fs_ <= RESONANCE_BAND[1])
    micro = gauge.to_microstrain(strain)
    qd = log.qd if log.qd is not None else np.diff(log.q, axis=0) / log.period
    return CircleMetrics(
        tip=PathMetrics(**circle_metrics(tip, circle, t)),
        true_tip=PathMetrics(**circle_metrics(tail.tip, circle, t)),
        resonance_hz=_per_axis(f, A, lambda f_, a: dominant_resonance(f_, a, *RESONANCE_BAND)),
        resonance_true_tip_hz=_per_axis(
            ft, At, lambda f_, a: dominant_resonance(f_, a, *RESONANCE_BAND)),
        true_tip_peak_3hz_axes_m=_per_axis(ft, At, lambda f_, a: peak_amplitude(f_, a, F1,
                                                                                BAND1)),
        true_tip_peak_7hz_axes_m=_per_axis(ft, At, lambda f_, a: peak_amplitude(f_, a, F2,
                                                                                BAND2)),
        tip_peak_3hz_m=_per_axis(f, A, lambda f_, a: peak_amplitude(f_, a, F1, BAND1)),
        tip_peak_7hz_m=_per_axis(f, A, lambda f_, a: peak_amplitude(f_, a, F2, BAND2)),
        tip_noise_floor_m={ax: float(np.median(A[band, k])) for k, ax in enumerate(AXES)},
        strain_peak_3hz_v={n: peak_amplitude(fs_, As[:, ch], F1, BAND1)
                           for n, ch in channels.items()},
        strain_peak_7hz_v={n: peak_amplitude(fs_, As[:, ch], F2, BAND2)
                           for n, ch in channels.items()},
        strain_resonance_hz={n: [peak_frequency(fs_, As[:, ch], F1, BAND1),
                                 peak_frequency(fs_, As[:, ch], F2, BAND2)]
                             for n, ch in channels.items()},
        strain_noise_floor_v={n: float(np.median(As[bs, ch])) for n, ch in channels.items()},
        strain_mean_ue={n: float(np.mean(micro[:, ch])) for n, ch in channels.items()},
        peak_joint_velocity_rad_s=float(np.max(np.abs(qd))),
        peak_joint_velocity_per_joint_rad_s=np.max(np.abs(qd), axis=0).tolist(),
        peak_command=float(np.max(np.abs(log.commands))),
        duration_s=float(t[-1] + log.period),
    )
