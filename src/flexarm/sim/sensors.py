"""Sensor models between the plant and the controller: encoders, strain gauges, motion capture.

Each sensor turns the plant's physical outputs (:meth:`flexarm.sim.plant.Plant.outputs`)
into what the controller would read on the rig, at the loop's sample instants. Noise comes
from a :class:`numpy.random.Generator` created from an explicit seed; :meth:`reset`
restarts the stream, so the same seed gives the same numbers.

Every sensor has ``name`` (the key of its reading in the measurement dict), ``reset(seed)``
and ``measure(t, outputs) -> np.ndarray``.

References
----------
Paper (Maeno et al.), section 2: 1000 pulse/rev optical encoders on the motors, strain
gauges at the roots of links 1 and 2 by the 2-gauge method with bridge and Kyowa
DPM713B/DPM913B amplifiers, A/D sampling at 0.01 s, OptiTrack tip marker at 100 Hz.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence

import numpy as np

from flexarm.errors import FlexarmError, require_nonnegative, require_positive


class Sensor:
    """Base class: a named, seeded measurement of the plant outputs."""

    name: str = "sensor"

    def __init__(self, seed: int | None = 0) -> None:
        self.seed = seed
        self.rng = np.random.default_rng(seed)

    def reset(self, seed: int | None = None) -> None:
        """Restart the noise stream (from ``seed`` if given, else the constructor's seed)."""
        if seed is not None:
            self.seed = seed
        self.rng = np.random.default_rng(self.seed)

    def measure(self, t: float, outputs: dict[str, np.ndarray]) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    @staticmethod
    def _output(outputs, key):
        if key not in outputs:
            raise FlexarmError(f"the plant does not provide output {key!r} needed by this sensor")
        return np.asarray(outputs[key], dtype=float)


def gear_ratios(value, name: str = "gear_ratio") -> float | np.ndarray:
    """A gear ratio (float) or one per joint (1-D array), each positive and finite;
    :class:`FlexarmError` naming ``name`` otherwise."""
    if np.ndim(value) == 0:
        return require_positive(name, value)
    v = np.asarray(value, dtype=float)
    if v.ndim != 1 or v.size == 0 or not np.all(np.isfinite(v) & (v > 0)):
        raise FlexarmError(f"{name} must be a positive number or one positive number per "
                           f"joint, got {value!r}")
    return v


def motor_encoder_gear_ratio(model) -> np.ndarray:
    """Gear ratio between each motor and its joint of ``model`` (N,) (its description's
    ``motor.gear_ratio``): the paper's encoders sit on the motor shafts (section 2: "the
    motor shaft encoder"), so each count is 1/n of a pulse at the joint
    (``Encoder(gear_ratio=motor_encoder_gear_ratio(model))``)."""
    return np.array([float(j.motor.gear_ratio) for j in model.description.joints])


class Encoder(Sensor):
    """Incremental optical encoders on the joints, quantised joint angles [rad].

    Parameters
    ----------
    pulses_per_rev : int
        Line count of the encoder (paper: 1000 pulse/rev).
    quadrature : {1, 2, 4}
        Edge decoding. Default 4 (x4 quadrature decoding of the A/B channels, the usual
        dSPACE encoder interface setting; the paper does not state it): 4000 counts/rev,
        resolution 2 pi / 4000 = 1.57e-3 rad.
    gear_ratio : float or sequence of float
        Motor turns per joint turn (encoder on the motor shaft), one for all joints or one
        per joint. The paper gives no gear ratio; default 1 (encoder resolution referred
        to the joint as stated).
    name : str
        Key of the reading (default ``"encoder"``).

    Notes
    -----
    ``q_meas = r * round(q / r)``, ``r = 2 pi / (pulses_per_rev * quadrature * gear_ratio)``;
    the counter is zeroed at the home pose q = 0 (index pulse), so the error is within
    +-r/2 and deterministic (no noise).
    """

    def __init__(self, pulses_per_rev: int = 1000, quadrature: int = 4, gear_ratio: float = 1.0,
                 name: str = "encoder", key: str = "q") -> None:
        super().__init__(None)
        if quadrature not in (1, 2, 4):
            raise FlexarmError(f"quadrature must be 1, 2 or 4, got {quadrature!r}")
        self.pulses_per_rev = int(require_positive("pulses_per_rev", pulses_per_rev))
        self.quadrature = quadrature
        self.gear_ratio = gear_ratios(gear_ratio)
        self.name = name
        self.key = key

    @property
    def resolution(self) -> float | np.ndarray:
        """Joint angle per count [rad] (an array if the gear ratios are per joint)."""
        return 2 * np.pi / (self.pulses_per_rev * self.quadrature * self.gear_ratio)

    def counts(self, q) -> np.ndarray:
        """Counter value for joint angles ``q`` [rad]."""
        q = np.asarray(q, dtype=float)
        r = self.resolution
        if np.ndim(r) and q.shape[-1:] != np.shape(r):
            raise FlexarmError(f"the encoder has {np.size(r)} gear ratios for {q.shape[-1]} "
                               "joints")
        return np.round(q / r)

    def measure(self, t, outputs):
        return self.counts(self._output(outputs, self.key)) * self.resolution


class Tachometer(Sensor):
    """Joint velocity [rad/s] with optional white noise (standard deviation ``noise_std``)."""

    def __init__(self, noise_std: float = 0.0, seed: int | None = 0, name: str = "tacho") -> None:
        super().__init__(seed)
        self.noise_std = require_nonnegative("noise_std", noise_std)
        self.name = name

    def measure(self, t, outputs):
        qd = self._output(outputs, "qd")
        if self.noise_std:
            qd = qd + self.noise_std * self.rng.standard_normal(qd.shape)
        return qd


class StateSensor(Sensor):
    """The full plant state ``x`` (ideal full-state measurement, as the lecture's trackers
    assume: "the system state is fully measurable")."""

    def __init__(self, name: str = "state") -> None:
        super().__init__(None)
        self.name = name

    def measure(self, t, outputs):
        return self._output(outputs, "x").copy()


BENDING_IN_PLANE, BENDING_OUT_OF_PLANE, TORSION = 0, 1, 2
_COMPONENT_NAMES = ("in-plane bending", "out-of-plane bending", "torsion")


class StrainGauge(Sensor):
    """Root strain gauges (2-gauge method), bridge and strain amplifier; output in volts.

    Parameters
    ----------
    channels : sequence of (link, component)
        Which strains are wired: ``link`` 0-based, ``component`` 0 in-plane bending,
        1 out-of-plane bending, 2 torsional shear (the columns of
        ``model.root_strains``). Default: all three on both links (6 channels).
    volts_per_microstrain : float
        Amplifier output per microstrain of *indicated* strain [V/ue]. Default 0.005 V/ue,
        i.e. the amplifier range set to 1000 ue = 5 V (Kyowa DPM-700/900 series: +-5 V at
        the selected range). The paper does not give the setting.
    gauge_factor : float
        Gauge factor (typ. 2.0 to 2.1 for foil gauges); with ``excitation`` it sets the
        bridge voltage but the amplifier is calibrated in microstrain, so it cancels out of
        the output scaling and is kept for :meth:`bridge_voltage`.
    excitation : float
        Bridge excitation [V] (DPM-700: 2 V).
    noise_std : float, optional
        White noise at the amplifier output [V]. Default: ``noise_microstrain`` times the
        scale (2 mV at the default scale).
    noise_microstrain : float
        Input-referred noise [indicated ue] used when ``noise_std`` is not given (default
        0.4 ue, typical of a DC bridge amplifier with a 2 V excitation).
    polarity : sequence of +-1
        Sign of each channel's wiring. On the rig the polarity of each bridge is chosen so
        that the strain feedback adds damping (Luo's DSFB); see
        :class:`flexarm.control.DSFBController`.
    seed : int
        Noise seed.

    Notes
    -----
    2-gauge method: two active gauges per quantity in adjacent arms of a half bridge.
    Bending: gauges on opposite faces, ``+eps`` and ``-eps``: ``V_b / V_ex = GF * 2 eps / 4``,
    indicated strain ``eps_i = 2 eps`` (axial strain and temperature cancel). Torsion:
    gauges at +-45 deg to the axis see the principal strains ``+-gamma / 2``, indicated
    strain ``eps_i = gamma``. Output ``V = polarity * volts_per_microstrain * 1e6 * eps_i
    + noise``.
    """

    BRIDGE_FACTOR = (2.0, 2.0, 1.0)
    """Indicated strain per surface strain for (in-plane, out-of-plane, torsion) [-]."""

    def __init__(self, channels: Sequence[tuple[int, int]] | None = None,
                 volts_per_microstrain: float = 0.005, gauge_factor: float = 2.0,
                 excitation: float = 2.0, noise_std: float | None = None,
                 polarity: Sequence[float] | None = None, seed: int | None = 0,
                 name: str = "strain", noise_microstrain: float = 0.4) -> None:
        super().__init__(seed)
        if channels is None:
            channels = [(link, c) for link in range(2) for c in range(3)]
        self.channels = [(int(a), int(b)) for a, b in channels]
        for link, comp in self.channels:
            if link < 0 or comp not in (0, 1, 2):
                raise FlexarmError(f"strain channel {(link, comp)} is invalid: link must be "
                                   ">= 0 and component 0, 1 or 2")
        self.volts_per_microstrain = require_positive("volts_per_microstrain",
                                                      volts_per_microstrain)
        self.gauge_factor = require_positive("gauge_factor", gauge_factor)
        self.excitation = require_positive("excitation", excitation)
        if noise_std is None:
            noise_std = require_nonnegative("noise_microstrain", noise_microstrain) * \
                self.volts_per_microstrain
        self.noise_std = require_nonnegative("noise_std", noise_std)
        pol = np.ones(len(self.channels)) if polarity is None else np.asarray(polarity, float)
        if pol.shape != (len(self.channels),) or not np.all(np.abs(pol) == 1):
            raise FlexarmError("polarity must hold one +1 or -1 per strain channel")
        self.polarity = pol
        self.name = name
        self._link = np.array([c[0] for c in self.channels])
        self._comp = np.array([c[1] for c in self.channels])
        self._factor = np.array([self.BRIDGE_FACTOR[c] for c in self._comp])

    def channel_names(self) -> list[str]:
        """Readable labels, e.g. ``"link 1 in-plane bending"``."""
        return [f"link {a + 1} {_COMPONENT_NAMES[b]}" for a, b in self.channels]

    def channel_index(self, link: int, component: int) -> int:
        """Index in the reading of the channel wired to (``link``, ``component``)."""
        try:
            return self.channels.index((link, component))
        except ValueError:
            raise FlexarmError(f"no strain channel wired to link {link}, "
                               f"component {component}") from None

    def ideal(self, strain) -> np.ndarray:
        """Noise-free amplifier output [V] for root strains ``strain`` (n_links, 3) [-].

        Accepts a leading batch axis, ``(..., n_links, 3)``.
        """
        s = np.asarray(strain, dtype=float)
        if s.ndim < 2 or s.shape[-1] != 3 or s.shape[-2] <= int(self._link.max()):
            raise FlexarmError(f"root strains must have shape (n_links, 3) covering link "
                               f"{int(self._link.max())}, got {s.shape}")
        eps = s[..., self._link, self._comp]
        return self.polarity * self.volts_per_microstrain * 1e6 * self._factor * eps

    def to_microstrain(self, volts) -> np.ndarray:
        """Surface strain [ue] (bending) or shear strain [ue] (torsion) from the output [V]."""
        v = np.asarray(volts, dtype=float)
        return v * self.polarity / (self.volts_per_microstrain * self._factor)

    def bridge_voltage(self, strain) -> np.ndarray:
        """Bridge output before the amplifier [V]: ``V_ex * GF * eps_i / 4``."""
        s = np.asarray(strain, dtype=float)
        eps = s[..., self._link, self._comp]
        return self.excitation * self.gauge_factor * self._factor * eps / 4.0

    def measure(self, t, outputs):
        v = self.ideal(self._output(outputs, "strain"))
        if self.noise_std:
            v = v + self.noise_std * self.rng.standard_normal(v.shape)
        return v


class MotionCapture(Sensor):
    """Optical motion capture of a tip marker (OptiTrack), positions [m].

    Parameters
    ----------
    rate : float
        Frame rate [Hz] (paper: 100 Hz). The sensor sees the plant at the loop's sample
        instants, so a frame is taken at the first loop instant at or after each frame time
        (rates above the loop rate are not resolved).
    noise_std : float
        White noise on each coordinate [m] (default 0.2 mm; OptiTrack marker jitter is
        typically 0.1 to 0.3 mm).
    latency : float
        Delay [s] between a frame and its delivery (default 0); rounded up to whole loop
        periods in the loop.
    seed : int
        Noise seed.
    """

    def __init__(self, rate: float = 100.0, noise_std: float = 0.2e-3, latency: float = 0.0,
                 seed: int | None = 0, name: str = "mocap") -> None:
        super().__init__(seed)
        self.rate = require_positive("rate", rate)
        self.noise_std = require_nonnegative("noise_std", noise_std)
        self.latency = require_nonnegative("latency", latency)
        self.name = name
        self._frames: deque = deque()
        self._next_frame = -np.inf
        self._last = None

    def reset(self, seed: int | None = None) -> None:
        super().reset(seed)
        self._frames = deque()
        self._next_frame = -np.inf
        self._last = None

    def measure(self, t, outputs):
        eps = 1e-9
        if t + eps >= self._next_frame:
            tip = self._output(outputs, "tip").copy()
            if self.noise_std:
                tip = tip + self.noise_std * self.rng.standard_normal(tip.shape)
            self._frames.append((t, tip))
            k = np.floor((t + eps) * self.rate) + 1.0
            self._next_frame = k / self.rate
        while self._frames and self._frames[0][0] + self.latency <= t + eps:
            self._last = self._frames.popleft()[1]
        if self._last is None:
            # nothing delivered yet: the first frame is reported (system warming up)
            return self._frames[0][1].copy()
        return self._last.copy()
