"""Pairing measured modes with model modes: by order within the band, or by MAC.

The modal assurance criterion of a measured shape ``a`` and a model shape ``b`` (complex
allowed) is ``MAC = |a^H b|^2 / ((a^H a)(b^H b))`` in [0, 1], 1 for parallel shapes whatever
their scale and sign (Allemang & Brown, 1982). MAC pairing solves the assignment problem
that maximises the sum of the MACs of the pairs (scipy's ``linear_sum_assignment``), so two
measured modes never take the same model mode.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from flexarm.calibrate.modal import ModelModes
from flexarm.calibrate.targets import ResolvedCondition

WEAK_MAC = 0.8
"""A pair whose MAC is below this is reported as weakly correlated (a warning)."""


def mac(a, b) -> float:
    """Modal assurance criterion of two shape vectors (see the module docstring)."""
    a = np.asarray(a, dtype=complex).ravel()
    b = np.asarray(b, dtype=complex).ravel()
    den = float(np.vdot(a, a).real * np.vdot(b, b).real)
    return float(abs(np.vdot(a, b)) ** 2 / den) if den > 0 else 0.0


def mac_matrix(measured, model_shapes: np.ndarray) -> np.ndarray:
    """MAC of every measured shape (rows) against every model shape (columns of
    ``model_shapes``, shape (n_out, m))."""
    return np.array([[mac(a, model_shapes[:, j]) for j in range(model_shapes.shape[1])]
                     for a in measured]).reshape(len(measured), model_shapes.shape[1])


@dataclass(frozen=True)
class Pair:
    """Measured mode ``measured_mode`` (0-based, as listed in the targets) of a condition
    paired with model mode ``model_mode`` (0-based among the condition's model modes, by
    frequency; None: the model has no mode left to pair) at ``model_frequency_hz``, with
    the MAC of the pair when shapes were given."""

    condition: str
    measured_mode: int
    model_mode: int | None
    model_frequency_hz: float | None
    mac: float | None


def pair_modes(cond: ResolvedCondition, modes: ModelModes) -> tuple[Pair, ...]:
    """Pair the condition's measured modes with ``modes`` (its ``pairing``: ``order`` pairs
    measured mode k with model mode k in the band; ``mac`` by the best total MAC)."""
    m = modes.frequencies_hz.size
    n = cond.n_modes
    macs = None
    if cond.shapes is not None and modes.shapes is not None and m:
        macs = mac_matrix(cond.shapes, modes.shapes)
    if cond.pairing == "mac" and macs is not None:
        rows, cols = linear_sum_assignment(-macs)
        chosen: list[int | None] = [None] * n
        for r, c in zip(rows, cols):
            chosen[int(r)] = int(c)
    else:
        chosen = [k if k < m else None for k in range(n)]
    return tuple(Pair(cond.name, k, j, None if j is None else float(modes.frequencies_hz[j]),
                      None if (j is None or macs is None) else float(macs[k, j]))
                 for k, j in enumerate(chosen))
