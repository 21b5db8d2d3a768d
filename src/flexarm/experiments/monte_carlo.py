"""Paper findings over seeds and a spread of the calibrated parameters (issue 11, section 3).

A finding of the paper is judged by how often it holds, not by one run: each experiment
(:data:`PAPER_EXPERIMENTS`) runs at :data:`DRAWS` points drawn from a Latin hypercube
(fixed :data:`SAMPLING_SEED`) over

- every calibrated free parameter of the description (:func:`calibrated_free_paths`),
  uniform in nominal (1 +- :data:`SPREAD`), and
- the noise seed, a uniform choice among :data:`SEEDS` (the hypercube's strata give each
  seed the same number of draws when ``draws`` is a multiple of their count),

through the sweep engine (:func:`flexarm.sweep.run_sweep`, one point per draw and
experiment, ``for_each: [options.experiment]``). :func:`flexarm.experiments.findings.aggregate`
turns the runs' findings into held fractions and verdicts (reproduced from 80 % of the
runs, partly from 50 %). A run that fails (an exception or a user error of the experiment,
e.g. unreachable tip targets) is a run in which none of that experiment's findings held.

Everything a draw changes is run again at the draw: the inverse's identification, too,
since the paper identified its model on the arm it then controlled. The inverse's
quantisation rerun (:attr:`~flexarm.experiments.inverse.InverseConfig.quantisation_check`)
is skipped in the draws: it adds text to a finding, never a verdict.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from flexarm.errors import FlexarmError
from flexarm.experiments.findings import Finding, aggregate

PAPER_EXPERIMENTS = ("ik", "dsfb", "inverse")
"""The experiments whose findings are the paper's (sections 3-5)."""
SEEDS = (0, 1, 2, 3, 4)
"""Noise seeds of the Monte Carlo runs."""
SPREAD = 0.10
"""Relative half-width of the uniform spread of each free parameter about its value."""
DRAWS = 20
"""Draws of a full reproduction (each run by every paper experiment)."""
QUICK_DRAWS = 2
"""Draws of ``--quick`` (held fractions then come in halves: a first look, inside the
minute ``--quick`` has)."""
SAMPLING_SEED = 11
"""Seed of the Latin hypercube (fixed: the same draws on every machine)."""
SAMPLING_KIND = "latin-hypercube"
DRAW_OPTIONS: dict[str, dict[str, Any]] = {"inverse": {"quantisation_check": False}}
"""Configuration fields set in every draw of an experiment (see the module notes)."""

CANDIDATE_PATHS = ("joints[2].hub.mass", "joints[2].link.payload.mass",
                   "joints[1].link.section.width")
"""The free parameters of the one gifu-3dof calibration (issue 11, section 2;
docs/robot-description.md, "gifu-3dof calibration": joint 3's motor mass, the tip weight,
link 1's section width), the ones the paper leaves open and the calibration set."""


def calibrated_free_paths(desc) -> tuple[str, ...]:
    """The description paths the Monte Carlo spreads: those of :data:`CANDIDATE_PATHS`
    that ``desc`` (a :class:`~flexarm.robot.RobotDescription`) has with a non-zero value
    (a spread about 0 is empty). The one place to change when the calibration's free set
    changes."""
    from flexarm.robot.paths import get_value

    out = []
    for p in CANDIDATE_PATHS:
        try:
            v = get_value(desc, p)
        except FlexarmError:
            continue
        if math.isfinite(v) and v != 0.0:
            out.append(p)
    return tuple(out)


@dataclass(frozen=True)
class MonteCarloConfig:
    """What a Monte Carlo of the paper findings runs.

    Attributes
    ----------
    experiments : names in :mod:`flexarm.experiments.registry` (default the paper's).
    draws : Latin-hypercube draws (>= 1); each experiment runs once per draw.
    seeds : noise seeds the draws choose among.
    spread : relative half-width of the uniform spread of each free parameter (0 < s < 1).
    sampling_seed : seed of the hypercube.
    quick : the experiments' short runs.
    paths : the free parameters (None: :func:`calibrated_free_paths` of the robot).
    options : extra configuration fields per experiment, ``((name, ((field, value), ...)),
        ...)`` on top of :data:`DRAW_OPTIONS` (e.g. a shorter ``periods`` in tests).
    """

    experiments: tuple[str, ...] = PAPER_EXPERIMENTS
    draws: int = DRAWS
    seeds: tuple[int, ...] = SEEDS
    spread: float = SPREAD
    sampling_seed: int = SAMPLING_SEED
    quick: bool = False
    paths: tuple[str, ...] | None = None
    options: tuple[tuple[str, tuple[tuple[str, Any], ...]], ...] = ()

    def __post_init__(self) -> None:
        from flexarm.experiments import registry

        if int(self.draws) < 1:
            raise FlexarmError(f"draws must be >= 1, got {self.draws}")
        if not 0.0 < float(self.spread) < 1.0:
            raise FlexarmError(f"spread must lie in (0, 1), got {self.spread!r}")
        if not self.seeds:
            raise FlexarmError("seeds: give at least one seed")
        if not self.experiments:
            raise FlexarmError("experiments: give at least one experiment")
        for name in self.experiments:
            if not registry.get(name).needs_robot:
                raise FlexarmError(f"experiment {name!r} runs on its own model: its findings "
                                   "are deterministic, there is nothing to spread")

    def experiment_options(self, name: str) -> dict[str, Any]:
        """The configuration fields set in every draw of experiment ``name``."""
        return DRAW_OPTIONS.get(name, {}) | dict(dict(self.options).get(name, ()))


def sweep_spec(config: MonteCarloConfig, robot: str | Path, paths) -> dict:
    """The :func:`flexarm.sweep.run_sweep` spec of the Monte Carlo: ``robot`` (preset or
    file), the ``paths`` spread, the seed drawn, every draw run by each experiment."""
    params: dict[str, Any] = {p: {"spread": float(config.spread)} for p in paths}
    params["seed"] = {"values": [int(s) for s in config.seeds]}
    params["options.experiment"] = {"values": list(config.experiments)}
    return {"robot": str(robot), "parameters": params, "metrics": ["held"],
            "samples": {"kind": SAMPLING_KIND, "n": int(config.draws),
                        "seed": int(config.sampling_seed),
                        "for_each": ["options.experiment"]}}


def finding_record(f: Finding) -> dict[str, Any]:
    """A finding as the JSON a sweep point returns (every field, for :func:`aggregate`)."""
    return asdict(f)


def _finding(d: dict[str, Any]) -> Finding:
    return Finding(**d)


class FindingsEvaluator:
    """The sweep evaluator of the Monte Carlo: runs ``point.options["experiment"]`` on the
    point's description (the drawn parameter values applied) at the point's seed and
    returns ``{"experiment", "cpu_s", "held": [0/1 per finding], "findings": [...]}``
    (``cpu_s``: the run's processor time [s]); an experiment that raises becomes
    ``{"experiment", "cpu_s", "error"}`` (a run that held nothing).
    """

    def __init__(self, config: MonteCarloConfig):
        self.config = config

    def identity(self) -> dict:
        c = self.config
        return {"callable": "flexarm.experiments.monte_carlo.FindingsEvaluator",
                "quick": c.quick, "options": repr(c.options)}

    def warm(self, robot: Any = None) -> dict:
        from flexarm.sweep.evaluate import warm_kernels

        t0 = time.perf_counter()
        import matplotlib

        matplotlib.use("Agg")
        from flexarm.experiments import registry

        for name in self.config.experiments:
            registry.config_class(registry.get(name))
        return warm_kernels(robot) | {"import_s": time.perf_counter() - t0}

    def __call__(self, point) -> dict:
        from flexarm.experiments import registry

        name = point.options["experiment"]
        info = registry.get(name)
        cpu0 = time.process_time()
        try:
            cfg = registry.make_config(info, robot=point.robot, seed=int(point.seed),
                                       quick=self.config.quick,
                                       **self.config.experiment_options(name))
            result = registry.run(info, cfg, out=None)
        except Exception as exc:  # noqa: BLE001 - a failed run is data: it held nothing
            text = str(exc).strip().splitlines()
            return {"result": {"experiment": name, "cpu_s": time.process_time() - cpu0,
                               "error": f"{type(exc).__name__}: {text[0] if text else ''}"}}
        return {"result": {"experiment": name, "cpu_s": time.process_time() - cpu0,
                           "held": [int(f.holds) for f in result.findings],
                           "findings": [finding_record(f) for f in result.findings]}}


@dataclass
class MonteCarloResult:
    """The Monte Carlo's outcome: per experiment the aggregated findings (held fraction,
    verdict, median and range of the values), the per-run findings, the design
    (``design``: paths with their nominal values, spread, seeds, draws, sampling) and the
    failed runs."""

    findings: dict[str, list[Finding]]
    runs: dict[str, list[list[Finding]]]
    design: dict[str, Any]
    failures: list[dict[str, Any]] = field(default_factory=list)
    wall_s: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """The JSON form for ``metrics.json`` (``"monte_carlo"``)."""
        return {**self.design, "wall_s": self.wall_s,
                "runs": {k: len(v) for k, v in self.runs.items()},
                "failures": self.failures,
                "findings": {k: [f.to_dict() for f in v] for k, v in self.findings.items()}}


def _failed_run(template: list[Finding], error: str) -> list[Finding]:
    return [Finding(claim=f.claim, where=f.where, ours="run failed", verdict="not",
                    key=f.key or f.claim, unit=f.unit, reason=f"run failed: {error}")
            for f in template]


def collect(records, experiments) -> tuple[dict[str, list[list[Finding]]], list[dict]]:
    """Per experiment the findings of each run, in point order, from the sweep's
    ``records``; a failed run is one ``not`` per finding the other runs report (reason:
    its error). Returns (runs, failures)."""
    ok: dict[str, list[tuple[int, list[Finding]]]] = {e: [] for e in experiments}
    bad: dict[str, list[tuple[int, str]]] = {e: [] for e in experiments}
    failures = []
    for rec in sorted(records, key=lambda r: r["index"]):
        res = rec.get("result") or {}
        name = res.get("experiment") or rec["values"].get("options.experiment")
        err = rec.get("error") if rec.get("status") != "ok" else res.get("error")
        if err:
            bad[name].append((rec["index"], err))
            failures.append({"experiment": name, "values": rec["values"], "error": err})
        else:
            ok[name].append((rec["index"], [_finding(d) for d in res["findings"]]))
    runs = {}
    for name in experiments:
        template = ok[name][0][1] if ok[name] else []
        merged = ok[name] + [(i, _failed_run(template, e)) for i, e in bad[name]]
        runs[name] = [fs for _, fs in sorted(merged, key=lambda t: t[0])]
    return runs, failures


def run_monte_carlo(config: MonteCarloConfig | None = None, robot: str | Path = "gifu-3dof",
                    out: str | Path | None = None, *, client=None,
                    workers: int | None = None, progress: bool = False,
                    console=None) -> MonteCarloResult:
    """Run the Monte Carlo of ``config`` on ``robot`` (a preset name or a description
    file) through :func:`flexarm.sweep.run_sweep` (records and ``results.parquet`` in
    ``out``, a temporary folder when None; a Dask ``client`` or a local cluster of
    ``workers``) and aggregate each experiment's findings (:func:`aggregate`)."""
    from flexarm.robot import load_robot
    from flexarm.robot.paths import get_value
    from flexarm.sweep import run_sweep

    config = MonteCarloConfig() if config is None else config
    desc = load_robot(robot)
    paths = tuple(config.paths) if config.paths is not None else calibrated_free_paths(desc)
    if not paths:
        raise FlexarmError(f"robot {robot}: none of the calibrated free parameters "
                           f"({', '.join(CANDIDATE_PATHS)}) has a non-zero value to spread")
    spec = sweep_spec(config, robot, paths)
    t0 = time.perf_counter()
    res = run_sweep(spec, out=out, client=client, workers=workers,
                    evaluate=FindingsEvaluator(config), progress=progress, console=console,
                    report=False)
    runs, failures = collect(res.records, config.experiments)
    findings = {name: aggregate(rs) for name, rs in runs.items()}
    seeds_used = sorted({int(r["values"]["seed"]) for r in res.records})
    design = {"draws": int(config.draws), "seeds": [int(s) for s in config.seeds],
              "seeds_drawn": seeds_used, "spread": float(config.spread),
              "sampling": {"kind": SAMPLING_KIND, "seed": int(config.sampling_seed)},
              "quick": bool(config.quick),
              "parameters": {p: get_value(desc, p) for p in paths},
              "draw_options": {e: config.experiment_options(e) for e in config.experiments},
              "experiments": list(config.experiments)}
    design["cpu_s"] = {e: float(sum((r.get("result") or {}).get("cpu_s", 0.0)
                                    for r in res.records
                                    if r["values"].get("options.experiment") == e))
                       for e in config.experiments}
    return MonteCarloResult(findings, runs, design, failures, time.perf_counter() - t0)
