"""Rest-to-rest profiles: a path from one value to another that starts and ends at rest.

One polynomial family, three representations, and the bang-bang profiles:

- :func:`blend_coefficients` — the normalised blend ``s(tau)`` on [0, 1] of odd degree
  ``2k + 1`` with ``s(0) = 0``, ``s(1) = 1`` and derivatives 1..k zero at both ends
  (``10 tau^3 - 15 tau^4 + 6 tau^5`` for degree 5), used by
  :class:`~flexarm.trajectory.polynomial.PolynomialTrajectory`;
- :func:`rest_to_rest_polynomial` — the same polynomial scaled to ``y0 -> yf`` in ``T``
  seconds, in ascending powers of t (stable inversion takes its derivatives as rows,
  :func:`rest_to_rest_derivatives`);
- :func:`rest_to_rest_bernstein` — the same polynomial in Bernstein form (a scipy
  ``BPoly``): exact and well conditioned, its high derivatives stay accurate (the flat
  outputs need up to the 4 n_e + 3 rd);
- :func:`bang_bang_profile` — a smoothed bang-bang acceleration (polynomial phases), and
  :func:`bang_bang_acceleration` — the plain one (``+a`` then ``-a``).

References
----------
Lecture "Robots with flexible links" (seeds/002), sections "Joint trajectory tracking",
"Rest-to-rest motion" (degree 4 n_e + 3 on the flat output, the 19th-degree polynomial,
bang-bang variant) and "Inversion in the frequency domain" (bang-bang acceleration).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from math import comb

import numpy as np
from numpy.polynomial import polynomial as npoly
from scipy.interpolate import BPoly

from flexarm.errors import FlexarmError, require_finite_array, require_positive


def blend_coefficients(degree: int) -> np.ndarray:
    """Coefficients (ascending powers of tau in [0, 1]) of the normalised rest-to-rest blend.

    ``s(tau) = tau^(k+1) sum_{j=0}^{k} C(k+j, j) (1 - tau)^j`` with ``degree = 2k + 1``:
    ``s(0) = 0``, ``s(1) = 1`` and ``s^(i)(0) = s^(i)(1) = 0`` for ``i = 1..k``.
    Degree 5 gives ``10 tau^3 - 15 tau^4 + 6 tau^5``.
    """
    if int(degree) != degree or degree < 1 or degree % 2 == 0:
        raise FlexarmError(f"degree must be an odd integer >= 1, got {degree!r}")
    k = (int(degree) - 1) // 2
    c = np.zeros(1)
    for j in range(k + 1):
        term = npoly.polypow([1.0, -1.0], j) * comb(k + j, j)
        c = npoly.polyadd(c, term)
    c = npoly.polymul(c, np.r_[np.zeros(k + 1), 1.0])
    return np.trim_zeros(c, "b")


def _n_zero(n_zero) -> int:
    n = int(n_zero)
    if n < 0:
        raise FlexarmError(f"n_zero must be >= 0, got {n_zero}")
    return n


def rest_to_rest_polynomial(y0: float, yf: float, T: float, n_zero: int) -> np.ndarray:
    """Ascending coefficients (powers of t [s]) of the rest-to-rest polynomial of degree
    ``2 n_zero + 1`` on ``[0, T]``.

    It satisfies ``y(0) = y0``, ``y(T) = yf`` and ``y^(i)(0) = y^(i)(T) = 0`` for
    ``i = 1..n_zero`` (degree 7 for ``n_zero = 3``; degree ``4 n_e + 3`` for the flat
    output of a link with ``n_e`` modes, ``n_zero = 2 n_e + 1``):
    ``y(t) = y0 + (yf - y0) s(t/T)`` with ``s`` of :func:`blend_coefficients`.
    """
    T = require_positive("T", T)
    n = _n_zero(n_zero)
    c = blend_coefficients(2 * n + 1)
    c = np.pad(c, (0, max(0, 2 * n + 2 - c.size)))
    c = c / T ** np.arange(c.size) * (yf - y0)
    c[0] += y0
    return c


def polynomial_derivatives(coeffs: Sequence[float], t: np.ndarray, n_deriv: int) -> np.ndarray:
    """Values and derivatives of ``y(t) = sum_k coeffs[k] t^k`` (ascending powers).

    Returns an array of shape ``(n_deriv + 1, len(t))``: row ``k`` is ``y^(k)(t)``.
    """
    c = require_finite_array("coeffs", coeffs).ravel()
    t = np.asarray(t, dtype=float)
    P = np.polynomial.Polynomial(c)
    return np.vstack([P.deriv(k)(t) if k else P(t) for k in range(n_deriv + 1)])


def rest_to_rest_derivatives(
    y0: float, yf: float, T: float, t: np.ndarray, n_deriv: int, n_zero: int, t_start: float = 0.0
) -> np.ndarray:
    """The rest-to-rest polynomial (:func:`rest_to_rest_polynomial`) and its first
    ``n_deriv`` derivatives sampled on ``t`` [s], shape ``(n_deriv + 1, len(t))``.

    Held at ``y0`` before ``t_start`` and at ``yf`` after ``t_start + T`` (all derivatives
    zero there): the desired-output rows stable inversion takes.
    """
    c = rest_to_rest_polynomial(y0, yf, T, n_zero)
    t = np.asarray(t, dtype=float)
    tau = np.clip(t - t_start, 0.0, T)
    Y = polynomial_derivatives(c, tau, n_deriv)
    outside = (t < t_start) | (t > t_start + T)
    Y[1:, outside] = 0.0
    return Y


def rest_to_rest_bernstein(y0: float, yf: float, T: float, n_zero: int) -> BPoly:
    """Rest-to-rest polynomial on ``[0, T]`` of degree ``2 n_zero + 1`` in Bernstein form.

    ``y^(i)(0) = y^(i)(T) = 0`` for ``i = 1..n_zero`` (``n_zero = 2 n_e + 1`` gives the
    lecture's degree ``4 n_e + 3``; ``2 n_e + 3`` gives degree 19 for three modes and a
    torque with a continuous first derivative). The Bernstein coefficients are ``y0`` for
    ``j <= n_zero`` and ``yf`` for ``j > n_zero`` (exact; the ``BPoly``'s high
    derivatives stay accurate).
    """
    T = require_positive("T", T)
    n = _n_zero(n_zero)
    c = np.concatenate([np.full(n + 1, float(y0)), np.full(n + 1, float(yf))])
    return BPoly(c[:, None], np.array([0.0, T]))


def bang_bang_profile(y0: float, yf: float, T: float, n_cont: int, ramp: float = 0.1) -> BPoly:
    """Smoothed bang-bang acceleration profile: ``y'' = +a, -a`` with polynomial phases.

    ``y''`` rises from 0 to ``a`` on ``[0, ramp T]``, stays, switches to ``-a`` on
    ``[T/2 - ramp T, T/2 + ramp T]``, and returns to 0 on ``[T - ramp T, T]``; every phase
    is a smoothstep with ``n_cont`` vanishing derivatives at its ends, so ``y`` is
    ``C^(n_cont + 2)`` and ``y^(i)(0) = y^(i)(T) = 0`` for ``i = 1..n_cont + 2``. ``a`` is
    fixed by ``y(T) = yf``. Returns ``y`` [rad] on ``[0, T]`` (Bernstein pieces).
    """
    T = require_positive("T", T)
    if not 0.0 < ramp <= 0.25:
        raise FlexarmError(f"ramp must be in (0, 0.25] (fraction of T), got {ramp}")
    k = int(n_cont)
    tr = ramp * T
    bps = np.array([0.0, tr, T / 2 - tr, T / 2 + tr, T - tr, T])
    step = lambda lo, hi: np.concatenate([np.full(k + 1, lo), np.full(k + 1, hi)])
    pieces = [step(0.0, 1.0), step(1.0, 1.0), step(1.0, -1.0), step(-1.0, -1.0), step(-1.0, 0.0)]
    acc = BPoly(np.column_stack(pieces), bps)
    y = acc.antiderivative(2)
    scale = (yf - y0) / float(y(T))
    return BPoly(y.c * scale + y0, y.x)


def bang_bang_acceleration(
    amplitude: float, T: float, t_start: float = 0.0
) -> Callable[[np.ndarray], np.ndarray]:
    """Bang-bang acceleration ``+a`` on ``[t0, t0 + T/2)``, ``-a`` on ``[t0 + T/2, t0 + T)``.

    Rest-to-rest displacement ``a T^2 / 4`` [rad for a in rad/s^2]; zero mean. Returns a
    vectorised callable ``t [s] -> y''(t)``.
    """
    a = float(amplitude)
    T = require_positive("T", T)

    def f(t):
        t = np.asarray(t, dtype=float) - t_start
        return np.where((t >= 0) & (t < T / 2), a, 0.0) - np.where(
            (t >= T / 2) & (t < T), a, 0.0
        )

    return f


def profile_values(profiles: Sequence[BPoly], T: float, t, k: int = 0) -> np.ndarray:
    """The ``k``-th derivative of rest-to-rest profiles on ``[0, T]`` at times ``t`` [s],
    shape ``(len(profiles), len(t))``; outside ``[0, T]`` the profiles rest at their end
    values (derivatives zero)."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    out = np.vstack([(p.derivative(k) if k else p)(np.clip(t, 0.0, T)) for p in profiles])
    if k:
        out[:, (t < 0) | (t > T)] = 0.0
    return out
