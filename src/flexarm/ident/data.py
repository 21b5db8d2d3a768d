"""Input/output records for identification: the :class:`IOData` container, loaders, detrending.

Every check that can make a data set unusable for subspace identification lives here, so
that the algorithms can assume clean, uniformly sampled, finite data. Each failure raises
:class:`flexarm.errors.FlexarmError` naming the cause (NaN, non-uniform time, length
mismatch, too few samples, no excitation).

References: seed 000, section 5 (joint angles in, tip position out, sampled records).
"""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from flexarm.errors import FlexarmError

#: relative tolerance on the sampling interval before the time column counts as non-uniform
TIME_TOL = 1e-3


@dataclass(frozen=True)
class IOData:
    """A uniformly sampled multi-input multi-output record.

    Attributes
    ----------
    time : (N,) array [s]
        Sample instants, uniformly spaced by ``dt``.
    u : (N, m) array
        Inputs (e.g. joint angles [rad]); column j is input j.
    y : (N, p) array
        Outputs (e.g. tip coordinates [m]); column i is output i.
    input_names, output_names : tuple of str
        Names of the columns of ``u`` and ``y``.
    u_offset, y_offset : (m,), (p,) arrays
        Operating point subtracted by :meth:`detrend` (zeros if never detrended).
    """

    time: np.ndarray
    u: np.ndarray
    y: np.ndarray
    input_names: tuple[str, ...] = ()
    output_names: tuple[str, ...] = ()
    u_offset: np.ndarray = field(default=None)  # type: ignore[assignment]
    y_offset: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        u = _as_2d("u", self.u)
        y = _as_2d("y", self.y)
        t = np.asarray(self.time, dtype=float).ravel()
        if u.shape[0] != y.shape[0]:
            raise FlexarmError(
                f"length mismatch: u has {u.shape[0]} samples, y has {y.shape[0]}"
            )
        if t.shape[0] != u.shape[0]:
            raise FlexarmError(
                f"length mismatch: time has {t.shape[0]} samples, u and y have {u.shape[0]}"
            )
        if u.shape[0] < 2:
            raise FlexarmError(f"too few samples: {u.shape[0]} (need at least 2)")
        for name, arr in (("time", t), ("u", u), ("y", y)):
            bad = ~np.isfinite(arr)
            if bad.any():
                idx = int(np.argwhere(bad)[0][0])
                raise FlexarmError(
                    f"{name} contains NaN or infinite values (first at sample {idx})"
                )
        _check_uniform(t)
        m, p = u.shape[1], y.shape[1]
        in_names = tuple(self.input_names) or tuple(f"u{j + 1}" for j in range(m))
        out_names = tuple(self.output_names) or tuple(f"y{i + 1}" for i in range(p))
        if len(in_names) != m:
            raise FlexarmError(f"input_names has {len(in_names)} names for {m} input columns")
        if len(out_names) != p:
            raise FlexarmError(f"output_names has {len(out_names)} names for {p} output columns")
        uo = np.zeros(m) if self.u_offset is None else np.asarray(self.u_offset, float).ravel()
        yo = np.zeros(p) if self.y_offset is None else np.asarray(self.y_offset, float).ravel()
        object.__setattr__(self, "time", t)
        object.__setattr__(self, "u", u)
        object.__setattr__(self, "y", y)
        object.__setattr__(self, "input_names", in_names)
        object.__setattr__(self, "output_names", out_names)
        object.__setattr__(self, "u_offset", uo)
        object.__setattr__(self, "y_offset", yo)

    # ------------------------------------------------------------------ properties
    @property
    def n_samples(self) -> int:
        """Number of samples N."""
        return int(self.u.shape[0])

    @property
    def n_inputs(self) -> int:
        """Number of inputs m."""
        return int(self.u.shape[1])

    @property
    def n_outputs(self) -> int:
        """Number of outputs p."""
        return int(self.y.shape[1])

    @property
    def dt(self) -> float:
        """Sampling interval [s] (mean spacing of ``time``)."""
        return float((self.time[-1] - self.time[0]) / (self.n_samples - 1))

    # ------------------------------------------------------------------ operations
    def detrend(self, u0=None, y0=None) -> IOData:
        """Subtract an operating point: the means (default) or the given ``u0`` (m,), ``y0`` (p,).

        The subtracted values are accumulated in ``u_offset`` / ``y_offset`` so that a model
        identified on the detrended data predicts ``y - y_offset`` from ``u - u_offset``.
        """
        u0 = self.u.mean(axis=0) if u0 is None else _vector("u0", u0, self.n_inputs)
        y0 = self.y.mean(axis=0) if y0 is None else _vector("y0", y0, self.n_outputs)
        return replace(
            self,
            u=self.u - u0,
            y=self.y - y0,
            u_offset=self.u_offset + u0,
            y_offset=self.y_offset + y0,
        )

    def split(self, fraction: float) -> tuple[IOData, IOData]:
        """Split into (estimation, validation) records; the last ``fraction`` is held out."""
        if not 0.0 < float(fraction) < 1.0:
            raise FlexarmError(f"validation fraction must be in (0, 1), got {fraction!r}")
        k = int(round(self.n_samples * (1.0 - float(fraction))))
        if k < 2 or self.n_samples - k < 2:
            raise FlexarmError(
                f"too few samples ({self.n_samples}) to hold out a fraction {fraction}"
            )
        return self.slice(0, k), self.slice(k, self.n_samples)

    def delayed(self, delay) -> IOData:
        """The record with input j delayed by ``delay[j]`` samples (zeros before the start):
        a model identified on it is driven by ``u_j(k - nk_j)``."""
        from flexarm.ident.refit import _delayed

        d = np.asarray(delay, dtype=int).reshape(self.n_inputs)
        return replace(self, u=_delayed(self.u, d, 0, self.n_samples))

    def slice(self, start: int, stop: int) -> IOData:
        """Samples ``start:stop`` as a new record (same names and offsets)."""
        return replace(self, time=self.time[start:stop], u=self.u[start:stop],
                       y=self.y[start:stop])

    def check_excitation(self, rtol: float = 1e-8) -> None:
        """Raise :class:`FlexarmError` unless the input columns are linearly independent.

        A constant (after detrending) or duplicated input column makes the input block of
        the Hankel matrix rank deficient and the identification meaningless.
        """
        mean = self.u.mean(axis=0)
        G = np.zeros((self.n_inputs, self.n_inputs))
        for k in range(0, self.n_samples, 65536):  # centred Gram matrix, bounded memory
            c = self.u[k:k + 65536] - mean
            G += c.T @ c
        s = np.sqrt(np.clip(np.linalg.eigvalsh(G / self.n_samples), 0.0, None))[::-1]
        scale = max(float(np.abs(self.u).max()), 1e-300)
        if s.size == 0 or s[-1] <= rtol * max(s[0], scale):
            dead = [self.input_names[j] for j in range(self.n_inputs) if np.ptp(self.u[:, j]) == 0]
            why = f"constant input(s) {', '.join(dead)}" if dead else "linearly dependent inputs"
            raise FlexarmError(f"no excitation: input is rank deficient ({why})")


def make_iodata(u, y, dt: float | None = None, time=None, input_names=(),
                output_names=()) -> IOData:
    """Build :class:`IOData` from arrays and either ``dt`` [s] or a ``time`` column [s]."""
    u = _as_2d("u", u)
    if time is None:
        if dt is None or not float(dt) > 0:
            raise FlexarmError(f"dt must be positive when no time column is given, got {dt!r}")
        time = np.arange(u.shape[0]) * float(dt)
    return IOData(time=time, u=u, y=y, input_names=tuple(input_names),
                  output_names=tuple(output_names))


def load_csv(path: str | os.PathLike[str], inputs: list[str], outputs: list[str],
             time: str | None = "t", dt: float | None = None) -> IOData:
    """Load a CSV file with a header row; pick the named time, input and output columns.

    Parameters
    ----------
    path : file with a header line of column names and numeric rows.
    inputs, outputs : column names for u (m) and y (p).
    time : name of the time column [s]; ``None`` (or absent when ``dt`` is given) uses ``dt``.
    dt : sampling interval [s] when there is no time column.
    """
    p = Path(path)
    if not p.is_file():
        raise FlexarmError(f"data file not found: {p}")
    try:
        with p.open(newline="", encoding="utf-8") as fh:
            reader = csv.reader(fh)
            header = next(reader, None)
            if header is None:
                raise FlexarmError(f"{p}: empty file")
            header = [h.strip() for h in header]
            rows = [r for r in reader if r and any(c.strip() for c in r)]
    except (OSError, UnicodeDecodeError) as exc:
        raise FlexarmError(f"cannot read {p}: {exc}") from None
    index = {name: k for k, name in enumerate(header)}
    use_time = time is not None and (time in index or dt is None)
    wanted = list(inputs) + list(outputs) + ([time] if use_time else [])
    missing = [c for c in wanted if c not in index]
    if missing:
        raise FlexarmError(f"{p}: missing column(s) {', '.join(missing)} "
                           f"(available: {', '.join(header)})")
    data = np.empty((len(rows), len(wanted)))
    for r, row in enumerate(rows):
        for c, name in enumerate(wanted):
            k = index[name]
            try:
                data[r, c] = float(row[k]) if k < len(row) and row[k].strip() else np.nan
            except ValueError:
                raise FlexarmError(f"{p}: row {r + 2}, column {name}: not a number "
                                   f"({row[k]!r})") from None
    m, q = len(inputs), len(outputs)
    return make_iodata(data[:, :m], data[:, m:m + q], dt=dt,
                       time=data[:, m + q] if use_time else None,
                       input_names=inputs, output_names=outputs)


def load_npz(path: str | os.PathLike[str]) -> IOData:
    """Load an NPZ file with arrays ``u`` (N, m), ``y`` (N, p) and ``time`` (N,) or ``dt``.

    Optional string arrays ``input_names`` / ``output_names``.
    """
    p = Path(path)
    if not p.is_file():
        raise FlexarmError(f"data file not found: {p}")
    try:
        with np.load(p, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (OSError, ValueError) as exc:
        raise FlexarmError(f"cannot read {p} as NPZ: {exc}") from None
    for key in ("u", "y"):
        if key not in arrays:
            raise FlexarmError(f"{p}: missing array {key!r}")
    time = arrays.get("time", arrays.get("t"))
    dt = float(arrays["dt"]) if "dt" in arrays else None
    return make_iodata(arrays["u"], arrays["y"], dt=dt, time=time,
                       input_names=[str(s) for s in arrays.get("input_names", [])],
                       output_names=[str(s) for s in arrays.get("output_names", [])])


def save_npz(path: str | os.PathLike[str], data: IOData) -> Path:
    """Write ``data`` in the format read by :func:`load_npz` (atomically)."""
    from flexarm.io import atomic_path

    with atomic_path(path) as tmp:
        np.savez(tmp, time=data.time, u=data.u, y=data.y,
                 input_names=np.array(data.input_names), output_names=np.array(data.output_names))
    return Path(path)


def _as_2d(name: str, a) -> np.ndarray:
    try:
        arr = np.asarray(a, dtype=float)
    except (TypeError, ValueError) as exc:
        raise FlexarmError(f"{name} must be numeric: {exc}") from None
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2 or arr.shape[1] == 0:
        raise FlexarmError(f"{name} must be an (N, channels) array, got shape {arr.shape}")
    return arr


def _vector(name: str, v, n: int) -> np.ndarray:
    arr = np.asarray(v, dtype=float).ravel()
    if arr.size == 1:
        arr = np.full(n, float(arr[0]))
    if arr.size != n or not np.all(np.isfinite(arr)):
        raise FlexarmError(f"{name} must be {n} finite numbers, got {v!r}")
    return arr


def _check_uniform(t: np.ndarray) -> None:
    d = np.diff(t)
    if np.any(d <= 0):
        k = int(np.argmax(d <= 0))
        raise FlexarmError(f"time is not increasing (sample {k + 1}: {t[k + 1]!r} after {t[k]!r})")
    h = (t[-1] - t[0]) / (t.size - 1)
    dev = np.abs(d - h)
    if np.any(dev > TIME_TOL * h + 1e-12 * max(abs(t[0]), abs(t[-1]))):
        k = int(np.argmax(dev))
        raise FlexarmError(
            f"non-uniform time: step {d[k]!r} s at sample {k + 1} differs from the mean {h!r} s"
        )
