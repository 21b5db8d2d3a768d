"""Newton-type frequency-domain inversion of a nonlinear multi-link flexible arm.

For ``M(q) q'' + c(q, q') + g(q) + D q' + K q = S tau`` with ``S = [I; 0]`` and the output
``y = theta + C_e delta``, write ``theta = y_d - C_e delta``: the last ``M`` (modal)
equations no longer contain the torque,

    R(delta) = [M(q) q'' + c(q, q') + g(q) + D q' + K q]_delta = 0,
    q = (y_d - C_e delta, delta),

a periodic boundary-value problem for ``delta(t)`` once the rest-to-rest motion is embedded
in a period (the lecture's non-causal inversion). It is solved on ``n`` samples of the
period with spectral (FFT) derivatives by Newton's method: each step re-linearises the
equations along the current trajectory,

    J v = A_0(t) v + A_1(t) v' + A_2(t) v'',
    A_2 = [M E_d]_delta,   A_1 = [dc/dq' E_d + D E_d]_delta,
    A_0 = [d(M q'' + c + g)/dq E_d]_delta + K,

with ``E_d = [-C_e; I]`` (the blocks by forward differences of the model at every sample),
and solves ``J v = -R`` by GMRES, preconditioned by the inverse of the same operator with
the coefficients averaged over the period (one ``M x M`` solve per frequency: the linear
FFT inversion of :mod:`flexarm.inversion.frequency`). The torque is then the first ``N``
equations, ``tau = [M q'' + c + g + F_v theta']_theta``.

Compared with the frozen-inertia fixed point of
:func:`flexarm.inversion.frequency_multilink.multilink_frequency_inversion` (which treats
``(M_0 - M(q)) q''`` as a known forcing and diverges when the inertia varies much along
the motion), the Newton step keeps the whole first-order variation of the equations along
the trajectory and converges quadratically near the solution.

References
----------
Lecture "Robots with flexible links: modeling and control" (seeds/002), "Inversion in the
frequency domain — remarks" ("extended to the (multilink flexible) nonlinear setting by
iterative linear approximations along the nominal trajectory (starting from the rigid body
motion)") and "Application to the two-link FLEXARM".
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.sparse.linalg import LinearOperator, gmres

from flexarm.errors import FlexarmError
from flexarm.inversion.frequency_multilink import MultilinkInversionResult, model_terms

__all__ = ["multilink_newton_inversion"]


def _linear_step(A0, A1, A2, w, jw, rhs, derivs, rtol):
    """Solve ``A_0 v + A_1 v' + A_2 v'' = rhs`` ((M, K) on the period) by GMRES,
    preconditioned with the period-averaged coefficients (one M x M solve per frequency);
    returns ``v`` and the number of operator applications."""
    Mm, Nn = rhs.shape
    Zinv = np.linalg.inv(A0.mean(axis=0)[None] + jw[:, None, None] * A1.mean(axis=0)[None]
                         - (w**2)[:, None, None] * A2.mean(axis=0)[None])
    count = [0]

    def matvec(v):
        count[0] += 1
        v = v.reshape(Mm, Nn)
        vd, vdd = derivs(v)
        return (np.einsum("kij,jk->ik", A0, v) + np.einsum("kij,jk->ik", A1, vd)
                + np.einsum("kij,jk->ik", A2, vdd)).ravel()

    def precond(v):
        V = np.fft.rfft(v.reshape(Mm, Nn), axis=-1)
        return np.fft.irfft(np.einsum("kij,jk->ik", Zinv, V), n=Nn, axis=-1).ravel()

    shape = (Mm * Nn, Mm * Nn)
    step, _ = gmres(LinearOperator(shape, matvec=matvec, dtype=float), rhs.ravel(),
                    M=LinearOperator(shape, matvec=precond, dtype=float), rtol=rtol, atol=0.0,
                    restart=60, maxiter=8)
    return step.reshape(Mm, Nn), count[0]


def multilink_newton_inversion(
    model,
    C_e: np.ndarray,
    y: Callable[[np.ndarray], np.ndarray],
    yd: Callable[[np.ndarray], np.ndarray],
    ydd: Callable[[np.ndarray], np.ndarray],
    t_span: tuple[float, float],
    period: float | None = None,
    n_samples: int = 1024,
    max_iter: int = 20,
    tol: float = 1e-10,
    eps: float = 1e-7,
    gmres_rtol: float = 1e-6,
    delta0: np.ndarray | None = None,
) -> MultilinkInversionResult:
    """Non-causal torques reproducing ``y = theta + C_e delta`` on a nonlinear flexible arm,
    by Newton's method on the modal equations (module docstring).

    Parameters
    ----------
    model
        Multi-link model with the ``flexarm.dynamics`` interface (``n_joints``,
        ``n_modes``, ``mass_matrix``, ``bias_forces``, ``gravity_forces``, ``stiffness``,
        ``damping``, ``joint_viscous``, ``create_data``); ``q = (theta, delta)``.
    C_e : (N, M) array
        Output weights (``tip_angle_matrix`` for the tip angles) [rad per modal unit].
    y, yd, ydd : callables
        Desired output and its first two derivatives, ``t [s] -> (N, len(t))``, at rest
        outside ``t_span`` [rad, rad/s, rad/s^2].
    period, n_samples
        Embedding period [s] (default: the motion + 1.5 s on each side) and number of
        samples (even).
    max_iter, tol
        Newton steps at most; stop when the largest modal-equation residual falls below
        ``tol`` times the largest torque [N m].
    eps : float
        Relative step of the forward differences of the model for ``A_0``, ``A_1``.
    gmres_rtol : float
        Relative tolerance of each linear solve.

    Returns
    -------
    MultilinkInversionResult
        ``eom_residual`` [N m] per Newton step (the first entry: the rigid motion,
        ``delta = 0``), ``torque_change`` relative, ``converged``.

    Notes
    -----
    Gravity enters through the full ``g(q)``, but ``delta`` is periodic: rest-to-rest
    motions between configurations with different static deflections need the horizontal
    plane. A Newton step is halved (up to 8 times) until the residual decreases.
    """
    Nj, Mm = int(model.n_joints), int(model.n_modes)
    nq = Nj + Mm
    if Mm == 0:
        raise FlexarmError("the model has no modal coordinates to invert for")
    C_e = np.asarray(C_e, dtype=float).reshape(Nj, Mm)
    Kd = np.asarray(model.stiffness, dtype=float)
    Dd = np.asarray(model.damping, dtype=float)
    Fv = np.asarray(model.joint_viscous, dtype=float).ravel()
    t0, tf = (float(v) for v in t_span)
    if period is None:
        period = (tf - t0) + 3.0
    Nn = int(n_samples)
    if Nn < 8 or Nn % 2:
        raise FlexarmError(f"n_samples must be an even number >= 8, got {n_samples}")
    h = period / Nn
    t = 0.5 * (t0 + tf) - period / 2 + h * np.arange(Nn)
    Y, Yd, Ydd = (np.atleast_2d(np.asarray(f(t), dtype=float)) for f in (y, yd, ydd))
    w = 2.0 * np.pi * np.fft.rfftfreq(Nn, d=h)
    jw = 1j * w
    jw[-1] = 0.0  # the Nyquist bin of a real signal has no first derivative
    Ed = np.vstack([-C_e, np.eye(Mm)])
    ws = model.create_data()
    terms = model_terms(model, ws)

    def f(q, qd, qdd):
        M, rest = terms(q, qd)
        return M @ qdd + rest

    def derivs(d):
        Dw = np.fft.rfft(d, axis=-1)
        return (np.fft.irfft(jw * Dw, n=Nn, axis=-1), np.fft.irfft(-(w**2) * Dw, n=Nn, axis=-1))

    def trajectory(delta):
        dd, ddd = derivs(delta)
        q = np.vstack([Y - C_e @ delta, delta])
        qd = np.vstack([Yd - C_e @ dd, dd])
        qdd = np.vstack([Ydd - C_e @ ddd, ddd])
        return q, qd, qdd

    def residual(delta):
        q, qd, qdd = trajectory(delta)
        r = np.empty((nq, Nn))
        Ms = np.empty((Nn, nq, nq))
        for k in range(Nn):
            M, rest = terms(q[:, k], qd[:, k])
            Ms[k] = M
            r[:, k] = M @ qdd[:, k] + rest
        r[Nj:] += Kd @ q[Nj:] + Dd @ qd[Nj:]
        r[:Nj] += Fv[:, None] * qd[:Nj]
        return r, (q, qd, qdd, Ms)

    def blocks(state, r):
        """A_0, A_1, A_2 (K, M, M) along the trajectory (forward differences)."""
        q, qd, qdd, Ms = state
        A0 = np.empty((Nn, Mm, Mm))
        A1 = np.empty((Nn, Mm, Mm))
        A2 = np.einsum("kij,jl->kil", Ms[:, Nj:, :], Ed)
        base = r[Nj:] - (Kd @ q[Nj:] + Dd @ qd[Nj:])  # [M q'' + c + g]_delta
        sv = eps * np.maximum(1.0, np.max(np.abs(qd), axis=0))
        for k in range(Nn):
            qk, qdk, qddk = q[:, k], qd[:, k], qdd[:, k]
            bk = base[:, k]
            for j in range(Mm):
                e = Ed[:, j]
                A0[k, :, j] = (f(qk + eps * e, qdk, qddk)[Nj:] - bk) / eps
                A1[k, :, j] = (f(qk, qdk + sv[k] * e, qddk)[Nj:] - bk) / sv[k]
        A0 += Kd[None]
        A1 += Dd[None]
        return A0, A1, A2

    delta = np.zeros((Mm, Nn)) if delta0 is None else np.array(delta0, dtype=float)
    r, state = residual(delta)
    tau = r[:Nj].copy()
    residuals = [float(np.max(np.abs(r[Nj:])))]
    changes: list[float] = []
    converged = False
    gmres_iters: list[int] = []
    for _ in range(max_iter):
        scale = max(float(np.max(np.abs(r[:Nj]))), 1e-300)
        if residuals[-1] <= tol * scale:
            converged = True
            break
        A0, A1, A2 = blocks(state, r)
        step, n_lin = _linear_step(A0, A1, A2, w, jw, -r[Nj:], derivs, gmres_rtol)
        gmres_iters.append(n_lin)
        lam = 1.0
        for _ in range(9):
            trial = delta + lam * step
            r_new, state_new = residual(trial)
            if np.all(np.isfinite(r_new)) and np.linalg.norm(r_new[Nj:]) < np.linalg.norm(r[Nj:]):
                break
            lam *= 0.5
        else:
            break  # no decrease along the Newton direction
        delta, r, state = trial, r_new, state_new
        tau_new = r[:Nj].copy()
        changes.append(float(np.max(np.abs(tau_new - tau)) / max(np.max(np.abs(tau_new)),
                                                                 1e-300)))
        tau = tau_new
        residuals.append(float(np.max(np.abs(r[Nj:]))))
    else:
        scale = max(float(np.max(np.abs(r[:Nj]))), 1e-300)
        converged = residuals[-1] <= tol * scale
    q, qd, qdd, _ = state
    return MultilinkInversionResult(t=t, tau=tau, q=q, qd=qd, qdd=qdd, torque_change=changes,
                                    eom_residual=residuals, converged=converged,
                                    method="newton", linear_iterations=gmres_iters)
