"""``flexarm calibrate``: update a robot description from measured modal data."""

from __future__ import annotations

import argparse
import math

from flexarm.commands._common import add_json, add_robot, print_json


def add_parser(sub) -> None:
    p = sub.add_parser(
        "calibrate",
        help="fit free numbers of a robot description to measured frequencies, damping, sag",
        description="Model updating: change the free numbers of the description (--free, by "
        "path) until the linearised arm's modes and static sag match the measured targets "
        "(weighted least squares on relative residuals, scaled parameters, bounds; modes "
        "paired by order within the band or by MAC). Writes the calibrated description "
        "(same schema, loadable by every command) and reports whether the targets pin the "
        "parameters down (docs/calibration.md).",
    )
    add_robot(p)
    p.add_argument("--targets", required=True,
                   help="TARGETS.yaml: a list of conditions (pose or tip, loop free/held/"
                   "operated) with frequencies_hz, damping, static_tip_deflection_m")
    p.add_argument("--free", required=True, action="append",
                   help="PATH[=LO:HI],PATH...: description numbers to fit, e.g. "
                   "joints[1].link.section.height=0.018:0.022 (an empty side of LO:HI is "
                   "open); may be repeated")
    p.add_argument("--out", required=True, help="calibrated description file (YAML)")
    p.add_argument("--max-evaluations", type=int, default=None,
                   help="cap on residual evaluations (default 100 per free parameter)")
    add_json(p)
    p.set_defaults(func=run)


def _header(args, res) -> str:
    lines = [f"Calibrated by flexarm calibrate from {args.robot} against {args.targets}.",
             "Free parameters (initial -> calibrated):"]
    for k, v in res.parameters.items():
        lines.append(f"  {k}: {res.initial[k]:.6g} -> {v:.6g}")
    lines.append("Targets (measured, model, relative residual):")
    for t in res.targets:
        lines.append(f"  {t.name}: {t.measured:.6g}, {t.model:.6g}, {100 * t.residual:+.3f} %")
    kappa = "inf" if not math.isfinite(res.condition_number) else f"{res.condition_number:.3g}"
    lines.append(f"cost {res.cost:.4g}, condition number {kappa}, success {res.success}")
    lines += [f"warning: {w}" for w in res.warnings]
    return "\n".join(lines)


def _table(res) -> None:
    from rich.console import Console
    from rich.table import Table

    con = Console()
    t = Table(title="free parameters")
    for col in ("path", "initial", "calibrated", "1 sigma"):
        t.add_column(col, justify="left" if col == "path" else "right")
    for k, v in res.parameters.items():
        t.add_row(k, f"{res.initial[k]:.6g}", f"{v:.6g}", f"{res.uncertainty[k]:.3g}")
    con.print(t)
    t = Table(title="targets")
    for col in ("target", "measured", "initial", "model", "residual", "tol.", "mode", "MAC"):
        t.add_column(col, justify="left" if col == "target" else "right")
    init = {x.name: x.model for x in res.initial_targets}
    pairs = {(p.condition, p.measured_mode): p for p in res.pairing}
    for x in res.targets:
        p = pairs.get((x.condition, x.mode))
        mode = "" if p is None or p.model_mode is None else str(p.model_mode + 1)
        mac = "" if p is None or p.mac is None else f"{p.mac:.3f}"
        t.add_row(x.name, f"{x.measured:.5g}", f"{init[x.name]:.5g}", f"{x.model:.5g}",
                  f"{100 * x.residual:+.2f} %", f"{100 * x.tolerance:g} %", mode, mac)
    con.print(t)
    kappa = "inf" if not math.isfinite(res.condition_number) else f"{res.condition_number:.3g}"
    con.print(f"cost {res.cost:.4g} (initial {res.initial_cost:.4g}), condition number "
              f"{kappa}, {res.iterations} iterations, success: {res.success}")


def run(args: argparse.Namespace) -> int:
    from flexarm.calibrate import calibrate
    from flexarm.commands._common import warn
    from flexarm.errors import FlexarmError
    from flexarm.io import check_output_file
    from flexarm.robot.paths import save_robot

    if args.max_evaluations is not None and args.max_evaluations < 1:
        raise FlexarmError("--max-evaluations must be at least 1")
    check_output_file(args.out, "--out", (".yaml", ".yml"))
    res = calibrate(args.robot, args.targets, args.free,
                    max_evaluations=args.max_evaluations)
    save_robot(res.description, args.out, header=_header(args, res))
    for w in res.warnings:
        warn(w)
    if args.json:
        print_json({**res.to_dict(), "out": str(args.out)})
    else:
        _table(res)
        print(f"wrote {args.out}")
    return 0
