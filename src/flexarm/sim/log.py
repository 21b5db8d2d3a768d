"""Simulation logs: time series as arrays, savable to CSV or NPZ."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flexarm.errors import FlexarmError
from flexarm.io import atomic_path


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
        """Read a log written by :meth:`save` in NPZ form."""
        with np.load(path) as z:
            return cls(
                t=z["t"], q=z["q"], qd=z["qd"], tip=z["tip"], strain=z["strain"], u=z["u"],
                n_joints=int(z["n_joints"]),
            )
