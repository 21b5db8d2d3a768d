"""The frozen configurations the experiments take (one dataclass per experiment).

Every experiment is ``run(config, out=None) -> ExperimentResult``; its configuration is a
frozen dataclass deriving from :class:`RunConfig` (the circle experiments from
:class:`CircleConfig`), checked when it is made, and recorded in the metrics under
``"config"`` (:func:`config_record`). The command line maps its options onto these fields
(:func:`flexarm.experiments.registry.make_config`).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from flexarm.control.joint import PAPER_KP
from flexarm.errors import FlexarmError
from flexarm.sim.loop import DEFAULT_PERIOD
from flexarm.sim.sensors import gear_ratios

ELBOW = "down"
"""IK branch of the paper: eq. (3.13) gives theta_3 = acos(...) >= 0."""
MOTOR_SHAFT = "motor"
"""``encoder_gear_ratio`` value that puts the encoders on the motor shafts, behind each
joint's gear (:func:`flexarm.sim.sensors.motor_encoder_gear_ratio`; paper, section 2: "the
motor shaft encoder"; gifu-3dof: 50:1, 2 pi / 4000 / 50 = 31 urad at the joint)."""
STRAIN_RANGE_UE = 2000.0
"""Full-scale range of the strain amplifiers [indicated microstrain at 5 V], the same for
every run and controller: 0.0025 V per indicated ue. The paper does not give its
DPM-713B / DPM-913B setting, so K_S = 0.4 has no scale of its own; the range is the
smallest standard one (:data:`flexarm.control.joint.AMPLIFIER_RANGES_UE`) that (a) holds
twice the largest static root strain of gifu-3dof on the circle (337 indicated ue at
link 1: room for the vibration on top of the self-weight strain; 1000 ue and up) and
(b) leaves the paper's DSFB loop (K_S = 0.4, Kp = 3, T = 0.01 s) stable, as the paper ran
it: at 1000 ue the sampled loop has a pole at the Nyquist frequency growing at 29 1/s
(|z| = 1.33, centre pose; the continuous loop is stable), at 2000 ue its largest |z| is
0.98 (the lightly damped 6.8 Hz mode)."""


@dataclass(frozen=True)
class RunConfig:
    """What every experiment takes: the noise ``seed`` and ``quick`` (shorter runs)."""

    seed: int = 0
    quick: bool = False


def check_choice(name: str, value, choices) -> None:
    """A FlexarmError naming ``name`` unless ``value`` is one of ``choices``."""
    if value not in choices:
        raise FlexarmError(f"{name} must be one of {', '.join(map(str, choices))}, "
                           f"got {value!r}")


@dataclass(frozen=True)
class CircleConfig(RunConfig):
    """The paper's circle on a simulated 3-joint arm (experiments 1-3, input shaping).

    Attributes
    ----------
    robot : preset name, YAML path, RobotDescription or ArmModel (default ``"gifu-3dof"``).
    kp : joint P gain [(rad/s)/rad] (paper: 3).
    periods : circle revolutions (None: 3, quick 1.5).
    settle : hold at the circle's first point before it starts [s].
    ramp_time : smooth ramp-in of the circle's angular rate [s] (0, default: the paper's
        step).
    period : loop sample period [s] (paper: 0.01).
    elbow : IK branch (paper: ``"down"``, theta_3 >= 0).
    strain_range : full-scale range of the strain amplifiers [indicated microstrain at
        5 V] (default :data:`STRAIN_RANGE_UE`, one scale for every run), or ``"auto"``
        (per arm, see :func:`flexarm.experiments.circle_setup.setup`).
    encoder_gear_ratio : motor turns per joint turn seen by the 1000 pulse/rev encoders:
        ``"motor"`` (default, :data:`MOTOR_SHAFT`: on the motor shafts behind each joint's
        gear, as the paper), one number or one per joint (1: the encoder on the joint,
        1.57 mrad).
    """

    robot: object = "gifu-3dof"
    kp: float = PAPER_KP
    periods: float | None = None
    settle: float = 1.0
    ramp_time: float = 0.0
    period: float = DEFAULT_PERIOD
    elbow: str = ELBOW
    strain_range: str | float = STRAIN_RANGE_UE
    encoder_gear_ratio: str | float | tuple[float, ...] = MOTOR_SHAFT

    def __post_init__(self) -> None:
        if not (isinstance(self.encoder_gear_ratio, str)
                and self.encoder_gear_ratio == MOTOR_SHAFT):
            if isinstance(self.encoder_gear_ratio, str):
                raise FlexarmError(f"encoder_gear_ratio must be {MOTOR_SHAFT!r}, a positive "
                                   f"number or one per joint, got {self.encoder_gear_ratio!r}")
            g = gear_ratios(self.encoder_gear_ratio, "encoder_gear_ratio")
            object.__setattr__(self, "encoder_gear_ratio",
                               float(g) if np.ndim(g) == 0 else tuple(float(v) for v in g))
        if self.strain_range != "auto":
            try:
                ok = float(self.strain_range) > 0
            except (TypeError, ValueError):
                ok = False
            if not ok:
                raise FlexarmError(f"strain_range must be 'auto' or a positive number, got "
                                   f"{self.strain_range!r}")
        check_choice("elbow", self.elbow, ("up", "down"))


def _jsonable(value):
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, (tuple, list, np.ndarray)):
        return [_jsonable(v) for v in np.asarray(value).tolist()] if isinstance(
            value, np.ndarray) else [_jsonable(v) for v in value]
    desc = getattr(value, "description", value)  # an ArmModel: its description's name
    name = getattr(desc, "name", None)
    return name if isinstance(name, str) else type(value).__name__


def config_record(config: RunConfig) -> dict:
    """The configuration as a JSON-able dict, field by field (a robot given as an object is
    recorded by its name)."""
    return {f.name: _jsonable(getattr(config, f.name)) for f in fields(config)}


@dataclass(frozen=True)
class Deviation:
    """One setting in which the experiments differ from the paper.

    Attributes
    ----------
    setting : what is set (the config field or the step of the experiment).
    paper : the paper's value or choice, with its section.
    ours : flexarm's default.
    reason : why it stays different, from measurements on the simulated arm.
    """

    setting: str
    paper: str
    ours: str
    reason: str


PAPER_DEVIATIONS: tuple[Deviation, ...] = (
    Deviation(
        setting="strain amplifier range (CircleConfig.strain_range)",
        paper="not stated (DPM-713B / DPM-913B amplifiers); DSFB at K_S = 0.4 ran stably "
              "(section 4)",
        ours=f"{STRAIN_RANGE_UE:g} indicated ue at 5 V for every run and controller",
        reason="chosen after a run failed: the physical rule alone (the smallest standard "
               "range holding twice the circle's 337 ue static root strain) gives 1000 ue, "
               "at which the paper's DSFB loop (K_S = 0.4, Kp = 3, T = 0.01 s) is unstable "
               "in the sampled loop (a pole at the Nyquist frequency, |z| = 1.33, 0.9 m RMS "
               "error); 2000 ue is the smallest range with that loop stable, as the paper "
               "ran it; the stability limit there is K_S = 0.60, a gain margin of 1.5"),
    Deviation(
        setting="inverse: identification input (InverseConfig.input_kind)",
        paper="joint displacements measured by the encoders (section 5)",
        ours="'commanded': the joint references the P loop receives",
        reason="the measured angle is another output of the servo loop (the links' reaction "
               "torques move it), not an exogenous input: CVA, N4SID and MOESP give negative "
               "validation fits with it (horizon 10 or 30, with or without D), although "
               "FK(q_measured) alone explains 84-97 % of the tip; the inverse's output "
               "replaces the reference, so the model must contain the P loop's lag"),
    Deviation(
        setting="inverse: identification data (InverseConfig.excitation)",
        paper="the IK circle run of experiment 1 (section 5)",
        ours="'multisine': shaped multisine about the circle-centre pose, last period held "
             "out",
        reason="the circle is not persistently exciting: identify refuses its data "
               "(condition number 4e16); with a 0.01-0.05 rad dither the models fit the "
               "held-out revolution badly (y, normal to the circle's plane, is hardly "
               "excited) and their inverses miss the circle by 7-10 cm RMS"),
    Deviation(
        setting="inverse: unstable zeros of the identified model (InverseConfig.nmp)",
        paper="a minimum-phase model was chosen during identification (section 5, Fig. 9)",
        ours="'stable': the exact filtered inverse run non-causally (the circle is known "
             "in advance); 'mirror' (closest minimum-phase model) is computed beside it",
        reason="the 10-state models identified from the simulated arm have unstable zeros "
               "(continuous images of the sampling zeros; 'unstable_zeros' in the metrics); "
               "the mirrored model's all-pass factors lag the 0.2 Hz circle "
               "('sim_error_other_nmp' in the metrics gives the model + inverse error)"),
    Deviation(
        setting="inverse: estimate of B (InverseConfig.refit)",
        paper="CVA of the System Identification Toolbox (section 5; focus not stated)",
        ours="CVA, then B re-estimated for the least simulation error (MATLAB's Focus = "
             "'simulation'), A and C kept",
        reason="CVA's projection estimate of B puts the truncation error of a 10-state "
               "model of the ~15-state closed loop anywhere in frequency (5-15 % gain error "
               "at 0.2 Hz); with the refit the validation fits rose from 91-95 % to "
               "96-98 % (docs/experiments.md)"),
)
"""Every setting of the paper's experiments that flexarm runs differently, with the
paper's value, ours and the measured reason (the report's table "where we deviate from
the paper"). Settings the paper states and we follow (encoders on the motor shafts,
Kp = 3, K_S = 0.4, T = 0.01 s, the 50 Hz low-pass, 10 states, the rate step at the circle's
start) are not listed; neither are values the paper does not give (sections, masses,
servo gains: the calibration, docs/robot-description.md; the strain amplifiers' range:
:data:`STRAIN_RANGE_UE`)."""
