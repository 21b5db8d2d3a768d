"""``flexarm simulate``: run a joint-input profile on the nonlinear arm and write the log."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from flexarm.commands._common import add_json, add_out, add_robot, print_json, warn
from flexarm.errors import FlexarmError

#: Most sub-steps per held sample an explicit integrator (rk4, dopri5, DOP853, RK45) may
#: need: the work of a run is this times its samples (5e6 steps for 5 s at 10 ms, seconds);
#: a stiffer arm or a smaller --max-step is an error before the run, not a run of hours.
MAX_EXPLICIT_SUBSTEPS = 10_000
_EXPLICIT = ("rk4", "dopri5", "DOP853", "RK45")


def add_parser(sub) -> None:
    p = sub.add_parser(
        "simulate",
        help="simulate the multi-link arm under a joint-input profile and write the log",
        description="Integrate the nonlinear multi-link arm (lecture seed, multi-link dynamics "
        "with gravity) from its rest pose under a joint-input profile held over each sample "
        "(zero-order hold). Inputs are torques [N m] (torque actuator) or velocity commands "
        "[rad/s] (servo actuator, paper section 2), added to the rest input that holds the "
        "arm at its static equilibrium unless --absolute is given. Warnings: a link "
        "deflecting beyond 10 % of its length (the assumed-modes model's small-deflection "
        "range), torques beyond the motors' torque_limit, servo commands that saturate the "
        "amplifier, steps after the end, sines above Nyquist. A diverged run keeps its "
        "partial log (the message names it).",
    )
    add_robot(p)
    src = p.add_mutually_exclusive_group()
    src.add_argument("--input", metavar="FILE", default=None,
                     help="CSV (header row of names, or no header: t, u1..uN) or NPZ (a "
                     "simulate log, an identification record) with a time column t or time "
                     "and the input columns --inputs; each row held until the next")
    src.add_argument("--step", action="append", default=None, metavar="J:AMP[@T]",
                     help="step of AMP on joint J (1-based) at time T >= 0 [s] (default 0)")
    src.add_argument("--sine", action="append", default=None, metavar="J:AMP:FREQ",
                     help="sine of amplitude AMP and frequency FREQ > 0 [Hz] on joint J "
                     "(a warning at or above the Nyquist frequency 1/(2 dt))")
    p.add_argument("--inputs", default=None, metavar="NAMES",
                   help="--input's columns, comma separated, one per joint (default u1..uN)")
    p.add_argument("--duration", type=float, default=5.0,
                   help="simulated time [s] (default 5; bounded by the memory of the log)")
    p.add_argument("--dt", type=float, default=0.01,
                   help="sample period [s], at most --duration (default 0.01)")
    p.add_argument("--actuator", choices=("torque", "servo"), default=None,
                   help="override the description's actuator")
    p.add_argument("--integrator", default="auto",
                   help="auto (default: chosen from the linearised arm, Gauss collocation "
                   "for stiff arms), gauss, rk4 (sub-steps from the stability limit, or "
                   "--max-step), dopri5, or a scipy method (DOP853, Radau, ...)")
    p.add_argument("--max-step", type=float, default=None,
                   help="RK4 sub-step [s] (default: from the fastest mode's stability limit); "
                   f"explicit integrators take at most {MAX_EXPLICIT_SUBSTEPS} sub-steps per "
                   "--dt sample")
    p.add_argument("--absolute", action="store_true", help="inputs are absolute, not offsets")
    p.add_argument("--format", choices=("csv", "npz"), default="csv", help="log file format")
    p.add_argument("--view", action="store_true",
                   help="also write OUT/view.html: the run in 3D (see flexarm view)")
    add_out(p)
    add_json(p)
    p.set_defaults(func=run)


def _log_bytes(model, K: int) -> float:
    """Memory a run of K samples holds [bytes]: the log (t, q, qd, tip, strain, u), the
    input profile and the integrator's output arrays, about three copies in all."""
    per_sample = 1 + 2 * model.nq + 3 + 3 * model.n_links + model.n_joints
    return 8.0 * (K + 1) * (3 * per_sample + 2 * model.n_joints)


def _samples(duration: float, dt: float) -> int:
    """K held samples for --duration and --dt (errors before any work; a warning when the
    duration is not a whole number of samples)."""
    from flexarm.errors import require_positive

    dt = require_positive("--dt", dt)
    duration = require_positive("--duration", duration)
    if dt > duration:
        raise FlexarmError(f"--dt {dt:g} s is longer than --duration {duration:g} s: not one "
                           "sample to simulate")
    K = int(round(duration / dt))
    if abs(K * dt - duration) > 1e-9 * duration:
        warn(f"--duration {duration:g} s is not a whole number of --dt {dt:g} s samples: "
             f"simulating {K} samples ({K * dt:g} s)")
    return K


def _check_outputs(args, model, K: int, path: Path) -> None:
    import shutil

    from flexarm.commands._common import check_memory
    from flexarm.io import check_output_dir

    check_memory(_log_bytes(model, K), f"--duration {args.duration:g} s at --dt {args.dt:g} s "
                 f"({K} samples)", "shorten --duration or raise --dt")
    check_output_dir(args.out, "--out")
    ncols = 1 + 2 * model.nq + 3 + 3 * model.n_links + model.n_joints
    size = (K + 1) * ncols * (25 if args.format == "csv" else 8)
    base = path.parent
    while not base.exists() and base != base.parent:
        base = base.parent
    free = shutil.disk_usage(base).free
    if size > free:
        raise FlexarmError(f"--out {args.out!r}: the log needs about {size / 1e9:.3g} GB, "
                           f"{free / 1e9:.3g} GB are free there")


def _check_substeps(sim, integrator: str, dt: float) -> None:
    """Raise :class:`FlexarmError` before the run when an explicit integrator would take
    more than :data:`MAX_EXPLICIT_SUBSTEPS` sub-steps per held sample of ``dt`` [s]: RK4's
    planned count (ceil(dt / --max-step), or its stability limit ω_max h <= 2.5), and for
    the adaptive explicit methods the same stability estimate ceil(ω_max dt / 2.5), with
    ω_max [rad/s] the fastest rate of the arm linearised at its home pose."""
    import math

    from flexarm.sim.integrators import RK4_STABILITY, max_step_substeps

    if integrator not in _EXPLICIT:
        return
    if integrator == "rk4" and sim.max_step is not None:
        n = max_step_substeps(dt, sim.max_step)
        fix = f"raise --max-step to at least {dt / MAX_EXPLICIT_SUBSTEPS:.3g} s"
        why = f"--max-step {sim.max_step:g} s"
    else:
        plan, w = sim.plan(dt), sim.rates[0]
        n = plan.substeps if plan is not None else math.ceil(w * dt / RK4_STABILITY - 1e-9)
        fix = "use --integrator auto (Gauss collocation, A-stable) or Radau"
        why = (f"stability at the fastest rate {w:.3g} rad/s ({w / (2 * math.pi):.3g} Hz) "
               "of the linearised arm")
    if n > MAX_EXPLICIT_SUBSTEPS:
        raise FlexarmError(f"--integrator {integrator}: {why} asks for about {float(n):.4g} "
                           f"sub-steps per --dt {dt:g} s sample, more than the "
                           f"{MAX_EXPLICIT_SUBSTEPS} an explicit integrator may take here: {fix}")


def _run(sim, U, dt: float):
    """sim.run over U in chunks (the same samples as one call), advancing the progress bar
    with the simulated time; the log of the whole run."""
    from flexarm.commands._progress import bar
    from flexarm.sim.errors import SimulationDiverged
    from flexarm.sim.log import SimulationLog

    K = U.shape[0]
    step = max(50, -(-K // 100))
    logs = []
    t0 = sim.t

    def joined(parts):
        log = SimulationLog.concatenate(parts)
        log.t = t0 + dt * np.arange(len(log))  # as one call: no rounding of chunk offsets
        return log

    with bar("simulating", total=K * dt, unit="s") as advance:
        for k0 in range(0, K, step):
            try:
                logs.append(sim.run(U[k0:k0 + step], dt))
            except SimulationDiverged as exc:
                if exc.log is not None and len(exc.log):
                    exc.log = joined([*logs, exc.log])
                raise
            advance((k0 + U[k0:k0 + step].shape[0]) * dt)
    return joined(logs)


def run(args: argparse.Namespace) -> int:
    from flexarm.commands._profile import check_specs, input_profile
    from flexarm.commands._validity import check_deflection, check_inputs, load_arm
    from flexarm.io import keep_on_failure
    from flexarm.sim.errors import SimulationDiverged
    from flexarm.sim.simulator import ArmSimulator

    K = _samples(args.duration, args.dt)
    dt, duration = args.dt, K * args.dt
    if args.max_step is not None:
        from flexarm.errors import require_positive

        require_positive("--max-step", args.max_step)
    model = load_arm(args.robot, args.actuator)
    out = Path(args.out) / f"simulation.{args.format}"
    _check_outputs(args, model, K, out)
    check_specs(args.step, args.sine, model.n_joints, duration, dt)
    sim = ArmSimulator(model, integrator=args.integrator, max_step=args.max_step)
    _check_substeps(sim, args.integrator, dt)
    plan = sim.plan(dt)
    if plan is not None and plan.unresolved_hz > 0:
        warn(f"undamped modes up to {plan.omega_undamped / (2 * np.pi):.4g} Hz: the "
             f"integration resolves them up to {plan.unresolved_hz:.4g} Hz only (give the "
             "links some damping, or check the description's stiffness)")
    U = input_profile(args, model.n_joints, K, dt)
    if not args.absolute:
        q0 = sim.rest_state()[: model.nq]
        U = U + model.rest_input(q0)[None, :]
    try:
        log = _run(sim, U, dt)
    except SimulationDiverged as exc:
        if exc.log is not None and len(exc.log):
            exc.log.save(out)
            keep_on_failure(out)
            check_deflection(model, exc.log.q, exc.log.t)
            raise FlexarmError(f"{exc} (partial log written to {out})") from None
        raise FlexarmError(str(exc)) from None
    check_deflection(model, log.q, log.t)
    check_inputs(model, log)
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
        "duration_s": duration,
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
