"""The joint-input profile of ``flexarm simulate``: steps, sines and input files.

Steps ``J:AMP[@T]`` and sines ``J:AMP:FREQ`` are checked as a physicist would: a negative
time or a non-positive frequency is an error; a step after the simulated time (no effect)
and a sine at or above the Nyquist frequency of the sample period (it aliases) are
warnings. Input files are read by name, as ``flexarm identify`` reads them
(:func:`flexarm.ident.loaders.read_columns`): a CSV with a header row or an NPZ (a
``flexarm simulate`` log, an identification record, or arrays), its time column ``t`` or
``time``, and the input columns ``--inputs`` (default ``u1..uN``). A CSV without a header
row is read by position: t, u1..uN.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from flexarm.commands._common import warn
from flexarm.commands._validity import check_sine
from flexarm.errors import FlexarmError


def parse_spec(text: str, kind: str, n_joints: int) -> tuple[int, list[float]]:
    """(joint index, values) of a ``--step J:AMP[@T]`` or ``--sine J:AMP:FREQ``."""
    example = "2:0.1@0.5" if kind == "step" else "1:0.2:0.5"
    try:
        if kind == "step":
            head, _, at = text.partition("@")
            parts = head.split(":")
            if "@" in text:
                parts.append(at)
        else:
            parts = text.split(":")
        j = int(parts[0])
        vals = [float(v) for v in parts[1:]]
    except ValueError:
        raise FlexarmError(f"--{kind} {text!r}: expected numbers like {example}") from None
    if not 1 <= j <= n_joints:
        raise FlexarmError(f"--{kind} {text!r}: joint must be 1..{n_joints}")
    need = (1, 2) if kind == "step" else (2,)
    if len(vals) not in need or (kind == "step" and len(vals) == 2 and "@" not in text):
        raise FlexarmError(f"--{kind} {text!r}: expected {example}")
    if not all(math.isfinite(v) for v in vals):
        raise FlexarmError(f"--{kind} {text!r}: the values must be finite")
    if kind == "step" and len(vals) == 2 and vals[1] < 0:
        raise FlexarmError(f"--step {text!r}: the step time must be >= 0 s (the run starts at "
                           "0 s)")
    if kind == "sine" and not vals[1] > 0:
        raise FlexarmError(f"--sine {text!r}: the frequency must be > 0 Hz")
    return j - 1, vals


def check_specs(steps, sines, n_joints: int, duration: float, dt: float) -> None:
    """Parse every ``--step``/``--sine`` before any work (errors), with their warnings."""
    for s in steps or []:
        _, v = parse_spec(s, "step", n_joints)
        if len(v) > 1 and v[1] >= duration:
            warn(f"--step {s}: at {v[1]:g} s, not before the end of the simulated "
                 f"{duration:g} s: it has no effect")
    for s in sines or []:
        _, v = parse_spec(s, "sine", n_joints)
        check_sine(s, v[1], dt)


def read_input_file(path: str, names: list[str] | None, n_joints: int
                    ) -> tuple[np.ndarray, np.ndarray]:
    """(t (R,), u (R, N)) of an input file (module notes); every error names the file."""
    from flexarm.ident.loaders import read_columns

    p = Path(path)
    if not p.is_file():
        raise FlexarmError(f"--input {path!r}: file not found")
    want = names or [f"u{j + 1}" for j in range(n_joints)]
    if len(want) != n_joints:
        raise FlexarmError(f"--inputs names {len(want)} columns; the robot has {n_joints} "
                           "joints")
    try:
        cols = read_columns(p)
    except FlexarmError as exc:
        raise FlexarmError(f"--input {path!r}: {exc}".replace(f"{p}: ", "")) from None
    if p.suffix.lower() != ".npz" and cols and _headerless(list(cols)):
        return _positional(p, path, n_joints)
    tname = "t" if "t" in cols else ("time" if "time" in cols else None)
    if tname is None:
        raise FlexarmError(f"--input {path!r}: no time column t or time (columns: "
                           f"{_list(cols)})")
    missing = [n for n in want if n not in cols]
    if missing:
        raise FlexarmError(f"--input {path!r}: no column {', '.join(missing)} (columns: "
                           f"{_list(cols)}; --inputs names others)")
    t = np.asarray(cols[tname], dtype=float).ravel()
    u = np.column_stack([np.asarray(cols[n], dtype=float).ravel() for n in want])
    npz = p.suffix.lower() == ".npz"
    return _checked(path, t, u, [tname, *want], "sample" if npz else "row", 1 if npz else 2)


def _list(cols) -> str:
    names = [k for k in cols if k != "dt"]
    return ", ".join(names[:12]) + (", ..." if len(names) > 12 else "")


def _headerless(names: list[str]) -> bool:
    try:
        [float(n) for n in names]
    except ValueError:
        return False
    return True


def _positional(p: Path, path: str, n_joints: int) -> tuple[np.ndarray, np.ndarray]:
    try:
        data = np.loadtxt(p, delimiter=",", ndmin=2, comments="#")
    except ValueError as exc:
        raise FlexarmError(f"--input {path!r}: not a numeric CSV ({exc})") from None
    if data.shape[1] != n_joints + 1:
        raise FlexarmError(f"--input {path!r}: a CSV without a header needs {n_joints + 1} "
                           f"columns (t, u1..u{n_joints}), got {data.shape[1]}")
    names = ["t", *(f"u{j + 1}" for j in range(n_joints))]
    return _checked(path, data[:, 0], data[:, 1:], names, "row", 1)


def _checked(path: str, t: np.ndarray, u: np.ndarray, names: list[str], row: str,
             first: int) -> tuple[np.ndarray, np.ndarray]:
    """Finite, time non-decreasing; errors name the file's row (``first``: the number of
    the first data row) and column."""
    if t.size == 0:
        raise FlexarmError(f"--input {path!r}: no rows")
    data = np.column_stack([t, u])
    bad = ~np.isfinite(data)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise FlexarmError(f"--input {path!r}: {row} {r + first}, column {names[c]}: "
                           f"{data[r, c]} is not a finite number")
    if np.any(np.diff(t) < 0):
        raise FlexarmError(f"--input {path!r}: the time column must be non-decreasing")
    return t, u


def input_profile(args, n_joints: int, K: int, dt: float) -> np.ndarray:
    """(K, N) inputs held over each sample, from --input, --step or --sine (offsets)."""
    t = np.arange(K) * dt
    U = np.zeros((K, n_joints))
    if args.input:
        names = None
        if getattr(args, "inputs", None):
            names = [s.strip() for s in args.inputs.split(",") if s.strip()]
        tt, uu = read_input_file(args.input, names, n_joints)
        if tt[0] >= K * dt or tt[-1] < 0:
            warn(f"--input {args.input}: its times {tt[0]:g}..{tt[-1]:g} s lie outside the "
                 f"simulated 0..{K * dt:g} s")
        idx = np.searchsorted(tt, t + 1e-12, side="right") - 1
        U = np.where(idx[:, None] >= 0, uu[np.clip(idx, 0, None)], 0.0)
    for s in args.step or []:
        j, v = parse_spec(s, "step", n_joints)
        U[t >= (v[1] if len(v) > 1 else 0.0) - 1e-12, j] += v[0]
    for s in args.sine or []:
        j, v = parse_spec(s, "sine", n_joints)
        U[:, j] += v[0] * np.sin(2 * np.pi * v[1] * t)
    return U
