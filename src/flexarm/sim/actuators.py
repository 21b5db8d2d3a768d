"""Joint actuators: ideal torque input (lecture) and speed-control servo amplifiers (paper).

The compiled dynamics evaluates the same laws inside the integrator
(:func:`flexarm.dynamics.kernels.joint_torque`); these classes state them, carry their
parameters and evaluate them in plain Python for analysis and tests.

- :class:`TorqueActuator` — lecture seed, "Dynamic model: equations of motion": the input
  is the joint torque, τ = u [N m].
- :class:`ServoActuator` — paper seed, section 2: each motor is driven by a speed-control
  servo amplifier commanded in velocity. The inner velocity loop of finite bandwidth is
  PI: τ = sat(Kv (u_cmd − θ̇) + Ki ∫(u_cmd − θ̇) dt, ±τ_max), u_cmd [rad/s] (Ki = 0: a P
  loop, which lets a static load pull the joint away by τ/(Kv Kp) under an outer P
  position loop; the integral holds static loads exactly); its bandwidth is about Kv / J [rad/s]
  with J the joint inertia including the reflected motor inertia J_rotor n² (which the
  model adds to M's joint diagonal).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class TorqueActuator:
    """τ = u: inputs are joint torques [N m]."""

    n: int
    kind: str = "torque"

    def torque(self, qd_joint: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Joint torques [N m] for input ``u`` (N,) at joint rates ``qd_joint`` [rad/s]."""
        return np.asarray(u, dtype=float).copy()


@dataclass(frozen=True)
class ServoActuator:
    """Speed-control servo: τ = clip(Kv (u − θ̇) + Ki (ψ − θ), −τ_max, τ_max), ψ̇ = u.

    Attributes: velocity gains ``Kv`` (N,) [N m s/rad], torque limits ``tau_max`` (N,)
    [N m], integral gains ``Ki`` (N,) [N m/rad] (None: zero). Inputs are joint velocity
    commands [rad/s]; ψ [rad] are the amplifier integrators.
    """

    Kv: np.ndarray
    tau_max: np.ndarray
    Ki: np.ndarray | None = None
    kind: str = "servo"

    @property
    def n(self) -> int:
        return int(np.size(self.Kv))

    def torque(self, qd_joint: np.ndarray, u: np.ndarray, q_joint=None, psi=None) -> np.ndarray:
        """Joint torques [N m] for velocity commands ``u`` [rad/s] at rates ``qd_joint``
        (with the integral term when joint angles ``q_joint`` and integrators ``psi`` are
        given)."""
        t = np.asarray(self.Kv) * (np.asarray(u, float) - np.asarray(qd_joint, float))
        if self.Ki is not None and q_joint is not None and psi is not None:
            t = t + np.asarray(self.Ki) * (np.asarray(psi, float) - np.asarray(q_joint, float))
        return np.clip(t, -np.asarray(self.tau_max), np.asarray(self.tau_max))

    def bandwidth(self, joint_inertia: np.ndarray) -> np.ndarray:
        """Velocity-loop bandwidth Kv / J [rad/s] for joint inertias J [kg m²]."""
        return np.asarray(self.Kv) / np.asarray(joint_inertia, float)


def actuator_of(model) -> TorqueActuator | ServoActuator:
    """The actuator a :class:`flexarm.dynamics.ArmModel` was built with."""
    if model.actuator == "servo":
        return ServoActuator(model.data.Kv.copy(), model.data.tau_max.copy(),
                             model.data.Ki.copy())
    return TorqueActuator(model.n_joints)
