"""Trajectories and kinematics: the paper's DH kinematics and IK, its tip circle, rest-to-rest
profiles, polynomial, via-point and sampled paths. Every trajectory offers
``sample(t) -> (p, v, a)``."""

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
)
from flexarm.trajectory.rest_to_rest import (
    bang_bang_acceleration,
    bang_bang_profile,
    blend_coefficients,
    profile_values,
    rest_to_rest_bernstein,
    rest_to_rest_derivatives,
    rest_to_rest_polynomial,
)
from flexarm.trajectory.rigid_kinematics import (
    A1,
    A2,
    arm_link_lengths,
    forward_kinematics,
    inverse_kinematics,
    jacobian,
    joint_rates,
)
from flexarm.trajectory.sampled import SampledTrajectory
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
    "IKJointTrajectory", "PolynomialTrajectory", "SampledTrajectory", "Trajectory",
    "ViaPointTrajectory", "arm_link_lengths", "as_trajectory", "bang_bang_acceleration",
    "bang_bang_profile", "blend_coefficients", "forward_kinematics", "inverse_kinematics",
    "jacobian", "joint_rates", "profile_values", "rest_to_rest_bernstein",
    "rest_to_rest_derivatives", "rest_to_rest_polynomial",
]
