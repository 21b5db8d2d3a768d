"""Residual analysis (MATLAB ``resid``): are the innovations white and independent of u?

For the one-step prediction errors ``e_k = y_k - yhat_k`` of the Kalman predictor
(:func:`flexarm.ident.validation.predict`) on a record of N samples:

* auto-correlation of each output's residual, normalised, ``r_ee(τ) = Σ e_k e_{k+τ} /
  Σ e_k^2`` for τ = 0..M;
* cross-correlation of each input with each residual, ``r_ue(τ) = Σ u_k e_{k+τ} /
  sqrt(Σ u_k^2 Σ e_k^2)`` for τ = -M..M (τ > 0: e after u).

For a white residual independent of u these are asymptotically normal with standard
deviation ``1/sqrt(N)``; the 99 % bound is ``z_{0.995} / sqrt(N) = 2.576 / sqrt(N)``
(Ljung 1999, sec. 16.6). The first samples (``initial_samples``) are dropped: the
predictor starts from x0 = 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.signal
import scipy.stats

from flexarm.errors import FlexarmError

CONFIDENCE = 0.99


@dataclass(frozen=True)
class ResidualAnalysis:
    """Correlations of the residuals and the 99 % bound (see the module docstring).

    ``lags`` (M + 1,), ``auto`` (M + 1, p); ``cross_lags`` (2M + 1,), ``cross``
    (2M + 1, m, p); ``bound`` (scalar); ``auto_outside`` (p,) count of lags 1..M outside
    the bound, ``cross_outside`` (m, p); ``n_samples``.
    """

    lags: np.ndarray
    auto: np.ndarray
    cross_lags: np.ndarray
    cross: np.ndarray
    bound: float
    auto_outside: np.ndarray
    cross_outside: np.ndarray
    n_samples: int
    output_names: tuple[str, ...] = ()
    input_names: tuple[str, ...] = ()

    def as_dict(self) -> dict:
        """Plain summary for JSON (the correlations themselves included)."""
        return {"confidence": CONFIDENCE, "bound": self.bound, "max_lag": int(self.lags[-1]),
                "n_samples": self.n_samples,
                "whiteness_outside": self.auto_outside, "independence_outside":
                self.cross_outside, "auto": self.auto, "cross": self.cross}


def _xcorr(a: np.ndarray, b: np.ndarray, M: int) -> np.ndarray:
    """Σ a_k b_{k+τ} for τ = -M..M (FFT)."""
    c = scipy.signal.correlate(b, a, mode="full", method="fft")  # index N-1 = lag 0
    mid = a.size - 1
    return c[mid - M: mid + M + 1]


def residual_analysis(model, data, max_lag: int = 25, skip: int | None = None
                      ) -> ResidualAnalysis:
    """Residual correlations of ``model`` on ``data`` (module docstring)."""
    from flexarm.ident.validation import _aligned, initial_samples, predict

    M = int(max_lag)
    if M < 1:
        raise FlexarmError(f"max_lag must be >= 1, got {max_lag}")
    u, y = _aligned(model, data)
    e = y - predict(model, data)
    s = min(initial_samples(model.order) if skip is None else int(skip), u.shape[0] // 4)
    u, e = u[s:], e[s:]
    N = e.shape[0]
    if N <= 2 * M:
        raise FlexarmError(f"too few samples ({N}) for residual lags up to {M}")
    m, p = u.shape[1], e.shape[1]
    ee = np.einsum("ij,ij->j", e, e)
    uu = np.einsum("ij,ij->j", u, u)
    auto = np.empty((M + 1, p))
    for i in range(p):
        auto[:, i] = _xcorr(e[:, i], e[:, i], M)[M:] / max(ee[i], 1e-300)
    cross = np.empty((2 * M + 1, m, p))
    for j in range(m):
        for i in range(p):
            cross[:, j, i] = _xcorr(u[:, j], e[:, i], M) / max(np.sqrt(uu[j] * ee[i]), 1e-300)
    bound = float(scipy.stats.norm.ppf(0.5 + CONFIDENCE / 2) / np.sqrt(N))
    return ResidualAnalysis(
        lags=np.arange(M + 1), auto=auto, cross_lags=np.arange(-M, M + 1), cross=cross,
        bound=bound, auto_outside=(np.abs(auto[1:]) > bound).sum(axis=0),
        cross_outside=(np.abs(cross) > bound).sum(axis=0), n_samples=N,
        output_names=tuple(data.output_names), input_names=tuple(data.input_names))


def plot_residuals(res: ResidualAnalysis, path) -> object:
    """PNG: residual auto-correlations (top row) and input cross-correlations, 99 % band."""
    from matplotlib.figure import Figure

    from flexarm.io import save_figure

    p = res.auto.shape[1]
    m = res.cross.shape[1]
    fig = Figure(figsize=(3.2 * p, 2.2 * (1 + m)))
    axs = fig.subplots(1 + m, p, squeeze=False)
    for i in range(p):
        ax = axs[0, i]
        ax.stem(res.lags, res.auto[:, i], basefmt=" ")
        ax.axhspan(-res.bound, res.bound, color="0.85")
        ax.set_title(f"r_ee {res.output_names[i] if res.output_names else i + 1}", fontsize=8)
        for j in range(m):
            ax = axs[1 + j, i]
            ax.stem(res.cross_lags, res.cross[:, j, i], basefmt=" ")
            ax.axhspan(-res.bound, res.bound, color="0.85")
            ax.set_title(f"r_ue {res.input_names[j] if res.input_names else j + 1}", fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path)
