"""``flexarm reproduce``: every experiment of both seeds, one report (what ``make demo`` runs)."""

from __future__ import annotations

import argparse
import sys
import time
import traceback
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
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
_QUEUE = None  # a worker's channel for its stage's simulated time (set by _init_worker)


def add_parser(sub) -> None:
    p = sub.add_parser(
        "reproduce",
        help="reproduce both seeds end to end: report.html, metrics.json, figures",
        description="Run the single-link analysis, the paper's experiments (IK, DSFB, "
        "identification + filtered inverse), input shaping and the lecture's methods; write "
        "OUT/report.html (self-contained), OUT/metrics.json and the PNG figures. The robot, "
        "the options and the output folder are checked before any stage starts (a run that "
        "cannot start writes nothing); a stage that fails is reported in its place and "
        "counted first, and the command exits 2 (a user error) or 1 (an internal failure) "
        "with the report kept. The link and lecture stages run on their own models and do "
        "not use --robot.",
    )
    add_robot(p)
    add_out(p)
    add_seed(p)
    p.add_argument("--quick", action="store_true", help="shorter runs (about 30 s in all)")
    p.add_argument("--only", default=None, metavar="NAMES",
                   help="comma-separated experiment names to run (link, ik, dsfb, inverse, "
                   "shaping, lecture)")
    from flexarm.commands.sweep import MAX_WORKERS

    p.add_argument("--jobs", type=int, default=2,
                   help=f"parallel worker processes, 1..{MAX_WORKERS} (default 2)")
    from flexarm.commands._monte_carlo import add_options

    add_options(p, "default 20, with --quick 2; each run by ik, dsfb and inverse")
    add_json(p)
    p.set_defaults(func=run)


def selected(only: str | None):
    """The stages ``--only`` names, in report order (errors for empty or unknown names)."""
    from flexarm.errors import FlexarmError
    from flexarm.experiments import registry

    infos = list(registry.EXPERIMENTS)
    if only is None:
        return infos
    wanted = [s.strip() for s in only.split(",")]
    if not any(wanted):
        raise FlexarmError(f"--only {only!r} names no stage; choose from "
                           + ", ".join(i.name for i in infos))
    if "" in wanted:
        raise FlexarmError(f"--only {only!r}: an empty name between commas")
    for w in wanted:
        registry.get(w)
    return [i for i in infos if i.name in wanted]


def _init_worker(queue) -> None:
    global _QUEUE
    _QUEUE = queue


def _run_stage(name: str, robot: str, out: str, seed: int, quick: bool):
    from flexarm.commands._progress import track_simulated_time
    from flexarm.errors import FlexarmError
    from flexarm.experiments import registry

    info = registry.get(name)

    def report(seconds: float) -> None:
        if _QUEUE is not None:
            try:
                _QUEUE.put_nowait((name, seconds))
            except Exception:  # noqa: BLE001 - progress must never fail a stage
                pass

    try:
        kwargs = {"out": Path(out) / name, "seed": seed, "quick": quick}
        kwargs["robot"] = robot if info.needs_robot else None
        with track_simulated_time(report):
            return name, registry.run(info, **kwargs), None, False
    except FlexarmError as exc:
        return name, None, str(exc), True
    except Exception:  # an internal failure: keep the other stages' results
        return name, None, traceback.format_exc(limit=6), False


def _preflight(args, infos) -> None:
    """Everything that can be known before a stage starts (FlexarmError: nothing written)."""
    from flexarm.commands._validity import load_arm
    from flexarm.errors import FlexarmError
    from flexarm.experiments import registry
    from flexarm.io import check_output_dir

    check_seed(args.seed)
    from flexarm.commands.sweep import MAX_WORKERS

    if args.jobs < 1:
        raise FlexarmError(f"--jobs must be >= 1, got {args.jobs}")
    if args.jobs > MAX_WORKERS:
        raise FlexarmError(f"--jobs must be at most {MAX_WORKERS}, got {args.jobs}")
    check_output_dir(args.out, "--out")
    robot_stages = [i for i in infos if i.needs_robot]
    if robot_stages:
        load_arm(args.robot)
    elif args.robot != DEFAULT_ROBOT:
        raise FlexarmError(f"the stages {', '.join(i.name for i in infos)} run on their own "
                           f"models, not on a robot description: drop --robot {args.robot}")
    for i in infos:
        registry.make_config(i, robot=args.robot, seed=args.seed, quick=args.quick)
    mc_config(args, infos)


def mc_config(args, infos):
    """The Monte Carlo of the selected paper experiments (None: none, ``--draws 0``, or a
    robot that is not a 3-joint arm, on which the circle stages fail on their own)."""
    from flexarm.commands import _monte_carlo
    from flexarm.experiments.monte_carlo import DRAWS, QUICK_DRAWS

    draws = args.draws if args.draws is not None else (QUICK_DRAWS if args.quick else DRAWS)
    return _monte_carlo.config([i.name for i in infos], draws, args.spread, args.quick,
                               args.robot)


def run(args: argparse.Namespace) -> int:
    from rich.console import Console

    from flexarm.errors import FlexarmError
    from flexarm.experiments import registry
    from flexarm.experiments.deviations import deviation_record, paper_deviations
    from flexarm.experiments.findings import summary_line
    from flexarm.io import keep_on_failure, write_json, write_text
    from flexarm.report.console import print_controllers, print_deviations, print_findings
    from flexarm.report.html import banner, render_report

    robot = args.robot
    infos = selected(args.only)
    _preflight(args, infos)
    out = Path(args.out)
    stream = sys.stderr if args.json else sys.stdout
    # a pipe or CI log has no width: give the side-by-side table room instead of 80 columns
    console = Console(stderr=args.json, width=None if stream.isatty() else 150)
    own = [i.name for i in infos if not i.needs_robot]
    if own:
        console.print(f"{', '.join(own)}: run{'s' * (len(own) == 1)} on the lecture's own "
                      f"model{'s' * (len(own) > 1)}, not on --robot {robot}", highlight=False)
    t_start = time.monotonic()
    mc_cfg, mc_run = mc_config(args, infos), {}

    def start_mc() -> None:  # after the stage pool has started its workers
        from flexarm.commands import _monte_carlo

        mc_run["future"] = _monte_carlo.start(
            mc_cfg, robot, out / "monte_carlo", args.jobs)

    n_stages = len(infos) + (mc_cfg is not None)  # the Monte Carlo is the last stage
    results, errors, user_errors = _run_all(args, infos, console,
                                            start_mc if mc_cfg is not None else None,
                                            n_stages)
    mc = _finish_mc(mc_run, errors, user_errors, console, t_start, n_stages)
    mc_single = {} if mc is None else _apply_mc(results, mc)
    ordered = [results[i.name] for i in infos if i.name in results]
    titles = {i.name: i.title for i in registry.EXPERIMENTS}
    failed = [i.name for i in infos if i.name in errors or i.name in user_errors]
    failed += [n for n in ("monte_carlo",) if n in errors or n in user_errors]
    every = [f for r in ordered for f in r.findings]
    line = banner(len(infos) + ("future" in mc_run), failed, summary_line(every))
    metrics = {r.name: r.metrics for r in ordered}
    metrics["findings"] = {r.name: r.findings_json() for r in ordered}
    metrics["errors"] = errors | user_errors
    if mc is not None:
        metrics["findings_single_run"] = mc_single
        metrics["monte_carlo"] = {k: v for k, v in mc.to_dict().items() if k != "findings"}
    devs = paper_deviations()
    metrics["paper_deviations"] = [deviation_record(d) for d in devs]
    metrics["summary"] = {"stages": [i.name for i in infos], "failed": failed,
                          "own_model": own, "robot": robot, "line": line}
    report, mfile = out / "report.html", out / "metrics.json"
    write_json(mfile, metrics)
    write_text(report, render_report(ordered, titles, errors | user_errors, robot,
                                     stages=[i.name for i in infos], own_model=own,
                                     deviations=devs,
                                     monte_carlo=metrics.get("monte_carlo")))
    keep_on_failure(report)
    keep_on_failure(mfile)
    if args.json:
        print_json(metrics)
    else:
        for r in ordered:
            print_findings(titles[r.name], r, console)
        print_controllers(ordered, console)
        print_deviations(devs, console)
        wall = time.monotonic() - t_start
        console.print(f"{line} ({wall:.0f} s)", highlight=False)
        console.print(f"report: {report}   metrics: {mfile}", highlight=False)
    if not failed:
        return 0
    names = ", ".join(failed)
    if errors:  # internal failures: exit 1, one line
        first = next(n for n in failed if n in errors)
        last = errors[first].strip().splitlines()[-1]
        print(f"flexarm: internal error in stage {first}: {last} ({len(failed)} of "
              f"{len(infos)} stages failed: {names}; the others' results and the traceback "
              f"are in {report})", file=sys.stderr)
        return 1
    by_msg: dict[str, list[str]] = {}
    for name in (n for n in failed if n in user_errors):  # stage order, not finish order
        by_msg.setdefault(user_errors[name], []).append(name)
    raise FlexarmError(f"{len(failed)} of {len(infos)} stages failed: "
                       + "; ".join(f"{', '.join(n)}: {m}" for m, n in by_msg.items())
                       + f" (the other stages' results are kept in {out}/: report.html, "
                       "metrics.json and their figures)")


def _apply_mc(results, mc) -> dict:
    from flexarm.commands import _monte_carlo

    return _monte_carlo.apply(results, mc)


def _finish_mc(mc_run: dict, errors: dict, user_errors: dict, console, t_start: float,
               n_stages: int):
    """Wait for the Monte Carlo (if one started); its failure is a failed stage
    ``monte_carlo`` (the single runs' findings are kept)."""
    if "future" not in mc_run:
        return None
    from flexarm.errors import FlexarmError

    try:
        mc = mc_run["future"].result()
    except FlexarmError as exc:
        user_errors["monte_carlo"] = str(exc)
        return None
    except Exception:  # noqa: BLE001 - keep the stages' results
        errors["monte_carlo"] = traceback.format_exc(limit=6)
        return None
    n = sum(len(v) for v in mc.runs.values())
    console.print(f"[{n_stages}/{n_stages}] Monte Carlo: {n} runs ({mc.design['draws']} draws x "
                  f"{', '.join(mc.design['experiments'])}) done after "
                  f"{time.monotonic() - t_start:.0f} s", highlight=False)
    return mc


def _run_all(args, infos, console, after_submit=None, n_stages: int | None = None):
    """Run the stages in worker processes; the progress shows stages done (of
    ``n_stages``, default the experiments) and each running stage's simulated seconds.
    ``after_submit`` is called once the stages are submitted (the pool's workers exist:
    the Monte Carlo's thread starts there)."""
    import multiprocessing as mp

    results, errors, user_errors = {}, {}, {}
    # forkserver: a stage's worker is not a fork of this process, whose threads (a test
    # runner's, the Monte Carlo's) may hold locks at the fork; a stage that starts threads
    # of its own (DSFB's in-process sweep) deadlocked in such a fork
    ctx = mp.get_context("forkserver")
    queue = ctx.Queue()
    live = console.is_terminal
    n = len(infos)
    progress = _progress(console, infos) if live else None
    t0 = time.monotonic()
    try:
        if progress is not None:
            progress.start()
        with ProcessPoolExecutor(max_workers=min(args.jobs, max(1, n)), mp_context=ctx,
                                 initializer=_init_worker, initargs=(queue,)) as pool:
            pending = {pool.submit(_run_stage, i.name, args.robot, str(args.out), args.seed,
                                   args.quick) for i in infos}
            if after_submit is not None:
                after_submit()
            while pending:
                done, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
                _drain(queue, progress)
                for fut in done:
                    name, result, err, is_user = fut.result()
                    if result is not None:
                        results[name] = result
                    elif is_user:
                        user_errors[name] = err
                    else:
                        errors[name] = err
                    k = len(results) + len(errors) + len(user_errors)
                    status = "done" if result is not None else "FAILED"
                    if progress is not None:
                        progress.finish(name, status)
                    else:
                        console.print(f"[{k}/{n_stages or n}] {name}: {status} after "
                                      f"{time.monotonic() - t0:.0f} s", highlight=False)
    finally:
        if progress is not None:
            progress.stop()
    return results, errors, user_errors


def _drain(queue, progress) -> None:
    import queue as q

    while True:
        try:
            name, seconds = queue.get_nowait()
        except (q.Empty, OSError, EOFError):
            return
        if progress is not None:
            progress.simulated(name, seconds)


class _StageProgress:
    """Rich bars: one over the stages (advances per stage), one line per stage with the
    simulated seconds its arm has integrated so far."""

    def __init__(self, console, infos) -> None:
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
        )

        self.p = Progress(TextColumn("{task.description}"), BarColumn(),
                          MofNCompleteColumn(), TextColumn("{task.fields[info]}"),
                          TimeElapsedColumn(), console=console, transient=False)
        self.total = self.p.add_task("stages", total=len(infos), info="")
        self.tasks = {i.name: self.p.add_task(f"  {i.title}", total=1, info="waiting")
                      for i in infos}
        self.finished: set[str] = set()

    def start(self) -> None:
        self.p.start()

    def stop(self) -> None:
        self.p.stop()

    def simulated(self, name: str, seconds: float) -> None:
        if name not in self.finished:  # a late report must not hide "done"
            self.p.update(self.tasks[name], info=f"{seconds:.0f} s simulated")

    def finish(self, name: str, status: str) -> None:
        self.finished.add(name)
        self.p.update(self.tasks[name], completed=1, info=status)
        self.p.advance(self.total)


def _progress(console, infos) -> _StageProgress:
    return _StageProgress(console, infos)
