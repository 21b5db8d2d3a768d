"""Addressing the numeric fields of a robot description by path.

A path names one number of a description the way the YAML file nests it:
``joints[1].link.section.height``, ``joints[2].link.payload.mass``,
``joints[0].hub.inertia[2]``, ``joints[1].motor.velocity_gain``, ``home[0]``.
Keys are separated by dots, list and vector entries are selected by ``[index]`` (0-based,
as in the YAML list). ``[*]`` selects every entry of a list: ``joints[*].motor.coulomb`` is
the same number on each joint (read only where all entries agree; set on all of them).
``flexarm calibrate --free`` and ``flexarm sweep`` parameters use this addressing.

Two conveniences keep a changed description consistent:

- a named material (``material: SUS304``) addressed by ``...link.material.E`` (``G``,
  ``rho``) is replaced by its values (``{E, G, rho}``) before the one entry is changed;
- changing ``joints[i].link.length`` also changes ``joints[i].dh.a`` when that is given
  (the schema requires the two to agree).

Every bad path raises one :class:`~flexarm.errors.FlexarmError` naming the path and the
reason; a value the schema rejects raises the schema's message for that field.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from flexarm.errors import FlexarmError
from flexarm.robot.description import RobotDescription, parse_robot
from flexarm.robot.materials import MATERIALS

_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_TOKEN = re.compile(r"\.([A-Za-z_][A-Za-z0-9_]*)|\[(\d+|\*)\]")
ALL = "*"  # the key of ``[*]``: every entry of a list

Key = str | int


def parse_path(path: str) -> tuple[Key, ...]:
    """Split ``path`` into keys (str) and list indices (int).

    >>> parse_path("joints[1].link.section.height")
    ('joints', 1, 'link', 'section', 'height')
    """
    if not isinstance(path, str) or not path.strip():
        raise FlexarmError("a description path must be a non-empty string such as "
                           "joints[1].link.section.height")
    text = path.strip()
    bad = FlexarmError(f"{path}: not a description path (expected a field name, then names "
                       f"joined by '.' and [index], e.g. joints[1].link.section.height)")
    first = _NAME.match(text)
    if first is None:
        raise bad
    keys: list[Key] = [first.group(0)]
    pos = first.end()
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None:
            raise bad
        if m.group(1) is not None:
            keys.append(m.group(1))
        else:
            keys.append(ALL if m.group(2) == ALL else int(m.group(2)))
        pos = m.end()
    return tuple(keys)


def format_path(keys: tuple[Key, ...]) -> str:
    """Inverse of :func:`parse_path`."""
    out = ""
    for k in keys:
        out += f"[{k}]" if isinstance(k, int) or k == ALL else (f".{k}" if out else k)
    return out


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _walk(tree: Any, keys: tuple[Key, ...], path: str) -> Any:
    node = tree
    for depth, k in enumerate(keys):
        here = format_path(keys[:depth]) or "the description"
        if isinstance(k, int):
            if not isinstance(node, list):
                raise FlexarmError(f"{path}: {here} is not a list; it cannot take [{k}]")
            if k >= len(node):
                raise FlexarmError(f"{path}: index [{k}] out of range ({here} has "
                                   f"{len(node)} entries)")
            node = node[k]
        else:
            if not isinstance(node, dict):
                what = "a list (select an entry with [index])" if isinstance(node, list) else (
                    f"a value ({node!r})")
                raise FlexarmError(f"{path}: {here} is {what}; it has no field {k!r}")
            if k not in node:
                fields = ", ".join(sorted(node))
                raise FlexarmError(f"{path}: {here} has no field {k!r} (fields: {fields})")
            node = node[k]
            if node is None:
                raise FlexarmError(f"{path}: {format_path(keys[: depth + 1])} is not given "
                                   f"in this description")
    return node


def _concrete(tree: Any, keys: tuple[Key, ...], path: str) -> list[tuple[Key, ...]]:
    """The paths without ``[*]`` that ``keys`` stands for (each ``[*]`` expanded over its
    list)."""
    if ALL not in keys:
        return [keys]
    i = keys.index(ALL)
    node = _walk(tree, keys[:i], path)
    if not isinstance(node, list):
        here = format_path(keys[:i]) or "the description"
        raise FlexarmError(f"{path}: {here} is not a list; it cannot take [*]")
    return [c for j in range(len(node))
            for c in _concrete(tree, (*keys[:i], j, *keys[i + 1:]), path)]


def _tree(desc: RobotDescription) -> dict[str, Any]:
    return desc.model_dump(mode="json")


def _expand_material(tree: dict[str, Any], keys: tuple[Key, ...]) -> None:
    """Replace a named material by its values when a path goes into it."""
    for i, k in enumerate(keys[:-1]):
        if k != "material":
            continue
        parent = _walk(tree, keys[:i], format_path(keys))
        name = parent.get("material") if isinstance(parent, dict) else None
        if isinstance(name, str) and name.lower() in MATERIALS:
            m = MATERIALS[name.lower()]
            parent["material"] = {"E": m.E, "G": m.G, "rho": m.rho}


def get_value(desc: RobotDescription, path: str) -> float:
    """The number at ``path`` in ``desc`` (a named material's E, G, rho included).

    Raises :class:`FlexarmError` for an unknown path or a field that is not a number.
    """
    tree = _tree(desc)
    found = []
    for keys in _concrete(tree, parse_path(path), path):
        _expand_material(tree, keys)
        value = _walk(tree, keys, path)
        if not _is_number(value):
            kind = "a list or vector (select an entry with [index])" if isinstance(value, list) \
                else "a group of fields" if isinstance(value, dict) \
                else f"not a number ({value!r})"
            raise FlexarmError(f"{format_path(keys)}: is {kind}")
        found.append(float(value))
    if any(v != found[0] for v in found):
        raise FlexarmError(f"{path}: the entries differ ({', '.join(f'{v:g}' for v in found)}); "
                           "a [*] path has one value only where they agree")
    return found[0]


def with_values(desc: RobotDescription, values: Mapping[str, float],
                source: str = "robot description") -> RobotDescription:
    """A copy of ``desc`` with the number at each path of ``values`` replaced.

    The result is validated by the schema (:func:`~flexarm.robot.parse_robot`), so a value
    the schema rejects (a negative length, a damping ratio of 1) raises its message.
    """
    tree = _tree(desc)
    for path, value in values.items():
        for keys in _concrete(tree, parse_path(path), path):
            _set(tree, keys, format_path(keys), value, desc)
    return parse_robot(tree, source)


def _set(tree: dict[str, Any], keys: tuple[Key, ...], path: str, value: Any,
         desc: RobotDescription) -> None:
    """Replace the number at the concrete path ``keys`` of ``tree`` (see :func:`with_values`)."""
    _expand_material(tree, keys)
    old = _walk(tree, keys, path)
    if not _is_number(old):
        get_value(desc, path)  # raises the message naming what is there instead
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise FlexarmError(f"{path}: the new value must be a number, got {value!r}") \
            from None
    if not math.isfinite(v):
        raise FlexarmError(f"{path}: the new value must be finite, got {value!r}")
    parent = _walk(tree, keys[:-1], path) if len(keys) > 1 else tree
    parent[keys[-1]] = int(v) if isinstance(old, int) and v.is_integer() else v
    if len(keys) == 4 and keys[0] == "joints" and keys[2:] == ("link", "length"):
        dh = tree["joints"][keys[1]].get("dh")
        if isinstance(dh, dict) and dh.get("a") is not None:
            dh["a"] = v


def numeric_paths(desc: RobotDescription) -> list[str]:
    """Every path of ``desc`` that holds a number, in file order (named materials are
    listed as ``material.E``, ``material.G``, ``material.rho``)."""
    tree = _tree(desc)
    out: list[str] = []

    def visit(node: Any, keys: tuple[Key, ...]) -> None:
        if _is_number(node):
            out.append(format_path(keys))
        elif isinstance(node, dict):
            for k, v in node.items():
                if k == "material" and isinstance(v, str) and v.lower() in MATERIALS:
                    for f in ("E", "G", "rho"):
                        out.append(format_path((*keys, "material", f)))
                else:
                    visit(v, (*keys, k))
        elif isinstance(node, list):
            for i, v in enumerate(node):
                visit(v, (*keys, i))

    visit(tree, ())
    return out


def to_yaml(desc: RobotDescription) -> str:
    """The description as YAML text in the schema of ``docs/robot-description.md``
    (loadable by every command; fields left unset are omitted)."""
    tree = desc.model_dump(mode="json", exclude_none=True)
    dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
    return yaml.dump(tree, Dumper=dumper, sort_keys=False, default_flow_style=None, width=100)


def save_robot(desc: RobotDescription, path: str | os.PathLike[str],
               header: str = "") -> Path:
    """Write ``desc`` as a YAML description file atomically; ``header`` lines become
    ``#`` comments at the top."""
    from flexarm.io import write_text

    lines = "".join(f"# {line}\n" for line in header.splitlines()) if header else ""
    return write_text(path, lines + to_yaml(desc))
