"""``flexarm identify``: subspace identification of a MIMO model from a CSV/NPZ record."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from flexarm.commands._common import add_json, print_json
from flexarm.errors import FlexarmError


def add_parser(sub) -> None:
    p = sub.add_parser(
        "identify",
        help="identify a discrete state-space model from input/output data (N4SID/MOESP/CVA)",
        description="Subspace identification (seed 000, section 5: CVA, 10 states, D = 0) of "
        "x+ = A x + B u + K e, y = C x + D u + e from a CSV file (header row, named columns) "
        "or an NPZ file (arrays u, y, time). Data are detrended about their mean.",
    )
    p.add_argument("file", metavar="FILE", help="CSV or NPZ record")
    p.add_argument("--inputs", required=True, help="input column names, comma separated")
    p.add_argument("--outputs", required=True, help="output column names, comma separated")
    p.add_argument("--time", default="t", help="time column [s] (default t)")
    p.add_argument("--dt", type=float, default=None,
                   help="sampling interval [s] if the file has no time column")
    p.add_argument("--order", type=int, default=None,
                   help="model order n (default: largest singular-value gap)")
    p.add_argument("--method", choices=("n4sid", "moesp", "cva"), default="n4sid",
                   help="SVD weighting (default n4sid; the seed used cva)")
    p.add_argument("--horizon", type=int, default=None, help="block rows i (default 10+)")
    p.add_argument("--no-d", action="store_true", help="fix the feed-through D = 0")
    p.add_argument("--focus", choices=("prediction", "simulation"), default="prediction",
                   help="simulation: re-fit B, D for the least simulation error (default "
                   "prediction: the subspace estimate)")
    p.add_argument("--no-detrend", action="store_true", help="do not subtract the means")
    p.add_argument("--validate", type=float, default=None, metavar="FRACTION",
                   help="hold out the last FRACTION of the record for the fit")
    p.add_argument("--save", metavar="MODEL", default=None, help="write the model as NPZ")
    p.add_argument("--plot", metavar="PNG", default=None, help="write a comparison plot")
    add_json(p)
    p.set_defaults(func=run)


def _names(text: str, what: str) -> list[str]:
    names = [s.strip() for s in str(text).split(",") if s.strip()]
    if not names:
        raise FlexarmError(f"--{what} needs at least one column name")
    if len(set(names)) != len(names):
        raise FlexarmError(f"--{what} repeats a column name: {text}")
    return names


def load_record(path: str, inputs: list[str], outputs: list[str], time: str | None,
                dt: float | None):
    """The IOData of a CSV or NPZ file (NPZ columns picked by name when it stores names)."""
    from flexarm.ident import load_csv, load_npz, make_iodata

    p = Path(path)
    if not p.is_file():
        raise FlexarmError(f"data file not found: {p}")
    if p.suffix.lower() == ".npz":
        d = load_npz(p)
        picked = []
        for names, have, arr, what in ((inputs, d.input_names, d.u, "input"),
                                       (outputs, d.output_names, d.y, "output")):
            missing = [n for n in names if n not in have]
            if missing:
                raise FlexarmError(f"{p}: missing {what} column(s) {', '.join(missing)} "
                                   f"(available: {', '.join(have)})")
            picked.append(arr[:, [have.index(n) for n in names]])
        return make_iodata(picked[0], picked[1], time=d.time, input_names=inputs,
                           output_names=outputs)
    return load_csv(p, inputs=inputs, outputs=outputs, time=time, dt=dt)


def compute(args: argparse.Namespace) -> tuple[dict, object, object, object]:
    """(JSON result, model, comparison, data) for the parsed arguments."""
    from flexarm.ident import identify
    from flexarm.ident.validation import compare

    inputs, outputs = _names(args.inputs, "inputs"), _names(args.outputs, "outputs")
    data = load_record(args.file, inputs, outputs, args.time, args.dt)
    if not args.no_detrend:
        data = data.detrend()
    if args.validate is not None:
        est, val = data.split(args.validate)
    else:
        est = val = data
    model = identify(est, order=args.order, method=args.method, horizon=args.horizon,
                     focus=args.focus,
                     include_d=not args.no_d)
    cmp = compare(model, val, "simulation")
    poles = model.poles
    result = {
        "dt": model.dt,
        "order": model.order,
        "A": model.A,
        "B": model.B,
        "C": model.C,
        "D": model.D,
        "poles": [[float(z.real), float(z.imag)] for z in poles],
        "singular_values": model.singular_values,
        "fit_percent": cmp.fit_percent,
        "method": model.method,
        "horizon": model.horizon,
        "K": model.K,
        "inputs": list(model.input_names),
        "outputs": list(model.output_names),
        "fit_on": "validation" if args.validate is not None else "estimation",
        "input_condition": model.input_condition,
        "n_samples": data.n_samples,
    }
    return result, model, cmp, data


def _continuous(z: complex, dt: float) -> tuple[float, float]:
    """(frequency [Hz], damping ratio) of a discrete pole via s = log(z)/dt."""
    if z == 0:
        return float("inf"), 1.0
    s = np.log(complex(z)) / dt
    w = abs(s)
    return w / (2 * np.pi), (-s.real / w if w > 0 else 1.0)


def run(args: argparse.Namespace) -> int:
    result, model, cmp, _ = compute(args)
    if args.save:
        model.save(args.save)
    if args.plot:
        from flexarm.ident.validation import plot_comparison

        plot_comparison(cmp, args.plot, title=f"{model.method}, order {model.order}")
    if args.json:
        print_json(result)
        return 0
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
    for name, fit, vaf in zip(cmp.output_names, cmp.fit_percent, cmp.vaf_percent):
        t.add_row(name, f"{fit:.2f}", f"{vaf:.2f}")
    con.print(t)
    if args.save:
        con.print(f"model written to {args.save}")
    return 0
