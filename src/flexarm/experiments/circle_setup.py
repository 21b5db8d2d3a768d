"""The paper's circle on the simulated arm: the set-up experiments 1-3 and input shaping share.

Set-up (paper, sections 2-4): the rigid-arm IK (eq. 3.13, theta_3 = +acos branch, i.e.
``elbow="down"`` in :func:`flexarm.trajectory.inverse_kinematics`, with the link lengths of
the robot's description) turns the circle (r = 0.15 m, centre (0, 0.8, 0.5) m, xz-plane,
1.25 rad/s) into joint references; the arm rests at the circle's first point (static
equilibrium under gravity) and the loop first holds that point for ``settle`` seconds,
then traces the circle starting from rest (the angular rate steps to 1.25 rad/s, as the
paper). Loop at T = 0.01 s with 1000 pulse/rev encoders (x4) on the motor shafts, root
strain gauges (2-gauge method, amplifier output in V, one fixed range) and a 100 Hz
motion-capture marker (:class:`flexarm.sim.rig.PaperSensors`); the tip metrics and spectra use the
motion-capture data, the strain spectra the amplifier outputs
(:func:`flexarm.analysis.circle_run.circle_run_metrics`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from flexarm.analysis.circle_run import F1, STRAIN_CHANNELS, CircleMetrics, circle_run_metrics
from flexarm.dynamics import ArmModel, load_model
from flexarm.errors import FlexarmError
from flexarm.experiments.config import CircleConfig
from flexarm.sim.loop import LoopLog
from flexarm.sim.rig import PaperSensors, Rig, strain_gauge
from flexarm.sim.sensors import motor_encoder_gear_ratio
from flexarm.trajectory import (
    CircleTrajectory,
    DelayedTrajectory,
    IKJointTrajectory,
    arm_link_lengths,
    inverse_kinematics,
)


def load(robot) -> ArmModel:
    """An arm model from a preset name / YAML path / description, or the model itself."""
    return robot if isinstance(robot, ArmModel) else load_model(robot)


@dataclass(frozen=True)
class CircleSetup:
    """Everything a circle run needs; built by :func:`setup`.

    Attributes
    ----------
    config : the :class:`~flexarm.experiments.config.CircleConfig` it was built from.
    model : the arm; circle : the ideal tip circle (time from the end of the hold).
    rig : the arm, its sensors and the IK joint reference (the hold, then the circle).
    link_lengths : (a1, a2) [m] of the rigid IK (from the robot's description).
    strain_range : how the strain amplifiers' range was chosen (recorded in the metrics).
    """

    config: CircleConfig
    model: ArmModel
    circle: CircleTrajectory
    rig: Rig
    link_lengths: tuple[float, float]
    strain_range: dict

    @property
    def settle(self) -> float:
        """Hold at the circle's first point before the circle starts [s]."""
        return self.config.settle

    @property
    def duration(self) -> float:
        """Length of a run, hold included [s]."""
        return self.rig.duration

    @property
    def period(self) -> float:
        """Loop sample period [s]."""
        return self.rig.period

    @property
    def reference(self):
        """The joint reference of the rig [rad]."""
        return self.rig.reference

    @property
    def gauge_polarity(self) -> np.ndarray:
        """Gauge polarity per strain channel (wired so that DSFB damps)."""
        return np.asarray(self.rig.sensors.gauge_polarity)

    @property
    def encoder_gear_ratio(self):
        """Motor turns per joint turn seen by the encoders (number or per joint)."""
        return self.rig.sensors.encoder_gear_ratio

    @property
    def revolutions(self) -> float:
        """Circle revolutions after the hold."""
        return (self.duration - self.settle) / self.circle.period

    def ik(self, p) -> np.ndarray:
        """Rigid IK of tip points ``p`` (..., 3) [m] on the set-up's branch [rad]."""
        a1, a2 = self.link_lengths
        return inverse_kinematics(p, a1, a2, elbow=self.config.elbow)

    def ik_reference(self, tip_path) -> IKJointTrajectory:
        """Joint trajectory that makes the rigid arm's tip follow ``tip_path``."""
        a1, a2 = self.link_lengths
        return IKJointTrajectory(tip_path, a1, a2, elbow=self.config.elbow)

    def with_reference(self, reference, duration: float | None = None) -> CircleSetup:
        """The same set-up following another joint reference."""
        return replace(self, rig=self.rig.with_reference(reference, duration))

    def with_encoder_gear_ratio(self, ratio) -> CircleSetup:
        """The same set-up with the encoders at another gear ratio."""
        sensors = replace(self.rig.sensors, encoder_gear_ratio=ratio)
        return replace(self, rig=replace(self.rig, sensors=sensors))

    def sensors(self, seed_offset: int = 0) -> list:
        """Fresh, seeded sensors for one run (same offset: same noise sequence)."""
        return self.rig.make_sensors(seed_offset)

    def run(self, controller, sensors) -> LoopLog:
        """Run ``controller`` on the arm from rest at the reference's first point."""
        return self.rig.run(controller, sensors)

    def metrics(self, log: LoopLog, sensors) -> CircleMetrics:
        """Trajectory metrics, tip and strain spectra of one run (after the hold)."""
        return circle_run_metrics(log, self.circle, self.settle, strain_gauge(sensors),
                                  STRAIN_CHANNELS)


def setup(config: CircleConfig) -> CircleSetup:
    """Build the model, the circle, the joint reference and the rig of ``config``.

    Duration: the hold plus ``config.periods`` circle revolutions (full: 3, quick: 1.5).
    Encoders: ``config.encoder_gear_ratio`` motor turns per joint turn
    (:class:`flexarm.sim.sensors.Encoder`); ``"motor"`` (default): on the motor shafts,
    each joint's ``motor.gear_ratio`` (the paper; gifu-3dof 50:1, 31 urad at the joint).
    At 1 the encoder sits on the joint, 2 pi / 4000 = 1.57 mrad, and the count steps
    through the P loop excite the arm's modes during the whole circle.

    Strain amplifiers (``config.strain_range``): the full-scale range [indicated
    microstrain at 5 V], by default
    :data:`~flexarm.experiments.config.STRAIN_RANGE_UE` for every run and controller.
    ``"auto"``: the standard range with which the paper's K_S = 0.4
    about triples the damping of the closed-loop mode nearest 3 Hz (paper: the 3 Hz peak
    "significantly suppressed"; :func:`flexarm.control.joint.strain_amplifier_range`);
    when DSFB cannot reach that mode, the lowest mode it acts on is used instead
    (recorded). A number: that range. The gauge polarity is wired so that DSFB damps
    (Luo), found from the model at the centre pose (:func:`flexarm.control.dsfb_polarity`).
    """
    from flexarm.control import dsfb_polarity
    from flexarm.control.joint import dsfb_controllable_mode, strain_amplifier_range

    c = config
    model = load(c.robot)
    if int(model.n_joints) != 3:
        raise FlexarmError(f"the circle experiments need the 3-joint spatial arm; robot has "
                           f"{model.n_joints} joints")
    a1, a2 = arm_link_lengths(model.description)
    circle = CircleTrajectory(ramp_time=c.ramp_time)
    ref = DelayedTrajectory(IKJointTrajectory(circle, a1, a2, elbow=c.elbow), c.settle)
    n_per = (1.5 if c.quick else 3.0) if c.periods is None else float(c.periods)
    duration = c.settle + n_per * circle.period
    th_c = inverse_kinematics(circle.centre, a1, a2, elbow=c.elbow)
    pol = np.ones(6)
    for link, joint in ((0, 1), (1, 2)):
        pol[3 * link] = dsfb_polarity(model, th_c, joint=joint, link=link, component=0)
    info = {"requested": c.strain_range}
    if c.strain_range == "auto":
        try:
            R, vpu, fac = strain_amplifier_range(model, th_c, F1)
            info.update(target_mode_hz=F1, note="K_S = 0.4 about triples the damping of the "
                        "closed-loop mode nearest 3 Hz")
        except FlexarmError as exc:
            f_t = dsfb_controllable_mode(model, th_c)
            R, vpu, fac = strain_amplifier_range(model, th_c, f_t)
            info.update(target_mode_hz=f_t, note=f"{exc}; K_S = 0.4 scaled instead on the "
                        f"lowest mode DSFB acts on ({f_t:.2f} Hz)")
        info.update(range_ue=R, volts_per_microstrain=vpu, predicted_damping_factor=fac)
    else:
        R = float(c.strain_range)
        info.update(range_ue=R, volts_per_microstrain=5.0 / R)
    enc = (motor_encoder_gear_ratio(model) if isinstance(c.encoder_gear_ratio, str)
           else c.encoder_gear_ratio)
    sensors = PaperSensors(c.seed, tuple(pol), info["volts_per_microstrain"],
                           enc if np.ndim(enc) == 0 else tuple(np.ravel(enc)))
    rig = Rig(model, ref, duration, sensors, c.period)
    return CircleSetup(c, model, circle, rig, (a1, a2), info)
