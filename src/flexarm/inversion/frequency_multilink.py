"""Iterated FFT inversion of a nonlinear multi-link flexible arm.

For ``M(q) q'' + c(q, q') + g(q) + D q' + K q = S tau``: iterate along the nominal
trajectory starting from the rigid motion (``delta = 0``); at each iteration the model is
frozen at the trajectory-averaged inertia ``M_0`` and the rest,
``f = (M_0 - M(q^k)) q''^k - c(q^k, q'^k) - g(q^k)``, is a known forcing, so each iteration
is one linear FFT inversion (:mod:`flexarm.inversion.frequency`). The error per iteration
is reported.

References
----------
Lecture "Robots with flexible links: modeling and control" (seeds/002), "Inversion in the
frequency domain — remarks" and "application to the two-link FLEXARM" ("exponential
convergence rate of iterations").
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

__all__ = ["MultilinkInversionResult", "model_terms", "multilink_frequency_inversion"]


def model_terms(model, ws=None):
    """``(q, qd) -> (M(q), c(q, qd) + g(q))`` in public order: one kernel evaluation for an
    :class:`~flexarm.dynamics.ArmModel` (the compiled kernel directly, no argument checks:
    the caller passes finite (nq,) arrays), the three methods otherwise. ``ws``: the
    model's evaluation workspace (``model.create_data()``). The returned arrays are
    overwritten by the next call."""
    if hasattr(model, "evaluate") and hasattr(model, "perm"):
        from flexarm.dynamics import kernels as kn

        n = int(model.nq)
        P = np.asarray(model.perm)
        flat = (P[:, None] * n + P[None, :]).ravel()
        Jm = np.asarray(model.data.Jm, dtype=float)[P]
        diag = np.arange(n) * (n + 1)
        d = model.create_data() if ws is None else ws
        qk, qdk = np.empty(n), np.empty(n)
        M, h, hg = np.empty((n, n)), np.empty(n), np.empty(n)
        Mf = M.reshape(-1)

        def terms(q, qd):
            qk[P] = q
            qdk[P] = qd
            kn.evaluate(model.data, qk, qdk, d.M, d.c, d.g, d.ws)
            np.take(d.M, flat, out=Mf)
            Mf[diag] += Jm
            np.take(d.c, P, out=h)
            np.take(d.g, P, out=hg)
            np.add(h, hg, out=h)
            return M, h

        return terms

    def terms(q, qd):
        return (model.mass_matrix(q, ws),
                model.bias_forces(q, qd, ws) + model.gravity_forces(q, ws))

    return terms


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
    method : str
        ``"frozen"`` (fixed point with the frozen inertia) or ``"newton"``
        (:func:`flexarm.inversion.frequency_newton.multilink_newton_inversion`).
    linear_iterations : list of int
        Newton: preconditioned GMRES iterations of each step.
    """

    t: np.ndarray
    tau: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    torque_change: list[float] = field(default_factory=list)
    eom_residual: list[float] = field(default_factory=list)
    converged: bool = False
    method: str = "frozen"
    linear_iterations: list[int] = field(default_factory=list)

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
    terms = model_terms(model, ws)

    def G(z):
        """One linear FFT inversion with the nonlinear remainder of iterate ``z``."""
        q, qd, qdd = unpack(z)
        Ms = np.empty((Nn, nq, nq))
        bias = np.empty((nq, Nn))
        for k in range(Nn):
            Ms[k], bias[:, k] = terms(q[:, k], qd[:, k])
        if not M0_box:
            M0_box.append(Ms[motion].mean(axis=0))  # frozen at the rigid motion
        M0 = M0_box[0]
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
        residuals.append(_eom_residual(terms, q, qd, qdd, tau, Kf, Df, S))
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


def _eom_residual(terms, q, qd, qdd, tau, Kf, Df, S) -> float:
    worst = 0.0
    for k in range(q.shape[1]):
        M, rest = terms(q[:, k], qd[:, k])
        lhs = M @ qdd[:, k] + rest + Df @ qd[:, k] + Kf @ q[:, k]
        worst = max(worst, float(np.max(np.abs(lhs - S @ tau[:, k]))))
    return worst
