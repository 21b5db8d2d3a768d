"""The experiments ``flexarm experiment`` and ``flexarm reproduce`` know, in report order."""

from __future__ import annotations

import importlib
from dataclasses import dataclass


@dataclass(frozen=True)
class ExperimentInfo:
    """Name on the command line, module under :mod:`flexarm.experiments`, a title."""

    name: str
    module: str
    title: str
    needs_robot: bool = True


EXPERIMENTS: tuple[ExperimentInfo, ...] = (
    ExperimentInfo("link", "link_example", "Single flexible link: the lecture's example", False),
    ExperimentInfo("ik", "ik", "Experiment 1: inverse kinematics + P joint control"),
    ExperimentInfo("dsfb", "dsfb", "Experiment 2: direct strain feedback"),
    ExperimentInfo("inverse", "inverse", "Experiment 3: identification and filtered inverse"),
    ExperimentInfo("shaping", "shaping", "Input shaping of the joint references"),
    ExperimentInfo("lecture", "lecture", "Lecture: inversion, regulation, rest-to-rest", False),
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


def run(info: ExperimentInfo, **kwargs):
    """Run one experiment and return its :class:`~flexarm.experiments.result.ExperimentResult`."""
    module = importlib.import_module(f"flexarm.experiments.{info.module}")
    return module.run(**kwargs)
