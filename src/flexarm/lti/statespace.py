"""State-space matrices of a linear system, and the small computations done on them.

``x' = A x + B u, y = C x + D u`` (continuous, ``dt = 0``) or
``x(k+1) = A x(k) + B u(k)`` (discrete, sampling time ``dt`` [s]).
"""

from __future__ import annotations

from typing import NamedTuple

import control
import numpy as np

from flexarm.errors import FlexarmError


class StateMatrices(NamedTuple):
    """``(A, B, C, D, dt)`` as float arrays; ``dt = 0.0`` in continuous time [s]."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt: float


def abcd(sys) -> StateMatrices:
    """The matrices of ``sys`` as float arrays, with its sampling time.

    ``sys``: a ``control.StateSpace`` or ``TransferFunction``, an object with
    ``to_statespace()`` (e.g. :class:`flexarm.ident.IdentifiedModel`), or a tuple
    ``(A, B, C, D[, dt])`` (``D`` may be None: zero). A :class:`FlexarmError` names what
    is wrong (type, inconsistent shapes, ``dt=True``).
    """
    if not isinstance(sys, (control.StateSpace, control.TransferFunction, tuple, list)) \
            and hasattr(sys, "to_statespace"):
        sys = sys.to_statespace()
    if isinstance(sys, control.TransferFunction):
        sys = control.ss(sys)
    if isinstance(sys, control.StateSpace):
        mats = [np.asarray(x, dtype=float) for x in (sys.A, sys.B, sys.C, sys.D)]
        dt = float(sys.dt) if sys.dt not in (None, 0, False) else 0.0
        if sys.dt is True:
            raise FlexarmError("the system's sampling time must be a number, not True")
        return StateMatrices(*mats, dt)
    if not isinstance(sys, (tuple, list)) or len(sys) not in (4, 5):
        raise FlexarmError("system must be a control.StateSpace or (A, B, C, D[, dt])")
    A, B, C, D, *rest = sys
    A, B, C = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (A, B, C))
    D = np.zeros((C.shape[0], B.shape[1])) if D is None else np.atleast_2d(np.asarray(D, float))
    dt = float(rest[0]) if rest and rest[0] else 0.0
    if A.shape[0] != A.shape[1] or B.shape[0] != A.shape[0] or C.shape[1] != A.shape[0] \
            or D.shape != (C.shape[0], B.shape[1]):
        raise FlexarmError(f"inconsistent shapes A {A.shape}, B {B.shape}, C {C.shape}, "
                           f"D {D.shape}")
    return StateMatrices(A, B, C, D, dt)


def strictly_proper_abc(sys, purpose: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C) of a continuous-time, strictly proper plant (a StateSpace or a
    TransferFunction); a FlexarmError naming ``purpose`` otherwise."""
    if isinstance(sys, control.TransferFunction):
        sys = control.ss(sys)
    if not isinstance(sys, control.StateSpace):
        raise FlexarmError(f"{purpose} needs a control.StateSpace (or TransferFunction)")
    if not sys.isctime():
        raise FlexarmError(f"{purpose} needs a continuous-time system")
    A, B, C, D, _ = abcd(sys)
    if np.any(D != 0.0):
        raise FlexarmError(f"{purpose} needs a strictly proper system (D = 0)")
    return A, B, C


def steady_state(sys, u0) -> np.ndarray:
    """State of a stable LTI system at rest under the constant input ``u0``.

    Continuous: ``x = -A^{-1} B u0``; discrete: ``x = (I - A)^{-1} B u0``.
    """
    A, B, _, _, dt = abcd(sys)
    u0 = np.asarray(u0, dtype=float).ravel()
    if dt:
        return np.linalg.solve(np.eye(A.shape[0]) - A, B @ u0)
    return -np.linalg.solve(A, B @ u0)


def freqresp(sys, w) -> np.ndarray:
    """Frequency response ``C (j w I - A)^{-1} B + D`` (K, p, m) of a continuous
    system at the angular frequencies ``w`` [rad/s]."""
    A, B, C, D, _ = abcd(sys)
    n = A.shape[0]
    return np.stack([C @ np.linalg.solve(1j * wk * np.eye(n) - A, B) + D for wk in w])


def second_order_system(M, D, K, B, C) -> control.StateSpace:
    """``M q'' + D q' + K q = B u``, ``y = C q`` in state space, state ``(q, q')``.

    ``A = [[0, I], [-M^-1 K, -M^-1 D]]``, input matrix ``[0; M^-1 B]``, output
    ``[C, 0]``, no feed-through (lecture seed, "Dynamic model: equations of motion").
    """
    M, D, K = (np.asarray(x, dtype=float) for x in (M, D, K))
    B, C = np.atleast_2d(np.asarray(B, dtype=float)), np.atleast_2d(np.asarray(C, dtype=float))
    n = M.shape[0]
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ D]])
    Bs = np.vstack([np.zeros((n, B.shape[1])), Mi @ B])
    Cs = np.hstack([C, np.zeros((C.shape[0], n))])
    return control.ss(A, Bs, Cs, np.zeros((C.shape[0], B.shape[1])))
