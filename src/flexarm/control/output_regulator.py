"""End-effector trajectory tracking by output regulation: ``u = F (x - Pi w) + Gamma w``.

The feedforward ``Gamma w`` and the desired state ``Pi w`` solve the regulator equations
of the exosystem ``w' = S w`` (:mod:`flexarm.inversion.output_regulation`); the state
feedback ``F`` makes ``A + B F`` Hurwitz, so ``y -> y_d`` from any initial state.

References
----------
Lecture "Robots with flexible links: modeling and control" (seeds/002), "End-effector
trajectory tracking by state feedback" and "End-effector trajectory tracking by
regulation — numerical results".
"""

from __future__ import annotations

from collections.abc import Mapping

import control
import numpy as np

from flexarm.control.base import ControllerBase
from flexarm.errors import FlexarmError
from flexarm.inversion.output_regulation import Exosystem, solve_regulator_equations
from flexarm.lti import strictly_proper_abc


def _abcd(sys) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return strictly_proper_abc(sys, "output regulation")


class RegulatorController(ControllerBase):
    """State feedback plus feedforward ``u = F (x - Pi w(t)) + Gamma w(t)``.

    ``w(t) = expm(S (t - t0)) w0`` is evaluated exactly (no integration drift); ``t0`` is
    the time of the last :meth:`reset`. The ``reset()`` / ``step(t, measurement)`` shape is
    that of every flexarm controller; ``measurement`` is the state vector ``x`` in the
    plant model's coordinates, or a dict holding it under ``"x"``.

    Parameters
    ----------
    sys : control.StateSpace
        Plant model used for the regulator equations.
    exo : Exosystem
        Desired output generator.
    F : (m, n) array
        Gain with ``A + B F`` Hurwitz (see :func:`regulator_gain`).
    """

    def __init__(self, sys, exo: Exosystem, F: np.ndarray):
        A, B, _ = _abcd(sys)
        self.F = np.atleast_2d(np.asarray(F, dtype=float))
        if self.F.shape != (B.shape[1], A.shape[0]):
            raise FlexarmError(f"F must have shape {(B.shape[1], A.shape[0])}, got {self.F.shape}")
        self.exo = exo
        self.solution = solve_regulator_equations(sys, exo)
        self.closed_loop_poles = np.linalg.eigvals(A + B @ self.F)
        if np.max(np.real(self.closed_loop_poles)) >= 0:
            raise FlexarmError("F does not stabilise the plant: A + B F is not Hurwitz")
        self.t0 = 0.0

    @property
    def Pi(self) -> np.ndarray:
        return self.solution.Pi

    @property
    def Gamma(self) -> np.ndarray:
        return self.solution.Gamma

    def reset(self, t0: float = 0.0) -> None:
        """Restart the exosystem at ``w(t0) = w0``."""
        self.t0 = float(t0)

    def desired_state(self, t: float) -> np.ndarray:
        """``x_d(t) = Pi w(t)``."""
        return self.Pi @ self.exo.state(t - self.t0)

    def feedforward(self, t: float) -> np.ndarray:
        """``u_d(t) = Gamma w(t)``."""
        return self.Gamma @ self.exo.state(t - self.t0)

    def step(self, t: float, measurement) -> np.ndarray:
        """Control input ``u = F (x - Pi w) + Gamma w`` [N m] at time ``t`` [s]."""
        if isinstance(measurement, Mapping):
            x = self.read(measurement, "x").ravel()
        else:
            x = np.asarray(measurement, dtype=float).ravel()
        if x.size != self.F.shape[1]:
            raise FlexarmError(f"state must have {self.F.shape[1]} entries, got {x.size}")
        w = self.exo.state(t - self.t0)
        return self.F @ (x - self.Pi @ w) + self.Gamma @ w

    def closed_loop(self, sys) -> control.StateSpace:
        """Augmented autonomous system ``(x, w)`` under this controller, output ``e = y - y_d``."""
        A, B, C = _abcd(sys)
        S, Q = self.exo.S, self.exo.Q
        G = self.Gamma - self.F @ self.Pi
        Acl = np.block([[A + B @ self.F, B @ G], [np.zeros((S.shape[0], A.shape[0])), S]])
        Ccl = np.hstack([C, Q])
        return control.ss(Acl, np.zeros((Acl.shape[0], 1)), Ccl, np.zeros((C.shape[0], 1)))
