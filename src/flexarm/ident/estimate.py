"""``identify``: the estimation path from records to a stable, simulation-fitted model.

Steps (each documented where it lives):

1. records: one :class:`IOData` or a list of experiments (same channels and dt), input
   delays ``nk`` applied by shifting each input column inside the chunks;
2. channel scaling: every input and output is divided by its RMS inside the chunked data
   reductions (subspace methods are not invariant to the units of the channels);
3. horizon: ``i = clip(k_AIC, i_lo, i_hi)`` (:func:`default_horizon`);
4. data reduction: LQ factor of the block Hankel matrix (:mod:`flexarm.ident.lq`) or, for
   ``pbsid``, the Gram of the data windows (:mod:`flexarm.ident.gram`);
5. order: given, or scanned by the simulation fit of blocked K-fold cross-validation and
   AIC (:mod:`flexarm.ident.orders`);
6. A, C (and the subspace B, D, K) of the chosen method (:mod:`flexarm.ident.subspace`,
   :mod:`flexarm.ident.pbsid`), back in physical units;
7. stabilisation of A (:mod:`flexarm.ident.stability`) and, for ``focus="simulation"``
   (default of the open-loop methods) or after a stabilisation, B and D re-fitted for the
   least simulation error (:mod:`flexarm.ident.refit`). ``pbsid`` keeps its own B, D by
   default (:func:`default_focus`).

The defaults (MOESP, simulation focus, scaling, the AIC horizon, stabilisation) were
chosen from the measured table of BENCHMARKS.md (section Identification on real records):
one rule for every record, no per-record setting.
"""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np

from flexarm.errors import FlexarmError
from flexarm.ident.data import IOData, plain
from flexarm.ident.model import IdentifiedModel

METHODS = ("n4sid", "moesp", "cva", "pbsid")
DEFAULT_METHOD = "moesp"
#: budget of Hankel rows k = 2 i (m + p) for the automatic horizon (cost ~ N k^2)
ROW_BUDGET = 240
#: smallest automatic horizon
MIN_HORIZON = 5
#: largest order of the automatic scan
MAX_SCAN_ORDER = 15
#: input Hankel condition numbers: warning from, refusal from
WEAK_EXCITATION_COND = 1e6
NO_EXCITATION_COND = 1e9


def default_focus(method: str) -> str:
    """The default ``focus`` of a method: ``"simulation"``, or ``"prediction"`` for ``pbsid``.

    The simulation-error refit of B, D (:mod:`flexarm.ident.refit`) is an output-error
    regression on the measured input. Under feedback the input is correlated with the
    output noise, and an output-error estimate with coloured noise is then biased however
    long the record (U. Forssell, L. Ljung, *Closed-loop identification revisited*,
    Automatica 35, 1999: the direct method is consistent only with a correct noise model).
    PBSID's own B, D come from the predictor regressions and stay consistent; refitting
    them would bring the closed-loop bias back (BENCHMARKS.md, section Closed loop).
    """
    return "prediction" if str(method).lower() == "pbsid" else "simulation"


class IdentWarning(UserWarning):
    """A diagnostic of the identification (weak excitation, weak order evidence, ...)."""


def records_of(data) -> list[IOData]:
    """``data`` as a list of compatible records (one experiment or several)."""
    recs = list(data) if isinstance(data, (list, tuple)) else [data]
    if not recs or not all(isinstance(r, IOData) for r in recs):
        raise FlexarmError("data must be an IOData record (see flexarm.ident.make_iodata) "
                           "or a list of them (experiments)")
    r0 = recs[0]
    for r in recs[1:]:
        if (r.n_inputs, r.n_outputs) != (r0.n_inputs, r0.n_outputs):
            raise FlexarmError("all experiments must have the same number of inputs and "
                               "outputs")
        if abs(r.dt - r0.dt) > 1e-6 * r0.dt:
            raise FlexarmError(f"all experiments must have the same dt: {r0.dt:g} s and "
                               f"{r.dt:g} s")
    return recs


def channel_rms(recs: list[IOData]) -> tuple[np.ndarray, np.ndarray]:
    """RMS of every input and output over all records (chunked: no copy of the data)."""
    from flexarm.ident.refit import _sumsq

    n = sum(r.n_samples for r in recs)
    su = np.sqrt(sum(_sumsq(r.u) for r in recs) / n)
    sy = np.sqrt(sum(_sumsq(r.y) for r in recs) / n)
    return np.where(su > 0, su, 1.0), np.where(sy > 0, sy, 1.0)


def default_horizon(recs, m: int, p: int, order: int | None, max_order: int,
                    u_scale, y_scale, chunk_rows: int = 4096) -> tuple[int, int]:
    """``(i, k_aic)``: horizon ``clip(k_aic, i_lo, i_hi)``.

    ``k_aic`` is the order of the VARX model ``y_t = Σ_{j=1..k} Φ_j z_{t-j} + D u_t + e_t``
    (z = [u; y], scaled) that minimises Akaike's criterion ``N log det Σ_e + 2 p k (m + p)``:
    the memory the past horizon needs for the predictor state (Bauer & Ljung, *Some facts
    about the choice of the weighting matrices in Larimore type of subspace algorithms*,
    Automatica 38, 2002; Chiuso 2007). ``i_lo = max(5, ceil((n + 1) / p) + 1)`` with n the
    order (or the largest scanned order) so that (i - 1) p >= n; ``i_hi`` keeps the
    Hankel rows ``2 i (m + p)`` within ``ROW_BUDGET`` (and the record long enough).
    """
    from flexarm.ident.gram import index_y, solve_normal, window_gram

    n_need = int(order) if order is not None else int(max_order)
    i_lo = max(MIN_HORIZON, -(-(n_need + 1) // p) + 1)
    i_hi = max(i_lo, ROW_BUDGET // (2 * (m + p)))
    n_min = min(r.n_samples for r in recs)
    while i_hi > i_lo and n_min < 2 * i_hi - 1 + 4 * 2 * i_hi * (m + p):
        i_hi -= 1
    if i_hi == i_lo:
        return i_lo, 0
    K, d = i_hi, m + p
    G = np.zeros(((K + 1) * d,) * 2)
    count = 0
    for r in recs:
        g, c = window_gram(r.u, r.y, K + 1, chunk_rows, u_scale, y_scale)
        G += g
        count += c
    tgt = index_y(K, K + 1, m, p)
    best, k_aic = np.inf, 1
    for k in range(1, K + 1):
        rows = np.concatenate([np.arange((K - k) * d, K * d), K * d + np.arange(m)])
        th = solve_normal(G, rows, tgt)
        sel = np.concatenate([tgt, rows])
        T = np.hstack([np.eye(p), -th])
        S = T @ G[np.ix_(sel, sel)] @ T.T / count
        sign, logdet = np.linalg.slogdet(S)
        if sign <= 0:  # exactly explained (noise-free): the shortest such memory
            k_aic = k
            break
        aic = count * logdet + 2 * p * rows.size
        if aic < best:
            best, k_aic = aic, k
    return int(np.clip(k_aic, i_lo, i_hi)), int(k_aic)


def identify(
    data,
    order: int | None = None,
    method: str = DEFAULT_METHOD,
    horizon: int | None = None,
    include_d: bool = True,
    chunk_rows: int = 8192,
    lq_algorithm: str = "auto",
    focus: str | None = None,
    stabilise: bool = True,
    input_delay=None,
    scale: bool = True,
    max_order: int = MAX_SCAN_ORDER,
    order_folds: int | None = None,
) -> IdentifiedModel:
    """Identify a discrete innovations model ``(A, B, C, D, K)`` from input/output records.

    Parameters
    ----------
    data : IOData or list of IOData
        Uniformly sampled record(s) (u: N x m, y: N x p), ideally detrended
        (:meth:`IOData.detrend`); a list is several experiments of one system, merged into
        one estimate. The model's sampling interval is ``data.dt`` [s].
    order : int or None
        Model order n; ``None`` scans 1..``max_order`` by held-out simulation fit and AIC
        (:func:`flexarm.ident.orders.choose_order`; the scan is in ``model.order_scan``).
    order_folds : int or None
        Folds of the order scan's blocked cross-validation (``None``:
        :data:`flexarm.ident.orders.SCAN_FOLDS`; 1: a single split, the last quarter of
        each record held out).
    method : {"moesp", "n4sid", "cva", "pbsid"}
        Subspace method. ``moesp`` (default) and ``n4sid``/``cva`` weight the oblique
        projection (:mod:`flexarm.ident.subspace`; the seed uses CVA); ``pbsid`` is
        PBSID-opt (:mod:`flexarm.ident.pbsid`), consistent on closed-loop data (with
        ``include_d=False`` when the controller acts on the same sample's output: D is
        then not identifiable from the loop's data).
    horizon : int or None
        Block rows i (past = future horizon); default :func:`default_horizon`.
    include_d : bool
        Estimate the feed-through D; ``False`` fixes D = 0 (as the seed).
    chunk_rows, lq_algorithm
        Hankel columns per chunk (memory ~ chunk_rows x 2 i (m + p) doubles) and how the LQ
        factor is computed (:func:`flexarm.ident.lq.hankel_lq`).
    focus : {"simulation", "prediction"} or None
        ``"simulation"`` re-estimates B (and D) for the least simulation error
        (:func:`flexarm.ident.refit.refit_input_matrix`), keeping A and C; ``"prediction"``
        keeps the subspace B, D (and K), as MATLAB's ``Focus = "prediction"``. ``None``
        (default): :func:`default_focus` (simulation, prediction for ``pbsid``).
    stabilise : bool
        Move poles on or outside the unit circle inside (:mod:`flexarm.ident.stability`)
        and re-fit B, D; ``model.stabilised`` and ``model.raw_spectral_radius`` report it.
        ``False`` keeps the raw estimate.
    input_delay : int or (m,) ints
        Input delays nk [samples]: the model is driven by ``u_j(k - nk_j)``.
    scale : bool
        Divide each channel by its RMS for the subspace step (the model is returned in the
        data's units).

    Raises
    ------
    FlexarmError
        Unknown method, bad order or horizon, too few samples for the horizon, inputs not
        persistently exciting (input Hankel condition number >= 1e9). Weak excitation
        (condition number >= 1e6) and weak order evidence give an :class:`IdentWarning`.
    """
    from flexarm.ident import orders

    method = str(method).lower()
    if method not in METHODS:
        raise FlexarmError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    if focus is None:
        focus = default_focus(method)
    if focus not in ("prediction", "simulation"):
        raise FlexarmError(f"focus must be 'prediction' or 'simulation', got {focus!r}")
    recs = records_of(data)
    r0 = recs[0]
    m, p = r0.n_inputs, r0.n_outputs
    delay = _delays(input_delay, m)
    if np.any(delay):
        recs = [r.delayed(delay) for r in recs]
    if order is not None:
        order = int(order)
        if order < 1:
            raise FlexarmError(f"order must be >= 1, got {order}")
    for r in recs:
        r.check_excitation()
    su, sy = channel_rms(recs) if scale else (np.ones(m), np.ones(p))
    if horizon is None:
        i, _ = default_horizon(recs, m, p, order, max_order, su, sy)
    else:
        i = int(horizon)
        if i < 2:
            raise FlexarmError(f"horizon must be >= 2 block rows, got {horizon}")
    if order is not None and order > (i - 1) * p:
        raise FlexarmError(
            f"order {order} too large for horizon {i} with {p} outputs (max {(i - 1) * p}); "
            "increase --horizon"
        )
    k = 2 * i * (m + p)
    need = 2 * i - 1 + 2 * k
    short = min(r.n_samples for r in recs)
    if short < need:
        raise FlexarmError(
            f"too few samples for the horizon: {short} samples, horizon {i} needs at least "
            f"{need}"
        )
    opts = dict(method=method, horizon=i, include_d=include_d, chunk_rows=chunk_rows,
                lq_algorithm=lq_algorithm, focus=focus, stabilise=stabilise, su=su, sy=sy)
    scan = ()
    if order is None:
        folds = orders.SCAN_FOLDS if order_folds is None else int(order_folds)
        order, scan = orders.choose_order(recs, opts, max_order, folds)
    fitter = Fitter(recs, **opts)
    model = fitter.model(order)
    return replace(model, input_delay=delay, order_scan=tuple(scan))


def _delays(input_delay, m: int) -> np.ndarray:
    if input_delay is None:
        return np.zeros(m, dtype=int)
    d = np.atleast_1d(np.asarray(input_delay))
    if d.size == 1:
        d = np.full(m, d.item())
    if d.size != m or np.any(d < 0) or np.any(d != np.round(d)):
        raise FlexarmError(f"input_delay must be {m} non-negative whole numbers of samples, "
                           f"got {plain(input_delay)}")
    return d.astype(int)


class Fitter:
    """The data reduction of one set of records and method; :meth:`model` per order."""

    def __init__(self, recs, method, horizon, include_d, chunk_rows, lq_algorithm, focus,
                 stabilise, su, sy):
        from flexarm.ident.lq import merged_lq
        from flexarm.ident.subspace import Projection, input_condition

        self.recs, self.method, self.focus, self.stab = recs, method, focus, stabilise
        self.include_d, self.su, self.sy, self.i = include_d, su, sy, horizon
        m, p = recs[0].n_inputs, recs[0].n_outputs
        i = horizon
        L = merged_lq([(r.u, r.y) for r in recs], i, chunk_rows, lq_algorithm, su, sy)
        self.input_condition = cond = input_condition(L, i, m, p)
        if cond >= NO_EXCITATION_COND:
            raise FlexarmError(
                f"no excitation: the input is not persistently exciting of order {2 * i} "
                f"(condition number {cond:.3g}); use a richer input (e.g. a band up to "
                "near the Nyquist frequency) or a smaller horizon"
            )
        if cond >= WEAK_EXCITATION_COND:
            warnings.warn(
                f"weak excitation: the input Hankel matrix has condition number {cond:.3g} "
                f"(horizon {i}); the model is reliable only in the excited band",
                IdentWarning, stacklevel=3)
        if method == "pbsid":
            from flexarm.ident.gram import window_gram
            from flexarm.ident.pbsid import Pbsid

            G = np.zeros((2 * i * (m + p),) * 2)
            count = 0
            for r in recs:
                g, c = window_gram(r.u, r.y, 2 * i, chunk_rows, su, sy)
                G += g
                count += c
            self.core = Pbsid(G, count, m, p, i, i, include_d)
        else:
            self.core = Projection(L, i, m, p, method, include_d)
        self.singular_values = self.core.singular_values
        self.max_order = self.core.max_order

    def model(self, n: int) -> IdentifiedModel:
        """The identified model of order n (physical units, stabilised, refitted)."""
        from flexarm.ident.refit import refit_input_matrix
        from flexarm.ident.stability import spectral_radius, stabilise

        if n > self.max_order:
            raise FlexarmError(f"order {n} too large for horizon {self.i} (max "
                               f"{self.max_order}); increase --horizon")
        A, B, C, D, K, R = self.core.model(n)
        su, sy = self.su, self.sy
        B = B / su[None, :]
        C = C * sy[:, None]
        D = (D * sy[:, None]) / su[None, :]
        K = K / sy[None, :]
        R = R * np.outer(sy, sy)
        raw = spectral_radius(A)
        changed = False
        if self.stab:
            A, changed = stabilise(A)
        r0 = self.recs[0]
        model = IdentifiedModel(
            A=A, B=B, C=C, D=D, K=K, dt=r0.dt, singular_values=self.singular_values,
            method=self.method, order=n, horizon=self.i, noise_cov=R,
            input_condition=self.input_condition, input_names=r0.input_names,
            output_names=r0.output_names, u_offset=r0.u_offset, y_offset=r0.y_offset,
            stabilised=changed, raw_spectral_radius=raw,
        )
        if self.focus == "simulation" or changed:
            try:
                model = refit_input_matrix(model, self.recs, with_d=self.include_d, y_scale=sy)
            except FlexarmError as exc:  # a defective A: keep the subspace B, D
                warnings.warn(f"simulation-focused B, D not available ({exc}); the subspace "
                              "B, D are kept", IdentWarning, stacklevel=3)
        return model
