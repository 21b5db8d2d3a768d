"""Measured modal data to calibrate against: the TARGETS file (schema and loading).

A targets file is a YAML list of *conditions* (or a mapping with a ``conditions`` list).
Each condition is one measurement set-up: a pose, how the joints are driven (``loop``) and
what was measured there::

    - name: hanging                # optional (default condition1, condition2, ...)
      pose: [1.5708, -0.0368, 1.1896]   # joint angles [rad]; or tip: [x, y, z] (3 joints)
      loop: held                   # free | held | operated
      frequencies_hz: [2.96, 7.07, null, 17.6]   # null: this model mode is not measured
      damping: [0.013]             # damping ratios, same mode order as frequencies_hz
      static_tip_deflection_m: 0.0081
      tolerance: 0.01              # default relative tolerance of this condition (1 %)

A measured value may carry its own tolerance: ``{value: 7.07, tolerance: 0.02}``.
``loop: operated`` takes ``kp`` (joint P gain, default the paper's 3 (rad/s)/rad) and
``sample_period`` [s] (null: continuous loop). Mode shapes for MAC pairing:
``shapes: {outputs: [tip], modes: [[...], [...]]}``, one vector per measured mode in the
outputs of :func:`flexarm.dynamics.linearize` (``joints``, ``tip``, ``strain``, ``delta``).

The schema is checked by pydantic; every bad field raises one
:class:`~flexarm.errors.FlexarmError` naming the condition and the field
(``targets.yaml: conditions[1].loop: ...``). What needs the robot (the number of joints, the
length of a shape vector, the tip's inverse kinematics) is checked by :func:`resolve`.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from flexarm.errors import FlexarmError, validation_message

DEFAULT_TOLERANCE = 0.01
"""Relative tolerance of a target without its own (1 %)."""
DEFAULT_KP = 3.0
"""Joint P gain of ``loop: operated`` without ``kp`` [(rad/s)/rad] (paper, section 3)."""
DEFAULT_BAND_HZ = (0.01, math.inf)
"""Model modes below 0.01 Hz are rigid-body motion (free joints), not vibration modes."""

PosFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegFloat = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Finite = Annotated[float, Field(allow_inf_nan=False)]
Tolerance = Annotated[float, Field(gt=0, lt=1, allow_inf_nan=False,
                                   description="relative tolerance, a fraction: 0.01 = 1 %")]
SHAPE_OUTPUTS = ("joints", "tip", "strain", "delta")


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Value(_Strict):
    """A measured value with its own relative tolerance."""

    value: PosFloat
    tolerance: Tolerance | None = None


Measured = PosFloat | Value | None


class Shapes(_Strict):
    """Measured mode shapes: ``outputs`` name the blocks of each vector (in this order),
    ``modes`` give one vector per measured mode (real; sign and scale are free)."""

    outputs: Annotated[list[Literal["joints", "tip", "strain", "delta"]], Field(min_length=1)]
    modes: Annotated[list[list[Finite]], Field(min_length=1)]


class Condition(_Strict):
    """One measurement set-up and what was measured there (see the module docstring)."""

    name: str | None = None
    pose: Annotated[list[Finite], Field(min_length=1)] | None = None
    tip: tuple[Finite, Finite, Finite] | None = None
    elbow: Literal["up", "down"] = "down"
    loop: Literal["free", "held", "operated"]
    kp: PosFloat | Annotated[list[PosFloat], Field(min_length=1)] | None = None
    sample_period: PosFloat | None = None
    band_hz: tuple[NonNegFloat, PosFloat] | None = None
    max_damping: Annotated[float, Field(gt=0, le=1, allow_inf_nan=False)] = 1.0
    tolerance: Tolerance = DEFAULT_TOLERANCE
    frequencies_hz: list[Measured] = []
    damping: list[Measured] = []
    static_tip_deflection_m: Measured = None
    shapes: Shapes | None = None
    pairing: Literal["order", "mac"] | None = None

    @model_validator(mode="after")
    def _consistent(self) -> Condition:
        if self.pose is not None and self.tip is not None:
            raise ValueError("give pose or tip, not both")
        if self.loop != "operated" and (self.kp is not None or self.sample_period is not None):
            raise ValueError("kp and sample_period belong to loop: operated")
        if self.band_hz is not None and not self.band_hz[0] < self.band_hz[1]:
            raise ValueError(f"band_hz must be [low, high] with low < high, got "
                             f"{list(self.band_hz)}")
        n_modes = max(len(self.frequencies_hz), len(self.damping))
        has_mode_target = any(v is not None for v in (*self.frequencies_hz, *self.damping))
        if not has_mode_target and self.static_tip_deflection_m is None:
            raise ValueError("no target: give frequencies_hz, damping or "
                             "static_tip_deflection_m")
        if self.pairing == "mac" and self.shapes is None:
            raise ValueError("pairing: mac needs shapes")
        if self.shapes is not None and len(self.shapes.modes) != n_modes:
            raise ValueError(f"shapes.modes must give one shape per measured mode "
                             f"({n_modes}), got {len(self.shapes.modes)}")
        return self


class TargetsFile(_Strict):
    """The whole file: a non-empty list of conditions with unique names."""

    conditions: Annotated[list[Condition], Field(min_length=1)]

    @model_validator(mode="after")
    def _unique_names(self) -> TargetsFile:
        names = [c.name or f"condition{i + 1}" for i, c in enumerate(self.conditions)]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"condition names must be unique, repeated: {', '.join(dup)}")
        return self


def _message(exc: ValidationError, source: str) -> str:
    """One line: the first bad field by path, the error of the union branch that fits its
    input, and the other bad fields (:func:`flexarm.errors.validation_message`)."""
    return f"{source}: {validation_message(exc.errors())}"


def parse_targets(data: Any, source: str = "targets") -> TargetsFile:
    """Validate loaded YAML (a list of conditions, or ``{conditions: [...]}``)."""
    if isinstance(data, dict) and "conditions" in data:
        tree = data
    elif isinstance(data, list):
        tree = {"conditions": data}
    else:
        raise FlexarmError(f"{source}: must be a YAML list of conditions (or a mapping with a "
                           f"'conditions' list)")
    if not tree["conditions"]:
        raise FlexarmError(f"{source}: no conditions (the list of targets is empty)")
    try:
        return TargetsFile.model_validate(tree)
    except ValidationError as exc:
        raise FlexarmError(_message(exc, source)) from None


def load_targets(spec: str | os.PathLike[str] | TargetsFile | list | dict) -> TargetsFile:
    """A :class:`TargetsFile` from a YAML path, an already-loaded list/mapping, or itself."""
    if isinstance(spec, TargetsFile):
        return spec
    if isinstance(spec, (list, dict)):
        return parse_targets(spec)
    path = Path(spec)
    if not path.is_file():
        raise FlexarmError(f"targets file {str(spec)!r} not found")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise FlexarmError(f"{path}: not valid YAML: {exc}".splitlines()[0]) from None
    return parse_targets(data, str(path))


@dataclass(frozen=True)
class Target:
    """One measured number: ``kind`` is ``"frequency"`` [Hz], ``"damping"`` [-] or
    ``"static_tip_deflection"`` [m]; ``mode`` the 0-based measured-mode index (None for
    the static sag)."""

    name: str
    condition: str
    kind: str
    mode: int | None
    measured: float
    tolerance: float


@dataclass(frozen=True)
class ResolvedCondition:
    """A condition checked against a robot: pose in joint angles, gains per joint."""

    name: str
    pose: np.ndarray
    loop: str
    kp: np.ndarray | None
    sample_period: float | None
    band_hz: tuple[float, float]
    max_damping: float
    n_modes: int
    targets: tuple[Target, ...]
    shape_outputs: tuple[str, ...]
    shapes: tuple[np.ndarray, ...] | None
    pairing: str

    @property
    def needs_static(self) -> bool:
        return any(t.kind == "static_tip_deflection" for t in self.targets)


def _value(m: Measured, tol: float) -> tuple[float, float] | None:
    if m is None:
        return None
    if isinstance(m, Value):
        return m.value, m.tolerance if m.tolerance is not None else tol
    return float(m), tol


def _tip_pose(desc, tip, elbow: str, where: str) -> np.ndarray:
    """Joint angles for a rigid tip target by the paper's IK (eq. 3.13) with the
    description's link lengths."""
    from flexarm.trajectory import arm_link_lengths, inverse_kinematics

    if desc.n_joints != 3 or desc.joints[1].link is None or desc.joints[2].link is None:
        raise FlexarmError(f"{where}.tip: needs a 3-joint arm with links on joints 2 and 3 "
                           f"like gifu-3dof; give pose (joint angles) instead")
    a1, a2 = arm_link_lengths(desc)
    try:
        return np.asarray(inverse_kinematics(np.asarray(tip, float), a1=a1, a2=a2,
                                             elbow=elbow), float)
    except FlexarmError as exc:
        raise FlexarmError(f"{where}.tip: {exc}") from None


def output_sizes(desc) -> dict[str, int]:
    """Length of each shape-output block for ``desc``: joints N, tip 3, strain 3 per link,
    delta the number of modal coordinates."""
    links = [j.link for j in desc.joints if j.link is not None]
    n_modes = sum(ln.modes.in_plane + ln.modes.out_of_plane + ln.modes.torsion for ln in links)
    return {"joints": desc.n_joints, "tip": 3, "strain": 3 * len(links), "delta": n_modes}


def resolve(targets: TargetsFile, desc, source: str = "targets",
            sizes: dict[str, int] | None = None) -> tuple[ResolvedCondition, ...]:
    """Check ``targets`` against the robot ``desc`` and resolve poses and gains.

    ``pose`` must list one angle per joint; ``tip`` is turned into joint angles once, with
    the initial description's link lengths (the pose of the measurement does not move when
    a length is calibrated). Without ``pose`` and ``tip`` the description's ``home`` pose is
    used. ``sizes`` overrides :func:`output_sizes` (e.g. from the built model).
    """
    N = desc.n_joints
    sizes = sizes or output_sizes(desc)
    out = []
    for i, c in enumerate(targets.conditions):
        name = c.name or f"condition{i + 1}"
        where = f"{source}: conditions[{i}]"
        if c.pose is not None:
            if len(c.pose) != N:
                raise FlexarmError(f"{where}.pose: must list {N} joint angles (the robot has "
                                   f"{N} joints), got {len(c.pose)}")
            pose = np.asarray(c.pose, float)
        elif c.tip is not None:
            pose = _tip_pose(desc, c.tip, c.elbow, where)
        else:
            pose = np.asarray(desc.home, float)
        kp = None
        if c.loop == "operated":
            k = DEFAULT_KP if c.kp is None else c.kp
            if isinstance(k, list):
                if len(k) != N:
                    raise FlexarmError(f"{where}.kp: must be one gain or {N} gains (one per "
                                       f"joint), got {len(k)}")
                kp = np.asarray(k, float)
            else:
                kp = np.full(N, float(k))
        tgts = []
        n_modes = max(len(c.frequencies_hz), len(c.damping))
        for k in range(n_modes):
            for kind, values, label in (("frequency", c.frequencies_hz, "f"),
                                        ("damping", c.damping, "zeta")):
                v = _value(values[k], c.tolerance) if k < len(values) else None
                if v is not None:
                    tgts.append(Target(f"{name}.{label}{k + 1}", name, kind, k, *v))
        v = _value(c.static_tip_deflection_m, c.tolerance)
        if v is not None:
            tgts.append(Target(f"{name}.static_tip_deflection", name, "static_tip_deflection",
                               None, *v))
        shapes = None
        outputs: tuple[str, ...] = ()
        if c.shapes is not None:
            outputs = tuple(c.shapes.outputs)
            n_out = sum(sizes[o] for o in outputs)
            shapes = []
            for k, s in enumerate(c.shapes.modes):
                if len(s) != n_out:
                    raise FlexarmError(f"{where}.shapes.modes[{k}]: must have {n_out} entries "
                                       f"({' + '.join(f'{o} {sizes[o]}' for o in outputs)}), "
                                       f"got {len(s)}")
                vec = np.asarray(s, float)
                if not np.any(vec):
                    raise FlexarmError(f"{where}.shapes.modes[{k}]: a mode shape cannot be "
                                       f"all zeros")
                shapes.append(vec)
            shapes = tuple(shapes)
        pairing = c.pairing or ("mac" if c.shapes is not None else "order")
        band = c.band_hz if c.band_hz is not None else DEFAULT_BAND_HZ
        out.append(ResolvedCondition(name, pose, c.loop, kp, c.sample_period,
                                     (float(band[0]), float(band[1])), c.max_damping,
                                     n_modes, tuple(tgts), outputs, shapes, pairing))
    return tuple(out)
