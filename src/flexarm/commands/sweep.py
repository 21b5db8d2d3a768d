"""``flexarm sweep``: run a command over a grid or random sample of parameters on Dask."""

from __future__ import annotations

import argparse
import signal

from flexarm.commands._common import add_json, print_json, warn

#: Most local worker processes (each holds an interpreter, numpy and the kernels).
MAX_WORKERS = 64


def add_parser(sub) -> None:
    p = sub.add_parser(
        "sweep",
        help="sweep parameters / Monte Carlo of any --json command on a Dask cluster",
        description="Run a flexarm command that prints --json (modes, simulate, experiment "
        "NAME, identify) at every point of SPEC.yaml: description paths "
        "(joints[2].link.payload.mass), options.NAME and seed, on a grid, random or Latin "
        "hypercube sample. Each point runs in a Dask worker and is stored in DIR/points/; "
        "DIR/results.parquet has one row per point (parameters, metrics, status, error, "
        "wall time, worker) and DIR/report.html the figures. A failing point is recorded "
        "and the sweep goes on. Local cluster by default (one single-threaded process per "
        "core); --scheduler for a running cluster whose workers have flexarm installed.",
    )
    p.add_argument("spec", metavar="SPEC.yaml", help="the sweep specification")
    p.add_argument("--out", required=True, metavar="DIR", help="results folder")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="a running Dask scheduler, tcp://HOST:PORT (default: a local cluster)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help=f"local worker processes, 1..{MAX_WORKERS} (default: the core count)")
    p.add_argument("--resume", action="store_true",
                   help="skip the points whose results are already in DIR")
    p.add_argument("--connect-timeout", type=float, default=10.0, metavar="S",
                   help="seconds to wait for --scheduler and its workers (default 10)")
    add_json(p)
    p.set_defaults(func=run)


def _interrupt(signum, frame):  # a plain `kill` ends the sweep as Ctrl-C does
    raise KeyboardInterrupt


def run(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.markup import escape

    from flexarm.errors import FlexarmError, require_positive
    from flexarm.io import keep_all_on_failure
    from flexarm.sweep import run_sweep

    require_positive("--connect-timeout", args.connect_timeout)
    if args.workers is not None and not 1 <= args.workers <= MAX_WORKERS:
        raise FlexarmError(f"--workers must be in 1..{MAX_WORKERS}, got {args.workers}")
    keep_all_on_failure()  # the point records stay for --resume, whatever ends the sweep
    console = Console(stderr=args.json)
    old = signal.signal(signal.SIGTERM, _interrupt)
    try:
        res = run_sweep(args.spec, args.out, scheduler=args.scheduler, workers=args.workers,
                        resume=args.resume, progress=True, console=console,
                        connect_timeout=args.connect_timeout)
    finally:
        signal.signal(signal.SIGTERM, old)
    s = res.summary
    if s["missing_metrics"]:
        warn("no run's JSON has the metric(s) " + ", ".join(s["missing_metrics"]))
    if args.json:
        print_json({k: s[k] for k in ("points", "ok", "failed", "results", "wall_s",
                                      "skipped", "report")})
    else:
        console.print(f"{s['points']} point{'s' * (s['points'] != 1)}: {s['ok']} ok, "
                      f"{s['failed']} failed"
                      + (f" ({s['skipped']} from an earlier run)" if s["skipped"] else "")
                      + f", {s['wall_s']:.1f} s", soft_wrap=True)
        for r in res.failures[:10]:
            vals = ", ".join(f"{k}={v}" for k, v in r["values"].items())
            console.print(f"  [red]failed[/] point {r['index']} ({escape(vals)}): "
                          f"{escape(r['error'] or '')}", highlight=False, soft_wrap=True)
        if len(res.failures) > 10:
            console.print(f"  ... {len(res.failures) - 10} more in the report")
        console.print(f"table: {s['results']}   report: {s['report']}", soft_wrap=True,
                      highlight=False)
    return 0
