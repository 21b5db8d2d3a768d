"""Filtered inverse: ``u = G^{-1} F r`` with a low-pass filter F that makes it proper.

The Silverman inverse (:mod:`flexarm.inversion.silverman`) needs the output derivatives
``y_i^(r_i)``. A low-pass filter ``F_i(s) = a_0 / (s^N + a_{N-1} s^{N-1} + ... + a_0)`` of
order ``N >= r_i`` per reference channel, realised in controllable canonical form, provides
the filtered reference ``rho_i = F_i r_i`` and its derivatives as states
``z_i = (rho_i, rho_i', ..., rho_i^(N-1))`` and ``rho_i^(N) = -a . z_i + a_0 r_i``. Feeding
``v_i = rho_i^(r_i)`` to the inverse gives the proper system ``H = G^{-1} F`` from r to u
with ``G H = F``: unit gain below the cutoff, high-frequency gain of the inverse rolled off
(seed 000, section 5: "filtered inverse system", 50 Hz cutoff, well above the 3 Hz mode).

The inverse's ``sum r_i`` poles at the origin (integrator chains rebuilding
``y, ..., y^(r_i - 1)`` from v) would stay in H as uncontrollable marginal modes (the
seed's neglected "pole near the origin"). Since the filter also knows
``xi = (rho_i, ..., rho_i^(r_i - 1))``, we add the output injection
``-L (T_xi xhat - xi)`` to the inverse's state equation. Along every trajectory from rest
``T_xi xhat = xi``, so the transfer function is unchanged, while the chain modes move to
``-lambda`` (``(s + lambda)^(r_i)``, default lambda = the cutoff in rad/s). H's poles are then
the filter poles, those chain poles and the model's transmission zeros.

Discrete time: the same construction with advances instead of derivatives (states
``rho(k), ..., rho(k + N - 1)``); filter poles ``exp(p dt)`` (matched), DC gain 1, chain
poles ``exp(-lambda dt)``.

Use in a 0.01 s loop: :meth:`FilteredInverse.discretize` gives the exact first-order-hold
equivalent at the loop period (exact for piecewise-linear references, stable whatever the
cutoff, including 50 Hz at 100 Hz sampling), :meth:`FilteredInverse.stepper` wraps it with
``reset()`` / ``step(r)``; :meth:`FilteredInverse.simulate` runs the continuous system on a
whole reference with :func:`scipy.signal.lsim` (feedforward computed off line).

References
----------
Seed 000, section 5 and Fig. 11 (filtered inverse control system), ref. [10] (Njeri et al.,
filtered inverse controller).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import control
import numpy as np
import scipy.signal

from flexarm.errors import FlexarmError, require_positive
from flexarm.inversion.silverman import SilvermanInverse, silverman_inverse
from flexarm.lti import abcd, steady_state

__all__ = ["FilteredInverse", "InverseStepper", "filtered_inverse", "interval_mean",
           "lowpass_filter"]

FILTER_KINDS = ("butterworth", "binomial", "bessel")


def _filter_poles(order: int, wc: float, kind: str) -> np.ndarray:
    if kind == "butterworth":
        _, p, _ = scipy.signal.buttap(order)
    elif kind == "bessel":
        _, p, _ = scipy.signal.besselap(order, norm="mag")
    elif kind == "binomial":
        p = -np.ones(order)
    else:
        raise FlexarmError(f"filter kind must be one of {', '.join(FILTER_KINDS)}, got {kind!r}")
    return np.asarray(p, dtype=complex) * wc


def _denominator(order: int, cutoff_hz: float, kind: str, dt: float) -> tuple[np.ndarray, float]:
    """Monic denominator [1, c_1, ..., c_N] and numerator constant b0 (DC gain 1)."""
    p = _filter_poles(order, 2 * np.pi * cutoff_hz, kind)
    if dt:
        p = np.exp(p * dt)
    den = np.real(np.poly(p))
    b0 = float(np.sum(den)) if dt else float(den[-1])
    return den, b0


def _companion(den: np.ndarray, b0: float, scale: float = 1.0):
    """Controllable canonical form with states ``rho^(k) / scale^k`` (k = 0..N-1).

    Returns (A, B, S, last) with ``S = diag(scale^k)`` (``rho^(k) = S_kk z_k``) and ``last``
    the row giving ``rho^(N) = last . z + b0 r``. Scaling by the cutoff keeps the entries
    O(cutoff) instead of O(cutoff^N).
    """
    N = den.size - 1
    A = np.zeros((N, N))
    A[:-1, 1:] = np.eye(N - 1)
    A[-1] = -den[1:][::-1]
    B = np.zeros((N, 1))
    B[-1, 0] = b0
    S = scale ** np.arange(N, dtype=float)
    return (A * S[None, :]) / S[:, None], B / S[:, None], S, A[-1] * S


def lowpass_filter(order: int, cutoff_hz: float = 50.0, kind: str = "butterworth",
                   dt: float = 0.0) -> control.StateSpace:
    """SISO low-pass ``F = a_0 / den`` (DC gain 1) as ``control.StateSpace`` in controllable
    canonical form (state k = k-th derivative of the filtered signal divided by
    ``(2 pi cutoff)^k``; discrete: the advances ``rho(k + j)``).

    Parameters: order N >= 1, cutoff [Hz] (-3 dB for Butterworth), kind
    ("butterworth", "binomial" = N-fold real pole, "bessel"), dt = 0 continuous, else
    sampling interval [s] (poles matched, ``z = exp(p dt)``).
    """
    order = int(order)
    if order < 1:
        raise FlexarmError(f"filter order must be >= 1, got {order}")
    cutoff_hz = require_positive("cutoff_hz", cutoff_hz)
    den, b0 = _denominator(order, cutoff_hz, kind, dt)
    A, B, _, _ = _companion(den, b0, 1.0 if dt else 2 * np.pi * cutoff_hz)
    C = np.zeros((1, order))
    C[0, 0] = 1.0
    return control.ss(A, B, C, [[0.0]], dt if dt else 0)


@dataclass(frozen=True)
class FilteredInverse:
    """``H = G^{-1} F`` from the reference r (p) to the input u (m).

    Attributes
    ----------
    system : control.StateSpace, r -> u (states: filter states, then the inverse's n).
    filter : control.StateSpace, the p x p diagonal low-pass F (``G H = F``).
    inverse : SilvermanInverse used.
    order : tuple of int, filter order per channel (>= relative degree).
    cutoff_hz : float [Hz]; kind : str; chain_pole : float [rad/s].
    """

    system: control.StateSpace
    filter: control.StateSpace
    inverse: SilvermanInverse
    order: tuple[int, ...]
    cutoff_hz: float
    kind: str
    chain_pole: float

    @property
    def dt(self) -> float:
        return self.inverse.dt

    @property
    def poles(self) -> np.ndarray:
        return np.linalg.eigvals(np.asarray(self.system.A))

    def simulate(self, t, r, x0=None) -> np.ndarray:
        """u (N, m) for the reference r (N, p) sampled at t (N,) [s].

        ``x0``: the initial state (None: at rest, zero; ``"steady"``: the steady state of
        ``r[0]``, :func:`flexarm.lti.steady_state`, so a reference that starts at rest has
        no start transient). Continuous systems use :func:`scipy.signal.lsim` (exact for r
        linear between samples), discrete ones :func:`scipy.signal.dlsim` (t must then be
        spaced by ``dt``).
        """
        t = np.asarray(t, dtype=float).ravel()
        r = np.asarray(r, dtype=float)
        if r.ndim == 1:
            r = r[:, None]
        p = self.system.ninputs
        if r.shape != (t.size, p):
            raise FlexarmError(f"reference must be ({t.size}, {p}), got {r.shape}")
        if not (np.all(np.isfinite(r)) and np.all(np.isfinite(t))):
            raise FlexarmError("reference contains NaN or infinite values")
        S = self.system
        if isinstance(x0, str):
            if x0 != "steady":
                raise FlexarmError(f"x0 must be None, 'steady' or a state, got {x0!r}")
            x0 = steady_state(S, r[0])
        mats = abcd(S)[:4]
        if self.dt:
            if t.size > 1 and not np.allclose(np.diff(t), self.dt, rtol=1e-6):
                raise FlexarmError(f"time must be spaced by the model's dt = {self.dt} s")
            _, u, _ = scipy.signal.dlsim((*mats, self.dt), r, x0=x0)
        else:
            _, u, _ = scipy.signal.lsim(mats, r, t, X0=x0)
        u = np.asarray(u)
        return u[:, None] if u.ndim == 1 else u

    def discretize(self, dt: float, method: str = "foh") -> control.StateSpace:
        """Exact discrete equivalent at the loop period ``dt`` [s] (continuous systems).

        ``method="foh"`` is exact for references that are linear between samples, "zoh"
        for references held between samples.
        """
        dt = require_positive("dt", dt)
        if self.dt:
            if not np.isclose(dt, self.dt):
                raise FlexarmError(f"the filtered inverse is already discrete with dt={self.dt}")
            return self.system
        if method not in ("foh", "zoh", "tustin"):
            raise FlexarmError(f"method must be foh, zoh or tustin, got {method!r}")
        return control.sample_system(self.system, dt, method=method)

    def stepper(self, dt: float, method: str = "foh") -> InverseStepper:
        """A ``reset()`` / ``step(r) -> u`` object running :meth:`discretize` at ``dt``."""
        return InverseStepper(self.discretize(dt, method))


class InverseStepper:
    """Runs a discrete filtered inverse sample by sample: ``u_k = step(r_k)``."""

    def __init__(self, sys: control.StateSpace):
        self._A, self._B, self._C, self._D, _ = abcd(sys)
        self.dt = float(sys.dt)
        self.x = np.zeros(self._A.shape[0])

    def reset(self, x0=None) -> None:
        self.x = np.zeros(self._A.shape[0]) if x0 is None else np.asarray(x0, float).copy()

    def step(self, r) -> np.ndarray:
        r = np.asarray(r, dtype=float).ravel()
        u = self._C @ self.x + self._D @ r
        self.x = self._A @ self.x + self._B @ r
        return u


def _chain_gain_rows(r: int, lam: float, dt: float) -> np.ndarray:
    """Coefficients [c_0, ..., c_{r-1}] of (s + lam)^r (discrete: (z - exp(-lam dt))^r)."""
    root = np.exp(-lam * dt) if dt else -lam
    return np.real(np.poly(np.full(r, root)))[1:][::-1]


def filtered_inverse(model, cutoff_hz: float = 50.0, order: int | Sequence[int] | None = None,
                     kind: str = "butterworth", chain_pole: float | None = None,
                     allow_unstable: bool = False) -> FilteredInverse:
    """Filtered inverse ``G^{-1} F`` of a square model (seed 000, section 5, Fig. 11).

    Parameters
    ----------
    model : control.StateSpace, (A, B, C, D[, dt]) or a :class:`SilvermanInverse`
        The model G (continuous or discrete), e.g. ``IdentifiedModel.to_continuous()``.
    cutoff_hz : float
        Low-pass cutoff [Hz] (seed: 50 Hz).
    order : int or per-output sequence, default max relative degree
        Filter order, each >= the output's relative degree (so that H is proper).
    kind : "butterworth" (default), "binomial" or "bessel".
    chain_pole : float [rad/s], default 2 pi cutoff
        Where the inverse's integrator-chain modes are moved (see the module docstring).
    allow_unstable : bool
        Build H even if the model is non-minimum-phase (H is then unstable); otherwise a
        :class:`FlexarmError` names the unstable zeros.

    Returns
    -------
    FilteredInverse with ``system`` (r -> u) satisfying ``G H = F``.
    """
    inv = model if isinstance(model, SilvermanInverse) else silverman_inverse(model)
    if inv.unstable_zeros.size and not allow_unstable:
        raise FlexarmError(
            "the model is non-minimum-phase, its inverse is unstable (zeros "
            + ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" for z in inv.unstable_zeros)
            + "); use closest_minimum_phase(model) first or allow_unstable=True"
        )
    cutoff_hz = require_positive("cutoff_hz", cutoff_hz)
    dt = inv.dt
    if dt and cutoff_hz >= 0.5 / dt:
        raise FlexarmError(f"cutoff {cutoff_hz} Hz must be below the Nyquist frequency "
                           f"{0.5 / dt} Hz of the discrete model")
    rdeg = inv.relative_degree
    p = len(rdeg)
    rmax = max(rdeg)
    orders = (max(rmax, 1),) * p if order is None else (
        (int(order),) * p if np.isscalar(order) else tuple(int(o) for o in order))
    if len(orders) != p:
        raise FlexarmError(f"order must give one filter order per output ({p}), got {orders}")
    for i, (o, ri) in enumerate(zip(orders, rdeg)):
        if o < max(ri, 1):
            raise FlexarmError(f"filter order {o} for output {i + 1} is below its relative "
                               f"degree {ri}: G^-1 F would not be proper")
    lam = 2 * np.pi * cutoff_hz if chain_pole is None else require_positive(
        "chain_pole", chain_pole)

    # filter blocks, and the maps z -> xi, (z, r) -> v
    nz = sum(orders)
    Af = np.zeros((nz, nz))
    Bf = np.zeros((nz, p))
    Sxi = np.zeros((sum(rdeg), nz))
    Sv = np.zeros((p, nz))
    Tv = np.zeros((p, p))
    Fblocks = []
    off = row = 0
    for i, (o, ri) in enumerate(zip(orders, rdeg)):
        den, b0 = _denominator(o, cutoff_hz, kind, dt)
        Ai, Bi, Si, last = _companion(den, b0, 1.0 if dt else 2 * np.pi * cutoff_hz)
        Af[off:off + o, off:off + o] = Ai
        Bf[off:off + o, i] = Bi[:, 0]
        for k in range(ri):
            Sxi[row + k, off + k] = Si[k]
        if ri < o:
            Sv[i, off + ri] = Si[ri]
        else:
            Sv[i, off:off + o] = last
            Tv[i, i] = b0
        Fblocks.append((Ai, Bi))
        off += o
        row += ri

    # output injection that moves the chain modes to -lam
    nr = sum(rdeg)
    if nr:
        Ke = np.zeros((nr, nr))
        row = 0
        for ri in rdeg:
            if ri:
                Ke[row + ri - 1, row:row + ri] = _chain_gain_rows(ri, lam, dt)
            row += ri
        L = np.linalg.pinv(inv.T_xi) @ Ke
    else:
        L = np.zeros((inv.A.shape[0], 0))
    Ah, Bh, Ch, Dh = inv.A, inv.B, inv.C, inv.D
    n = Ah.shape[0]
    A = np.block([[Af, np.zeros((nz, n))], [Bh @ Sv + L @ Sxi, Ah - L @ inv.T_xi]])
    B = np.vstack([Bf, Bh @ Tv])
    C = np.hstack([Dh @ Sv, Ch])
    D = Dh @ Tv
    system = control.ss(A, B, C, D, dt if dt else 0)

    FA = np.zeros((nz, nz))
    FB = np.zeros((nz, p))
    FC = np.zeros((p, nz))
    off = 0
    for i, (Ai, Bi) in enumerate(Fblocks):
        o = Ai.shape[0]
        FA[off:off + o, off:off + o] = Ai
        FB[off:off + o, i] = Bi[:, 0]
        FC[i, off] = 1.0
        off += o
    filt = control.ss(FA, FB, FC, np.zeros((p, p)), dt if dt else 0)
    return FilteredInverse(system=system, filter=filt, inverse=inv, order=orders,
                           cutoff_hz=cutoff_hz, kind=kind, chain_pole=lam)


def interval_mean(x, n: int) -> np.ndarray:
    """Centred running mean of x (K, ...) over ``n`` grid steps (trapezoid weights
    ``[1/2, 1, ..., 1, 1/2] / n``; end values held): on a grid of step h, the mean of the
    piecewise-linear signal over ``[t - n h / 2, t + n h / 2]`` for even n.

    A filtered inverse run on a fine grid for a loop of period ``n h``: the sample held
    over one period should be the mean of the continuous input over it, which this gives
    when the loop samples it half a period ahead (the plain sample would lag by half a
    period; paper, section 5: the inverse's output feeds a 0.01 s loop)."""
    import scipy.ndimage

    n = int(n)
    if n < 1:
        raise FlexarmError(f"averaging window must be >= 1 grid step, got {n}")
    w = np.ones(n + 1)
    w[[0, -1]] = 0.5
    return scipy.ndimage.convolve1d(np.asarray(x, dtype=float), w / n, axis=0, mode="nearest")
