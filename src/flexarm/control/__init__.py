"""Feedback laws. Every controller has ``reset()`` and ``step(t, measurement) -> command``.

- :class:`JointPController`, :class:`DSFBController` — velocity commands for servo-driven
  joints (paper, sections 2 and 4); :class:`AdaptiveDSFBController` — DSFB with its gain
  scheduled on the measured vibration (paper, introduction, refs. 6, 7).
- :class:`PDGravityRegulator` with :func:`gravity_gradient_bound` and
  :func:`check_regulation_gains` — torque regulation under gravity (lecture).
- :class:`JointTrackingController` — joint tracking by inversion (lecture).
- :class:`RegulatorController` — end-effector tracking by output regulation (lecture).
- :mod:`flexarm.control.shaping` — ZV/ZVD input shapers for joint references.
"""

from flexarm.control.adaptive_dsfb import AdaptiveDSFBController
from flexarm.control.base import Controller, ControllerBase, VelocityEstimator
from flexarm.control.gravity_pd import (
    GravityBound,
    PDGravityRegulator,
    check_regulation_gains,
    desired_deflection,
    gravity_gradient_bound,
)
from flexarm.control.joint import (
    PAPER_KP,
    PAPER_KS,
    DSFBController,
    JointPController,
    dsfb_polarity,
)
from flexarm.control.output_regulator import RegulatorController
from flexarm.control.shaping import (
    ShapedTrajectory,
    Shaper,
    convolve,
    residual_vibration,
    shaper_for_modes,
    zv_shaper,
    zvd_shaper,
)
from flexarm.control.tracking import (
    FeedforwardPDController,
    JointTrackingController,
    NominalJointFeedforward,
    StateFeedbackController,
    inversion_torque,
)

__all__ = [
    "AdaptiveDSFBController", "PAPER_KP", "PAPER_KS", "Controller", "ControllerBase",
    "DSFBController", "GravityBound",
    "FeedforwardPDController", "NominalJointFeedforward", "StateFeedbackController",
    "JointPController", "JointTrackingController", "PDGravityRegulator", "RegulatorController",
    "ShapedTrajectory",
    "Shaper", "VelocityEstimator", "check_regulation_gains", "convolve", "desired_deflection",
    "dsfb_polarity",
    "gravity_gradient_bound", "inversion_torque", "residual_vibration", "shaper_for_modes",
    "zv_shaper", "zvd_shaper",
]
