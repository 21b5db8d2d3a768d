"""The simulated rig: plant, sensors and reference wired once, run with any controller.

A :class:`Rig` holds what stays the same across the runs of an experiment: the arm model,
the joint reference the controller follows, how long to run, the sample period and how to
build fresh sensors (:class:`PaperSensors`: the paper's set-up). ``rig.run(controller)``
starts the simulator at rest at the reference's first point (static equilibrium under
gravity) and runs the sampled-data loop (:func:`flexarm.sim.loop.run_loop`), returning its
:class:`~flexarm.sim.loop.LoopLog`. Variants (another reference, finer encoders) are
``dataclasses.replace`` copies: the rig itself is immutable.

References
----------
Paper (Maeno et al.), section 2: dSPACE loop at T = 0.01 s, 1000 pulse/rev motor encoders,
root strain gauges with strain amplifiers, and the 100 Hz motion-capture tip marker.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from flexarm.errors import FlexarmError, require_positive
from flexarm.sim.loop import DEFAULT_PERIOD, LoopLog, run_loop
from flexarm.sim.sensors import Encoder, MotionCapture, Sensor, StrainGauge, gear_ratios


@dataclass(frozen=True)
class PaperSensors:
    """The paper's sensors, built fresh (and seeded) for every run.

    Encoders (1000 pulse/rev, x4; ``encoder_gear_ratio`` motor turns per joint turn, one
    number or one per joint), the root strain gauges (2-gauge bridges, amplifier output in
    V: ``volts_per_microstrain``; ``gauge_polarity`` per channel, wired so that strain
    feedback damps) and the 100 Hz motion-capture marker. ``sensors(seed_offset)`` seeds
    the gauges' and the marker's noise from ``SeedSequence([seed, seed_offset])``: runs
    with the same offset see the same noise sequence (common random numbers).
    """

    seed: int
    gauge_polarity: tuple[float, ...]
    volts_per_microstrain: float
    encoder_gear_ratio: float | tuple[float, ...] = 1.0

    def __post_init__(self) -> None:
        g = gear_ratios(self.encoder_gear_ratio, "encoder_gear_ratio")
        object.__setattr__(self, "encoder_gear_ratio",
                           float(g) if np.ndim(g) == 0 else tuple(float(v) for v in g))
        object.__setattr__(self, "gauge_polarity",
                           tuple(float(v) for v in np.ravel(self.gauge_polarity)))
        require_positive("volts_per_microstrain", self.volts_per_microstrain)

    def __call__(self, seed_offset: int = 0) -> list[Sensor]:
        """Encoder, strain gauges and motion capture, seeded for ``seed_offset``."""
        base = np.random.SeedSequence([self.seed, seed_offset]).spawn(2)
        ratio = self.encoder_gear_ratio
        return [Encoder(gear_ratio=ratio if np.ndim(ratio) == 0 else np.asarray(ratio)),
                StrainGauge(polarity=np.asarray(self.gauge_polarity),
                            volts_per_microstrain=self.volts_per_microstrain,
                            seed=int(base[0].generate_state(1)[0])),
                MotionCapture(seed=int(base[1].generate_state(1)[0]))]


def strain_gauge(sensors: Sequence[Sensor]) -> StrainGauge:
    """The strain gauge among ``sensors`` (a FlexarmError if there is none)."""
    for s in sensors:
        if isinstance(s, StrainGauge):
            return s
    raise FlexarmError("the rig's sensors have no strain gauge")


@dataclass(frozen=True)
class Rig:
    """An arm, its sensors and a joint reference, wired once.

    Attributes
    ----------
    model : flexarm.dynamics.ArmModel
        The simulated arm (:class:`flexarm.sim.simulator.ArmSimulator` runs it).
    reference : Trajectory
        Joint reference [rad] of the runs; the arm starts at rest (static equilibrium
        under gravity) at ``reference.sample(0)``.
    duration : float
        Length of every run [s].
    sensors : callable
        ``sensors(seed_offset) -> list of Sensor``, fresh sensor objects for one run
        (e.g. :class:`PaperSensors`).
    period : float
        Sample period of the loop [s] (paper: 0.01).
    """

    model: object
    reference: object
    duration: float
    sensors: Callable[[int], list[Sensor]]
    period: float = DEFAULT_PERIOD

    def make_sensors(self, seed_offset: int = 0) -> list[Sensor]:
        """Fresh sensors for one run (see :attr:`sensors`)."""
        return self.sensors(seed_offset)

    def initial_state(self) -> np.ndarray:
        """(q, q̇) at rest at the reference's first point (static equilibrium)."""
        th0 = self.reference.sample(0.0)[0]
        return np.r_[self.model.equilibrium(th0), np.zeros(int(self.model.nq))]

    def run(self, controller, sensors: Sequence[Sensor] | None = None,
            seed_offset: int = 0) -> LoopLog:
        """Run ``controller`` for :attr:`duration` from :meth:`initial_state`, reading
        ``sensors`` (default: :meth:`make_sensors` with ``seed_offset``)."""
        from flexarm.sim.simulator import ArmSimulator

        sensors = self.make_sensors(seed_offset) if sensors is None else sensors
        x0 = self.initial_state()
        return run_loop(ArmSimulator(self.model), controller, self.duration, sensors=sensors,
                        period=self.period, x0=x0)

    def with_reference(self, reference, duration: float | None = None) -> Rig:
        """The same rig following another reference (and optionally for another time)."""
        return replace(self, reference=reference,
                       duration=self.duration if duration is None else float(duration))
