"""Model updating by weighted least squares on modal targets (sensitivity-based).

Minimise over the scaled free parameters p (:mod:`flexarm.calibrate.free`)

    cost(p) = 1/2 sum_k ((m_k(p) - d_k) / (d_k tol_k))^2

(d_k measured, m_k the model's value of target k, tol_k its relative tolerance) with
``scipy.optimize.least_squares`` (``dogbox``: a rectangular trust region with the bounds on
p as an active set, which puts a parameter whose optimum lies beyond a bound exactly on it;
the reflective ``trf`` creeps towards such a bound over tens of iterations), re-pairing
the modes at every evaluation. Mottershead & Friswell, "Model updating in structural dynamics:
a survey", J. Sound Vib. 167 (1993): sensitivity-based updating and its conditioning.

Identifiability is judged at the solution from the scaled Jacobian
``J = d((m - d)/(d tol))/dp`` (central differences): its rows are in tolerance units, its
columns in relative (log) parameter units, so its singular values do not depend on the
parameters' units. Two checks:

- condition number sigma_max / sigma_min > :data:`KAPPA_MAX` (1e3): some combination of
  parameters moves the targets a thousand times less than another. Physical parameters move
  modal frequencies with elasticities d ln f / d ln x of 0.05 to 0.5 (f ~ sqrt(EI / m)), so
  a well-posed set stays at kappa ~ 1-100; parameters that enter only as a product, or more
  parameters than independent targets, give kappa > 1e6 (or a rank-deficient J). The
  threshold sits between, and far above the finite-difference noise (~1e-7 relative);
- the 1-sigma spread of a parameter if every target were off by its tolerance,
  sqrt(diag((J^T J)^-1)), above :data:`UNCERTAINTY_MAX` (1: +-100 % for a log-scaled
  parameter): the targets, as accurately as they are known, leave it undetermined.

Either makes ``success`` false with a warning ("the targets cannot pin the parameters
down"), as do a parameter on a bound, a solver that did not converge, and a target outside
its tolerance.
"""

from __future__ import annotations

import math
import os

import numpy as np
from scipy.optimize import least_squares

from flexarm.calibrate.evaluate import Comparison, Evaluator
from flexarm.calibrate.free import FreeParameter, bounds_scaled, parse_free
from flexarm.calibrate.pairing import WEAK_MAC
from flexarm.calibrate.result import CalibrationResult
from flexarm.calibrate.targets import load_targets, resolve
from flexarm.errors import FlexarmError

KAPPA_MAX = 1e3
"""Largest condition number of the scaled Jacobian accepted as identifiable."""
UNCERTAINTY_MAX = 1.0
"""Largest 1-sigma spread of a scaled parameter (from the targets' tolerances) accepted."""
JAC_STEP = 1e-6
"""Finite-difference step in scaled parameters for the solver's Jacobian."""
JAC_STEP_FINAL = 1e-4
"""Central-difference step for the identifiability checks at the solution."""
BOUND_TOL = 1e-6
"""A scaled parameter closer than this to a bound counts as on the bound."""


def _conditioning(J: np.ndarray, params) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """Condition number, singular values, 1-sigma spreads (scaled) and the weakest
    direction of the scaled Jacobian."""
    n = len(params)
    if not np.all(np.isfinite(J)):
        return math.inf, np.full(n, np.nan), np.full(n, math.inf), np.full(n, np.nan)
    _, s, Vt = np.linalg.svd(J, full_matrices=True)
    sv = np.zeros(n)
    sv[: s.size] = s
    weakest = Vt[-1] * np.sign(Vt[-1][np.argmax(np.abs(Vt[-1]))])
    if sv[-1] <= sv[0] * 1e-15 or sv[0] == 0:
        return math.inf, sv, np.full(n, math.inf), weakest
    spread = np.sqrt(np.sum((Vt.T / sv) ** 2, axis=1))
    return float(sv[0] / sv[-1]), sv, spread, weakest


def _physical_spread(q: FreeParameter, x: float, s: float) -> float:
    if not math.isfinite(s):
        return math.inf
    return abs(x) * s if q.scale == "log" else q.unit * s


def _warnings(comp: Comparison, params, x_final, spread, kappa, at_bounds, converged,
              message) -> list[str]:
    out = []
    if not converged:
        out.append(f"the solver stopped before converging: {message}")
    if not kappa <= KAPPA_MAX:
        k = "infinite (rank deficient)" if not math.isfinite(kappa) else f"{kappa:.3g}"
        out.append(f"the targets cannot pin the parameters down: the condition number of "
                   f"the scaled Jacobian is {k} (> {KAPPA_MAX:g})")
    for q, s in zip(params, spread):
        if kappa <= KAPPA_MAX and s > UNCERTAINTY_MAX:
            what = f"+-{100 * s:.0f} %" if q.scale == "log" else \
                f"+-{_physical_spread(q, x_final[q.path], s):.3g}"
            out.append(f"the targets cannot pin the parameters down: {q.path} is determined "
                       f"only to {what} (1 sigma from the targets' tolerances)")
    for path in at_bounds:
        q = next(q for q in params if q.path == path)
        side = "lower" if abs(x_final[path] - q.lower) <= abs(x_final[path] - q.upper) \
            else "upper"
        out.append(f"{path} ended on its {side} bound ({x_final[path]:.6g}): the best fit "
                   f"lies at or beyond it")
    for t in comp.targets:
        if not t.within_tolerance:
            out.append(f"{t.name}: model {t.model:.6g} vs measured {t.measured:.6g} "
                       f"({100 * t.residual:+.2f} %), outside its {100 * t.tolerance:g} % "
                       f"tolerance")
    for p in comp.pairing:
        if p.mac is not None and p.mac < WEAK_MAC:
            out.append(f"{p.condition} measured mode {p.measured_mode + 1}: paired with MAC "
                       f"{p.mac:.2f} (< {WEAK_MAC:g}): the shapes do not correlate well")
    return out


def calibrate(description, targets, free, actuator: str | None = None,
              max_evaluations: int | None = None) -> CalibrationResult:
    """Calibrate the free parameters of ``description`` to the measured ``targets``.

    Parameters
    ----------
    description : preset name, YAML path or :class:`~flexarm.robot.RobotDescription`
    targets : targets YAML path, its loaded list/mapping, or a
        :class:`~flexarm.calibrate.targets.TargetsFile` (see
        :mod:`flexarm.calibrate.targets`)
    free : ``"PATH[=LO:HI],PATH..."``, a list of such strings, or ``{PATH: (LO, HI)}``
        (see :mod:`flexarm.calibrate.free`)
    actuator : override of the description's actuator
    max_evaluations : cap on residual evaluations (default 100 per free parameter)

    Returns a :class:`CalibrationResult` (see :mod:`flexarm.calibrate.solve` for the
    criteria of ``success``). Raises :class:`FlexarmError` for bad inputs, or when the
    initial description cannot be evaluated against the targets.
    """
    from flexarm.robot import load_robot

    desc = load_robot(description)
    tf = load_targets(targets)
    source = str(targets) if isinstance(targets, (str, os.PathLike)) else "targets"
    conds = resolve(tf, desc, source)
    params = parse_free(free, desc)
    ev = Evaluator(desc, conds, params, actuator)
    p0 = np.zeros(len(params))
    comp0 = ev.compare(p0, strict=True)
    missing = [t.name for t in comp0.targets if not np.isfinite(t.model)]
    if missing:
        raise FlexarmError(f"{missing[0]}: the initial model has fewer modes in the "
                           f"condition's band than are measured (widen band_hz or "
                           f"max_damping, or check the mode list)")
    lo, hi = bounds_scaled(params)
    nfev = max_evaluations or 100 * len(params)
    res = least_squares(ev.residuals, p0, jac=lambda p: ev.jacobian(p, JAC_STEP, lo, hi),
                        bounds=(lo, hi), method="dogbox", x_scale=1.0, max_nfev=nfev,
                        xtol=1e-10, ftol=1e-10, gtol=1e-10)
    p = np.asarray(res.x, float)
    comp = ev.compare(p, strict=True)
    J = ev.jacobian(p, JAC_STEP_FINAL, lo, hi, central=True)
    kappa, sv, spread, weakest = _conditioning(J, params)
    values = ev.values(p)
    at_bounds = tuple(q.path for q, v, a, b in zip(params, p, lo, hi)
                      if v - a <= BOUND_TOL or b - v <= BOUND_TOL)
    converged = bool(res.status > 0)
    identifiable = bool(kappa <= KAPPA_MAX and np.all(spread <= UNCERTAINTY_MAX))
    targets_met = all(t.within_tolerance for t in comp.targets)
    warnings = _warnings(comp, params, values, spread, kappa, at_bounds, converged,
                         res.message)
    r = comp.weighted
    return CalibrationResult(
        description=ev.description(p),
        parameters=values,
        initial={q.path: q.initial for q in params},
        bounds={q.path: (q.lower, q.upper) for q in params},
        uncertainty={q.path: _physical_spread(q, values[q.path], s)
                     for q, s in zip(params, spread)},
        targets=comp.targets,
        initial_targets=comp0.targets,
        pairing=comp.pairing,
        cost=float(0.5 * r @ r),
        initial_cost=float(0.5 * comp0.weighted @ comp0.weighted),
        condition_number=kappa,
        singular_values=tuple(float(v) for v in sv),
        weakest={q.path: float(w) for q, w in zip(params, weakest)},
        converged=converged,
        identifiable=identifiable,
        targets_met=targets_met,
        at_bounds=at_bounds,
        success=converged and identifiable and not at_bounds and targets_met,
        iterations=int(res.njev or 0),
        evaluations=int(res.nfev),
        builds=ev.builds,
        message=str(res.message),
        warnings=tuple(warnings),
    )
