"""Trajectories and kinematics: the paper's DH kinematics and IK, its tip circle, rest-to-rest
polynomials and via-point paths. Every trajectory offers ``sample(t) -> (p, v, a)``."""

from flexarm.trajectory.base import (
    ConstantTrajectory,
    DelayedTrajectory,
    Trajectory,
    as_trajectory,
)
from flexarm.trajectory.polynomial import (
    CycloidalTrajectory,
    PolynomialTrajectory,
    ViaPointTrajectory,
    rest_to_rest_coefficients,
)
from flexarm.trajectory.rigid_kinematics import (
    A1,
    A2,
    forward_kinematics,
    inverse_kinematics,
    jacobian,
    joint_rates,
)
from flexarm.trajectory.tip_circle import (
    PAPER_CENTRE,
    PAPER_OMEGA,
    PAPER_RADIUS,
    CircleTrajectory,
    IKJointTrajectory,
)

__all__ = [
    "A1", "A2", "PAPER_CENTRE", "PAPER_OMEGA", "PAPER_RADIUS",
    "CircleTrajectory", "ConstantTrajectory", "CycloidalTrajectory", "DelayedTrajectory",
    "IKJointTrajectory",
    "PolynomialTrajectory", "Trajectory", "ViaPointTrajectory", "as_trajectory",
    "forward_kinematics", "inverse_kinematics", "jacobian", "joint_rates",
    "rest_to_rest_coefficients",
]
