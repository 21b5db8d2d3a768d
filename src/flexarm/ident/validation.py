"""Model validation: simulation, one-step prediction, NRMSE fit and VAF, comparison plots.

Fit (as MATLAB's ``compare``), per output channel i, in percent::

    fit_i = 100 (1 - ||y_i - yhat_i|| / ||y_i - mean(y_i)||)

Variance accounted for::

    VAF_i = 100 (1 - var(y_i - yhat_i) / var(y_i))
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flexarm.errors import FlexarmError
from flexarm.ident.data import IOData
from flexarm.ident.model import IdentifiedModel
from flexarm.ident.recursion import recursion


@dataclass(frozen=True)
class Comparison:
    """Measured and model outputs on one record.

    Attributes: ``kind`` ("simulation" or "prediction"), ``time`` (N,) [s], ``y`` (N, p)
    measured (deviation from the model's operating point), ``y_model`` (N, p),
    ``fit_percent`` (p,), ``vaf_percent`` (p,), ``output_names``.
    """

    kind: str
    time: np.ndarray
    y: np.ndarray
    y_model: np.ndarray
    fit_percent: np.ndarray
    vaf_percent: np.ndarray
    output_names: tuple[str, ...]


def fit_percent(y, y_model) -> np.ndarray:
    """NRMSE fit per output column [%] (100 = perfect, can be negative)."""
    y, yh = np.atleast_2d(np.asarray(y, float)), np.atleast_2d(np.asarray(y_model, float))
    num = np.linalg.norm(y - yh, axis=0)
    den = np.linalg.norm(y - y.mean(axis=0), axis=0)
    return 100.0 * (1.0 - num / np.where(den > 0, den, np.nan))


def vaf_percent(y, y_model) -> np.ndarray:
    """Variance accounted for per output column [%]."""
    y, yh = np.atleast_2d(np.asarray(y, float)), np.atleast_2d(np.asarray(y_model, float))
    v = y.var(axis=0)
    return 100.0 * (1.0 - (y - yh).var(axis=0) / np.where(v > 0, v, np.nan))


def _aligned(model: IdentifiedModel, data: IOData) -> tuple[np.ndarray, np.ndarray]:
    """u, y of ``data`` as deviations from the model's operating point."""
    if data.n_inputs != model.n_inputs or data.n_outputs != model.n_outputs:
        raise FlexarmError(
            f"data has {data.n_inputs} inputs / {data.n_outputs} outputs, the model "
            f"{model.n_inputs} / {model.n_outputs}"
        )
    du = data.u_offset - model.u_offset
    dy = data.y_offset - model.y_offset
    u = data.u + du if np.any(du) else data.u
    y = data.y + dy if np.any(dy) else data.y
    return u, y


def dsim(A, B, C, D, u, x0=None, chunk: int = 65536, return_state: bool = False):
    """Outputs (N, p) of ``x_{k+1} = A x_k + B u_k, y_k = C x_k + D u_k`` from ``x0``
    (and the state ``x_N`` after the last sample with ``return_state``).

    Diagonalisable A (eigenvector condition number < 1e8): modal coordinates, one
    first-order recursion per pole (:func:`flexarm.ident.recursion.recursion`) over chunks
    of ``chunk`` samples with the states carried over; otherwise
    :func:`scipy.signal.dlsim`.
    """
    A, B, C, D = (np.asarray(x, dtype=float) for x in (A, B, C, D))
    u = np.asarray(u, dtype=float)
    n = A.shape[0]
    N, p = u.shape[0], C.shape[0]
    x0 = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float)
    if n == 0:
        return (u @ D.T, x0) if return_state else u @ D.T
    lam, V = np.linalg.eig(A)
    if not np.all(np.isfinite(lam)) or np.linalg.cond(V) > 1e8:
        import scipy.signal

        _, y, xs = scipy.signal.dlsim((A, B, C, D, 1.0), u, x0=x0)
        y = np.asarray(y).reshape(N, p)
        if return_state:
            xs = np.atleast_2d(xs)
            return y, A @ xs[-1] + B @ u[-1]
        return y
    Vinv = np.linalg.inv(V)
    Bm, Cm = Vinv @ B, C @ V
    state = (Vinv @ x0).astype(np.result_type(Bm, complex))
    y = np.empty((N, p))
    for start in range(0, N, chunk):
        stop = min(start + chunk, N)
        uc = u[start:stop]
        w = (uc @ Bm.T).astype(state.dtype)
        v = np.empty_like(w)  # x_k = λ x_{k-1} + v_k with v_0 = x_start, v_k = w_{k-1}
        v[0] = state
        v[1:] = w[:-1]
        x = recursion(lam, v)
        state = lam * x[-1] + w[-1]
        y[start:stop] = (x @ Cm.T).real + uc @ D.T
    if return_state:
        return y, (V @ state).real
    return y


def residual_stats(model: IdentifiedModel, u: np.ndarray, y: np.ndarray,
                   chunk: int = 65536) -> tuple[np.ndarray, np.ndarray]:
    """``(fit_percent (p,), residual covariance (p, p))`` of the simulation (least-squares
    x0) on deviation arrays, chunk by chunk: no output-sized array is formed."""
    u = _delayed_input(model, u)
    A, B, C, D = model.A, model.B, model.C, model.D
    n, p = model.order, model.n_outputs
    x = _initial_state(A, B, C, D, u, y, initial_samples(n))
    N = u.shape[0]
    ee = np.zeros((p, p))
    s1, s2 = np.zeros(p), np.zeros(p)
    for start in range(0, N, chunk):
        stop = min(start + chunk, N)
        yh, x = dsim(A, B, C, D, u[start:stop], x, return_state=True)
        r = y[start:stop] - yh
        ee += r.T @ r
        s1 += y[start:stop].sum(axis=0)
        s2 += np.einsum("ij,ij->j", y[start:stop], y[start:stop])
    den = np.sqrt(np.maximum(s2 - s1 * s1 / N, 0.0))
    fit = 100.0 * (1.0 - np.sqrt(np.diag(ee)) / np.where(den > 0, den, np.nan))
    return fit, ee / N


def _initial_state(A, B, C, D, u, y, n_init):
    """Least-squares x0 from the first ``n_init`` samples: y_k - y0_k = C A^k x0."""
    n = A.shape[0]
    n_init = int(min(n_init, u.shape[0]))
    y0 = dsim(A, B, C, D, u[:n_init], np.zeros(n))
    obs = np.empty((n_init, C.shape[0], n))
    M = C.copy()
    for k in range(n_init):
        obs[k] = M
        M = M @ A
    x0 = np.linalg.lstsq(obs.reshape(-1, n), (y[:n_init] - y0).reshape(-1), rcond=None)[0]
    return x0


def _delayed_input(model: IdentifiedModel, u: np.ndarray) -> np.ndarray:
    if not np.any(model.input_delay):
        return u
    from flexarm.ident.refit import _delayed

    return _delayed(u, model.input_delay, 0, u.shape[0])


def initial_samples(order: int) -> int:
    """Samples used for the least-squares initial state: ``max(1000, 20 n)``."""
    return max(1000, 20 * int(order))


def simulate_arrays(model: IdentifiedModel, u: np.ndarray, y: np.ndarray | None = None,
                    ) -> np.ndarray:
    """Simulated outputs for deviation inputs ``u`` (N, m); with ``y`` given the initial
    state is fitted by least squares to its first :func:`initial_samples` samples."""
    u = _delayed_input(model, u)
    A, B, C, D = model.A, model.B, model.C, model.D
    x0 = (_initial_state(A, B, C, D, u, y, initial_samples(model.order)) if y is not None
          else np.zeros(model.order))
    return dsim(A, B, C, D, u, x0)


def simulate(model: IdentifiedModel, data: IOData, estimate_x0: bool = True) -> np.ndarray:
    """Simulated outputs (N, p) of the deterministic part driven by ``data.u``.

    With ``estimate_x0`` the initial state is fitted by least squares to the first
    :func:`initial_samples` samples (as MATLAB ``compare``); otherwise x0 = 0.
    """
    u, y = _aligned(model, data)
    return simulate_arrays(model, u, y if estimate_x0 else None)


def predict(model: IdentifiedModel, data: IOData) -> np.ndarray:
    """One-step-ahead predictions (N, p) with the Kalman predictor (x0 = 0).

    ``x_{k+1} = (A - K C) x_k + (B - K D) u_k + K y_k``, ``yhat_k = C x_k + D u_k``.
    """
    u, y = _aligned(model, data)
    u = _delayed_input(model, u)
    A, B, C, D, K = model.A, model.B, model.C, model.D, model.K
    Bp = np.hstack([B - K @ D, K])
    Dp = np.hstack([D, np.zeros((model.n_outputs, model.n_outputs))])
    return dsim(A - K @ C, Bp, C, Dp, np.hstack([u, y]), np.zeros(model.order))


def compare(model: IdentifiedModel, data: IOData, kind: str = "simulation") -> Comparison:
    """Fit and VAF of the model on ``data`` (typically held-out) by simulation or prediction."""
    if kind not in ("simulation", "prediction"):
        raise FlexarmError(f"kind must be 'simulation' or 'prediction', got {kind!r}")
    _, y = _aligned(model, data)
    yh = simulate(model, data) if kind == "simulation" else predict(model, data)
    return Comparison(kind=kind, time=data.time, y=y, y_model=yh, fit_percent=fit_percent(y, yh),
                      vaf_percent=vaf_percent(y, yh), output_names=data.output_names)


def plot_comparison(comparisons: Comparison | list[Comparison], path: str | os.PathLike[str],
                    title: str | None = None) -> Path:
    """PNG with one panel per output: measured vs model (one line per comparison)."""
    from matplotlib.figure import Figure

    from flexarm.io import save_figure

    comps = [comparisons] if isinstance(comparisons, Comparison) else list(comparisons)
    if not comps:
        raise FlexarmError("nothing to plot: no comparison given")
    first = comps[0]
    p = first.y.shape[1]
    fig = Figure(figsize=(8, 2.2 * p))
    axes = fig.subplots(p, 1, sharex=True, squeeze=False)
    for i in range(p):
        ax = axes[i, 0]
        ax.plot(first.time, first.y[:, i], color="0.3", lw=1.0, label="measured")
        for c in comps:
            ax.plot(c.time, c.y_model[:, i], lw=0.9,
                    label=f"{c.kind} (fit {c.fit_percent[i]:.1f} %)")
        ax.set_ylabel(first.output_names[i] if i < len(first.output_names) else f"y{i + 1}")
        ax.legend(loc="upper right", fontsize=7)
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("time [s]")
    if title:
        fig.suptitle(title)
    return save_figure(fig, path)
