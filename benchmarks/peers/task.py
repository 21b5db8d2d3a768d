"""The common task of the peer benchmark and its accuracy measure (fixture, pure Python).

Task: flexarm's accuracy task (:func:`flexarm.sim.accuracy.reference_task`): the paper's
circle under rigid IK and the 100 Hz joint P loop (K_p = 3, velocity servos), from rest in
the static equilibrium at the first reference sample. Every engine builds its model at that
pose and runs the same sampled references through the same control law.

Accuracy: the largest tip distance [m] over the run between an engine's run and the same
engine's converged reference run (same model, the time step refined until the tip no
longer moves: :data:`REFERENCE_SUBSTEPS`). On this task the tip's motion relative to the
rigid circle is the first two modes (the 2.7 Hz sway and the 5.9 Hz twist of link 1,
excited by the circle's start and its joint-1 motion), so the tip error measures how well
an integration carries those two modes. "Equal accuracy" = each engine at the coarsest
time step on the ladder whose error is within the same tolerance; the discretisation is
the coarsest whose first two locked frequencies are as close to flexarm's finite-element
reference as flexarm's own are.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

FREQ_TOL = 0.01
"""Default largest relative error of the first two locked frequencies vs the FE reference
(the benchmark uses flexarm's own error instead: equal accuracy)."""
TIP_TOLS = (1e-4, 1e-5)
"""Tip error tolerances [m] the speed is reported at (flexarm states 1e-5 m over 10 s)."""


def tip_error(tips: np.ndarray, ref: np.ndarray) -> float:
    """Largest distance [m] between two tip histories (S+1, 3) sampled at the same times."""
    tips, ref = np.asarray(tips, float), np.asarray(ref, float)
    if tips.shape != ref.shape:
        raise ValueError(f"tip histories differ in shape: {tips.shape} vs {ref.shape}")
    if not (np.all(np.isfinite(tips)) and np.all(np.isfinite(ref))):
        return float("inf")
    return float(np.max(np.linalg.norm(tips - ref, axis=1)))


def relative_errors(freqs: Sequence[float], ref: Sequence[float]) -> np.ndarray:
    """(f - f_ref) / f_ref of the first min(len) frequencies."""
    n = min(len(freqs), len(ref))
    f, r = np.asarray(freqs[:n], float), np.asarray(ref[:n], float)
    return (f - r) / r


def coarsest_converged(levels: Sequence[int], freqs: Callable[[int], Sequence[float]],
                       ref: Sequence[float], n_check: int = 2,
                       tol: float = FREQ_TOL) -> tuple[int, dict[int, list[float]]]:
    """The first of ``levels`` (increasing discretisations) whose first ``n_check``
    frequencies ``freqs(level)`` are within ``tol`` of ``ref``, with every level's
    frequencies tried; raises ValueError if none is."""
    seen: dict[int, list[float]] = {}
    for lv in levels:
        f = list(map(float, freqs(lv)))
        seen[lv] = f
        if np.all(np.abs(relative_errors(f[:n_check], ref[:n_check])) <= tol):
            return lv, seen
    raise ValueError(f"no level of {list(levels)} within {tol:.1%} of the reference")


def coarsest_within(errors: dict[int, float], tol: float) -> int | None:
    """The smallest sub-step count whose error is within ``tol`` such that every finer
    count tried is too (an error that rises again with refinement is not convergence);
    None if there is none."""
    best = None
    for s in sorted(errors, reverse=True):
        if errors[s] <= tol:
            best = s
        else:
            break
    return best
