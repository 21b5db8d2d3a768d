"""``flexarm reproduce``: every experiment of both seeds, one report (what ``make demo`` runs)."""

from __future__ import annotations

import argparse
import sys
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from flexarm.commands._common import add_json, add_out, add_robot, add_seed, print_json


def add_parser(sub) -> None:
    p = sub.add_parser(
        "reproduce",
        help="reproduce both seeds end to end: report.html, metrics.json, figures",
        description="Run the single-link analysis, the paper's experiments (IK, DSFB, "
        "identification + filtered inverse), input shaping and the lecture's methods; write "
        "OUT/report.html (self-contained), OUT/metrics.json and the PNG figures.",
    )
    add_robot(p)
    add_out(p)
    add_seed(p)
    p.add_argument("--quick", action="store_true", help="shorter runs (about 30 s in all)")
    p.add_argument("--only", default=None, help="comma-separated experiment names to run")
    p.add_argument("--jobs", type=int, default=2, help="parallel worker processes (default 2)")
    add_json(p)
    p.set_defaults(func=run)


def _run_stage(name: str, robot: str, out: str, seed: int, quick: bool):
    from flexarm.errors import FlexarmError
    from flexarm.experiments import registry

    info = registry.get(name)
    try:
        kwargs = {"out": Path(out) / name, "seed": seed, "quick": quick}
        kwargs["robot"] = robot if info.needs_robot else None
        return name, registry.run(info, **kwargs), None, False
    except FlexarmError as exc:
        return name, None, str(exc), True
    except Exception:  # an internal failure: keep the other stages' results
        return name, None, traceback.format_exc(limit=6), False


def run(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from flexarm.errors import FlexarmError
    from flexarm.experiments import registry
    from flexarm.io import write_json, write_text
    from flexarm.report.console import print_controllers, print_findings
    from flexarm.report.html import render_report

    robot = args.robot
    infos = list(registry.EXPERIMENTS)
    if args.only:
        wanted = [s.strip() for s in args.only.split(",") if s.strip()]
        for w in wanted:
            registry.get(w)
        infos = [i for i in infos if i.name in wanted]
    if args.jobs < 1:
        raise FlexarmError(f"--jobs must be >= 1, got {args.jobs}")
    out = Path(args.out)
    stream = sys.stderr if args.json else sys.stdout
    # a pipe or CI log has no width: give the side-by-side table room instead of 80 columns
    console = Console(stderr=args.json, width=None if stream.isatty() else 150)
    results, errors, user_errors = {}, {}, {}
    with Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        TimeElapsedColumn(),
        console=console,
        transient=False,
    ) as progress:
        tasks = {i.name: progress.add_task(i.title, total=1) for i in infos}
        with ProcessPoolExecutor(max_workers=min(args.jobs, max(1, len(infos)))) as pool:
            futures = [
                pool.submit(_run_stage, i.name, robot, str(out), args.seed, args.quick)
                for i in infos
            ]
            for fut in as_completed(futures):
                name, result, err, is_user = fut.result()
                progress.update(tasks[name], completed=1)
                if result is not None:
                    results[name] = result
                elif is_user:
                    user_errors[name] = err
                else:
                    errors[name] = err
    ordered = [results[i.name] for i in infos if i.name in results]
    titles = {i.name: i.title for i in registry.EXPERIMENTS}
    metrics = {r.name: r.metrics for r in ordered}
    metrics["findings"] = {r.name: r.findings_json() for r in ordered}
    metrics["errors"] = errors | user_errors
    write_json(out / "metrics.json", metrics)
    write_text(out / "report.html", render_report(ordered, titles, errors | user_errors, robot))
    if args.json:
        print_json(metrics)
    else:
        for r in ordered:
            print_findings(titles[r.name], r, console)
        print_controllers(ordered, console)
        console.print(f"report: {out / 'report.html'}   metrics: {out / 'metrics.json'}")
    for name, msg in errors.items():
        console.print(f"[red]stage {name} failed:[/] {msg.strip().splitlines()[-1]}")
    if errors:
        return 1
    if user_errors:
        by_msg: dict[str, list[str]] = {}
        for name, msg in user_errors.items():
            by_msg.setdefault(msg, []).append(name)
        raise FlexarmError("; ".join(f"{', '.join(names)}: {msg}" for msg, names in by_msg.items())
                           + " (the other stages' results are in the report)")
    return 0
