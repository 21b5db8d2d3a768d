"""Named columns from CSV and NPZ files, and the record built from them.

Column naming (the same for both formats, so that ``--inputs/--outputs`` mean the same):

* CSV: the header row names the columns.
* NPZ: a 1-D array ``name`` (N,) is the column ``name``; a 2-D array ``name`` (N, k) gives
  the columns ``name1 .. namek`` -- except ``tip`` (N, 3), which gives ``tip_x, tip_y,
  tip_z`` -- and a 3-D ``strain`` (N, links, 3) gives ``strain<j>_in``, ``_out``, ``_tors``:
  exactly the column names :meth:`flexarm.sim.log.SimulationLog.columns` writes to CSV.
  A ``flexarm simulate`` NPZ log (arrays t, q, qd, tip, strain, u, n_joints) is read with
  the log's own names (``theta1``, ``delta1``, ``theta1_dot``, ...). The record format of
  :func:`flexarm.ident.save_npz` (arrays u, y, time, input_names, output_names) gives its
  named columns.

Time: the column ``time_column`` (default ``t``; ``time`` in NPZ records) if present.
``dt`` given as well must agree with its mean step (relative ``DT_AGREEMENT``), else it is
a user error. Without a time column the samples are ``k dt`` (``dt`` given) or the sample
index (dt = 1). Jitter of the time column below ``JITTER_ERROR`` of the step is accepted
(with an :class:`~flexarm.ident.IdentWarning` from ``JITTER_WARN``), above it refused.
"""

from __future__ import annotations

import csv
import os
import warnings
from pathlib import Path

import numpy as np

from flexarm.errors import FlexarmError
from flexarm.io import READ_ERRORS

DT_AGREEMENT = 1e-6
JITTER_WARN = 1e-6
JITTER_ERROR = 1e-2


def read_columns(path: str | os.PathLike[str]) -> dict[str, np.ndarray]:
    """All named columns of a CSV or NPZ file (see the module docstring)."""
    p = Path(path)
    if not p.is_file():
        raise FlexarmError(f"data file not found: {p}")
    if p.suffix.lower() == ".npz":
        return _npz_columns(p)
    return _csv_columns(p)


def _csv_columns(p: Path) -> dict[str, np.ndarray]:
    try:
        with p.open(newline="", encoding="utf-8") as fh:
            header = next(csv.reader(fh), None)
    except (OSError, UnicodeDecodeError) as exc:
        raise FlexarmError(f"cannot read {p}: {exc}") from None
    if header is None:
        raise FlexarmError(f"{p}: empty file")
    header = [h.strip() for h in header]
    try:
        data = np.loadtxt(p, delimiter=",", skiprows=1, ndmin=2)
    except ValueError:
        data = _csv_slow(p, header)
    if data.size == 0:
        raise FlexarmError(f"{p}: no data rows below the header")
    if data.shape[1] != len(header):
        raise FlexarmError(f"{p}: {data.shape[1]} values per row, {len(header)} column names")
    return {name: data[:, k] for k, name in enumerate(header)}


def _csv_slow(p: Path, header: list[str]) -> np.ndarray:
    """Row by row, to name the first bad cell (1-based file row)."""
    rows = []
    with p.open(newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        next(reader)
        for r, row in enumerate(reader):
            if not row or not any(c.strip() for c in row):
                continue
            vals = []
            for k, name in enumerate(header):
                cell = row[k].strip() if k < len(row) else ""
                try:
                    vals.append(float(cell) if cell else np.nan)
                except ValueError:
                    raise FlexarmError(f"{p}: row {r + 2}, column {name}: not a number "
                                       f"({cell!r})") from None
            rows.append(vals)
    return np.array(rows, dtype=float).reshape(len(rows), len(header))


def _npz_columns(p: Path) -> dict[str, np.ndarray]:
    try:
        with np.load(p, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except READ_ERRORS as exc:
        raise FlexarmError(f"cannot read {p} as NPZ: {exc}") from None
    if {"t", "q", "qd", "tip", "strain", "u", "n_joints"} <= set(arrays):
        from flexarm.sim.log import SimulationLog

        log = SimulationLog(t=arrays["t"], q=arrays["q"], qd=arrays["qd"], tip=arrays["tip"],
                            strain=arrays["strain"], u=arrays["u"],
                            n_joints=int(arrays["n_joints"]))
        return log.columns()
    cols: dict[str, np.ndarray] = {}
    if "u" in arrays and "y" in arrays and "input_names" in arrays:
        for key, names in (("u", "input_names"), ("y", "output_names")):
            a = np.asarray(arrays[key])
            if a.dtype.kind not in "fiub" or a.ndim not in (1, 2):
                raise FlexarmError(f"{p}: array {key!r} must be numeric, (N,) or (N, k); got "
                                   f"{a.dtype} {a.shape}")
            a = a.reshape(a.shape[0], -1).astype(float, copy=False)
            nm = [str(s) for s in np.atleast_1d(arrays.get(names, []))] or [
                f"{key}{j + 1}" for j in range(a.shape[1])]
            if len(nm) != a.shape[1]:
                raise FlexarmError(f"{p}: {names} names {len(nm)} columns, array {key!r} has "
                                   f"{a.shape[1]}")
            cols.update({n: a[:, j] for j, n in enumerate(nm)})
        if "time" in arrays:
            cols["time"] = np.asarray(arrays["time"], float).ravel()
        if "dt" in arrays:
            cols["dt"] = np.asarray(arrays["dt"], float).ravel()
        return cols
    for key, a in arrays.items():
        if a.dtype.kind not in "fiub":
            continue
        if a.ndim == 1:
            cols[key] = a.astype(float)
        elif a.ndim == 2 and key == "tip" and a.shape[1] == 3:
            cols.update({f"tip_{ax}": a[:, k].astype(float) for k, ax in enumerate("xyz")})
        elif a.ndim == 2:
            cols.update({f"{key}{j + 1}": a[:, j].astype(float) for j in range(a.shape[1])})
        elif a.ndim == 3 and key == "strain" and a.shape[2] == 3:
            for j in range(a.shape[1]):
                for k, kind in enumerate(("in", "out", "tors")):
                    cols[f"strain{j + 1}_{kind}"] = a[:, j, k].astype(float)
    return cols


def _stack(columns: list[np.ndarray]) -> np.ndarray:
    """The (N, k) array of the columns: a view of the array they are the columns of, in
    order, if there is one (an NPZ record's u or y: no copy), else a new array."""
    c0 = columns[0]
    n, k = c0.size, len(columns)
    base = c0.base
    if (isinstance(base, np.ndarray) and base.dtype == float and base.flags.c_contiguous
            and base.size == n * k and c0.strides == (k * base.itemsize,)
            and all(c.base is base and c.ctypes.data == base.ctypes.data + j * base.itemsize
                    for j, c in enumerate(columns))):
        return base.reshape(n, k)
    return np.column_stack(columns)


def load_record(path: str | os.PathLike[str], inputs: list[str], outputs: list[str],
                time: str | None = None, dt: float | None = None):
    """The :class:`~flexarm.ident.IOData` of the named columns of a CSV or NPZ file.

    ``time``: name of the time column (default ``t``, or ``time`` in NPZ records);
    ``dt`` [s]: the sampling interval (checked against the time column if both exist).
    """
    from flexarm.ident.data import make_iodata

    cols = read_columns(path)
    missing = [c for c in list(inputs) + list(outputs) if c not in cols]
    if missing:
        raise FlexarmError(f"{path}: missing column(s) {', '.join(missing)} "
                           f"(available: {', '.join(k for k in cols if k != 'dt')})")
    u = _stack([cols[c] for c in inputs])
    y = _stack([cols[c] for c in outputs])
    if time is not None and time not in cols and time.lower() != "none":
        raise FlexarmError(f"{path}: no time column {time!r} (available: "
                           f"{', '.join(k for k in cols if k != 'dt')})")
    tname = time if time is not None else ("t" if "t" in cols else "time")
    t = cols.get(tname) if tname not in list(inputs) + list(outputs) else None
    if dt is None and "dt" in cols and cols["dt"].size == 1:
        dt = float(cols["dt"][0])
    return make_iodata(u, y, dt=dt, time=t, input_names=inputs, output_names=outputs,
                       dt_default=1.0)


def check_time(t: np.ndarray, dt: float | None) -> float:
    """Mean step of the time column [s], after the agreement and jitter checks."""
    t = np.asarray(t, dtype=float)
    if t.size < 2:
        raise FlexarmError(f"too few samples: {t.size} (need at least 2)")
    h = (t[-1] - t[0]) / (t.size - 1)
    if not h > 0:
        raise FlexarmError("time is not increasing")
    worst, k = 0.0, 0
    for s in range(0, t.size - 1, 1 << 20):
        d = np.diff(t[s:s + (1 << 20) + 1])
        if np.any(d <= 0):
            j = s + int(np.argmax(d <= 0))
            raise FlexarmError(f"time is not increasing (sample {j + 2}: {t[j + 1]:.9g} s "
                               f"after {t[j]:.9g} s)")
        dev = np.abs(d - h)
        j = int(np.argmax(dev))
        if dev[j] > worst:
            worst, k = float(dev[j]), s + j
    scale = 1e-12 * max(abs(t[0]), abs(t[-1]))
    if worst > JITTER_ERROR * h + scale:
        raise FlexarmError(f"non-uniform time: step {t[k + 1] - t[k]:.6g} s at sample {k + 2} "
                           f"differs from the mean {h:.6g} s by more than 1 %")
    if worst > JITTER_WARN * h + scale:
        from flexarm.ident.estimate import IdentWarning

        warnings.warn(f"time jitter up to {100 * worst / h:.3g} % of the step {h:.6g} s "
                      f"(largest at sample {k + 2}): treated as uniform", IdentWarning,
                      stacklevel=3)
    if dt is not None and abs(float(dt) - h) > DT_AGREEMENT * h:
        raise FlexarmError(f"--dt {float(dt):g} s disagrees with the time column's mean step "
                           f"{h:.9g} s (drop --dt or fix the time column)")
    return float(h)
