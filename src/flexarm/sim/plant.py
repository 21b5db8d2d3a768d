"""The protocol every simulated (or real) plant offers to the sampled-data loop.

The loop (:mod:`flexarm.sim.loop`) only talks to a plant through this protocol, so the
same controller objects run on the nonlinear multi-link simulator, on a linear model, or
on hardware.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Plant(Protocol):
    """A continuous-time system advanced by the loop with a held input.

    Attributes
    ----------
    n_inputs : int
        Length of the input vector ``u`` (joint torques [N m] or joint velocity
        commands [rad/s], as the plant's actuator model defines).
    t : float
        Current time [s].
    """

    n_inputs: int
    t: float

    def reset(self, x0: np.ndarray | None = None, t0: float = 0.0) -> None:
        """Put the plant in state ``x0`` (None: its default rest state) at time ``t0``."""

    def advance(self, u: np.ndarray, dt: float) -> None:
        """Integrate over ``dt`` seconds with ``u`` held constant (zero-order hold).

        Raises :class:`flexarm.sim.errors.SimulationDiverged` on NaN or blow-up.
        """

    def outputs(self) -> dict[str, np.ndarray]:
        """Physical signals at the current time, in SI units.

        Keys the multi-link arm provides: ``"q"`` joint angles [rad] (n_joints),
        ``"qd"`` joint velocities [rad/s], ``"delta"`` modal coordinates,
        ``"tip"`` tip position in the base frame [m] (3,), ``"strain"`` root surface
        strains [-] (per link: in-plane bending, out-of-plane bending, torsional shear),
        ``"x"`` the full state vector.
        """
