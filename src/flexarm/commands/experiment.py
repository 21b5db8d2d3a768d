"""``flexarm experiment NAME``: run one of the seeds' experiments."""

from __future__ import annotations

import argparse
from pathlib import Path

from flexarm.commands._common import add_json, add_out, add_robot, add_seed, print_json


def add_parser(sub) -> None:
    from flexarm.experiments.registry import EXPERIMENTS

    p = sub.add_parser(
        "experiment",
        help="run one experiment of the seeds (figures + metrics.json)",
        description="Run one experiment on the simulated arm: "
        + "; ".join(f"{e.name}: {e.title}" for e in EXPERIMENTS),
    )
    p.add_argument("name", choices=[e.name for e in EXPERIMENTS], help="which experiment")
    add_robot(p)
    add_out(p, default="out")
    add_seed(p)
    p.add_argument("--quick", action="store_true", help="shorter runs (for a first look)")
    p.add_argument("--encoder-gear-ratio", type=float, default=None, metavar="N",
                   help="circle experiments: motor turns per joint turn seen by the 1000 "
                   "pulse/rev encoders (default 1: 1.57 mrad at the joint; the preset's 50 "
                   "puts them on the motor shafts, 31 urad)")
    p.add_argument("--kp", type=float, default=None, metavar="GAIN",
                   help="circle experiments: joint P gain [(rad/s)/rad] (default the paper's 3)")
    add_json(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from flexarm.experiments import registry
    from flexarm.io import write_json

    info = registry.get(args.name)
    kwargs = {}
    for flag, key in (("--encoder-gear-ratio", "encoder_gear_ratio"), ("--kp", "kp")):
        if getattr(args, key) is None:
            continue
        if not info.needs_robot:
            from flexarm.errors import FlexarmError

            raise FlexarmError(f"{flag} applies to the circle experiments ("
                               + ", ".join(e.name for e in registry.EXPERIMENTS if e.needs_robot)
                               + f"), not to {args.name!r}")
        kwargs[key] = getattr(args, key)
    out = Path(args.out) / args.name
    result = registry.run(info, robot=args.robot, out=out, seed=args.seed, quick=args.quick,
                          **kwargs)
    record = {**result.metrics, "findings": result.findings_json()}
    write_json(out / "metrics.json", record)
    if args.json:
        print_json(record)
        return 0
    from flexarm.report.console import print_findings

    print_findings(info.title, result)
    print(f"figures and metrics.json written to {out}/")
    return 0
