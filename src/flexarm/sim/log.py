"""Simulation logs: time series as arrays, savable to CSV or NPZ."""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flexarm.errors import FlexarmError
from flexarm.io import READ_ERRORS, atomic_path


@dataclass
class SimulationLog:
    """Logged signals of one run, one row per logged sample.

    Attributes
    ----------
    t : (K,) time [s]
    q : (K, nq) generalised coordinates (joint angles [rad], then modal coordinates)
    qd : (K, nq) their rates
    tip : (K, 3) tip position in the base frame [m]
    strain : (K, n_links, 3) root surface strains [-] (in-plane, out-of-plane, torsion)
    u : (K, n_inputs) input held over the sample that starts at ``t``
    n_joints : number of joint angles at the front of ``q``
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tip: np.ndarray
    strain: np.ndarray
    u: np.ndarray
    n_joints: int
    meta: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.t.size)

    @property
    def theta(self) -> np.ndarray:
        """Joint angles (K, N) [rad]."""
        return self.q[:, : self.n_joints]

    @property
    def delta(self) -> np.ndarray:
        """Modal coordinates (K, M)."""
        return self.q[:, self.n_joints :]

    @classmethod
    def concatenate(cls, logs: list[SimulationLog]) -> SimulationLog:
        """One log of consecutive runs, each starting where the previous ended: every
        run's rows but its last (the next run's first sample, with the next input), then
        the last run's rows."""
        logs = [g for g in logs if len(g)]
        if not logs:
            raise FlexarmError("no samples to concatenate")
        if len(logs) == 1:
            return logs[0]
        parts = [*(g._rows(slice(0, -1)) for g in logs[:-1]), logs[-1]._rows(slice(None))]
        first = logs[0]
        return cls(**{k: np.concatenate([p[k] for p in parts]) for k in parts[0]},
                   n_joints=first.n_joints, meta=dict(first.meta))

    def _rows(self, s: slice) -> dict[str, np.ndarray]:
        return {"t": self.t[s], "q": self.q[s], "qd": self.qd[s], "tip": self.tip[s],
                "strain": self.strain[s], "u": self.u[s]}

    def columns(self) -> dict[str, np.ndarray]:
        """Flat named columns (time first), as written to CSV."""
        cols: dict[str, np.ndarray] = {"t": self.t}
        nq = self.q.shape[1]
        for i in range(nq):
            name = f"theta{i + 1}" if i < self.n_joints else f"delta{i - self.n_joints + 1}"
            cols[name] = self.q[:, i]
        for i in range(nq):
            name = f"theta{i + 1}_dot" if i < self.n_joints else f"delta{i - self.n_joints + 1}_dot"
            cols[name] = self.qd[:, i]
        for k, ax in enumerate("xyz"):
            cols[f"tip_{ax}"] = self.tip[:, k]
        for j in range(self.strain.shape[1]):
            for k, kind in enumerate(("in", "out", "tors")):
                cols[f"strain{j + 1}_{kind}"] = self.strain[:, j, k]
        for i in range(self.u.shape[1]):
            cols[f"u{i + 1}"] = self.u[:, i]
        return cols

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the log to ``path``: ``.csv`` (one header line, named columns) or ``.npz``."""
        path = Path(path)
        if path.suffix == ".npz":
            with atomic_path(path) as tmp:
                np.savez(
                    tmp, t=self.t, q=self.q, qd=self.qd, tip=self.tip, strain=self.strain,
                    u=self.u, n_joints=self.n_joints,
                )
        elif path.suffix == ".csv":
            cols = self.columns()
            data = np.column_stack(list(cols.values())) if len(self) else np.empty((0, len(cols)))
            with atomic_path(path) as tmp:
                np.savetxt(tmp, data, delimiter=",", header=",".join(cols), comments="")
        else:
            raise FlexarmError(f"log file {str(path)!r} must end in .csv or .npz")
        return path

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> SimulationLog:
        """Read a log written by :meth:`save` (``.npz``, or ``.csv`` with its header of
        named columns: t, theta*, delta*, their rates, tip_*, strain*, u*)."""
        path = Path(path)
        if not path.is_file():
            raise FlexarmError(f"log file {str(path)!r} not found")
        if path.suffix == ".csv":
            return cls._load_csv(path)
        try:
            with np.load(path) as z:
                return cls(
                    t=z["t"], q=z["q"], qd=z["qd"], tip=z["tip"], strain=z["strain"], u=z["u"],
                    n_joints=int(z["n_joints"]),
                )
        except READ_ERRORS as exc:
            raise FlexarmError(f"log file {str(path)!r} is not a flexarm log (.npz with t, q, "
                               f"qd, tip, strain, u, n_joints): {exc}") from None

    @classmethod
    def _load_csv(cls, path: Path) -> SimulationLog:
        try:
            with open(path, encoding="utf-8") as fh:
                names = fh.readline().strip().split(",")
            data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
        except (OSError, UnicodeDecodeError, ValueError) as exc:
            raise FlexarmError(f"log file {str(path)!r} is not a numeric CSV log: {exc}") from None
        col = {n: k for k, n in enumerate(names)}
        theta = [n for n in names if re.fullmatch(r"theta\d+", n)]
        delta = [n for n in names if re.fullmatch(r"delta\d+", n)]
        need = ["t", *theta, *delta, *(f"{n}_dot" for n in theta + delta),
                "tip_x", "tip_y", "tip_z"]
        missing = [n for n in need if n not in col]
        if not theta or missing or data.shape[1] != len(names):
            raise FlexarmError(f"log file {str(path)!r} is not a flexarm log: header "
                               f"{','.join(names[:6])}... lacks "
                               f"{', '.join(missing) or 'joint-angle columns theta1..'}")

        def cols(keys):
            return data[:, [col[k] for k in keys]] if keys else np.zeros((len(data), 0))

        n_links = len([n for n in names if re.fullmatch(r"strain\d+_in", n)])
        strain = cols([f"strain{j + 1}_{k}" for j in range(n_links)
                       for k in ("in", "out", "tors")]).reshape(len(data), n_links, 3)
        u = cols([n for n in names if re.fullmatch(r"u\d+", n)])
        return cls(t=data[:, col["t"]], q=cols(theta + delta),
                   qd=cols([f"{n}_dot" for n in theta + delta]),
                   tip=cols(["tip_x", "tip_y", "tip_z"]), strain=strain, u=u,
                   n_joints=len(theta))
