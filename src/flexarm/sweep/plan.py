"""From a spec to the list of points to run, checked before anything runs.

Every name is resolved here, in the client: a description path against the robot
description (:func:`flexarm.robot.paths.get_value`), ``options.NAME`` and the spec's
``options`` against the command's parser, ``seed`` against the command's ``--seed``; then
each point's command line is parsed as the command would parse it. Any problem is one
:class:`~flexarm.errors.FlexarmError` naming the field, so a spec error costs no run.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from flexarm.errors import FlexarmError
from flexarm.sweep.evaluate import CallableEvaluator, CommandEvaluator, Job
from flexarm.sweep.sampling import Parameter, sample_points
from flexarm.sweep.spec import SweepSpec
from flexarm.sweep.store import point_key


@dataclass(frozen=True)
class Plan:
    """A checked sweep: its parameters, the base robot description, the fixed options
    (by dest), the points and their keys (duplicates merged, first kept)."""

    spec: SweepSpec
    evaluator: Any
    parameters: tuple[Parameter, ...]
    robot: Any  # RobotDescription or None
    robot_label: str | None
    options: dict[str, Any]
    points: tuple[dict[str, Any], ...]
    keys: tuple[str, ...]
    duplicates: int

    @property
    def names(self) -> list[str]:
        return [p.name for p in self.parameters]

    def jobs(self, files_dir: Path | None, run_id: str) -> list[Job]:
        """One :class:`Job` per point, in point order."""
        out = []
        for i, (key, values) in enumerate(zip(self.keys, self.points)):
            desc = {p.name: values[p.name] for p in self.parameters
                    if p.target == "description"}
            opts = dict(self.options)
            seed = opts.get("seed")
            for p in self.parameters:
                if p.target == "option":
                    opts[p.dest] = values[p.name]
                elif p.target == "seed":
                    seed = values[p.name]
                    if isinstance(self.evaluator, CommandEvaluator):
                        opts["seed"] = seed
            files = str(files_dir / key) if files_dir is not None else None
            out.append(Job(key, i, dict(values), desc, opts, seed, files, run_id))
        return out


def _load_robot(name: str, base_dir: Path | None):
    from flexarm.robot import PRESETS, load_robot

    if name in PRESETS:
        return load_robot(name), name
    path = Path(name).expanduser()
    if not path.is_absolute() and base_dir is not None:
        path = base_dir / path
    try:
        return load_robot(path), str(path)
    except FlexarmError as exc:
        raise FlexarmError(f"robot: {exc}") from None


def _fingerprint(robot) -> str | None:
    if robot is None:
        return None
    text = json.dumps(robot.model_dump(mode="json"), sort_keys=True)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _resolve(spec: SweepSpec, evaluator, robot) -> tuple[list[Parameter], dict[str, Any]]:
    from flexarm.robot.paths import get_value
    from flexarm.sweep.command import check_value

    cmd = evaluator.command if isinstance(evaluator, CommandEvaluator) else None
    options: dict[str, Any] = {}
    for name, value in spec.options.items():
        where = f"options.{name}"
        if cmd is not None:
            opt = cmd.option(name, where)
            check_value(opt, value, where)
            dest = opt.dest
        else:
            dest = name
        if dest in options:
            raise FlexarmError(f"{where}: given twice (as {dest})")
        options[dest] = value
    params: list[Parameter] = []
    targets: dict[tuple[str, str], str] = {}
    for name, ps in spec.parameters.items():
        where = f"parameters.{name}"
        form_numeric = ps.values is None
        if name == "seed" or (name.startswith("options.") and name[8:].replace("-", "_")
                              == "seed"):
            if cmd is not None and not cmd.takes("seed"):
                raise FlexarmError(f"{where}: '{cmd.label}' has no --seed")
            opt = cmd.options["seed"] if cmd is not None else None
            p = Parameter(name, "seed", "seed", ps,
                          nominal=opt.default if opt is not None else None,
                          integer=True)
        elif name.startswith("options."):
            if cmd is not None:
                opt = cmd.option(name[8:], where)
                if form_numeric and not opt.numeric:
                    raise FlexarmError(f"{where}: --{opt.dest} takes "
                                       f"{'a switch' if opt.kind in ('true', 'false') else 'text'}"
                                       "; give values")
                nominal = opt.default if isinstance(opt.default, (int, float)) and not \
                    isinstance(opt.default, bool) else None
                p = Parameter(name, "option", opt.dest, ps, nominal, integer=opt.integer)
            else:
                p = Parameter(name, "option", name[8:], ps)
        elif robot is not None:
            try:
                nominal = get_value(robot, name)
            except FlexarmError as exc:
                raise FlexarmError(f"{where}: not options.NAME, seed or a description path "
                                   f"of the robot: {exc}") from None
            p = Parameter(name, "description", name, ps, nominal)
        elif cmd is not None:
            raise FlexarmError(f"{where}: '{cmd.label}' takes no robot description, so "
                               "only options.NAME and seed can be swept")
        else:
            p = Parameter(name, "value", name, ps)
        if (p.target, p.dest) in targets or (p.target == "option" and p.dest in options) or \
                (p.target == "seed" and "seed" in options):
            raise FlexarmError(f"{where}: sets the same value as "
                               f"{targets.get((p.target, p.dest), 'options')}")
        targets[(p.target, p.dest)] = where
        params.append(p)
    return params, options


def make_plan(spec: SweepSpec, base_dir: Path | None = None, evaluate=None) -> Plan:
    """Resolve and check ``spec``; ``evaluate`` (a callable of a
    :class:`~flexarm.sweep.evaluate.Point`) replaces the spec's ``run``."""
    from flexarm.sweep.command import build_argv, check_value, parse_argv

    if evaluate is not None and spec.run is not None:
        raise FlexarmError("run: give the spec's run or an evaluate callable, not both")
    if evaluate is None and spec.run is None:
        raise FlexarmError("run: missing (the flexarm command to sweep, e.g. 'experiment ik')")
    robot_name = spec.robot
    if evaluate is None:
        evaluator = CommandEvaluator(spec.run)
        cmd = evaluator.command
        if robot_name is not None and not cmd.takes("robot"):
            raise FlexarmError(f"robot: '{cmd.label}' takes no --robot")
        if robot_name is None and cmd.takes("robot"):
            robot_name = cmd.options["robot"].default
    else:
        evaluator = evaluate if hasattr(evaluate, "identity") else CallableEvaluator(evaluate)
    robot, label = _load_robot(robot_name, base_dir) if robot_name else (None, None)
    if isinstance(evaluator, CommandEvaluator):
        evaluator.robot = label
    params, options = _resolve(spec, evaluator, robot)
    s = spec.samples
    points = sample_points(params, s.kind, s.n, s.seed, tuple(s.for_each))
    context = {**evaluator.identity(), "robot": _fingerprint(robot), "options": options}
    keys, kept, seen = [], [], set()
    for pt in points:
        k = point_key(context, pt)
        if k not in seen:
            seen.add(k)
            keys.append(k)
            kept.append(pt)
    plan = Plan(spec, evaluator, tuple(params), robot, label, options, tuple(kept),
                tuple(keys), len(points) - len(kept))
    if isinstance(evaluator, CommandEvaluator):
        cmd = evaluator.command
        by_name = {p.name: p for p in params}
        checked: set[str] = set()
        for job in plan.jobs(None, ""):
            for name, v in job.values.items():
                p = by_name[name]
                if p.target in ("option", "seed") and (name, repr(v)) not in checked:
                    check_value(cmd.options[p.dest], v, f"parameters.{name}")
                    checked.add((name, repr(v)))
            try:
                parse_argv(build_argv(cmd, job.options, robot="ROBOT", out="OUT"))
            except FlexarmError as exc:
                raise FlexarmError(f"point {job.index} ({_short(job.values)}): {exc}") from None
    return plan


def _short(values: dict[str, Any]) -> str:
    return ", ".join(f"{k}={v}" for k, v in values.items())
