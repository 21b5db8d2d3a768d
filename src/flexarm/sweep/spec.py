"""The sweep specification (SPEC.yaml): what to run, which parameters, how to sample them.

.. code-block:: yaml

    robot: gifu-3dof                  # preset name or description file
    run: experiment ik                # a flexarm command that prints --json
    options: {quick: true}            # that command's options (argparse dest or flag name)
    parameters:                       # description paths, options.NAME, or seed
      joints[2].link.payload.mass: {values: [0.3, 0.6, 0.9]}
      options.kp: {range: [2.0, 4.0], num: 5}
      seed: {values: [0, 1, 2]}
    samples: {kind: grid}             # or {kind: random, n: 200, seed: 1}
                                      # or {kind: latin-hypercube, n: 200, seed: 1}
    metrics: [rms_error_m, tip_peak_3hz_m.x]   # default: every scalar leaf of the JSON

A parameter is one of

- ``{values: [v1, v2, ...]}`` — the listed values (grid), or a uniform choice among them
  (random kinds);
- ``{range: [lo, hi], num: n}`` — ``n`` evenly spaced values, ends included (grid);
  ``{range: [lo, hi]}`` — uniform on [lo, hi] (random kinds);
- ``{spread: s, num: n}`` / ``{spread: s}`` — the same with ``range`` = nominal (1 - s,
  1 + s): the nominal is the description's value or the option's default;
- ``{distribution: normal, mean: m, std: sd, clip: [lo, hi]}`` — a normal draw clipped to
  [lo, hi] (random kinds; ``mean`` defaults to the nominal, ``spread: s`` instead of ``std``
  means ``std = s |nominal|``);
- ``{distribution: uniform, range: [lo, hi]}`` — as ``range`` alone.

``samples.for_each`` lists parameters (given by ``values`` or ``range`` + ``num``) that every
random draw is run for: ``{kind: random, n: 20, seed: 1, for_each: [seed]}`` with
``seed: {values: [0, 1, 2, 3, 4]}`` gives 100 runs, the 20 draws at each of 5 seeds.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from flexarm.errors import FlexarmError, validation_message

Scalar = bool | int | float | str


class ParameterSpec(BaseModel):
    """How one parameter varies (see the module docstring for the forms)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    values: list[Scalar] | None = Field(default=None, min_length=1)
    range: tuple[float, float] | None = None
    num: int | None = Field(default=None, ge=2)
    spread: float | None = Field(default=None, gt=0)
    distribution: Literal["uniform", "normal"] | None = None
    mean: float | None = None
    std: float | None = Field(default=None, gt=0)
    clip: tuple[float, float] | None = None

    @field_validator("range", "clip")
    @classmethod
    def _interval(cls, v):
        if v is not None:
            lo, hi = v
            if not (math.isfinite(lo) and math.isfinite(hi)):
                raise ValueError(f"must be finite numbers, got [{lo:g}, {hi:g}]")
            if not lo < hi:
                raise ValueError(f"needs low < high, got [{lo:g}, {hi:g}]")
        return v

    @field_validator("values")
    @classmethod
    def _finite(cls, v):
        for x in v or ():
            if isinstance(x, float) and not math.isfinite(x):
                raise ValueError(f"values must be finite, got {x!r}")
        return v

    def check_form(self, name: str, kind: str, gridded: bool) -> None:
        """Raise :class:`FlexarmError` unless the fields make one form valid for ``kind``
        (``gridded``: the parameter is enumerated, by a grid or ``for_each``)."""
        given = [f for f in ("values", "range", "spread") if getattr(self, f) is not None]
        normal = self.distribution == "normal"
        if normal:
            if self.values is not None or self.range is not None:
                raise FlexarmError(f"parameters.{name}: a normal distribution takes mean, std "
                                   "(or spread) and clip, not values or range")
            if (self.std is None) == (self.spread is None):
                raise FlexarmError(f"parameters.{name}: a normal distribution needs std or "
                                   "spread (one of them)")
            if gridded:
                raise FlexarmError(f"parameters.{name}: a distribution cannot be enumerated "
                                   f"by {'a grid' if kind == 'grid' else 'for_each'}; give "
                                   "values or range + num")
            return
        for f in ("mean", "std", "clip"):
            if getattr(self, f) is not None:
                raise FlexarmError(f"parameters.{name}: {f} applies to "
                                   "distribution: normal only")
        if len(given) != 1:
            raise FlexarmError(f"parameters.{name}: give exactly one of values, range or "
                               f"spread (got {', '.join(given) or 'none'})")
        if self.values is not None:
            if self.num is not None or self.distribution is not None:
                raise FlexarmError(f"parameters.{name}: values takes no num or distribution")
            return
        if gridded and self.num is None:
            raise FlexarmError(f"parameters.{name}: {given[0]} needs num (how many evenly "
                               f"spaced values) to be enumerated")
        if not gridded and self.num is not None:
            raise FlexarmError(f"parameters.{name}: num applies to grid sampling and "
                               f"for_each; {kind} sampling draws from the {given[0]}")


class SamplesSpec(BaseModel):
    """How the points are formed from the parameters."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    kind: Literal["grid", "random", "latin-hypercube"] = "grid"
    n: int | None = Field(default=None, ge=1, le=1_000_000)
    seed: int = Field(default=0, ge=0)
    for_each: list[str] = Field(default_factory=list)


class SweepSpec(BaseModel):
    """A parsed and schema-checked SPEC.yaml (names are checked by
    :func:`flexarm.sweep.plan.make_plan` against the robot and the command)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    robot: str | None = None
    run: str | None = None
    options: dict[str, Any] = Field(default_factory=dict)
    parameters: dict[str, ParameterSpec] = Field(min_length=1)
    samples: SamplesSpec = SamplesSpec()
    metrics: list[str] | None = None
    keep_files: bool = False

    def check(self) -> None:
        """Cross-field rules pydantic cannot state per field."""
        s = self.samples
        if s.kind == "grid":
            if s.n is not None:
                raise FlexarmError("samples.n applies to random and latin-hypercube sampling; "
                                   "a grid's size is the product of the parameters' counts")
            if s.for_each:
                raise FlexarmError("samples.for_each applies to random and latin-hypercube "
                                   "sampling (a grid already enumerates every parameter)")
        elif s.n is None:
            raise FlexarmError(f"samples.n: {s.kind} sampling needs the number of draws n")
        for name in s.for_each:
            if name not in self.parameters:
                raise FlexarmError(f"samples.for_each: {name!r} is not one of the parameters")
        if s.kind != "grid" and len(s.for_each) == len(self.parameters):
            raise FlexarmError("samples.for_each lists every parameter: nothing is left to "
                               "draw (use kind: grid)")
        for name, p in self.parameters.items():
            p.check_form(name, s.kind, s.kind == "grid" or name in s.for_each)
        if self.metrics is not None:
            for m in self.metrics:
                if not isinstance(m, str) or not m.strip():
                    raise FlexarmError("metrics must be dotted paths such as rms_error_m or "
                                       "tip_peak_3hz_m.x")


def _first_error(exc: ValidationError) -> str:
    """One line for pydantic's first problem (:func:`flexarm.errors.validation_message`)."""
    return validation_message(exc.errors())


def parse_spec(data: Any, source: str = "sweep spec") -> SweepSpec:
    """Validate a spec mapping; one :class:`FlexarmError` line naming the field on error."""
    if isinstance(data, SweepSpec):
        data.check()
        return data
    if not isinstance(data, dict):
        raise FlexarmError(f"{source}: expected a mapping with robot, run, parameters, ... "
                           f"got {type(data).__name__}")
    try:
        spec = SweepSpec.model_validate(data)
    except ValidationError as exc:
        raise FlexarmError(f"{source}: {_first_error(exc)}") from None
    try:
        spec.check()
    except FlexarmError as exc:
        raise FlexarmError(f"{source}: {exc}") from None
    return spec


def load_spec(spec: str | os.PathLike[str] | dict | SweepSpec) -> tuple[SweepSpec, Path | None]:
    """(spec, folder its relative robot path is resolved from) from a YAML file, a mapping
    or a :class:`SweepSpec`."""
    if isinstance(spec, (SweepSpec, dict)):
        return parse_spec(spec), None
    path = Path(spec)
    if not path.is_file():
        raise FlexarmError(f"sweep spec {str(path)!r}: file not found")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise FlexarmError(f"{path}: not valid YAML: {str(exc).splitlines()[0]}") from None
    return parse_spec(data, str(path)), path.resolve().parent
