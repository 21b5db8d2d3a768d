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
    ramp_time : smooth ramp-in of the circle's angular rate [s] (0: the paper's step).
    period : loop sample period [s] (paper: 0.01).
    elbow : IK branch (paper: ``"down"``, theta_3 >= 0).
    strain_range : full-scale range of the strain amplifiers [indicated microstrain at
        5 V], or ``"auto"`` (see :func:`flexarm.experiments.circle_setup.setup`).
    encoder_gear_ratio : motor turns per joint turn seen by the 1000 pulse/rev encoders,
        one number or one per joint (1: the paper's resolution referred to the joint,
        1.57 mrad; the preset's 50 puts them on the motor shafts, 31 urad).
    """

    robot: object = "gifu-3dof"
    kp: float = PAPER_KP
    periods: float | None = None
    settle: float = 1.0
    ramp_time: float = 0.0
    period: float = DEFAULT_PERIOD
    elbow: str = ELBOW
    strain_range: str | float = "auto"
    encoder_gear_ratio: float | tuple[float, ...] = 1.0

    def __post_init__(self) -> None:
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
