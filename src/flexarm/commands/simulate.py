"""``flexarm simulate``: run a joint-input profile on the nonlinear arm and write the log."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from flexarm.commands._common import add_json, add_out, add_robot, print_json
from flexarm.errors import FlexarmError


def add_parser(sub) -> None:
    p = sub.add_parser(
        "simulate",
        help="simulate the multi-link arm under a joint-input profile and write the log",
        description="Integrate the nonlinear multi-link arm (lecture seed, multi-link dynamics "
        "with gravity) from its rest pose under a joint-input profile held over each sample "
        "(zero-order hold). Inputs are torques [N m] (torque actuator) or velocity commands "
        "[rad/s] (servo actuator, paper section 2), added to the rest input that holds the "
        "arm at its static equilibrium unless --absolute is given.",
    )
    add_robot(p)
    src = p.add_mutually_exclusive_group()
    src.add_argument("--input", metavar="CSV", default=None,
                     help="CSV with columns t, u1..uN (header line optional)")
    src.add_argument("--step", action="append", default=None, metavar="J:AMP[@T]",
                     help="step of AMP on joint J (1-based) at time T [s] (default 0)")
    src.add_argument("--sine", action="append", default=None, metavar="J:AMP:FREQ",
                     help="sine of amplitude AMP and frequency FREQ [Hz] on joint J")
    p.add_argument("--duration", type=float, default=5.0, help="simulated time [s] (default 5)")
    p.add_argument("--dt", type=float, default=0.01, help="sample period [s] (default 0.01)")
    p.add_argument("--actuator", choices=("torque", "servo"), default=None,
                   help="override the description's actuator")
    p.add_argument("--integrator", default="auto",
                   help="auto (default: chosen from the linearised arm, Gauss collocation "
                   "for stiff arms), gauss, rk4 (sub-steps from the stability limit, or "
                   "--max-step), dopri5, or a scipy method (DOP853, Radau, ...)")
    p.add_argument("--max-step", type=float, default=None,
                   help="RK4 sub-step [s] (default: from the fastest mode's stability limit)")
    p.add_argument("--absolute", action="store_true", help="inputs are absolute, not offsets")
    p.add_argument("--format", choices=("csv", "npz"), default="csv", help="log file format")
    p.add_argument("--view", action="store_true",
                   help="also write OUT/view.html: the run in 3D (see flexarm view)")
    add_out(p)
    add_json(p)
    p.set_defaults(func=run)


def _spec(text: str, kind: str, n_joints: int) -> tuple[int, list[float]]:
    try:
        head, *rest = text.replace("@", ":").split(":")
        j = int(head)
        vals = [float(v) for v in rest]
    except ValueError:
        raise FlexarmError(f"--{kind} {text!r}: expected numbers like "
                           f"{'2:0.1@0.5' if kind == 'step' else '1:0.2:0.5'}") from None
    if not 1 <= j <= n_joints:
        raise FlexarmError(f"--{kind} {text!r}: joint must be 1..{n_joints}")
    need = (1, 2) if kind == "step" else (2,)
    if len(vals) not in need:
        raise FlexarmError(f"--{kind} {text!r}: wrong number of values")
    return j - 1, vals


def input_profile(args: argparse.Namespace, n_joints: int, K: int, dt: float) -> np.ndarray:
    """(K, N) inputs held over each sample, from --input, --step or --sine (offsets)."""
    t = np.arange(K) * dt
    U = np.zeros((K, n_joints))
    if args.input:
        path = Path(args.input)
        if not path.is_file():
            raise FlexarmError(f"--input {args.input!r}: file not found")
        try:
            data = np.genfromtxt(path, delimiter=",", comments="#")
        except ValueError as exc:
            raise FlexarmError(f"--input {args.input!r}: not a numeric CSV: {exc}") from None
        data = np.atleast_2d(data)
        if np.isnan(data[0]).all():
            data = data[1:]
        if data.shape[1] != n_joints + 1 or not np.all(np.isfinite(data)):
            raise FlexarmError(f"--input {args.input!r}: need {n_joints + 1} numeric columns "
                               f"(t, u1..u{n_joints}), got {data.shape[1]}")
        tt = data[:, 0]
        if np.any(np.diff(tt) < 0):
            raise FlexarmError(f"--input {args.input!r}: time column must be non-decreasing")
        idx = np.searchsorted(tt, t + 1e-12, side="right") - 1
        U = np.where(idx[:, None] >= 0, data[np.clip(idx, 0, None), 1:], 0.0)
    for s in args.step or []:
        j, v = _spec(s, "step", n_joints)
        U[t >= (v[1] if len(v) > 1 else 0.0) - 1e-12, j] += v[0]
    for s in args.sine or []:
        j, v = _spec(s, "sine", n_joints)
        U[:, j] += v[0] * np.sin(2 * np.pi * v[1] * t)
    return U


def run(args: argparse.Namespace) -> int:
    from flexarm.dynamics import load_model
    from flexarm.errors import require_positive
    from flexarm.sim.errors import SimulationDiverged
    from flexarm.sim.simulator import ArmSimulator

    dt = require_positive("--dt", args.dt)
    duration = require_positive("--duration", args.duration)
    model = load_model(args.robot, args.actuator)
    sim = ArmSimulator(model, integrator=args.integrator, max_step=args.max_step)
    K = int(round(duration / dt))
    U = input_profile(args, model.n_joints, K, dt)
    if not args.absolute:
        q0 = sim.rest_state()[: model.nq]
        U = U + model.rest_input(q0)[None, :]
    out = Path(args.out) / f"simulation.{args.format}"
    try:
        log = sim.run(U, dt)
    except SimulationDiverged as exc:
        if exc.log is not None:
            exc.log.save(out)
        raise FlexarmError(f"{exc} (partial log written to {out})") from None
    log.save(out)
    summary = {"log": str(out)}
    if args.view:
        from flexarm.report.view import write_view

        summary["view"] = str(write_view(model, log, out.parent / "view.html"))
    plan = sim.plan(dt)
    summary |= {
        "integration": {"integrator": args.integrator,
                        **({"method": plan.method, "substeps": plan.substeps,
                            "reason": plan.reason} if plan is not None else {}),
                        **sim.integration_statistics()},
        "samples": len(log),
        "final_tip_m": log.tip[-1],
        "max_abs_strain": float(np.max(np.abs(log.strain))) if log.strain.size else 0.0,
        "final_q_rad": log.theta[-1],
    }
    if args.json:
        print_json(summary)
    else:
        print(f"wrote {out} ({len(log)} samples, {duration:g} s)")
        if args.view:
            print(f"wrote {summary['view']} (3D view)")
        print("final tip [m]: " + ", ".join(f"{v:.5f}" for v in log.tip[-1]))
    return 0
