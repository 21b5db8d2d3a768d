"""``flexarm bench``: speed and accuracy of the default integration on this machine."""

from __future__ import annotations

import argparse

from flexarm.commands._common import add_json, add_robot, print_json

#: Longest --seconds: three timed repeats and a reference run of an hour of motion already
#: take minutes.
MAX_SECONDS = 3600.0
#: Shortest --seconds: two 10 ms samples (a torque-driven arm's reference torque needs the
#: rates of its joint reference, differences of samples).
MIN_SECONDS = 0.02


def add_parser(sub) -> None:
    p = sub.add_parser(
        "bench",
        help="realtime factor of the default integration, its tip error against DOPRI5, "
        "and the cost of one dynamics evaluation",
        description="Simulated seconds per wall-clock second of the default integration "
        "under the 100 Hz joint P loop on one core (the paper's circle for the 3-joint arm, "
        "a joint motion of the same rate for other arms), the largest tip distance of that "
        "run from an adaptive Dormand-Prince reference (rtol 1e-10), and the cost of one "
        "forward-dynamics evaluation [µs].",
    )
    add_robot(p)
    p.add_argument("--seconds", type=float, default=10.0,
                   help=f"simulated time, {MIN_SECONDS:g} to at most {MAX_SECONDS:g} s "
                   "(default 10 s)")
    add_json(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from flexarm.commands._validity import load_arm
    from flexarm.dynamics.bench import eval_us, realtime_factor
    from flexarm.errors import FlexarmError, require_positive
    from flexarm.sim.accuracy import tip_error_vs_reference

    seconds = require_positive("--seconds", args.seconds)
    if not MIN_SECONDS <= seconds <= MAX_SECONDS:
        raise FlexarmError(f"--seconds must be in {MIN_SECONDS:g}..{MAX_SECONDS:g} (two 10 ms "
                           f"samples at least), got {seconds:g}")
    model = load_arm(args.robot)
    try:
        rt = realtime_factor(model, seconds=seconds)
    except RuntimeError as exc:  # the timed run diverged: the description, not the code
        raise FlexarmError(f"{args.robot}: {exc} (simulate it with --integrator dopri5 to see "
                           "where)") from None
    acc = tip_error_vs_reference(model, seconds=seconds)
    result = {"realtime_factor": rt["realtime_factor"],
              "tip_error_vs_reference_m": acc["tip_error_m"],
              "eval_us": eval_us(model), "nq": model.nq, "method": rt["method"],
              "substeps": rt["substeps"],
              "evaluations_per_sample": rt["evaluations_per_sample"],
              "seconds": seconds, "task": rt["task"]}
    if args.json:
        print_json(result)
    else:
        print(f"{args.robot} (nq = {model.nq}): {result['realtime_factor']:.0f}x real time "
              f"({rt['method']}, {rt['evaluations_per_sample']:.2f} evaluations per 10 ms "
              f"sample), tip within {result['tip_error_vs_reference_m']:.2g} m of DOPRI5 "
              f"rtol 1e-10 over {seconds:g} s, {result['eval_us']:.2f} us per dynamics "
              "evaluation")
    return 0
