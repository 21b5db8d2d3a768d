"""Non-causal inversion in the frequency domain (FFT), linear and iterated nonlinear.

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

Nonlinear multi-link arm (``M(q) q'' + c(q, q') + g(q) + D q' + K q = S tau``): iterate
along the nominal trajectory starting from the rigid motion (``delta = 0``); at each
iteration the model is frozen at the trajectory-averaged inertia ``M_0`` and the rest,
``f = (M_0 - M(q^k)) q''^k - c(q^k, q'^k) - g(q^k)``, is a known forcing, so each iteration
is one linear FFT inversion. The error per iteration is reported.

References
----------
Lecture "Robots with flexible links: modeling and control" (seeds/002), sections
"Inversion in the frequency domain" (computational procedure, remarks, application to
the two-link FLEXARM: "exponential convergence rate of iterations").
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import control
import numpy as np
import scipy.linalg as sla

from flexarm.errors import FlexarmError, require_finite_array, require_positive
from flexarm.lti import second_order_system

__all__ = [
    "FrequencyInversionResult",
    "MultilinkInversionResult",
    "frequency_inversion",
    "lecture_g11",
    "multilink_frequency_inversion",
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


# --------------------------------------------------------------------------- multi-link iteration


@dataclass
class MultilinkInversionResult:
    """Iterated FFT inversion of a multi-link flexible arm.

    Attributes
    ----------
    t : (K,) array
        One period [s].
    tau : (N, K) array
        Joint torques [N m].
    q, qd, qdd : (nq, K) arrays
        Nominal trajectory ``(theta, delta)`` consistent with ``tau``.
    torque_change : list of float
        ``max|tau^(k+1) - tau^k| / max|tau^(k+1)|`` per iteration.
    eom_residual : list of float
        ``max_t |M q'' + c + g + D q' + K q - S tau|`` of each iterate [N m].
    converged : bool
    """

    t: np.ndarray
    tau: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    torque_change: list[float] = field(default_factory=list)
    eom_residual: list[float] = field(default_factory=list)
    converged: bool = False

    @property
    def rate(self) -> float:
        """Geometric convergence ratio: median of successive torque-change ratios."""
        e = np.asarray(self.torque_change)
        e = e[e > 0]
        if e.size < 3:
            return float("nan")
        return float(np.median(e[1:] / e[:-1]))


def multilink_frequency_inversion(
    model,
    C_e: np.ndarray,
    y: Callable[[np.ndarray], np.ndarray],
    yd: Callable[[np.ndarray], np.ndarray],
    ydd: Callable[[np.ndarray], np.ndarray],
    t_span: tuple[float, float],
    period: float | None = None,
    n_samples: int = 2048,
    max_iter: int = 40,
    tol: float = 1e-10,
    max_deflection: float = 1e3,
    anderson: int = 0,
) -> MultilinkInversionResult:
    """Non-causal torques reproducing ``y = theta + C_e delta`` on a nonlinear flexible arm.

    Parameters
    ----------
    model
        Multi-link model with the ``flexarm.dynamics`` interface: ``n_joints``,
        ``n_modes``, ``mass_matrix(q)``, ``bias_forces(q, qd)``, ``gravity_forces(q)``,
        ``stiffness``, ``damping``, ``joint_viscous``, ``create_data()`` (e.g.
        :class:`~flexarm.dynamics.ArmModel`, :class:`~flexarm.dynamics.ForearmArm`);
        ``q = (theta, delta)``.
    C_e : (N, M) array
        Output weights (e.g. ``phi_ij(l_i)/l_i`` for tip angles).
    y, yd, ydd : callables
        Desired output and its first two derivatives, ``t [s] -> (N, len(t))``; at rest
        outside ``t_span``.
    period, n_samples
        Embedding period [s] (default motion + 1.5 s on each side) and FFT length.
    max_iter, tol
        Stop when the relative torque change falls below ``tol``.
    max_deflection : float
        Stop (not converged) when a modal coordinate exceeds this; the iteration also
        stops when the residual grows tenfold over two iterations. Divergence is reported
        through ``converged = False`` and an infinite last entry, not raised.
    anderson : int
        Memory of Anderson acceleration of the fixed-point iteration (0: plain
        iteration, whose convergence is geometric when it converges; a few, e.g. 5, for
        large motions where the plain iteration's contraction is weak or lost).

    Notes
    -----
    Iteration ``k``: with ``M_0`` the time average of ``M(q(t))`` over the rigid motion,
    ``(M_0 + D/(j w) - K/w^2)(E_y Y'' + E_d D'') = S T + F`` with
    ``E_y = [I; 0]``, ``E_d = [-C_e; I]``, is solved for ``(D'', T)`` at every ``w != 0``;
    the mean (``w = 0``) gives ``T(0) = -F_theta(0)``, ``K mean(delta) = F_delta(0)``
    (exact without gravity, where ``delta`` is periodic). ``q^0`` is the rigid motion.
    Gravity is handled only through its periodic part: use horizontal arms for
    rest-to-rest motions between different configurations.

    References
    ----------
    Lecture seeds/002, "Inversion in the frequency domain — remarks" and "Application to
    the two-link FLEXARM".
    """
    Nj, Mm = int(model.n_joints), int(model.n_modes)
    nq = Nj + Mm
    C_e = np.asarray(C_e, dtype=float).reshape(Nj, Mm)
    Kf = np.zeros((nq, nq))
    Df = np.zeros((nq, nq))
    Kf[Nj:, Nj:] = np.asarray(model.stiffness, dtype=float)
    Df[Nj:, Nj:] = np.asarray(model.damping, dtype=float)
    Df[:Nj, :Nj] = np.diag(np.asarray(model.joint_viscous, dtype=float).ravel())
    t0, tf = (float(v) for v in t_span)
    if period is None:
        period = (tf - t0) + 3.0
    Nn = int(n_samples)
    h = period / Nn
    t = 0.5 * (t0 + tf) - period / 2 + h * np.arange(Nn)
    Y, Yd, Ydd = (np.atleast_2d(np.asarray(f(t), dtype=float)) for f in (y, yd, ydd))
    w = 2.0 * np.pi * np.fft.rfftfreq(Nn, d=h)
    Ydd_w = np.fft.rfft(Ydd, axis=1)
    Ey = np.vstack([np.eye(Nj), np.zeros((Mm, Nj))])
    Ed = np.vstack([-C_e, np.eye(Mm)])
    S = Ey
    motion = (t >= t0) & (t <= tf)

    def assemble(delta, ddelta, dddelta):
        q = np.vstack([Y - C_e @ delta, delta])
        qd = np.vstack([Yd - C_e @ ddelta, ddelta])
        qdd = np.vstack([Ydd - C_e @ dddelta, dddelta])
        return q, qd, qdd

    nf = w.size
    Kd = Kf[Nj:, Nj:]

    def unpack(z):
        DDw = (z[: Mm * nf] + 1j * z[Mm * nf : 2 * Mm * nf]).reshape(Mm, nf)
        D0 = z[2 * Mm * nf :]
        with np.errstate(divide="ignore", invalid="ignore"):
            Dw = np.where(w > 0, -DDw / w**2, 0.0)
            Dwd = np.where(w > 0, DDw / (1j * w), 0.0)
        Dw[:, 0] = D0
        delta = np.fft.irfft(Dw, n=Nn, axis=1)
        ddelta = np.fft.irfft(Dwd, n=Nn, axis=1)
        dddelta = np.fft.irfft(DDw, n=Nn, axis=1)
        return assemble(delta, ddelta, dddelta)

    def pack(DDw, D0):
        return np.concatenate([DDw.real.ravel(), DDw.imag.ravel(), np.real(D0)])

    M0_box: list[np.ndarray] = []
    ws = model.create_data()  # evaluation workspace of this iteration

    def G(z):
        """One linear FFT inversion with the nonlinear remainder of iterate ``z``."""
        q, qd, qdd = unpack(z)
        Ms = np.array([model.mass_matrix(q[:, k], ws) for k in range(Nn)])  # (K, nq, nq)
        if not M0_box:
            M0_box.append(Ms[motion].mean(axis=0))  # frozen at the rigid motion
        M0 = M0_box[0]
        bias = np.array(
            [
                model.bias_forces(q[:, k], qd[:, k], ws) + model.gravity_forces(q[:, k], ws)
                for k in range(Nn)
            ]
        ).T
        F = np.einsum("ij,jk->ik", M0, qdd) - np.einsum("kij,jk->ik", Ms, qdd) - bias
        Fw = np.fft.rfft(F, axis=1)
        Tw = np.zeros((Nj, nf), dtype=complex)
        DDw = np.zeros((Mm, nf), dtype=complex)
        for k, wk in enumerate(w):
            if wk == 0.0:
                # mean of the joint equations: T(0) = F_v mean(theta') - F_theta(0)
                Tw[:, k] = Df[:Nj, :Nj] @ Yd.sum(axis=1) - Fw[:Nj, k]
                continue
            Z = M0 + Df / (1j * wk) - Kf / wk**2
            L = np.hstack([Z @ Ed, -S])
            sol = np.linalg.solve(L, Fw[:, k] - Z @ Ey @ Ydd_w[:, k])
            DDw[:, k] = sol[:Mm]
            Tw[:, k] = sol[Mm:]
        D0 = np.linalg.solve(Kd, Fw[Nj:, 0]) if Mm else np.zeros(0)
        return pack(DDw, D0), np.fft.irfft(Tw, n=Nn, axis=1)

    z = np.zeros(2 * Mm * nf + Mm)  # rigid motion: delta = 0
    q, qd, qdd = unpack(z)
    tau = np.zeros((Nj, Nn))
    changes: list[float] = []
    residuals: list[float] = []
    converged = False
    dF: list[np.ndarray] = []
    dG: list[np.ndarray] = []
    f_prev = g_prev = None
    for _ in range(max_iter):
        gz, tau_new = G(z)
        qn, qdn, qddn = unpack(gz)
        if not (np.all(np.isfinite(tau_new)) and np.all(np.isfinite(qn))) or (
            np.max(np.abs(qn[Nj:])) > max_deflection
        ):
            changes.append(float("inf"))
            residuals.append(float("inf"))
            break  # diverged: keep the last finite iterate
        q, qd, qdd = qn, qdn, qddn
        change = float(np.max(np.abs(tau_new - tau)) / max(np.max(np.abs(tau_new)), 1e-300))
        tau = tau_new
        changes.append(change)
        residuals.append(_eom_residual(model, q, qd, qdd, tau, Kf, Df, S, ws))
        if change < tol:
            converged = True
            break
        if len(residuals) >= 3 and residuals[-1] > 10.0 * residuals[-3]:
            break  # diverging
        f = gz - z
        if anderson and f_prev is not None:
            dF.append(f - f_prev)
            dG.append(gz - g_prev)
            if len(dF) > anderson:
                dF.pop(0)
                dG.pop(0)
            Fm = np.column_stack(dF)
            gamma = np.linalg.lstsq(Fm, f, rcond=None)[0]
            z_next = gz - np.column_stack(dG) @ gamma
        else:
            z_next = gz
        f_prev, g_prev = f, gz
        z = z_next
    return MultilinkInversionResult(
        t=t, tau=tau, q=q, qd=qd, qdd=qdd, torque_change=changes, eom_residual=residuals,
        converged=converged,
    )


def _eom_residual(model, q, qd, qdd, tau, Kf, Df, S, ws=None) -> float:
    worst = 0.0
    for k in range(q.shape[1]):
        lhs = (
            model.mass_matrix(q[:, k], ws) @ qdd[:, k]
            + model.bias_forces(q[:, k], qd[:, k], ws)
            + model.gravity_forces(q[:, k], ws)
            + Df @ qd[:, k]
            + Kf @ q[:, k]
        )
        worst = max(worst, float(np.max(np.abs(lhs - S @ tau[:, k]))))
    return worst
