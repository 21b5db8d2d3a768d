"""``flexarm model show|compare|bode|step MODEL [DATA]``: work with a saved identified model."""

from __future__ import annotations

import argparse

import numpy as np

from flexarm.commands._common import add_json, print_json
from flexarm.errors import FlexarmError

#: Longest step response: a million samples of every input/output pair.
MAX_STEPS = 1_000_000


def add_parser(sub) -> None:
    p = sub.add_parser("model", help="show, compare, Bode-plot or step a saved identified model",
                       description="Saved models come from flexarm identify --save MODEL.")
    p.add_argument("action", choices=("show", "compare", "bode", "step"))
    p.add_argument("model", metavar="MODEL", help="model NPZ from flexarm identify --save")
    p.add_argument("data", metavar="DATA", nargs="?", default=None,
                   help="CSV/NPZ record (compare: required; bode: Welch overlay)")
    p.add_argument("--time", default=None, help="time column of DATA")
    p.add_argument("--dt", type=float, default=None, help="sampling interval of DATA [s]")
    p.add_argument("--steps", type=int, default=200,
                   help=f"step: samples, 2..{MAX_STEPS} (default 200)")
    p.add_argument("--plot", metavar="PNG", default=None,
                   help="write the figure (.png, .pdf, .svg, ...)")
    add_json(p)
    p.set_defaults(func=run)


def _data(args, model):
    from flexarm.ident.loaders import load_record

    if args.data is None:
        return None
    return load_record(args.data, list(model.input_names), list(model.output_names),
                       time=args.time, dt=args.dt)


def run(args: argparse.Namespace) -> int:
    from flexarm.commands.identify import _continuous, _pin_blas_threads
    from flexarm.ident import load_identified_model

    _pin_blas_threads()
    if args.plot:
        from flexarm.io import FIGURE_SUFFIXES, check_output_file

        if args.action == "show":
            raise FlexarmError("model show draws no figure: --plot is for compare, bode, step")
        check_output_file(args.plot, "--plot", FIGURE_SUFFIXES)
    if args.action == "step" and not 2 <= args.steps <= MAX_STEPS:
        raise FlexarmError(f"--steps must be in 2..{MAX_STEPS}, got {args.steps}")
    model = load_identified_model(args.model)
    data = _data(args, model)
    out: dict = {"action": args.action, "order": model.order, "dt": model.dt,
                 "method": model.method, "inputs": list(model.input_names),
                 "outputs": list(model.output_names)}
    if args.action == "show":
        out["poles"] = [{"z": [float(z.real), float(z.imag)], "abs": float(abs(z)),
                         "frequency_hz": _continuous(z, model.dt)[0],
                         "damping": _continuous(z, model.dt)[1]} for z in model.poles]
        out["stabilised"] = bool(model.stabilised)
        out["input_delay"] = model.input_delay
        out["dc_gain"] = _dc_gain(model)
    elif args.action == "compare":
        if data is None:
            raise FlexarmError("model compare needs DATA (a CSV/NPZ record)")
        from flexarm.ident.validation import compare, plot_comparison

        c = compare(model, data)
        out.update(fit_percent=c.fit_percent, vaf_percent=c.vaf_percent,
                   n_samples=data.n_samples)
        if args.plot:
            plot_comparison(c, args.plot, title=f"{args.model}")
    elif args.action == "bode":
        from flexarm.ident.spectral import model_frf, plot_bode

        f = np.logspace(np.log10(0.5 / model.dt) - 3, np.log10(0.5 / model.dt), 50)
        G = model_frf(model, f)
        out.update(frequency_hz=f, magnitude_db=20 * np.log10(np.abs(G) + 1e-300))
        if args.plot:
            plot_bode(model, args.plot, data=data)
    else:
        from flexarm.ident.validation import dsim

        if args.steps < 2:
            raise FlexarmError(f"--steps must be >= 2, got {args.steps}")
        resp = np.empty((args.steps, model.n_outputs, model.n_inputs))
        for j in range(model.n_inputs):
            u = np.zeros((args.steps, model.n_inputs))
            u[:, j] = 1.0
            ss = model.to_statespace()
            resp[:, :, j] = dsim(ss.A, ss.B, ss.C, ss.D, u)
        out.update(time=np.arange(args.steps) * model.dt, step=resp, final=resp[-1],
                   dc_gain=_dc_gain(model))
        if args.plot:
            _plot_step(out, model, args.plot)
    if args.json:
        print_json(out)
        return 0
    for k, v in out.items():
        if isinstance(v, np.ndarray) and v.size > 12:
            continue
        print(f"{k}: {_text(v)}")
    return 0


def _text(v) -> str:
    """Plain text of a value (numbers to 6 significant digits, no numpy reprs)."""
    if isinstance(v, np.ndarray):
        v = v.tolist()
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_text(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {_text(x)}" for k, x in v.items()) + "}"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def _dc_gain(model):
    n = model.order
    try:
        return model.C @ np.linalg.solve(np.eye(n) - model.A, model.B) + model.D
    except np.linalg.LinAlgError:
        return None


def _plot_step(out, model, path):
    from matplotlib.figure import Figure

    from flexarm.io import save_figure

    p, m = model.n_outputs, model.n_inputs
    fig = Figure(figsize=(3.5 * m, 2.2 * p))
    axs = fig.subplots(p, m, squeeze=False, sharex=True)
    for i in range(p):
        for j in range(m):
            axs[i, j].plot(out["time"], out["step"][:, i, j])
            axs[i, j].set_title(f"{out['inputs'][j]} -> {out['outputs'][i]}", fontsize=8)
            axs[i, j].grid(True, alpha=0.3)
    fig.tight_layout()
    save_figure(fig, path)
