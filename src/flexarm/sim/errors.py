"""Errors raised by the simulator."""

from __future__ import annotations

from typing import Any

from flexarm.errors import FlexarmError


class SimulationDiverged(FlexarmError):
    """The integration produced NaN/inf or a state beyond the blow-up bound.

    Attributes
    ----------
    time : float
        Simulated time [s] at which the divergence was detected.
    coordinate : str
        Name of the first offending state coordinate (e.g. ``"qd[2]"`` or ``"delta[1]"``;
        empty for a numerical failure that no coordinate caused).
    log : Any
        What was logged until then (a :class:`flexarm.sim.log.SimulationLog`, or None).
    kind : str
        ``"physical"``: the motion itself grew without bound while the integrator met its
        accuracy tests (an unstable closed loop or input); ``"numerical"``: the integrator
        failed; ``"unknown"``: an integrator that cannot tell (fixed-step RK4, DOPRI5,
        scipy).
    """

    def __init__(self, message: str, time: float, coordinate: str, log: Any = None,
                 kind: str = "unknown") -> None:
        super().__init__(message)
        self.time = float(time)
        self.coordinate = coordinate
        self.log = log
        self.kind = kind
