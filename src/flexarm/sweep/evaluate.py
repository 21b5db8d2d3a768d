"""How one point of a sweep is evaluated, in the worker.

An *evaluator* turns a :class:`Point` into a JSON-able mapping (the run's result). Two
ship here: :class:`CommandEvaluator` runs a ``flexarm`` command in-process
(:mod:`flexarm.sweep.command`), :class:`CallableEvaluator` wraps any Python function of a
:class:`Point` (a batch simulation, a model check). :func:`run_point` is the task a Dask
worker executes: it applies the point's description values, calls the evaluator and
turns every failure (an invalid value, a diverged simulation, any exception) into an error
record, so one bad point never stops a sweep; :func:`run_points` runs a batch of them.
"""

from __future__ import annotations

import os
import shutil
import socket
import tempfile
import time
import traceback
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from flexarm.errors import FlexarmError

#: BLAS / OpenMP thread variables pinned to 1 in the workers (one thread per worker).
THREAD_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


@dataclass(frozen=True)
class Point:
    """One point as the evaluator sees it.

    ``values``: every swept parameter of the point by its spec name; ``options``: the
    command options (the spec's ``options`` with the swept ``options.NAME`` and ``seed``
    applied, by argparse dest); ``seed``: the swept or fixed seed, None if none;
    ``robot``: the description with the point's description values applied (None when the
    sweep has no robot); ``robot_changed``: some description value was swept; ``workdir``:
    a folder for the files the run writes.
    """

    key: str
    index: int
    values: dict[str, Any]
    options: dict[str, Any]
    seed: int | None
    robot: Any
    robot_changed: bool
    workdir: Path


class CommandEvaluator:
    """Evaluate a point by running ``flexarm RUN ... --json`` in-process.

    A point whose description values change gets a temporary YAML description in its work
    folder (``--robot`` points to it); an unchanged preset is passed by name, a
    description file as a YAML copy (so remote workers need not see the client's files).
    """

    def __init__(self, run: str, robot: str | None = None):
        from flexarm.sweep.command import resolve_command

        self.run = run
        self.robot = robot
        self.command = resolve_command(run)

    def identity(self) -> dict:
        return {"run": list(self.command.words)}

    def __getstate__(self):
        return {"run": self.run, "robot": self.robot}

    def __setstate__(self, state):
        self.__init__(state["run"], state["robot"])

    def argv(self, point: Point) -> list[str]:
        from flexarm.robot import PRESETS
        from flexarm.robot.paths import save_robot
        from flexarm.sweep.command import build_argv

        robot = None
        if self.command.takes("robot") and point.robot is not None:
            if not point.robot_changed and self.robot in PRESETS:
                robot = self.robot
            else:
                robot = str(save_robot(point.robot, point.workdir / f"robot-{point.key}.yaml",
                                       header=f"sweep point {point.key}: {point.values}"))
        return build_argv(self.command, point.options, robot=robot,
                          out=str(point.workdir / "out"))

    def warm(self, robot: Any = None) -> dict:
        """Load the parser, matplotlib, the experiments and what they import (for
        ``experiment NAME``), the model and the compiled kernels in this process."""
        import importlib
        import pkgutil

        import flexarm.experiments
        from flexarm.sweep.command import parser

        t0 = time.perf_counter()
        parser()
        import matplotlib.pyplot  # noqa: F401  (the first figure of a run costs its import)

        if self.command.name == "experiment":  # what a first run would import
            for m in pkgutil.iter_modules(flexarm.experiments.__path__,
                                          "flexarm.experiments."):
                importlib.import_module(m.name)
        return warm_kernels(robot) | {"import_s": time.perf_counter() - t0}

    def __call__(self, point: Point) -> dict:
        from flexarm.sweep.command import run_command_captured

        argv = self.argv(point)
        t0 = time.perf_counter()
        out = run_command_captured(argv)
        extra = {"run_s": time.perf_counter() - t0}  # the command alone (wall_s: the point)
        if out.stderr.strip():
            extra["stderr"] = out.stderr[-2000:]
        if out.warnings:
            extra["warnings"] = out.warnings[:20]
        return {"result": out.result, **extra}


class CallableEvaluator:
    """Evaluate a point with ``fn(point) -> mapping`` (any picklable Python callable).

    ``name`` identifies the function in the points' keys (default its qualified name), so
    a changed function under the same name should get a new name to be re-run on resume.
    """

    def __init__(self, fn: Callable[[Point], Mapping], name: str | None = None,
                 warm: Callable[[], Any] | None = None):
        if not callable(fn):
            raise FlexarmError(f"evaluate must be callable, got {type(fn).__name__}")
        self.fn = fn
        self.name = name or f"{getattr(fn, '__module__', '')}.{getattr(fn, '__qualname__', fn)}"
        self.warm_fn = warm

    def identity(self) -> dict:
        return {"callable": self.name}

    def warm(self, robot: Any = None) -> dict:
        t0 = time.perf_counter()
        if self.warm_fn is not None:
            self.warm_fn()
        return {"warm_s": time.perf_counter() - t0}

    def __call__(self, point: Point) -> dict:
        result = self.fn(point)
        if not isinstance(result, Mapping):
            raise TypeError(f"{self.name} returned {type(result).__name__}, not a mapping")
        return {"result": dict(result)}


def warm_kernels(robot: Any = None) -> dict:
    """Load ``robot``'s model and run two samples so numba's kernels are compiled (or
    loaded from its cache) before the first point; returns timing and thread settings."""
    t0 = time.perf_counter()
    info = {"threads": {k: os.environ.get(k) for k in THREAD_ENV}}
    if robot is not None:
        import numpy as np

        from flexarm.dynamics import load_model
        from flexarm.sim.simulator import ArmSimulator

        try:
            model = load_model(robot)
            sim = ArmSimulator(model)
            q0 = sim.rest_state()[: model.nq]
            sim.run(np.tile(model.rest_input(q0), (2, 1)), 0.01)
        except Exception as exc:  # warming is an optimisation; the points report failures
            info["warm_error"] = f"{type(exc).__name__}: {exc}"
    info["warm_s"] = time.perf_counter() - t0
    return info


_WARMED: set[str] = set()


def worker_name() -> str:
    """The Dask worker's address, or host:pid outside a worker."""
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return f"{socket.gethostname()}:{os.getpid()}"


def warm_worker(evaluator, robot: Any = None) -> dict:
    """Warm this process once per evaluator identity (a task the runner sends to every
    worker before the points; :func:`run_point` calls it too for workers that join
    later)."""
    import flexarm

    tag = repr(sorted(evaluator.identity().items()))
    info = {"worker": worker_name(), "pid": os.getpid(), "flexarm": flexarm.__version__}
    if tag not in _WARMED:
        os.environ.setdefault("MPLBACKEND", "Agg")
        info |= evaluator.warm(robot)
        _WARMED.add(tag)
    return info


@dataclass(frozen=True)
class Job:
    """What the client sends for one point."""

    key: str
    index: int
    values: dict[str, Any]
    description: dict[str, float]  # the description paths among values
    options: dict[str, Any]
    seed: int | None
    files: str | None = None  # keep the run's files here (None: a temporary folder)
    run_id: str = ""


def run_point(evaluator, robot: Any, job: Job) -> dict:
    """Evaluate one point; always returns its record (``status`` ``ok`` or ``error``).

    The record: key, index, values, status, error (one line), traceback (internal
    failures), result (the run's JSON object), wall_s (the run alone, after warming),
    worker, started (UNIX time), run_id.
    """
    warm_worker(evaluator, robot)
    rec: dict[str, Any] = {"key": job.key, "index": job.index, "values": job.values,
                           "status": "ok", "error": None, "worker": worker_name(),
                           "started": time.time(), "run_id": job.run_id}
    work = Path(job.files) if job.files else Path(tempfile.mkdtemp(prefix=f"sweep-{job.key}-"))
    t0 = time.perf_counter()
    try:
        work.mkdir(parents=True, exist_ok=True)
        desc = robot
        if job.description:
            from flexarm.robot.paths import with_values

            desc = with_values(robot, job.description, source="robot description")
        point = Point(job.key, job.index, dict(job.values), dict(job.options), job.seed, desc,
                      bool(job.description), work)
        rec |= evaluator(point)
    except FlexarmError as exc:
        rec |= {"status": "error", "error": str(exc).strip().splitlines()[0]}
    except Exception as exc:  # any failure of the point is data, not the end of the sweep
        text = str(exc).strip().splitlines()
        rec |= {"status": "error", "error": f"{type(exc).__name__}: {text[0] if text else ''}",
                "traceback": traceback.format_exc(limit=8)}
    finally:
        rec["wall_s"] = time.perf_counter() - t0
        if not job.files:
            shutil.rmtree(work, ignore_errors=True)
    return rec


def run_points(evaluator, robot: Any, jobs: list[Job]) -> list[dict]:
    """Evaluate a batch of points one after the other (one Dask task for several short
    points, see :func:`flexarm.sweep.runner.batch_size`); one record per point."""
    return [run_point(evaluator, robot, job) for job in jobs]
