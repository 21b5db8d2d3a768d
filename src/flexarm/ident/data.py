"""Input/output records for identification: the :class:`IOData` container, loaders, detrending.

Every check that can make a data set unusable for subspace identification lives here, so
that the algorithms can assume clean, uniformly sampled, finite data. Each failure raises
:class:`flexarm.errors.FlexarmError` naming the cause (NaN, non-uniform time, length
mismatch, too few samples, no excitation).

References: seed 000, section 5 (joint angles in, tip position out, sampled records).
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from flexarm.errors import FlexarmError
from flexarm.ident.loaders import check_time
from flexarm.io import READ_ERRORS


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
            _check_finite(name, arr)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            check_time(t, None)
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
        """Sampling interval [s] (mean spacing of ``time``, to 12 significant digits)."""
        return float(f"{(self.time[-1] - self.time[0]) / (self.n_samples - 1):.12g}")

    # ------------------------------------------------------------------ operations
    def detrend(self, u0=None, y0=None, kind: str = "constant", copy: bool = True) -> IOData:
        """Subtract an operating point: the means (default) or the given ``u0`` (m,), ``y0`` (p,).

        The subtracted values are accumulated in ``u_offset`` / ``y_offset`` so that a model
        identified on the detrended data predicts ``y - y_offset`` from ``u - u_offset``.
        ``kind="linear"`` subtracts each channel's least-squares straight line in time
        (MATLAB ``detrend(data, 1)``); the offsets then get the line's mean, and the slope
        (a drift, not a property of the system) is dropped. ``copy=False`` subtracts in
        the record's own arrays (no second copy of u and y: for a record nobody else uses,
        as the command line's freshly loaded one).
        """
        if kind not in ("constant", "linear"):
            raise FlexarmError(f"detrend kind must be 'constant' or 'linear', got {kind!r}")
        u, y = (self.u, self.y) if not copy else (self.u.copy(), self.y.copy())
        if kind == "linear":
            tc = self.time - self.time.mean()
            den = float(tc @ tc) or 1.0
            for a in (u, y):
                mean = a.mean(axis=0)
                for j in range(a.shape[1]):  # one column at a time: no (N, k) temporary
                    a[:, j] -= tc * (float(tc @ (a[:, j] - mean[j])) / den)
        u0 = u.mean(axis=0) if u0 is None else _vector("u0", u0, self.n_inputs)
        y0 = y.mean(axis=0) if y0 is None else _vector("y0", y0, self.n_outputs)
        u -= u0
        y -= y0
        return replace(self, u=u, y=y, u_offset=self.u_offset + u0,
                       y_offset=self.y_offset + y0)

    def split(self, fraction: float) -> tuple[IOData, IOData]:
        """Split into (estimation, validation) records; the last ``fraction`` is held out."""
        if not 0.0 < float(fraction) < 1.0:
            raise FlexarmError(f"validation fraction must be in (0, 1), got {plain(fraction)}")
        k = int(round(self.n_samples * (1.0 - float(fraction))))
        if k < 2 or self.n_samples - k < 2:
            raise FlexarmError(
                f"too few samples ({self.n_samples}) to hold out a fraction {fraction}"
            )
        return self.slice(0, k), self.slice(k, self.n_samples)

    def periodic_average(self, period: int) -> IOData:
        """One period of ``period`` samples averaged over the record's whole periods (the
        leading partial period dropped): noise variance / n_periods for a periodic input.
        The time column is the last period's."""
        P = int(period)
        if P < 2 or self.n_samples < 2 * P:
            raise FlexarmError(f"periodic averaging needs a period of at least 2 samples and "
                               f"two whole periods; got period {period}, {self.n_samples} "
                               "samples")
        k = self.n_samples // P
        s0 = self.n_samples - k * P
        u = self.u[s0:].reshape(k, P, self.n_inputs).mean(axis=0)
        y = self.y[s0:].reshape(k, P, self.n_outputs).mean(axis=0)
        return replace(self, time=self.time[-P:], u=u, y=y)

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
        m = self.n_inputs
        G = np.zeros((m, m))
        lo, hi, big = np.full(m, np.inf), np.full(m, -np.inf), 0.0
        for k in range(0, self.n_samples, 65536):  # centred Gram matrix, bounded memory
            c = self.u[k:k + 65536]
            lo, hi = np.minimum(lo, c.min(axis=0)), np.maximum(hi, c.max(axis=0))
            big = max(big, float(np.max(np.abs(c))))
            c = c - mean
            G += c.T @ c
        s = np.sqrt(np.clip(np.linalg.eigvalsh(G / self.n_samples), 0.0, None))[::-1]
        scale = max(big, 1e-300)
        if s.size == 0 or s[-1] <= rtol * max(s[0], scale):
            dead = [self.input_names[j] for j in range(m) if hi[j] == lo[j]]
            why = f"constant input(s) {', '.join(dead)}" if dead else "linearly dependent inputs"
            raise FlexarmError(f"no excitation: input is rank deficient ({why})")


def make_iodata(u, y, dt: float | None = None, time=None, input_names=(),
                output_names=(), dt_default: float | None = None) -> IOData:
    """Build :class:`IOData` from arrays and ``dt`` [s] and/or a ``time`` column [s].

    With both, they must agree (:func:`flexarm.ident.loaders.check_time`: a user error
    otherwise; time jitter below 1 % of the step is accepted with a warning). Without a time
    column the samples are ``k dt``, or ``k dt_default`` when ``dt`` is None too (e.g. the
    sample index, ``dt_default = 1``).
    """
    u = _as_2d("u", u)
    if time is not None:
        time = np.asarray(time, dtype=float).ravel()
        _check_finite("time", time)
        check_time(time, dt)
    else:
        if dt is None:
            dt = dt_default
        if dt is None or not float(dt) > 0:
            raise FlexarmError(f"dt must be positive when no time column is given, got {plain(dt)}")
        time = np.arange(u.shape[0]) * float(dt)
    return IOData(time=time, u=u, y=y, input_names=tuple(input_names),
                  output_names=tuple(output_names))


def load_csv(path: str | os.PathLike[str], inputs: list[str], outputs: list[str],
             time: str | None = None, dt: float | None = None) -> IOData:
    """Load a CSV file with a header row; pick the named time, input and output columns.

    Parameters
    ----------
    path : file with a header line of column names and numeric rows.
    inputs, outputs : column names for u (m) and y (p).
    time : name of the time column [s] (a named column that is absent is an error); by
        default ``t`` if the file has one, else ``dt`` or the sample index.
    dt : sampling interval [s]; with a time column it must agree with its step.
    """
    from flexarm.ident.loaders import load_record

    return load_record(path, inputs, outputs, time=time, dt=dt)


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
    except READ_ERRORS as exc:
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
        arr = np.asarray(a, dtype=float)  # no copy of a float array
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
        raise FlexarmError(f"{name} must be {n} finite numbers, got {plain(v)}")
    return arr


def plain(v) -> str:
    """A value for a message: numbers as ``%g``, sequences as ``a, b, c`` (no numpy reprs)."""
    if isinstance(v, str):
        return repr(v)
    try:
        arr = np.asarray(v)
    except Exception:  # noqa: BLE001 - anything printable
        return str(v)
    if arr.dtype.kind in "fiub":
        if arr.ndim == 0:
            return f"{arr.item():g}"
        return "[" + ", ".join(f"{x:g}" for x in arr.ravel().tolist()) + "]"
    return str(v)


def _check_finite(name: str, arr: np.ndarray, chunk: int = 1 << 18) -> None:
    """Raise naming the first non-finite sample (1-based), scanning in chunks."""
    for k in range(0, arr.shape[0], chunk):
        c = arr[k:k + chunk]
        ok = np.isfinite(c)
        if not ok.all():
            bad = np.argwhere(~ok)[0]
            where = f"sample {k + int(bad[0]) + 1}"
            if arr.ndim == 2:
                where += f", column {int(bad[1]) + 1}"
            raise FlexarmError(f"{name} contains NaN or infinite values (first at {where})")
