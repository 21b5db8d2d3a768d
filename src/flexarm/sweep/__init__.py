"""Parameter sweeps and Monte Carlo runs on Dask: ``flexarm sweep`` and its Python API.

Data flow: SPEC.yaml (:mod:`~flexarm.sweep.spec`) -> checked points
(:mod:`~flexarm.sweep.plan`, :mod:`~flexarm.sweep.sampling`) -> one task per point on a Dask
cluster (:mod:`~flexarm.sweep.cluster`, :mod:`~flexarm.sweep.runner`), each evaluated
in-process by a ``flexarm`` command or a Python callable (:mod:`~flexarm.sweep.evaluate`,
:mod:`~flexarm.sweep.command`) -> one record per point and ``results.parquet``
(:mod:`~flexarm.sweep.store`) -> ``report.html`` (:mod:`~flexarm.sweep.report`).
"""

from flexarm.sweep.command import run_command
from flexarm.sweep.evaluate import CallableEvaluator, CommandEvaluator, Point
from flexarm.sweep.plan import Plan, make_plan
from flexarm.sweep.runner import SweepResult, run_sweep
from flexarm.sweep.spec import SweepSpec, load_spec, parse_spec

__all__ = [
    "CallableEvaluator",
    "CommandEvaluator",
    "Plan",
    "Point",
    "SweepResult",
    "SweepSpec",
    "load_spec",
    "make_plan",
    "parse_spec",
    "run_command",
    "run_sweep",
]
