"""Gain-adaptive direct strain feedback: the strain gain follows the measured vibration.

A fixed DSFB gain "allow[s] noise feedback once the strain has subsided" (paper,
introduction, on refs. 3-5); refs. 6 and 7 (the Gifu group) vary the feedback gain with
the state of the vibration — a neural network tunes it online so that the root moment goes
to zero — and report better results than a fixed gain. :class:`AdaptiveDSFBController`
keeps that principle with a stated, bounded law instead of a trained network: the gain of
each fed-back joint is scheduled on the amplitude of the vibration its own gauge measures,
high while the link rings, low once the strain has subsided to the noise.

Law (every sample ``t_k``, per fed-back channel j, signal ``s_j`` [V] as fed back):

1. vibration part ``v_j = HP(s_j)``: a 2nd-order Butterworth high-pass at ``highpass_hz``
   (``scipy.signal.butter``, discretised at the loop period; the steady gravity strain and
   the slow strain of the trajectory are removed), started at its steady state on the
   first sample;
2. amplitude ``a_j = sqrt(m_j)``, ``m_j <- m_j + alpha (2 v_j^2 - m_j)``,
   ``alpha = T / (tau + T)`` (exponential mean of ``2 v^2`` over ``tau`` seconds: the
   amplitude of a sinusoid);
3. gain ``k_j = ks_min + (ks_max - ks_min) a_j / (a_j + amplitude_ref)``, so
   ``ks_min <= k_j < ks_max`` always, half-way at ``a_j = amplitude_ref``;
4. command ``u_j = K_p (q_ref,j - q_j) + k_j s_j`` (the DSFB of
   :class:`~flexarm.control.joint.DSFBController`, steady-strain compensation included if
   a ``strain_model`` is given).

Stability: every frozen combination of gains in ``[ks_min, ks_max]`` per channel is
checked on the linearised sampled loop by
:func:`flexarm.control.dsfb_stability.gain_box_radius`; the result holds for gains that
vary slowly against the loop's dynamics (``tau`` of several vibration periods).

References
----------
Paper (Maeno et al.), section 1 (fixed gains feed noise back; adaptive gains of refs. 6, 7
do better) and section 4 (DSFB, K_S = 0.4). Ref. 6: Njeri, Sasaki, Matsushita, "Gain
tuning for high-speed vibration control of a multilink flexible manipulator using
artificial neural network", ASME J. Vib. Acoust. 141 (2019). Ref. 7: Sasaki, Asai, Shimizu,
Ito, "Self-tuning control of a two-link flexible manipulator using neural networks",
ICCAS-SICE 2009. Ref. 4 (Luo, Sakawa, "Gain adaptive direct strain feedback control of
flexible robot arms", TENCON 1993) is the same idea for Luo's DSFB; its law is not given
in the seed, so it is not reproduced here.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy import signal

from flexarm.control.joint import PAPER_KP, DSFBController
from flexarm.errors import FlexarmError, require_nonnegative, require_positive
from flexarm.sim.loop import DEFAULT_PERIOD


class AdaptiveDSFBController(DSFBController):
    """P control plus DSFB whose gain is scheduled on the measured vibration amplitude.

    Parameters
    ----------
    reference, kp, joints, channels, strain_sensor, strain_model, feedforward, sensor :
        as :class:`~flexarm.control.joint.DSFBController`.
    ks_max : float or sequence
        Upper bound of the strain gain [(rad/s)/V] per fed-back joint (never reached).
    amplitude_ref : float or sequence
        Vibration amplitude [V] at which the gain is half-way between its bounds.
    ks_min : float or sequence
        Lower bound [(rad/s)/V] (default 0: no strain fed back while the links are still).
    highpass_hz : float
        Corner of the high-pass that separates the vibration from the steady strain [Hz]
        (default 1 Hz: below the paper's 3 Hz mode, above the 0.2 Hz circle).
    tau : float
        Averaging time of the amplitude [s] (default 0.5 s, 1.5 periods of the 3 Hz mode).
    period : float
        Loop sample period [s] the filters are designed for (paper: 0.01 s).

    Attributes
    ----------
    gain : (J,) the gains of the last step [(rad/s)/V]; ``gains`` : list of them, one per
    step since :meth:`reset` (for the report).
    """

    def __init__(self, reference, ks_max, amplitude_ref, ks_min=0.0, kp=PAPER_KP,
                 joints: Sequence[int] = (1, 2), channels: Sequence[int] = (0, 3),
                 highpass_hz: float = 1.0, tau: float = 0.5,
                 period: float = DEFAULT_PERIOD, strain_sensor: str = "strain",
                 strain_model=None, feedforward: bool = False, sensor: str = "encoder") -> None:
        super().__init__(reference, kp=kp, ks=ks_max, joints=joints, channels=channels,
                         strain_sensor=strain_sensor, strain_model=strain_model,
                         feedforward=feedforward, sensor=sensor)
        J = len(self.joints)
        self.ks_max = self.ks.copy()
        self.ks_min = np.broadcast_to(np.asarray(ks_min, dtype=float), (J,)).copy()
        for k in self.ks_min:
            require_nonnegative("ks_min", k)
        if np.any(self.ks_min > self.ks_max):
            raise FlexarmError(f"ks_min {self.ks_min.tolist()} exceeds ks_max "
                               f"{self.ks_max.tolist()}")
        self.amplitude_ref = np.broadcast_to(np.asarray(amplitude_ref, dtype=float),
                                             (J,)).copy()
        for a in self.amplitude_ref:
            require_positive("amplitude_ref", a)
        self.period = require_positive("period", period)
        self.highpass_hz = require_positive("highpass_hz", highpass_hz)
        if self.highpass_hz >= 0.5 / self.period:
            raise FlexarmError(f"highpass_hz {highpass_hz} must lie below the Nyquist rate "
                               f"{0.5 / self.period:g} Hz")
        self.tau = require_positive("tau", tau)
        self._sos = signal.butter(2, self.highpass_hz, "highpass", fs=1.0 / self.period,
                                  output="sos")
        self._alpha = self.period / (self.tau + self.period)
        self.reset()

    def reset(self) -> None:
        self._zi = None
        self._m = np.zeros(len(self.joints))
        self.gain = self.ks_min.copy()
        self.gains: list[np.ndarray] = []

    def scheduled_gain(self, amplitude) -> np.ndarray:
        """The gain law ``ks_min + (ks_max - ks_min) a / (a + amplitude_ref)`` for
        amplitudes ``a`` [V] (J,)."""
        a = np.asarray(amplitude, dtype=float)
        return self.ks_min + (self.ks_max - self.ks_min) * a / (a + self.amplitude_ref)

    def step(self, t, measurement):
        u, q = self.joint_command(t, measurement)
        s = self.strain_signal(measurement, q)
        if self._zi is None:  # the filter at rest on the first sample's value
            self._zi = signal.sosfilt_zi(self._sos)[:, :, None] * s[None, None, :]
        v, self._zi = signal.sosfilt(self._sos, s[None, :], axis=0, zi=self._zi)
        self._m += self._alpha * (2.0 * v[0] ** 2 - self._m)
        self.gain = self.scheduled_gain(np.sqrt(self._m))
        self.gains.append(self.gain.copy())
        u = u.copy()
        u[self.joints] += self.gain * s
        return u
