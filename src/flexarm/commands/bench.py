"""``flexarm bench``: speed of the compiled multi-link dynamics on this machine."""

from __future__ import annotations

import argparse

from flexarm.commands._common import add_json, add_robot, print_json

#: Longest --seconds: three timed repeats of an hour of motion already take minutes.
MAX_SECONDS = 3600.0


def add_parser(sub) -> None:
    p = sub.add_parser(
        "bench",
        help="realtime factor and cost of one dynamics evaluation",
        description="Simulated seconds per wall-clock second for 10 s of motion at 1 kHz RK4 "
        "integration on one core, and the cost of one forward-dynamics evaluation [µs].",
    )
    add_robot(p)
    p.add_argument("--seconds", type=float, default=10.0,
                   help=f"simulated time, 0.01 to at most {MAX_SECONDS:g} s (default 10 s)")
    add_json(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from flexarm.commands._validity import load_arm
    from flexarm.dynamics.bench import eval_us, realtime_factor
    from flexarm.errors import FlexarmError, require_positive

    seconds = require_positive("--seconds", args.seconds)
    if not 0.01 <= seconds <= MAX_SECONDS:
        raise FlexarmError(f"--seconds must be in 0.01..{MAX_SECONDS:g} (one 10 ms sample at "
                           f"least), got {seconds:g}")
    model = load_arm(args.robot)
    try:
        rt = realtime_factor(model, seconds=seconds)
    except RuntimeError as exc:  # the timed run diverged: the description, not the code
        raise FlexarmError(f"{args.robot}: {exc} (the arm's fastest mode is beyond the "
                           "benchmark's fixed integration step; simulate it with --integrator "
                           "dopri5)") from None
    result = {"realtime_factor": rt["realtime_factor"], "eval_us": eval_us(model)}
    if args.json:
        print_json(result)
    else:
        print(f"{args.robot} (nq = {model.nq}): {result['realtime_factor']:.0f}x real time "
              f"(RK4, 1 kHz), {result['eval_us']:.2f} us per dynamics evaluation")
    return 0
