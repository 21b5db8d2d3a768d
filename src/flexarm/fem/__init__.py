"""Finite-element frame reference of a robot description (independent of the assumed modes).

>>> from flexarm.fem import reference_modes
>>> res = reference_modes("planar-2link", [-1.5707963267948966, 0.0])
>>> round(float(res.frequencies_hz[0]), 2)
1.32

Each link is a chain of 3D Euler-Bernoulli frame elements (consistent mass, axial, two
bending planes, torsion with polar inertia); hubs, counterweights and payloads are rigid
bodies; the joints are locked at the pose; gravity prestresses the frame (geometric
stiffness of the axial forces and load stiffness of the offset weights). ``frame`` builds
the frame from the description, ``elements`` holds the element matrices, ``analysis`` the
pre-load solve, the second-order sag and the eigenvalue problem.
"""

from __future__ import annotations

import os

import numpy as np

from flexarm.fem.analysis import FemResult, analyse, buckling_factor
from flexarm.fem.frame import FrameModel, frame_model
from flexarm.robot.description import RobotDescription, load_robot


def reference_modes(robot: str | os.PathLike[str] | RobotDescription, theta,
                    n_elements: int = 32, n_modes: int = 8) -> FemResult:
    """Locked-joint frequencies [Hz] and static tip sag [m] of ``robot`` at θ [rad] from
    the finite-element frame (``n_elements`` per link)."""
    desc = load_robot(robot)
    return analyse(frame_model(desc, np.asarray(theta, float), n_elements), n_modes)


__all__ = ["FemResult", "FrameModel", "analyse", "buckling_factor", "frame_model",
           "reference_modes"]
