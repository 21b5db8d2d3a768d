"""Non-causal inversion in the frequency domain (FFT) of a linear flexible model.

Linear single link (or any linear model ``M q'' + D q' + K q = B tau`` with an output
``y = c q``, ``c = (1, c_e^T)``, ``q = (theta, delta)``): a zero-mean acceleration profile
``y_d''(t)`` that vanishes outside the motion is embedded as one period of a periodic
signal; with bilateral Fourier transforms at the acceleration level

    Y''(omega) = g11(omega) T(omega),    g11(omega) = -omega^2 c H(omega) B,
    H(omega) = (K - omega^2 M + j omega D)^(-1)

so ``T(omega) = r(omega) Y''(omega)`` with ``r = 1/g11`` and ``tau_d = IFFT(T)``. The torque
starts before and ends after the motion (pre-charging and discharging of the flexible
state); the poles of ``r`` are the zeros of the tip transfer function, so the tails decay
like ``exp(-|Re z| |t|)``.

The nonlinear multi-link arm is inverted by iterating this linear inversion along the
nominal trajectory: :mod:`flexarm.inversion.frequency_multilink`.

References
----------
Lecture "Robots with flexible links: modeling and control" (seeds/002), sections
"Inversion in the frequency domain" (computational procedure, remarks, application to
the two-link FLEXARM: "exponential convergence rate of iterations").
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg as sla

from flexarm.errors import FlexarmError, require_finite_array, require_positive
from flexarm.lti import second_order_system

__all__ = [
    "FrequencyInversionResult",
    "frequency_inversion",
    "lecture_g11",
    "output_transfer",
    "torque_support",
]


# --------------------------------------------------------------------------- helpers


def torque_support(t: np.ndarray, tau: np.ndarray, rel: float = 0.01) -> tuple[float, float]:
    """First and last time [s] where ``|tau| > rel max|tau|`` (the torque's support)."""
    tau = np.atleast_2d(tau)
    mag = np.max(np.abs(tau), axis=0)
    idx = np.flatnonzero(mag > rel * mag.max())
    if idx.size == 0:
        return float(t[0]), float(t[0])
    return float(t[idx[0]]), float(t[idx[-1]])


def _check_model(M, D, K, B, c):
    M = require_finite_array("M", M)
    K = require_finite_array("K", K)
    D = np.zeros_like(M) if D is None else require_finite_array("D", D)
    B = require_finite_array("B", B).reshape(M.shape[0], -1)
    c = require_finite_array("c", c).ravel()
    n = M.shape[0]
    if M.shape != (n, n) or K.shape != (n, n) or D.shape != (n, n) or c.size != n:
        raise FlexarmError(
            f"model shapes disagree: M {M.shape}, D {D.shape}, K {K.shape}, "
            f"B {B.shape}, c {c.shape}"
        )
    if B.shape[1] != 1:
        raise FlexarmError("frequency_inversion is single-input: B must have one column")
    return M, D, K, B, c


def output_transfer(M, D, K, B, c) -> control.StateSpace:
    """State space ``tau -> y = c q`` of ``M q'' + D q' + K q = B tau`` (state ``(q, q')``)."""
    M, D, K, B, c = _check_model(M, D, K, B, c)
    return second_order_system(M, D, K, B, c[None, :])


def lecture_g11(M, D, K, c_e, omega: float) -> complex:
    """``g11(omega)`` from the lecture's non-symmetric ``(y, delta)`` form (torque on theta).

    For ``M = [[m_tt, m_dt^T], [m_dt, m_dd]]``, ``D``, ``K`` acting on ``delta`` only and
    ``y = theta + c_e^T delta``::

        [[m_tt, m_dt^T - m_tt c_e^T], [m_dt, m_dd - m_dt c_e^T + D/(j w) - K/w^2]]
            (Y'', D'') = (T, 0)

    and ``g11`` is the (1, 1) entry of the inverse. Equal to :func:`frequency_inversion`'s
    ``-w^2 c H(w) B`` for ``B = (1, 0)``; kept as the lecture's formula for checking.
    """
    M = np.asarray(M, dtype=float)
    D = np.zeros_like(M) if D is None else np.asarray(D, dtype=float)
    K = np.asarray(K, dtype=float)
    ce = np.asarray(c_e, dtype=float).ravel()
    if omega == 0:
        raise FlexarmError("lecture_g11 needs omega != 0")
    mtt, mdt, mdd = M[0, 0], M[1:, 0], M[1:, 1:]
    G = np.empty(M.shape, dtype=complex)
    G[0, 0] = mtt
    G[0, 1:] = mdt - mtt * ce
    G[1:, 0] = mdt
    G[1:, 1:] = mdd - np.outer(mdt, ce) + D[1:, 1:] / (1j * omega) - K[1:, 1:] / omega**2
    return complex(np.linalg.inv(G)[0, 0])


def _rigid_limit(M, K, B, c) -> float:
    """``g11(0) = c N (N^T M N)^-1 N^T B``, N spanning the rigid modes (null space of K)."""
    N = sla.null_space(K)
    if N.shape[1] == 0:
        return 0.0
    return float(c @ N @ np.linalg.solve(N.T @ M @ N, N.T @ B[:, 0]))


# --------------------------------------------------------------------------- linear inversion


@dataclass(frozen=True)
class FrequencyInversionResult:
    """One period of the FFT inversion.

    Attributes
    ----------
    t : (N,) array
        Time grid of one period [s], centred on the motion.
    tau : (N,) array
        Feedforward torque [N m].
    ydd : (N,) array
        Sampled desired output acceleration [rad/s^2].
    delta, delta_dot, qdd : arrays
        Flexible coordinates ``(n - 1, N)``, their rates and all accelerations ``(n, N)``.
    omega : (N//2 + 1,) array
        Frequency samples [rad/s]; ``r`` the inverse ``1/g11`` there.
    support : (float, float)
        Torque support (|tau| above 1 % of its peak) [s].
    period : float
        Embedding period [s].
    """

    t: np.ndarray
    tau: np.ndarray
    ydd: np.ndarray
    delta: np.ndarray
    delta_dot: np.ndarray
    qdd: np.ndarray
    omega: np.ndarray
    r: np.ndarray
    support: tuple[float, float]
    period: float

    def torque_at(self, t: np.ndarray) -> np.ndarray:
        """Torque interpolated on ``t`` (zero outside the period) [N m]."""
        return np.interp(t, self.t, self.tau, left=0.0, right=0.0)


def frequency_inversion(
    M,
    D,
    K,
    B,
    c,
    ydd,
    t_span: tuple[float, float],
    period: float | None = None,
    n_samples: int = 8192,
    omega0: str = "limit",
    padding: float | None = None,
    cutoff: float | None = None,
    tail: float = 1e-12,
) -> FrequencyInversionResult:
    """Torque reproducing the output acceleration ``y_d''`` by FFT inversion.

    Parameters
    ----------
    M, D, K : (n, n) arrays
        Inertia [kg m^2], damping, stiffness of ``M q'' + D q' + K q = B tau`` (``D`` may be
        None), ``q = (theta, delta)``, ``K`` null on the rigid coordinate.
    B : (n,) or (n, 1) array
        Input map of the torque.
    c : (n,) array
        Output row, ``y = c q`` (``(1, c_e^T)``: e.g. the tip angle).
    ydd : callable or (t, samples)
        Desired acceleration [rad/s^2], zero outside ``t_span`` and zero-mean; a
        vectorised callable is sampled exactly on the FFT grid, samples are interpolated.
    t_span : (t0, tf)
        Motion interval [s].
    period : float, optional
        Embedding period [s]; default the motion plus ``padding`` on each side.
    padding : float, optional
        Zero padding on each side of the motion [s] when ``period`` is not given; default
        ``ln(1/tail)/min|Re z|``, ``z`` the zeros of ``c (s^2 M + s D + K)^-1 B`` (the poles
        of ``r``), so the non-causal tails have decayed to ``tail`` at the period's ends.
    n_samples : int
        FFT length (time samples per period; ``n_samples // 2 + 1`` frequency samples).
    omega0 : {"limit", "zero", "error"}
        ``T(0)``: the rigid-body limit ``r(0) Y''(0)``; zero (removes a residual mean); or
        raise if ``y_d''`` is not zero-mean to 1e-9 of its peak.
    cutoff : float, optional
        Frequency [rad/s] above which ``T(omega)`` is set to zero (truncation in frequency).

    Returns
    -------
    FrequencyInversionResult

    References
    ----------
    Lecture seeds/002, "Inversion in the frequency domain — computational procedure".
    """
    M, D, K, B, c = _check_model(M, D, K, B, c)
    t0, tf = (float(v) for v in t_span)
    if not tf > t0:
        raise FlexarmError("t_span must be (t0, tf) with tf > t0")
    if n_samples < 16:
        raise FlexarmError("n_samples must be at least 16")
    if omega0 not in ("limit", "zero", "error"):
        raise FlexarmError(f"omega0 must be 'limit', 'zero' or 'error', got {omega0!r}")
    n = M.shape[0]
    if period is None:
        pad = _tail_length(M, D, K, B, c, tail) if padding is None else float(padding)
        if not pad >= 0:
            raise FlexarmError(f"padding must be >= 0 s, got {padding!r}")
        period = (tf - t0) + 2.0 * pad
    period = require_positive("period", period)
    if period < tf - t0:
        raise FlexarmError(f"period {period} s is shorter than the motion {tf - t0} s")
    N = int(n_samples)
    h = period / N
    tc = 0.5 * (t0 + tf)
    t = tc - period / 2 + h * np.arange(N)
    a = _sample(ydd, t)
    peak = max(np.max(np.abs(a)), 1e-300)
    A = np.fft.rfft(a)
    if omega0 == "error" and abs(A[0].real) / N > 1e-9 * peak:
        raise FlexarmError("y_d'' is not zero-mean: not a rest-to-rest profile")
    w = 2.0 * np.pi * np.fft.rfftfreq(N, d=h)
    r = np.zeros(w.size, dtype=complex)
    Qdd = np.zeros((n, w.size), dtype=complex)  # accelerations per unit torque
    for k, wk in enumerate(w):
        if wk == 0.0:
            g = _rigid_limit(M, K, B, c)
            Nr = sla.null_space(K)
            if Nr.shape[1]:
                Qdd[:, k] = Nr @ np.linalg.solve(Nr.T @ M @ Nr, Nr.T @ B[:, 0])
        else:
            Z = K - wk**2 * M + 1j * wk * D
            hb = -(wk**2) * np.linalg.solve(Z, B[:, 0])
            Qdd[:, k] = hb
            g = c @ hb
        r[k] = 1.0 / g if g != 0 else 0.0
    T = r * A
    if omega0 == "zero":
        T[0] = 0.0
    if cutoff is not None:
        T[w > require_positive("cutoff", cutoff)] = 0.0
    tau = np.fft.irfft(T, n=N)
    QDD = Qdd * T[None, :]
    qdd = np.fft.irfft(QDD, n=N, axis=1)
    # flexible coordinates (periodic, zero mean for zero-mean torque)
    with np.errstate(divide="ignore", invalid="ignore"):
        Dlt = np.where(w > 0, -QDD[1:] / (w**2), 0.0)
        Dltd = np.where(w > 0, QDD[1:] / (1j * w), 0.0)
    if A.size and T[0] != 0:
        # static deflection under a mean torque: K_dd delta = B_d T(0) - M_dt * mean accel
        Kd = K[1:, 1:]
        Dlt[:, 0] = np.linalg.lstsq(Kd, (B[1:, 0] * T[0] - M[1:, :] @ QDD[:, 0]), rcond=None)[0]
    delta = np.fft.irfft(Dlt, n=N, axis=1)
    delta_dot = np.fft.irfft(Dltd, n=N, axis=1)
    return FrequencyInversionResult(
        t=t, tau=tau, ydd=a, delta=delta, delta_dot=delta_dot, qdd=qdd, omega=w, r=r,
        support=torque_support(t, tau), period=period,
    )


def _tail_length(M, D, K, B, c, tail: float) -> float:
    from flexarm.inversion.stable_inversion import normal_form

    nf = normal_form(output_transfer(M, D, K, B, c))
    z = nf.zeros
    re = np.abs(np.real(z))
    re = re[re > 1e-9 * max(1.0, np.max(np.abs(z), initial=1.0))]
    if re.size == 0:
        return 1.0
    return float(np.log(1.0 / tail) / re.min())


def _sample(ydd, t: np.ndarray) -> np.ndarray:
    if callable(ydd):
        a = np.asarray(ydd(t), dtype=float)
    else:
        try:
            ts, ys = ydd
        except (TypeError, ValueError):
            raise FlexarmError("ydd must be a callable or a (t, samples) pair") from None
        ts = require_finite_array("ydd times", ts).ravel()
        ys = require_finite_array("ydd samples", ys)
        a = np.interp(t, ts, ys, left=0.0, right=0.0) if ys.ndim == 1 else np.vstack(
            [np.interp(t, ts, yi, left=0.0, right=0.0) for yi in ys]
        )
    if not np.all(np.isfinite(a)):
        raise FlexarmError("ydd contains NaN or infinite values")
    return a
