"""A sweep's results on disk: one JSON file per point, one parquet table for all.

``DIR/points/KEY.json`` holds a point's record (written atomically once its run has
ended); KEY is a stable hash of what the point runs with (the command or callable, the
robot description, the fixed options and the point's parameter values), so a re-run of
the same spec finds its earlier results (``--resume``) and a changed spec does not.
``DIR/results.parquet`` has one row per point: the parameters, the metrics (dotted paths
into the run's JSON, lists flattened as ``name.0``, ``name.1``), ``status`` (``ok`` /
``error``), ``error``, ``wall_s``, ``worker``, ``key`` and ``point`` (its index).
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from flexarm.errors import FlexarmError
from flexarm.io import atomic_path, to_jsonable, write_json

META = ("point", "key", "status", "error", "wall_s", "worker")


def point_key(context: Mapping[str, Any], values: Mapping[str, Any]) -> str:
    """16 hex digits of SHA-256 over the canonical JSON of ``context`` and ``values``."""
    text = json.dumps({"context": to_jsonable(context), "values": to_jsonable(values)},
                      sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def points_dir(out: Path) -> Path:
    return Path(out) / "points"


def write_record(out: Path, rec: Mapping[str, Any]) -> Path:
    """Write one point's record atomically to ``DIR/points/KEY.json``."""
    return write_json(points_dir(out) / f"{rec['key']}.json", rec)


def read_records(out: Path, keys: Iterable[str]) -> dict[str, dict]:
    """The stored records among ``keys`` (a file that cannot be read counts as absent)."""
    d = points_dir(out)
    found: dict[str, dict] = {}
    for k in keys:
        p = d / f"{k}.json"
        try:
            rec = json.loads(p.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if isinstance(rec, dict) and rec.get("key") == k and rec.get("status") in ("ok",
                                                                                    "error"):
            found[k] = rec
    return found


def _scalar(v: Any) -> bool:
    return v is None or isinstance(v, (bool, int, float, str))


def flatten(obj: Any, prefix: str = "") -> dict[str, Any]:
    """Every scalar leaf of a JSON object by dotted path (list entries as ``.0``, ``.1``)."""
    if _scalar(obj):
        return {prefix: obj} if prefix else {}
    items = obj.items() if isinstance(obj, Mapping) else enumerate(obj) \
        if isinstance(obj, (list, tuple)) else ()
    out: dict[str, Any] = {}
    for k, v in items:
        out |= flatten(v, f"{prefix}.{k}" if prefix else str(k))
    return out


def lookup(obj: Any, path: str) -> tuple[bool, Any]:
    """(found, value) of the dotted ``path`` in a JSON object (integers index lists)."""
    node = obj
    for part in path.split("."):
        if isinstance(node, Mapping) and part in node:
            node = node[part]
        elif isinstance(node, (list, tuple)) and part.lstrip("-").isdigit() and \
                -len(node) <= int(part) < len(node):
            node = node[int(part)]
        else:
            return False, None
    return True, node


def select_metrics(result: Any, metrics: list[str] | None) -> dict[str, Any]:
    """The metric columns of one run: every scalar leaf (``metrics`` None) or the named
    paths, a path to a group or list giving all the leaves below it."""
    if metrics is None:
        return flatten(result)
    out: dict[str, Any] = {}
    for m in metrics:
        found, v = lookup(result, m)
        if not found:
            continue
        out |= {m: v} if _scalar(v) else flatten(v, m)
    return out


def _column(values: list[Any]):
    """A pyarrow array: bool, int64, float64 or string by what the non-null entries are."""
    import pyarrow as pa

    present = [v for v in values if v is not None]
    if present and all(isinstance(v, bool) for v in present):
        return pa.array(values, pa.bool_())
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in present):
        if present and all(isinstance(v, int) for v in present):
            return pa.array(values, pa.int64())
        return pa.array([None if v is None else float(v) for v in values], pa.float64())
    return pa.array([None if v is None else v if isinstance(v, str) else json.dumps(v)
                     for v in values], pa.string())


def metric_columns(rows: list[dict], metrics: list[str] | None) -> list[str]:
    """Column names of the metrics in first-seen order; a named metric that is a group
    stands for its leaves, one found in no row keeps an (all-null) column."""
    seen: dict[str, None] = {}
    for row in rows:
        for k in row:
            seen.setdefault(k, None)
    if metrics is None:
        return list(seen)
    names: dict[str, None] = {}
    for m in metrics:
        for k in [k for k in seen if k == m or k.startswith(m + ".")] or [m]:
            names.setdefault(k, None)
    return list(names)


def missing_metrics(records: list[dict], metrics: list[str] | None) -> list[str]:
    """The named metrics that no successful run's JSON has."""
    ok = [r.get("result") for r in records if r.get("status") == "ok"]
    if metrics is None or not ok:
        return []
    return [m for m in metrics if not any(lookup(res, m)[0] for res in ok)]


def build_table(records: list[dict], parameters: list[str], metrics: list[str] | None):
    """The results table (pyarrow) of ``records`` in their order: point, key,
    parameters, metrics, status, error, wall_s, worker.

    A metric whose name equals a parameter's or a fixed column's gets the prefix
    ``result.``. Failed points have null metrics.
    """
    import pyarrow as pa

    rows = [select_metrics(r.get("result"), metrics) if r.get("status") == "ok" else {}
            for r in records]
    names = metric_columns(rows, metrics)
    taken = set(parameters) | set(META)
    cols: dict[str, Any] = {"point": pa.array([int(r["index"]) for r in records], pa.int64()),
                            "key": pa.array([r["key"] for r in records], pa.string())}
    for p in parameters:
        cols[p] = _column([to_jsonable(r["values"].get(p)) for r in records])
    for m in names:
        col = f"result.{m}" if m in taken else m
        cols[col] = _column([to_jsonable(row.get(m)) for row in rows])
    cols["status"] = pa.array([r["status"] for r in records], pa.string())
    cols["error"] = pa.array([r.get("error") for r in records], pa.string())
    cols["wall_s"] = pa.array([_finite(r.get("wall_s")) for r in records], pa.float64())
    cols["worker"] = pa.array([r.get("worker") for r in records], pa.string())
    return pa.table(cols)


def _finite(v: Any) -> float | None:
    return float(v) if isinstance(v, (int, float)) and math.isfinite(v) else None


def write_table(table, path: Path) -> Path:
    """Write ``table`` as parquet atomically."""
    import pyarrow.parquet as pq

    try:
        with atomic_path(path) as tmp:
            pq.write_table(table, tmp)
    except OSError as exc:
        raise FlexarmError(f"{path}: cannot write the results table: {exc}") from None
    return Path(path)
