"""The one error type for user mistakes.

Every bad value, bad file, unreachable target or unusable data set raises
:class:`FlexarmError` (a :class:`ValueError`), whose message names the field or the
cause. The command line turns it into one line on stderr and exit code 2.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np


class FlexarmError(ValueError):
    """A user error: the message names the offending field or cause."""


def require_positive(name: str, value: float) -> float:
    """Return ``float(value)`` or raise :class:`FlexarmError` unless finite and > 0."""
    v = _as_float(name, value)
    if not v > 0.0:
        raise FlexarmError(f"{name} must be positive and finite, got {value!r}")
    return v


def require_nonnegative(name: str, value: float) -> float:
    """Return ``float(value)`` or raise :class:`FlexarmError` unless finite and >= 0."""
    v = _as_float(name, value)
    if not v >= 0.0:
        raise FlexarmError(f"{name} must be non-negative and finite, got {value!r}")
    return v


def require_finite_array(name: str, values: Iterable[float] | np.ndarray) -> np.ndarray:
    """Return ``values`` as a float array, raising :class:`FlexarmError` on NaN/inf."""
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise FlexarmError(f"{name} must be numeric: {exc}") from None
    if not np.all(np.isfinite(arr)):
        raise FlexarmError(f"{name} contains NaN or infinite values")
    return arr


def _as_float(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise FlexarmError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise FlexarmError(f"{name} must be finite, got {value!r}")
    return v


class FlexarmWarning(UserWarning):
    """A result that holds but should not be trusted without a look: a deflection beyond the
    model's small-deflection range, an input above the Nyquist frequency, an event outside
    the simulated time. The command line prints each as one ``flexarm: warning:`` line and
    lists them under ``"warnings"`` in its JSON."""


def require_int(name: str, value: int, lo: int, hi: int | None = None) -> int:
    """Return ``int(value)`` or raise :class:`FlexarmError` unless ``lo <= value <= hi``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise FlexarmError(f"{name} must be a whole number, got {value!r}")
    v = int(value)
    if v < lo or (hi is not None and v > hi):
        rng = f">= {lo}" if hi is None else f"in {lo}..{hi}"
        raise FlexarmError(f"{name} must be {rng}, got {v}")
    return v


# ------------------------------------------------------------------ schema messages
#: Parts of a pydantic error location that name a branch of a union, not a field.
_BRANCH_PREFIXES = ("list[", "tuple[", "dict[", "set[", "frozenset[", "function-", "union[",
                    "nullable[", "literal[", "json-or-python[", "chain[", "lax-or-strict[",
                    "is-instance[", "constrained-", "tagged-union[", "definition-ref")
_BRANCH_NAMES = {"float", "int", "bool", "str", "none", "bytes", "decimal", "lax-or-strict",
                 "json-or-python", "tagged-union", "default"}


def _model_names() -> set[str]:
    try:
        from pydantic import BaseModel
    except ImportError:  # pragma: no cover - pydantic is a dependency
        return set()
    seen, todo = set(), [BaseModel]
    while todo:
        for c in todo.pop().__subclasses__():
            if c not in seen:
                seen.add(c)
                todo.append(c)
    return {c.__name__ for c in seen}


def _is_branch(part, tags: Iterable[str], models: set[str]) -> bool:
    if not isinstance(part, str):
        return False
    return (part in _BRANCH_NAMES or part.startswith(_BRANCH_PREFIXES) or part in tags
            or part in models)


def _field_path(loc, tags, models) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif not _is_branch(part, tags, models):
            out += ("." if out else "") + str(part)
    return out


_KIND_ORDER = ("a number", "true/false", "text", "a list", "a mapping")


def _branch_kind(err: dict, tags, models) -> str | None:
    """What a union branch of a failed type check expected, in words."""
    part = next((p for p in err.get("loc", ()) if _is_branch(p, tags, models)), None)
    if part is None:
        return None
    if part in ("float", "int", "decimal") or part.startswith("constrained-"):
        return "a number"
    if part == "bool":
        return "true/false"
    if part == "str":
        return "text"
    if part.startswith(("list[", "tuple[", "set[", "frozenset[")):
        return "a list"
    if part in models or part.startswith("dict["):
        return "a mapping"
    return None


def show_value(value, limit: int = 60) -> str:
    """A value as the user wrote it: numbers as numbers (no ``np.float64(...)``), text
    quoted, long values cut."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, np.ndarray):
        value = value.tolist()
    text = repr(value) if isinstance(value, str) else str(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def validation_message(errors: list[dict], tags: Iterable[str] = ()) -> str:
    """One line for a schema's validation errors (pydantic's ``exc.errors()``): the first
    bad field by its path (``joints[0].link.damping``), the message of the union branch
    that fits its input (a list's bad element, a mapping's missing field, a text that is
    not a number), the value given, and the other bad fields by path. ``tags``: the
    discriminator values of tagged unions (they appear in locations, not in paths)."""
    tags = tuple(tags)
    models = _model_names()
    groups: dict[str, list[dict]] = {}
    for e in errors:
        loc = tuple(e.get("loc", ()))
        cut = next((i for i, p in enumerate(loc) if _is_branch(p, tags, models)), len(loc))
        groups.setdefault(_field_path(loc[:cut], tags, models), []).append(e)
    if not groups:
        return "invalid"
    where, errs = next(iter(groups.items()))

    def depth(e):
        return len(_field_path(tuple(e.get("loc", ())), tags, models))

    deeper = sorted((e for e in errs if depth(e) > len(where)), key=depth, reverse=True)
    plain = [e for e in errs if not str(e.get("type", "")).endswith("_type")]
    err = (deeper or plain or errs)[0]
    loc = _field_path(tuple(err.get("loc", ())), tags, models)
    msg = str(err.get("msg", "invalid"))
    for prefix in ("Value error, ", "Assertion failed, "):
        msg = msg.removeprefix(prefix)
    msg = msg.replace(" after validation", "")
    if err.get("type") == "extra_forbidden":
        msg = "unknown field (not in the schema)"
    inp = err.get("input")
    if not deeper and not plain and len(errs) > 1:
        kinds = {_branch_kind(e, tags, models) for e in errs} - {None}
        if kinds:
            names = [k for k in _KIND_ORDER if k in kinds]
            msg = "expected " + (", ".join(names[:-1]) + " or " + names[-1] if len(names) > 1
                                 else names[0])
    got = ""
    if err.get("type") not in ("missing", "extra_forbidden") and not isinstance(inp, (dict,
                                                                                    list)):
        got = f" (got {show_value(inp)})"
    others = [w or "(top level)" for w in list(groups)[1:]]
    also = ""
    if others:
        also = "; also wrong: " + ", ".join(others[:3]) + (", ..." if len(others) > 3 else "")
    text = f"{loc}: {msg}{got}" if loc else f"{msg}{got}"
    return " ".join((text + also).split())
