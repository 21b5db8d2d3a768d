"""Order from evidence: a scan of candidate orders by cross-validated fit and Akaike's criterion.

The validation data of the caller are never looked at. The estimation data are scored by
**blocked K-fold cross-validation for time series** (C. Bergmeir, J. M. Benítez, *On the
use of cross-validation for time series predictor evaluation*, Information Sciences 191,
2012; J. Racine, *Consistent cross-validatory model-selection for dependent data: hv-block
cross-validation*, J. Econometrics 99, 2000): every record is cut into ``K`` contiguous
blocks of equal length (:func:`fold_split`); fold k estimates on every block but the k-th
of every record -- the pieces before and after the held-out block are separate
experiments, so no Hankel column and no simulation crosses the gap -- and scores on the
k-th blocks. The held-out block's simulation starts from a least-squares initial state,
which absorbs the dependence on the samples before it. ``K = 1`` is the single split: the
first ``1 - SCAN_HOLDOUT`` of every record estimates, the last ``SCAN_HOLDOUT`` scores.
The default :data:`SCAN_FOLDS` = 4 makes each held-out block the size of that single
split's (its last fold *is* the single split) and averages four such estimates of the
out-of-sample fit instead of trusting one.

For each order n = 1..max_order the models identified on the fold estimation parts (same
method, horizon, focus and stabilisation as the final estimate) give

* ``fit_percent``: mean over the folds of the mean NRMSE simulation fit on the fold's
  held-out blocks (initial state by least squares, as MATLAB ``compare``);
  ``fit_folds``: the per-fold values (their spread is the noise of a single split);
* ``aic``: mean over the folds of ``N log det Σ + 2 d`` on the fold estimation part, Σ
  the covariance of the simulation error and ``d = n (m + p) + p m`` (D estimated) or
  ``n (m + p)`` the number of free parameters of an output-error model of order n
  (Ljung 1999, sec. 16.4).

The chosen order is the smallest whose fit is within ``FIT_TOLERANCE`` points of the best
(parsimony within the resolution of a fit). The evidence is called weak -- an
:class:`IdentWarning` -- when the AIC minimum is far from it (by more than
``max(2, n / 4)``), when the best fit is below 50 %, or when the best order is the largest
scanned.
"""

from __future__ import annotations

import warnings

import numpy as np

from flexarm.errors import FlexarmError

SCAN_HOLDOUT = 0.25
#: folds of the default scan (each held-out block = SCAN_HOLDOUT of the record)
SCAN_FOLDS = 4
FIT_TOLERANCE = 0.5


def fold_split(recs, folds: int, min_piece: int, min_block: int) -> list[tuple[list, list]]:
    """``[(estimation records, held-out records), ...]``: one pair per usable fold.

    ``folds = 1``: the single split (last ``SCAN_HOLDOUT`` of each record held out).
    ``folds >= 2``: record r of N samples has blocks ``[round(j N / K), round((j+1) N / K))``;
    fold k holds out block k of every record and estimates on the pieces before and after
    it, each a separate experiment. A piece shorter than ``min_piece`` samples (too short
    for the Hankel matrix of the horizon) is left out of that fold's estimation; a held-out
    block shorter than ``min_block`` samples is not scored. A fold left without an
    estimation piece or a held-out block is dropped. (:func:`choose_order` asks each piece
    for the samples :func:`flexarm.ident.identify` asks of a record, each block for 10
    samples per order scanned, and falls back to the single split when no fold is left.)
    """
    folds = int(folds)
    if folds < 1:
        raise FlexarmError(f"the order scan needs at least 1 fold, got {folds}")
    out = []
    if folds == 1:  # blocks [0, split) and [split, N): the second one is held out
        cuts = [[0, int(round(r.n_samples * (1.0 - SCAN_HOLDOUT))), r.n_samples]
                for r in recs]
        fold_ids = [1]
    else:
        cuts = [[int(round(j * r.n_samples / folds)) for j in range(folds + 1)] for r in recs]
        fold_ids = list(range(folds))
    for k in fold_ids:
        est, val = [], []
        for r, b in zip(recs, cuts):
            lo, hi = b[k], b[k + 1]
            for a, z in ((0, lo), (hi, r.n_samples)):
                if z - a >= min_piece:
                    est.append(r.slice(a, z))
            if hi - lo >= min_block:
                val.append(r.slice(lo, hi))
        if est and val:
            out.append((est, val))
    return out


def choose_order(recs, opts: dict, max_order: int, folds: int = SCAN_FOLDS,
                 ) -> tuple[int, list[dict]]:
    """``(order, scan)`` for the records and identify options (see the module docstring)."""
    from flexarm.ident.estimate import Fitter, IdentWarning

    i = int(opts["horizon"])
    m, p = recs[0].n_inputs, recs[0].n_outputs
    if int(folds) == 1:
        splits = fold_split(recs, 1, 1, 1)
    else:
        min_piece = 2 * i - 1 + 2 * (2 * i * (m + p))  # as identify asks of a record
        splits = fold_split(recs, folds, min_piece, min_block=10 * int(max_order))
        if not splits:  # records too short to cut: the single split
            splits = fold_split(recs, 1, 1, 1)
    fitters, error = [], None
    for est, val in splits:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", IdentWarning)
            try:
                fitters.append((Fitter(est, **opts), est, val))
            except FlexarmError as exc:  # e.g. a fold whose pieces do not excite the input
                error = exc
    if not fitters:
        raise error or FlexarmError("the records are too short for the order scan; give "
                                    "--order")
    top = min([int(max_order)] + [f.max_order for f, _, _ in fitters])
    if top < 1:
        raise FlexarmError("no order to scan: increase the horizon")
    scan = []
    for n in range(1, top + 1):
        fits, aics, poles = [], [], []
        for fitter, est, val in fitters:
            f, aic, z = _score(fitter, n, est, val, m, p, opts["include_d"])
            fits.append(f)
            aics.append(aic)
            poles = z or poles  # the last usable fold's (it estimates on the first blocks)
        ok = all(f is not None for f in fits)
        fit = float(np.mean(fits)) if ok else None
        aic = float(np.mean(aics)) if ok and all(a is not None for a in aics) else None
        entry = {"order": n, "fit_percent": fit, "aic": aic, "poles": poles}
        if len(fitters) > 1:
            entry["fit_folds"] = fits
        scan.append(entry)
    chosen = _decide(scan, top, fitters[0][0].max_order)
    return chosen, scan


def _score(fitter, n, est, val, m, p, include_d):
    """``(fit, aic, poles)`` of the order-n model of one fold (None, None, [] if unusable)."""
    from flexarm.ident.validation import residual_stats

    try:
        model = fitter.model(n)
    except (FlexarmError, np.linalg.LinAlgError):
        return None, None, []
    f = float(np.mean([np.mean(residual_stats(model, v.u, v.y)[0]) for v in val]))
    resid_cov = np.zeros((p, p))
    N = 0
    for e in est:
        resid_cov += residual_stats(model, e.u, e.y)[1] * e.n_samples
        N += e.n_samples
    sign, logdet = np.linalg.slogdet(resid_cov / N)
    d = n * (m + p) + (p * m if include_d else 0)
    aic = N * logdet + 2 * d if sign > 0 and np.isfinite(logdet) else None
    poles = [[float(z.real), float(z.imag)] for z in model.poles]
    return (f if np.isfinite(f) else None), aic, poles


def _decide(scan, top, fitter_max):
    """The parsimony rule and the weak-evidence warning of the module docstring."""
    from flexarm.ident.estimate import IdentWarning

    good = [s for s in scan if s["fit_percent"] is not None]
    if not good:
        raise FlexarmError("no order gave a usable model in the scan; give --order")
    best = max(s["fit_percent"] for s in good)
    chosen = min(s["order"] for s in good if s["fit_percent"] >= best - FIT_TOLERANCE)
    with_aic = [s for s in good if s["aic"] is not None]
    n_aic = min(with_aic, key=lambda s: s["aic"])["order"] if with_aic else chosen
    why = []
    if abs(n_aic - chosen) > max(2, chosen // 4):
        why.append(f"the information criterion prefers order {n_aic}")
    if best < 50.0:
        why.append(f"the best held-out fit is only {best:.1f} %")
    if chosen == top and top < fitter_max:
        why.append(f"the best fit is at the largest order scanned ({top}); raise --max-order")
    if why:
        warnings.warn(f"weak evidence for order {chosen}: " + "; ".join(why),
                      IdentWarning, stacklevel=4)
    return chosen
