"""``flexarm identify``: a MIMO state-space model from CSV/NPZ records, checked honestly."""

from __future__ import annotations

import argparse
import sys

import numpy as np

from flexarm.commands._common import add_json, print_json
from flexarm.errors import FlexarmError

METHOD_CHOICES = ("moesp", "n4sid", "cva", "pbsid")


def add_parser(sub) -> None:
    p = sub.add_parser(
        "identify",
        help="identify a discrete state-space model from input/output data "
        "(MOESP/N4SID/CVA/PBSID)",
        description="Subspace identification of x+ = A x + B u + K e, y = C x + D u + e from "
        "CSV files (header row, named columns) or NPZ files (flexarm simulate logs, records "
        "of arrays u, y, time; 2-D arrays give columns name1..nameK, tip gives tip_x, tip_y, "
        "tip_z). The last 30 % of the record is held back: fit and VAF are the simulation "
        "on that part, from a least-squares initial state (as MATLAB compare).",
    )
    p.add_argument("files", metavar="FILE", nargs="+",
                   help="CSV or NPZ record(s); several files are experiments merged into one "
                   "estimate")
    p.add_argument("--inputs", required=True, help="input column names, comma separated")
    p.add_argument("--outputs", required=True, help="output column names, comma separated")
    p.add_argument("--time", default=None,
                   help="time column [s] (default t, or time in NPZ records; none: --dt or "
                   "the sample index)")
    p.add_argument("--dt", type=float, default=None,
                   help="sampling interval [s]; must agree with a time column if there is one")
    p.add_argument("--order", default="auto",
                   help="model order n, or auto (default: scan 1..--max-order by the "
                   "cross-validated fit of --order-cv and AIC)")
    p.add_argument("--max-order", type=int, default=15, help="largest order of the scan")
    p.add_argument("--order-cv", type=int, default=None, metavar="K",
                   help="folds of the order scan's blocked cross-validation (default 4: each "
                   "record cut into 4 blocks, each held out in turn; 1: one split, the last "
                   "quarter of the estimation data held out)")
    p.add_argument("--method", choices=METHOD_CHOICES, default="moesp",
                   help="moesp (default), n4sid, cva (the seed's) or pbsid (closed-loop data; "
                   "with --no-d when the controller acts on the same sample's output)")
    p.add_argument("--horizon", type=int, default=None,
                   help="block rows i (default: the AIC order of a VARX model, clipped)")
    p.add_argument("--no-d", action="store_true", help="fix the feed-through D = 0")
    p.add_argument("--focus", choices=("simulation", "prediction"), default=None,
                   help="simulation (default; prediction for pbsid, whose B, D an "
                   "output-error refit would bias under feedback): B, D re-fitted for the "
                   "least simulation error; prediction: the subspace estimate")
    p.add_argument("--keep-unstable", action="store_true",
                   help="keep the raw estimate even if it has poles on/outside the unit circle")
    p.add_argument("--nk", default=None,
                   help="input delays [samples], one number or one per input (comma separated)")
    p.add_argument("--detrend", choices=("constant", "linear", "none"), default="constant",
                   help="subtract the means (default), straight lines, or nothing")
    p.add_argument("--no-detrend", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--period", type=int, default=None,
                   help="average the record over periods of this many samples first")
    p.add_argument("--validation-fraction", "--validate", dest="validation_fraction",
                   type=float, default=0.3, metavar="F",
                   help="hold back the last F of each record (default 0.3; 0: estimate on "
                   "everything, the fit is then on the estimation data)")
    p.add_argument("--refine", choices=("none", "pem"), default="none",
                   help="pem: prediction-error refinement of the subspace model")
    p.add_argument("--uncertainty", action="store_true",
                   help="asymptotic standard deviations of the poles, their frequencies and "
                   "damping (output-error Jacobian on the estimation data)")
    p.add_argument("--residuals", action="store_true",
                   help="residual analysis on the held-back data (99 %% bounds)")
    p.add_argument("--save", metavar="MODEL", default=None,
                   help="write the model as NPZ (MODEL.npz)")
    p.add_argument("--export-mat", metavar="MAT", default=None,
                   help="write A B C D K Ts to a MATLAB .mat file (MAT.mat)")
    p.add_argument("--plot", metavar="PNG", default=None,
                   help="comparison plot (.png, .pdf, .svg, ...; and PNG-stem_order.png: "
                   "stabilisation diagram, _bode.png with the Welch estimate, _resid.png)")
    add_json(p)
    p.set_defaults(func=run)


def _names(text: str, what: str) -> list[str]:
    names = [s.strip() for s in str(text).split(",") if s.strip()]
    if not names:
        raise FlexarmError(f"--{what} needs at least one column name")
    if len(set(names)) != len(names):
        raise FlexarmError(f"--{what} repeats a column name: {text}")
    return names


def _order(text: str):
    if str(text).strip().lower() == "auto":
        return None
    try:
        return int(text)
    except ValueError:
        raise FlexarmError(f"--order must be a whole number or auto, got {text!r}") from None


def _nk(text, m):
    if text is None:
        return None
    try:
        vals = [int(s) for s in str(text).split(",")]
    except ValueError:
        raise FlexarmError(f"--nk must be whole numbers of samples, got {text!r}") from None
    return vals if len(vals) > 1 else vals[0]


def load_record(path: str, inputs: list[str], outputs: list[str], time: str | None,
                dt: float | None):
    """The IOData of a CSV or NPZ file (see :mod:`flexarm.ident.loaders`)."""
    from flexarm.ident.loaders import load_record as _load

    return _load(path, inputs, outputs, time=time, dt=dt)


def compute(args: argparse.Namespace) -> tuple[dict, object, object, list, list]:
    """(JSON result, model, comparison, validation records, notes) for the parsed arguments."""
    from flexarm.ident import identify
    from flexarm.ident.estimate import default_focus
    from flexarm.ident.validation import compare

    inputs, outputs = _names(args.inputs, "inputs"), _names(args.outputs, "outputs")
    both = [n for n in inputs if n in outputs]
    if both:
        raise FlexarmError(f"column {', '.join(both)} is both an input and an output: a model "
                           "from a signal to itself says nothing about the system")
    if args.time is not None and args.time in inputs + outputs:
        raise FlexarmError(f"--time {args.time} is also an input or output column")
    if args.dt is not None:
        from flexarm.errors import require_positive

        require_positive("--dt", args.dt)
    if args.order_cv is not None and args.order_cv < 1:
        raise FlexarmError(f"--order-cv must be at least 1 fold, got {args.order_cv}")
    frac = float(args.validation_fraction)
    if not 0.0 <= frac < 1.0:
        raise FlexarmError(f"--validation-fraction must be in [0, 1), got {frac:g}")
    kind = "none" if args.no_detrend else args.detrend
    est, val = [], []
    n_total = 0
    for f in args.files:
        d = load_record(f, inputs, outputs, args.time, args.dt)
        if args.period:
            d = d.periodic_average(args.period)
        if kind != "none":
            d = d.detrend(kind=kind, copy=False)  # the loaded record: no second copy
        n_total += d.n_samples
        if frac > 0:
            e, v = d.split(frac)
        else:
            e = v = d
        est.append(e)
        val.append(v)
    notes = []
    if frac == 0:
        notes.append("validation fraction 0: estimated on all data, the fit is on the "
                     "estimation data (optimistic)")
    model = identify(est if len(est) > 1 else est[0], order=_order(args.order),
                     method=args.method, horizon=args.horizon, focus=args.focus,
                     include_d=not args.no_d, stabilise=not args.keep_unstable,
                     input_delay=_nk(args.nk, len(inputs)), max_order=args.max_order,
                     order_folds=args.order_cv)
    if model.stabilised:
        notes.append(f"the estimate had poles on or outside the unit circle (spectral radius "
                     f"{model.raw_spectral_radius:.4g}): stabilised by reflection, B and D "
                     "re-fitted (--keep-unstable keeps the raw estimate)")
    if args.refine == "pem":
        from flexarm.ident.pem import refine_pem

        model = refine_pem(model, est)
    cmps = [compare(model, v, "simulation") for v in val]
    cmp = cmps[-1]
    fit = np.mean([c.fit_percent for c in cmps], axis=0)
    vaf = np.mean([c.vaf_percent for c in cmps], axis=0)
    poles = model.poles
    result = {
        "dt": model.dt,
        "order": model.order,
        "method": model.method,
        "horizon": model.horizon,
        "focus": args.focus or default_focus(args.method),
        "A": model.A, "B": model.B, "C": model.C, "D": model.D, "K": model.K,
        "poles": [[float(z.real), float(z.imag)] for z in poles],
        "spectral_radius": float(np.max(np.abs(poles))),
        "stabilised": bool(model.stabilised),
        "raw_spectral_radius": float(model.raw_spectral_radius),
        "singular_values": model.singular_values,
        "fit_percent": fit,
        "vaf_percent": vaf,
        "fit_on": "validation" if frac > 0 else "estimation",
        "validation_fraction": frac,
        "n_validation": int(sum(v.n_samples for v in val)) if frac > 0 else 0,
        "order_scan": list(model.order_scan),
        "input_delay": model.input_delay,
        "inputs": list(model.input_names),
        "outputs": list(model.output_names),
        "input_condition": model.input_condition,
        "n_samples": n_total,
        "n_experiments": len(est),
        "refine": args.refine,
    }
    if args.uncertainty:
        from flexarm.ident.pem import pole_uncertainty

        result["pole_uncertainty"] = pole_uncertainty(model, est)
    if args.residuals:
        from flexarm.ident.residuals import residual_analysis

        result["residuals"] = residual_analysis(model, val[-1]).as_dict()
    return result, model, cmp, val, notes


def _continuous(z: complex, dt: float) -> tuple[float, float]:
    """(frequency [Hz], damping ratio) of a discrete pole via s = log(z)/dt."""
    if z == 0:
        return float("inf"), 1.0
    s = np.log(complex(z)) / dt
    w = abs(s)
    return w / (2 * np.pi), (-s.real / w if w > 0 else 1.0)


def _pin_blas_threads():
    """One BLAS thread: on a busy 2-core machine OpenBLAS threads oversubscribe the cores
    and spin (4 s CPU against 0.45 s for a 1e5-sample identification)."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - threadpoolctl is a dependency
        return None
    return threadpool_limits(limits=1, user_api="blas")


def check_outputs(args: argparse.Namespace) -> None:
    """The output files can be written (before the identification runs)."""
    from flexarm.io import FIGURE_SUFFIXES, check_output_file

    if args.save:
        check_output_file(args.save, "--save", (".npz",))
    if args.export_mat:
        check_output_file(args.export_mat, "--export-mat", (".mat",))
    if args.plot:
        check_output_file(args.plot, "--plot", FIGURE_SUFFIXES)


def run(args: argparse.Namespace) -> int:
    _pin_blas_threads()
    check_outputs(args)
    result, model, cmp, val, notes = compute(args)
    for n in notes:
        print(f"flexarm: note: {n}", file=sys.stderr)
    if args.save:
        model.save(args.save)
    if args.export_mat:
        from flexarm.ident.model import export_mat

        export_mat(args.export_mat, model)
    if args.plot:
        _plots(args.plot, model, cmp, val[-1], bool(args.residuals))
    if args.json:
        print_json(result)
        return 0
    _tables(result, model, cmp)
    if args.save:
        print(f"model written to {args.save}")
    return 0


def _plots(png: str, model, cmp, val, residuals: bool) -> None:
    from pathlib import Path

    from flexarm.ident.spectral import plot_bode
    from flexarm.ident.validation import plot_comparison

    plot_comparison(cmp, png, title=f"{model.method}, order {model.order} "
                    f"(held-out simulation)")
    stem = Path(png)
    plot_bode(model, stem.with_name(stem.stem + "_bode.png"), data=val)
    if model.order_scan:
        from flexarm.ident.plots import plot_order_scan

        plot_order_scan(model, stem.with_name(stem.stem + "_order.png"))
    if residuals:
        from flexarm.ident.residuals import plot_residuals, residual_analysis

        plot_residuals(residual_analysis(model, val), stem.with_name(stem.stem + "_resid.png"))


def _tables(result, model, cmp) -> None:
    from rich.console import Console
    from rich.table import Table

    con = Console()
    sv = model.singular_values
    t = Table(title=f"Singular values ({model.method}, horizon {model.horizon})")
    for col in ("k", "σ_k", "σ_k/σ_{k+1}", ""):
        t.add_column(col, justify="right")
    for k in range(min(sv.size, max(2 * model.order, 12))):
        ratio = f"{sv[k] / sv[k + 1]:.3g}" if k + 1 < sv.size and sv[k + 1] > 0 else ""
        t.add_row(str(k + 1), f"{sv[k]:.5g}", ratio, "◀ order" if k + 1 == model.order else "")
    con.print(t)
    if model.order_scan:
        k = len(model.order_scan[0].get("fit_folds", [0]))
        t = Table(title=f"Order scan ({k}-fold blocked CV of the estimation data)" if k > 1
                  else "Order scan (fit on the last 25 % of the estimation data)")
        for col in ("order", "fit [%]", "folds min..max", "AIC", ""):
            t.add_column(col, justify="right")
        for s in model.order_scan:
            fit = "" if s["fit_percent"] is None else f"{s['fit_percent']:.2f}"
            ff = s.get("fit_folds") or []
            spread = f"{min(ff):.1f}..{max(ff):.1f}" if fit and ff else ""
            aic = "" if s["aic"] is None else f"{s['aic']:.6g}"
            t.add_row(str(s["order"]), fit, spread, aic,
                      "◀" if s["order"] == model.order else "")
        con.print(t)
    t = Table(title=f"Poles (dt = {model.dt:g} s)")
    for col in ("#", "z", "|z|", "f [Hz]", "ζ"):
        t.add_column(col, justify="right")
    for k, z in enumerate(model.poles):
        f, zeta = _continuous(z, model.dt)
        t.add_row(str(k + 1), f"{z.real:+.5f}{z.imag:+.5f}j", f"{abs(z):.5f}", f"{f:.4g}",
                  f"{zeta:.4g}")
    con.print(t)
    t = Table(title=f"Simulation fit on the {result['fit_on']} data")
    for col in ("output", "fit [%]", "VAF [%]"):
        t.add_column(col, justify="right")
    for name, fit, vaf in zip(cmp.output_names, result["fit_percent"], result["vaf_percent"]):
        t.add_row(name, f"{fit:.2f}", f"{vaf:.2f}")
    con.print(t)
