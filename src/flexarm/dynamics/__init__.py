"""Spatial assumed-modes model of an open chain of flexible links with gravity.

>>> from flexarm.dynamics import load_model
>>> model = load_model("gifu-3dof")
>>> model.n_joints, model.nq
(3, 11)

One file per algorithm: ``build`` (modal integrals), ``kernels`` (compiled M, c, g, q̈,
RK4), ``arm`` (the :class:`ArmModel` API and its :class:`ArmData` workspace), ``frames``
(kinematics of the deformed chain), ``statics``, ``linearize``; ``forearm`` is a
hand-written two-link model with the same interface (:class:`ForearmArm`).
"""

from flexarm.dynamics.arm import ArmData, ArmModel, circle_centre_pose, load_model, tip_pose
from flexarm.dynamics.forearm import ForearmArm
from flexarm.dynamics.linearize import ModalResult, linearize, modal_analysis, static_tip_deflection

__all__ = [
    "ArmData",
    "ArmModel",
    "ForearmArm",
    "ModalResult",
    "circle_centre_pose",
    "linearize",
    "load_model",
    "modal_analysis",
    "static_tip_deflection",
    "tip_pose",
]
