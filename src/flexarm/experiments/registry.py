"""The experiments ``flexarm experiment`` and ``flexarm reproduce`` know, in report order.

Each experiment module offers a frozen configuration class and
``run(config, out=None) -> ExperimentResult``; :func:`make_config` maps the command line's
options onto the configuration's fields.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, fields


@dataclass(frozen=True)
class ExperimentInfo:
    """Name on the command line, module under :mod:`flexarm.experiments`, a title, the
    name of the module's configuration class, and whether it runs on ``--robot``."""

    name: str
    module: str
    title: str
    config: str
    needs_robot: bool = True


EXPERIMENTS: tuple[ExperimentInfo, ...] = (
    ExperimentInfo("link", "link_example", "Single flexible link: the lecture's example",
                   "LinkConfig", False),
    ExperimentInfo("ik", "ik", "Experiment 1: inverse kinematics + P joint control", "IKConfig"),
    ExperimentInfo("dsfb", "dsfb", "Experiment 2: direct strain feedback", "DSFBConfig"),
    ExperimentInfo("inverse", "inverse", "Experiment 3: identification and filtered inverse",
                   "InverseConfig"),
    ExperimentInfo("shaping", "shaping", "Input shaping of the joint references",
                   "ShapingConfig"),
    ExperimentInfo("lecture", "lecture",
                   "Lecture: zeros, regulation, tracking, inversion, rest-to-rest",
                   "LectureConfig", False),
)


def get(name: str) -> ExperimentInfo:
    """Look an experiment up by name."""
    for info in EXPERIMENTS:
        if info.name == name:
            return info
    from flexarm.errors import FlexarmError

    raise FlexarmError(
        f"unknown experiment {name!r}; choose from {', '.join(e.name for e in EXPERIMENTS)}"
    )


def config_class(info: ExperimentInfo) -> type:
    """The experiment's configuration dataclass."""
    module = importlib.import_module(f"flexarm.experiments.{info.module}")
    return getattr(module, info.config)


def make_config(info: ExperimentInfo, robot=None, seed: int = 0, quick: bool = False,
                **options):
    """The experiment's configuration from the command line's values: ``robot`` (ignored by
    experiments that do not run on a robot), ``seed``, ``quick`` and other ``options`` by
    field name (a FlexarmError names an option the experiment does not take)."""
    from flexarm.errors import FlexarmError

    cls = config_class(info)
    names = {f.name for f in fields(cls)}
    unknown = sorted(set(options) - names)
    if unknown:
        raise FlexarmError(f"experiment {info.name!r} has no option {', '.join(unknown)}")
    kwargs = dict(seed=seed, quick=quick, **options)
    if info.needs_robot and robot is not None:
        kwargs["robot"] = robot
    return cls(**kwargs)


def run(info: ExperimentInfo, config=None, out=None, **options):
    """Run one experiment with ``config`` (or the one :func:`make_config` makes from
    ``options``) and return its :class:`~flexarm.experiments.result.ExperimentResult`."""
    module = importlib.import_module(f"flexarm.experiments.{info.module}")
    if config is None:
        config = make_config(info, **options)
    return module.run(config, out=out)
