"""Run a sweep on a Dask cluster: the engine behind ``flexarm sweep`` and the Python API.

>>> from flexarm.sweep import run_sweep
>>> res = run_sweep({"run": "modes", "robot": "planar-2link",
...                  "parameters": {"joints[1].link.payload.mass": {"values": [0.1, 0.5]}}},
...                 out="sweep-out", workers=2)                         # doctest: +SKIP
>>> res.to_pandas()[["joints[1].link.payload.mass", "frequencies_hz.0"]]  # doctest: +SKIP

The client checks the spec (:func:`~flexarm.sweep.plan.make_plan`), sends the robot
description and the evaluator to every worker once, warms each worker (imports, parser,
compiled kernels) and submits the points not yet done, one task per point, or per batch of
a few points when there are many per worker thread (:func:`batch_size`: each task then
carries more than Dask's few milliseconds of scheduling). As each task ends, its records are
written atomically to ``DIR/points/KEY.json`` by the client, so the workers need no shared
file system and a killed sweep loses only the points that were running. At the
end ``DIR/results.parquet`` and ``DIR/report.html`` are written from all the records.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
import uuid
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from flexarm.errors import FlexarmError
from flexarm.io import check_output_dir
from flexarm.sweep.evaluate import run_points, warm_worker
from flexarm.sweep.plan import Plan, make_plan
from flexarm.sweep.spec import SweepSpec, load_spec
from flexarm.sweep.store import (
    build_table,
    missing_metrics,
    read_records,
    write_record,
    write_table,
)


@dataclass(frozen=True)
class SweepResult:
    """What a sweep produced: the table (pyarrow), every point's record, the summary
    (``points``, ``ok``, ``failed``, ``skipped``, ``results``, ``report``, ``wall_s``, ...)."""

    table: Any
    records: tuple[dict, ...]
    summary: dict
    out: Path

    def to_pandas(self):
        """The table as a :class:`pandas.DataFrame` (needs pandas)."""
        return self.table.to_pandas()

    @property
    def failures(self) -> list[dict]:
        return [r for r in self.records if r["status"] != "ok"]


class _Progress:
    """A rich progress bar counting done / failed / running points with an ETA."""

    def __init__(self, total: int, skipped: int, console=None, enabled: bool = True):
        self.enabled = enabled
        self.ok = self.failed = self.running = 0
        if not enabled:
            return
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self.bar = Progress(
            TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
            TextColumn("[green]ok {task.fields[ok]}[/] [red]failed {task.fields[failed]}[/] "
                       "running {task.fields[running]}"),
            TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
            console=console, transient=False)
        desc = "sweep" + (f" ({skipped} done before)" if skipped else "")
        self.task = self.bar.add_task(desc, total=total, ok=0, failed=0, running=0)

    def __enter__(self):
        if self.enabled:
            self.bar.__enter__()
        return self

    def __exit__(self, *exc):
        if self.enabled:
            self.bar.__exit__(*exc)

    def update(self, ok: int = 0, failed: int = 0, running: int | None = None) -> None:
        self.ok += ok
        self.failed += failed
        if running is not None:
            self.running = running
        if self.enabled:
            self.bar.update(self.task, advance=ok + failed, ok=self.ok, failed=self.failed,
                            running=self.running)


#: Batching of points into tasks: every worker thread gets at least this many tasks ...
TASKS_PER_THREAD = 8
#: ... and a task at most this many points.
MAX_BATCH = 8


def batch_size(n_points: int, n_threads: int) -> int:
    """Points per task: 1 unless there are more than :data:`TASKS_PER_THREAD` tasks per
    worker thread to spare, then up to :data:`MAX_BATCH` (40 points on 2 threads: 2)."""
    return max(1, min(MAX_BATCH, n_points // (TASKS_PER_THREAD * max(1, n_threads))))


def _running(client, prefix: str) -> int | None:
    """Points being computed now: tasks on the workers, at most one per thread."""
    try:
        processing = client.processing()
        nthreads = client.nthreads()
    except Exception:  # a status display must never end a sweep
        return None
    return sum(min(len([k for k in keys if str(k).startswith(prefix)]), nthreads.get(w, 1))
               for w, keys in processing.items())


def _lost_record(job, exc: BaseException | None, status: str) -> dict:
    text = str(exc).strip().splitlines() if exc is not None else []
    why = f"{type(exc).__name__}: {text[0] if text else ''}" if exc is not None else status
    return {"key": job.key, "index": job.index, "values": job.values, "status": "error",
            "error": f"task lost on the cluster ({why}); not stored, --resume runs it again",
            "worker": None, "wall_s": None, "run_id": job.run_id, "stored": False}


def _task_exception(result) -> BaseException | None:
    """The exception of a failed task as ``as_completed(with_results=True)`` hands it over
    (a ``(type, exception, traceback)`` triple, or the CancelledError itself)."""
    if isinstance(result, BaseException):
        return result
    if isinstance(result, (tuple, list)) and len(result) == 3 and \
            isinstance(result[1], BaseException):
        return result[1]
    return None


def _warm(client, plan: Plan, ev_f, robot_f) -> list[dict]:
    import flexarm

    workers = list(client.scheduler_info(n_workers=-1)["workers"])
    futs = [client.submit(warm_worker, ev_f, robot_f, workers=[w], allow_other_workers=False,
                          pure=False, key=f"warm-{uuid.uuid4().hex[:8]}-{i}")
            for i, w in enumerate(workers)]
    try:
        infos = client.gather(futs)
    except Exception as exc:
        raise FlexarmError(f"the workers cannot run the sweep (is flexarm installed there?): "
                           f"{type(exc).__name__}: {str(exc).strip().splitlines()[0]}") \
            from None
    for info in infos:
        if info.get("flexarm") != flexarm.__version__:
            print(f"flexarm: warning: worker {info['worker']} runs flexarm "
                  f"{info.get('flexarm')}, this client {flexarm.__version__}",
                  file=sys.stderr)
    return infos


def _execute(client, plan: Plan, jobs: list, out: Path, bar: _Progress, done: dict,
             infos: list) -> None:
    """Run ``jobs``; each finished record goes to ``done`` (and to disk) as it arrives."""
    from distributed import as_completed

    ev_f = client.scatter(plan.evaluator, broadcast=True, hash=False)
    robot_f = client.scatter(plan.robot, broadcast=True, hash=False) \
        if plan.robot is not None else None
    infos.extend(_warm(client, plan, ev_f, robot_f))
    prefix = f"point-{jobs[0].run_id}-"
    threads = sum(info.get("nthreads", 1) for info in
                  client.scheduler_info(n_workers=-1)["workers"].values())
    size = batch_size(len(jobs), threads)
    by_key: dict[str, list] = {}
    futures = []
    for i in range(0, len(jobs), size):
        group = jobs[i:i + size]
        key = prefix + group[0].key + (f"+{len(group) - 1}" if len(group) > 1 else "")
        f = client.submit(run_points, ev_f, robot_f, group, key=key, pure=False, retries=0)
        by_key[f.key] = group
        futures.append(f)
    # with_results: each result is fetched in the client's event loop as its task ends
    # (not by a blocking round trip per point in this thread)
    ac = as_completed(futures, loop=client.loop, with_results=True, raise_errors=False)
    last_poll = 0.0
    try:
        while len(done) < len(jobs):
            ready = ac.next_batch(block=False) if ac.has_ready() else []
            if not ready:
                now = time.monotonic()
                if now - last_poll > 0.5:
                    tasks = _running(client, prefix)
                    bar.update(running=None if tasks is None else
                               min(tasks * size, len(jobs) - len(done)))
                    last_poll = now
                time.sleep(0.02)
                continue
            for f, result in ready:
                group = by_key[f.key]
                if f.status == "finished":
                    recs = list(result)
                    for rec in recs:
                        write_record(out, rec)
                else:
                    why = _task_exception(result)
                    recs = [_lost_record(job, why, f.status) for job in group]
                f.release()
                for rec in recs:
                    done[rec["key"]] = rec
                ok = sum(rec["status"] == "ok" for rec in recs)
                bar.update(ok=ok, failed=len(recs) - ok,
                           running=max(0, min(bar.running, len(jobs) - len(done))))
    except BaseException:
        client.cancel([f for f in futures if not f.done()], force=True)
        raise


def run_sweep(spec: str | os.PathLike[str] | dict | SweepSpec, out: str | os.PathLike[str]
              | None = None, *, client=None, scheduler: str | None = None,
              workers: int | None = None, resume: bool = False, evaluate=None,
              progress: bool = False, console=None, connect_timeout: float = 10.0,
              report: bool = True) -> SweepResult:
    """Run every point of ``spec`` on a Dask cluster and collect the results.

    Parameters
    ----------
    spec : SPEC.yaml path, a mapping of the same fields, or a :class:`SweepSpec`.
    out : results folder DIR (default: a new temporary folder).
    client : a :class:`distributed.Client` to use (left open); else ``scheduler``
        (``tcp://HOST:PORT`` of a running cluster) or a local cluster of ``workers``
        single-threaded processes (default: the core count, at most one per point).
    resume : skip the points whose records are already in ``DIR/points``.
    evaluate : instead of the spec's ``run``: a callable ``fn(point) -> mapping`` of a
        :class:`~flexarm.sweep.evaluate.Point` (or an evaluator object with ``identity``,
        ``warm`` and ``__call__``), e.g. a batch simulation.
    progress : show the progress bar (on ``console``, a :class:`rich.console.Console`).
    report : write ``DIR/report.html``.

    Returns a :class:`SweepResult`; raises :class:`FlexarmError` for a spec error (before
    anything runs) or a cluster that cannot be reached. A failing point is an ``error``
    row, not an exception.
    """
    t_start = time.perf_counter()
    if client is not None and (scheduler is not None or workers is not None):
        raise FlexarmError("give a client, or scheduler / workers, not both")
    if scheduler is not None and workers is not None:
        raise FlexarmError("--workers sizes the local cluster; a running cluster "
                           "(--scheduler) has its own workers")
    if workers is not None and workers < 1:
        raise FlexarmError(f"--workers must be >= 1, got {workers}")
    spec_obj, base_dir = load_spec(spec)
    plan = make_plan(spec_obj, base_dir, evaluate)
    out_dir = Path(out) if out is not None else Path(tempfile.mkdtemp(prefix="flexarm-sweep-"))
    check_output_dir(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    run_id = uuid.uuid4().hex[:12]
    files = out_dir / "files" if spec_obj.keep_files else None
    existing = read_records(out_dir, plan.keys) if resume else {}
    jobs = [j for j in plan.jobs(files, run_id) if j.key not in existing]
    done: dict[str, dict] = {}
    infos: list[dict] = []
    bar = _Progress(len(jobs), len(existing), console, enabled=progress and bool(jobs))
    try:
        if jobs:
            n_local = None if scheduler is not None else min(
                workers if workers is not None else _cores(), len(jobs))
            from flexarm.sweep.cluster import open_client

            ctx = nullcontext(client) if client is not None else open_client(
                scheduler, n_local, connect_timeout)
            with ctx as c, bar:
                _execute(c, plan, jobs, out_dir, bar, done, infos)
    except KeyboardInterrupt:
        if done or existing:  # keep what finished in the table too
            _finish(plan, out_dir, existing, done, infos, t_start, report)
        raise
    return _finish(plan, out_dir, existing, done, infos, t_start, report)


def _cores() -> int:
    from flexarm.sweep.cluster import core_count

    return core_count()


def _finish(plan: Plan, out: Path, existing: dict, done: dict, infos: list, t_start: float,
            report: bool) -> SweepResult:
    records = [done.get(k) or existing.get(k) for k in plan.keys]
    records = [r for r in records if r is not None]
    metrics = plan.spec.metrics
    table = build_table(records, plan.names, metrics)
    results = write_table(table, out / "results.parquet")
    ok = sum(r["status"] == "ok" for r in records)
    summary = {
        "points": len(plan.keys), "ok": ok, "failed": len(records) - ok,
        "results": str(results), "wall_s": time.perf_counter() - t_start,
        "skipped": len(existing), "ran": len(done), "duplicates": plan.duplicates,
        "workers": len(infos), "missing_metrics": missing_metrics(records, metrics),
        "report": None, "out": str(out), "complete": len(records) == len(plan.keys),
    }
    if report:
        from flexarm.sweep.report import write_report

        summary["report"] = str(write_report(out / "report.html", plan, table, records,
                                             summary))
    return SweepResult(table, tuple(records), summary, out)
