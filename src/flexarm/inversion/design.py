"""From an identified discrete model to its filtered inverse, and the pole-zero check.

The paper's pipeline (section 5): the ZOH-equivalent continuous model G (eq. 1), its
Silverman inverse (eqs. 2-6) and the filtered inverse ``H = G^-1 F`` with a low-pass F
(Fig. 11). An identified model of a plant of relative degree > 1 has unstable zeros (the
continuous images of its sampling zeros). ``nmp="mirror"`` inverts the closest
minimum-phase model instead, as the paper; ``nmp="stable"`` keeps G itself, whose inverse
then has unstable poles and is run non-causally (:func:`flexarm.lti.bounded_response`:
stable part forward, antistable part backward in time) — possible when the reference is
known in advance. :func:`pole_zero_check` verifies Fig. 9: the inverse's poles are the
model's zeros and its zeros the model's poles.

References
----------
Paper (Maeno et al.), section 5: Silverman inverse (eqs. 2-6, Fig. 9), filtered inverse with
a 50 Hz low-pass (Figs. 10-12).
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from flexarm.errors import FlexarmError
from flexarm.inversion.filtered import FilteredInverse, filtered_inverse
from flexarm.inversion.silverman import (
    SilvermanInverse,
    closest_minimum_phase,
    invariant_zeros,
    silverman_inverse,
)

NMP = ("stable", "mirror")
"""How unstable zeros are treated: inverted non-causally, or mirrored (the paper)."""


@dataclass(frozen=True)
class InverseDesign:
    """The models and inverses of :func:`build_inverse`.

    Attributes
    ----------
    continuous : control.StateSpace, the ZOH-equivalent continuous model G.
    minimum_phase : control.StateSpace, the closest minimum-phase model of G.
    inverse : SilvermanInverse of G (``nmp="stable"``) or of the minimum-phase model.
    filtered : FilteredInverse H = G^-1 F of the same.
    n_unstable : int, number of unstable zeros of G.
    nmp : str, the treatment (:data:`NMP`).
    """

    continuous: control.StateSpace
    minimum_phase: control.StateSpace
    inverse: SilvermanInverse
    filtered: FilteredInverse
    n_unstable: int
    nmp: str

    @property
    def inverted(self) -> control.StateSpace:
        """The model the inverse inverts (G, or its minimum-phase version)."""
        return self.continuous if self.nmp == "stable" else self.minimum_phase


def build_inverse(model, cutoff_hz: float = 50.0, nmp: str = "stable",
                  filter_order: int | None = None) -> InverseDesign:
    """Continuous ZOH equivalent of ``model`` (an object with ``to_continuous()``, e.g.
    :class:`flexarm.ident.IdentifiedModel`), its closest minimum-phase model, and the
    Silverman and filtered inverses (``cutoff_hz`` [Hz], Butterworth of ``filter_order``,
    default the relative degree) of G (``nmp="stable"``) or of the minimum-phase model
    (``"mirror"``)."""
    if nmp not in NMP:
        raise FlexarmError(f"nmp must be one of {', '.join(NMP)}, got {nmp!r}")
    gc = model.to_continuous()
    inv_c = silverman_inverse(gc)
    n_bad = int(inv_c.unstable_zeros.size)
    gmp = closest_minimum_phase(gc)
    inv = silverman_inverse(gmp) if nmp == "mirror" else inv_c
    fi = filtered_inverse(inv, cutoff_hz=cutoff_hz, order=filter_order,
                          allow_unstable=nmp == "stable")
    return InverseDesign(gc, gmp, inv, fi, n_bad, nmp)


@dataclass(frozen=True)
class PoleZeroCheck:
    """Poles and zeros of a model and of its inverse [1/s], with the largest relative
    mismatches of inverse poles vs model zeros and inverse zeros vs model poles."""

    model_poles: np.ndarray
    model_zeros: np.ndarray
    inverse_poles: np.ndarray
    inverse_zeros: np.ndarray
    poles_vs_zeros: float
    zeros_vs_poles: float


def _set_distance(a, b) -> float:
    """Largest relative distance from a point of ``a`` to the nearest of ``b``."""
    a, b = np.atleast_1d(a), np.atleast_1d(b)
    if a.size == 0:
        return 0.0
    return float(max(np.min(np.abs(b - z)) / max(abs(z), 1.0) for z in a))


def pole_zero_check(sys, inv: SilvermanInverse) -> PoleZeroCheck:
    """Fig. 9: the inverse's poles are the model's zeros and its zeros the model's poles.

    ``sys``: the inverted model (control.StateSpace); ``inv``: its Silverman inverse. The
    inverse's ``sum r`` integrator-chain poles at the origin are removed before the
    comparison."""
    A = np.asarray(sys.A)
    poles = np.linalg.eigvals(A)
    zeros = invariant_zeros(sys, n_zeros=inv.zeros.size) if inv.zeros.size else inv.zeros
    ip = np.linalg.eigvals(inv.A)
    nr = sum(inv.relative_degree)
    ip = ip[np.argsort(np.abs(ip))][nr:]  # drop the chain poles at the origin
    iz = invariant_zeros((inv.A, inv.B, inv.C, inv.D), n_zeros=A.shape[0])
    return PoleZeroCheck(poles, zeros, ip, iz,
                         max(_set_distance(ip, zeros), _set_distance(zeros, ip)),
                         max(_set_distance(iz, poles), _set_distance(poles, iz)))
