"""Order from evidence: a scan of candidate orders by held-out fit and Akaike's criterion.

Every record of the estimation data is split into its first ``1 - SCAN_HOLDOUT`` (scan
estimation part) and its last ``SCAN_HOLDOUT`` (scan validation part); the validation data
of the caller are never looked at. For each order n = 1..max_order the model identified on
the scan estimation part (same method, horizon, focus and stabilisation as the final
estimate) is scored by

* ``fit_percent``: mean NRMSE simulation fit on the scan validation part (initial state by
  least squares, as MATLAB ``compare``);
* ``aic``: ``N log det Σ + 2 d`` on the scan estimation part, Σ the covariance of the
  simulation error and ``d = n (m + p) + p m`` (D estimated) or ``n (m + p)`` the number
  of free parameters of an output-error model of order n (Ljung 1999, sec. 16.4).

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
FIT_TOLERANCE = 0.5


def choose_order(recs, opts: dict, max_order: int) -> tuple[int, list[dict]]:
    """``(order, scan)`` for the records and identify options (see the module docstring)."""
    from flexarm.ident.estimate import Fitter, IdentWarning
    from flexarm.ident.validation import residual_stats

    est, val = [], []
    for r in recs:
        k = int(round(r.n_samples * (1.0 - SCAN_HOLDOUT)))
        est.append(r.slice(0, k))
        val.append(r.slice(k, r.n_samples))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentWarning)
        fitter = Fitter(est, **opts)
    top = min(int(max_order), fitter.max_order)
    if top < 1:
        raise FlexarmError("no order to scan: increase the horizon")
    m, p = recs[0].n_inputs, recs[0].n_outputs
    scan = []
    for n in range(1, top + 1):
        try:
            model = fitter.model(n)
        except (FlexarmError, np.linalg.LinAlgError):
            scan.append({"order": n, "fit_percent": None, "aic": None, "poles": []})
            continue
        fits = [float(np.mean(residual_stats(model, v.u, v.y)[0])) for v in val]
        resid_cov = np.zeros((p, p))
        N = 0
        for e in est:
            resid_cov += residual_stats(model, e.u, e.y)[1] * e.n_samples
            N += e.n_samples
        sign, logdet = np.linalg.slogdet(resid_cov / N)
        d = n * (m + p) + (p * m if opts["include_d"] else 0)
        aic = N * logdet + 2 * d if sign > 0 and np.isfinite(logdet) else None
        f = float(np.mean(fits))
        scan.append({"order": n, "fit_percent": f if np.isfinite(f) else None, "aic": aic,
                     "poles": [[float(z.real), float(z.imag)] for z in model.poles]})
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
    if chosen == top and top < fitter.max_order:
        why.append(f"the best fit is at the largest order scanned ({top}); raise --max-order")
    if why:
        warnings.warn(f"weak evidence for order {chosen}: " + "; ".join(why),
                      IdentWarning, stacklevel=3)
    return chosen, scan
