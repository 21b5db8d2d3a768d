"""Checks shared by the inversion algorithms on their linear plant."""

from __future__ import annotations

import control
import numpy as np

from flexarm.errors import FlexarmError


def strictly_proper_abc(sys, purpose: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C) of a continuous-time, strictly proper plant (a StateSpace or a
    TransferFunction); a FlexarmError naming ``purpose`` otherwise."""
    if isinstance(sys, control.TransferFunction):
        sys = control.ss(sys)
    if not isinstance(sys, control.StateSpace):
        raise FlexarmError(f"{purpose} needs a control.StateSpace (or TransferFunction)")
    if not sys.isctime():
        raise FlexarmError(f"{purpose} needs a continuous-time system")
    A, B, C, D = (np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))
    if np.any(D != 0.0):
        raise FlexarmError(f"{purpose} needs a strictly proper system (D = 0)")
    return A, B, C
