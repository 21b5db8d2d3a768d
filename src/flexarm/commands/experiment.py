"""``flexarm experiment NAME``: run one of the seeds' experiments."""

from __future__ import annotations

import argparse
from pathlib import Path

from flexarm.commands._common import (
    add_json,
    add_out,
    add_robot,
    add_seed,
    check_seed,
    print_json,
)

DEFAULT_ROBOT = "gifu-3dof"


def add_parser(sub) -> None:
    from flexarm.experiments.registry import EXPERIMENTS

    p = sub.add_parser(
        "experiment",
        help="run one experiment of the seeds (figures + metrics.json)",
        description="Run one experiment on the simulated arm: "
        + "; ".join(f"{e.name}: {e.title}" for e in EXPERIMENTS),
    )
    p.add_argument("name", choices=[e.name for e in EXPERIMENTS], help="which experiment")
    add_robot(p, default=DEFAULT_ROBOT)
    p._actions[-1].help += ("; another robot is an error for the experiments that run on their "
                            "own model: "
                            + ", ".join(e.name for e in EXPERIMENTS if not e.needs_robot))
    add_out(p, default="out")
    add_seed(p)
    p.add_argument("--quick", action="store_true", help="shorter runs (for a first look)")
    p.add_argument("--encoder-gear-ratio", type=float, default=None, metavar="N",
                   help="circle experiments: motor turns per joint turn seen by the 1000 "
                   "pulse/rev encoders (default: on the motor shafts, each joint's gear "
                   "ratio, as the paper; gifu-3dof 50, 31 urad; 1: on the joint, 1.57 mrad)")
    p.add_argument("--kp", type=float, default=None, metavar="GAIN",
                   help="circle experiments: joint P gain > 0 [(rad/s)/rad] (default the paper's "
                   "3)")
    from flexarm.commands._monte_carlo import add_options

    add_options(p, "ik, dsfb, inverse; default 0; 20 as in reproduce")
    from flexarm.commands.sweep import MAX_WORKERS

    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help=f"with --draws: Dask worker processes, 1..{MAX_WORKERS} (default the "
                   "core count)")
    add_json(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from flexarm.experiments import registry
    from flexarm.io import write_json

    info = registry.get(args.name)
    check_seed(args.seed)
    if args.robot not in (None, DEFAULT_ROBOT) and not info.needs_robot:
        from flexarm.errors import FlexarmError

        raise FlexarmError(f"experiment {args.name} runs on its own model (the lecture's), not "
                           f"on a robot description: drop --robot {args.robot}")
    robot = args.robot or DEFAULT_ROBOT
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
    if args.kp is not None:  # a P gain <= 0 is no feedback or positive feedback
        from flexarm.errors import require_positive

        require_positive("--kp", args.kp)
    from flexarm.commands._progress import bar, track_simulated_time
    from flexarm.commands._validity import load_arm
    from flexarm.io import check_output_dir

    out = Path(args.out) / args.name
    check_output_dir(out, "--out")
    registry.make_config(info, robot=robot, seed=args.seed, quick=args.quick, **kwargs)
    mc_cfg = _mc_config(args, info, robot, kwargs)
    if info.needs_robot:
        load_arm(robot)  # the description's errors and scale warnings before the run
    with bar(f"{args.name}: simulated", total=None, unit="s") as advance, \
            track_simulated_time(advance):
        result = registry.run(info, robot=robot, out=out, seed=args.seed, quick=args.quick,
                              **kwargs)
    extra = {}
    if mc_cfg is not None:
        from flexarm.commands import _monte_carlo
        from flexarm.experiments.monte_carlo import run_monte_carlo

        mc = run_monte_carlo(mc_cfg, robot, out / "monte_carlo", workers=args.workers)
        extra["findings_single_run"] = _monte_carlo.apply({info.name: result}, mc)[info.name]
        extra["monte_carlo"] = {k: v for k, v in mc.to_dict().items() if k != "findings"}
    record = {**result.metrics, "findings": result.findings_json(), **extra}
    write_json(out / "metrics.json", record)
    if args.json:
        print_json(record)
        return 0
    from flexarm.report.console import print_findings

    print_findings(info.title, result)
    print(f"figures and metrics.json written to {out}/")
    return 0


def _mc_config(args, info, robot, options):
    """The Monte Carlo that ``--draws N`` asks for (None for 0 or no draws), with the run's
    options in every draw; an experiment outside the paper's is an error."""
    from flexarm.commands import _monte_carlo
    from flexarm.commands.sweep import MAX_WORKERS
    from flexarm.errors import FlexarmError
    from flexarm.experiments.monte_carlo import PAPER_EXPERIMENTS

    if args.workers is not None and not 1 <= args.workers <= MAX_WORKERS:
        raise FlexarmError(f"--workers must be in 1..{MAX_WORKERS}, got {args.workers}")
    if not args.draws and args.spread is None:
        return _monte_carlo.config([info.name], 0, None, args.quick)  # checks --draws < 0
    if info.name not in PAPER_EXPERIMENTS:
        raise FlexarmError(f"--draws/--spread apply to the paper's experiments "
                           f"({', '.join(PAPER_EXPERIMENTS)}), not to {info.name!r}")
    if not args.draws:
        raise FlexarmError("--spread needs --draws N (N >= 1)")
    cfg = _monte_carlo.config([info.name], args.draws, args.spread, args.quick, robot)
    if cfg is None:
        raise FlexarmError(f"--draws: the Monte Carlo needs the 3-joint arm, not {robot}")
    from dataclasses import replace

    return replace(cfg, options=((info.name, tuple(options.items())),))
