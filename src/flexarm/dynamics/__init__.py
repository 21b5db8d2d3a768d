"""Spatial assumed-modes model of an open chain of flexible links with gravity.

>>> from flexarm.dynamics import load_model
>>> model = load_model("gifu-3dof")
>>> model.n_joints, model.nq
(3, 11)

One file per algorithm: ``build`` (modal integrals), ``kernels`` (compiled M, c, g, q̈,
RK4), ``model`` (the :class:`ArmModel` API), ``kinematics``, ``statics``, ``linearize``.
"""

from flexarm.dynamics.arm import ArmModel, circle_centre_pose, load_model, tip_pose
from flexarm.dynamics.linearize import ModalResult, linearize, modal_analysis, static_tip_deflection

__all__ = [
    "ArmModel",
    "ModalResult",
    "circle_centre_pose",
    "linearize",
    "load_model",
    "modal_analysis",
    "static_tip_deflection",
    "tip_pose",
]
