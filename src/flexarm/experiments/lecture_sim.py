"""Continuous-time closed loops for the lecture's simulations.

The lecture's numerical results are continuous-time simulations of a model and a control
law; :func:`simulate_law` integrates ``M(q) q'' + c + g + [0; D delta' + K delta] +
F_v theta' = [tau; 0]`` with ``tau = law(t, q, qd)`` by :func:`scipy.integrate.solve_ivp`
(one kernel evaluation per right-hand side through
:func:`flexarm.inversion.frequency_multilink.model_terms`). The sampled-data loop of
:mod:`flexarm.sim` is what a rig runs; here the law is evaluated inside the integrator.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline

from flexarm.errors import FlexarmError
from flexarm.inversion.frequency_multilink import model_terms


@dataclass(frozen=True)
class LawRun:
    """A continuous-time run: ``t`` (K,) [s], ``q``, ``qd`` (nq, K), ``tau`` (N, K) [N m],
    ``status`` of the integrator (0: reached the end)."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    status: int
    message: str


def simulate_law(model, law: Callable, x0, t_end: float, n_out: int = 2001,
                 method: str = "RK45", rtol: float = 1e-8, atol: float = 1e-10,
                 t0: float = 0.0, law_gains=None) -> LawRun:
    """Integrate the arm under the torque law ``law(t, q, qd) -> tau`` (N,) from the state
    ``x0 = (q, qd)`` over ``[t0, t_end]``; ``n_out`` samples of the solution. A run that
    fails (divergence) ends early with ``status < 0``.

    ``law_gains = (G_q, G_qd)``, the law's ``-d tau/dq``, ``-d tau/dqd`` (N, nq) (e.g. a
    PD's gains), gives an implicit ``method`` ("BDF", "Radau", "LSODA") the approximate
    Jacobian ``[[0, I], [-M^-1 (K + S G_q), -M^-1 (D + S G_qd)]]`` (inertia at the current
    state; Coriolis and gravity gradients left out): the stiff poles a high joint damping
    puts on a light hub are then taken implicitly. Only the integrator's Newton iteration
    uses it; the accuracy is set by ``rtol``, ``atol``."""
    N, nq = int(model.n_joints), int(model.nq)
    K = np.asarray(model.stiffness, dtype=float)
    D = np.asarray(model.damping, dtype=float)
    Fv = np.asarray(model.joint_viscous, dtype=float).ravel()
    terms = model_terms(model, model.create_data())

    out = np.empty(2 * nq)

    def f(t, x):
        q, qd = x[:nq], x[nq:]
        M, h = terms(q, qd)
        h[N:] += K @ q[N:] + D @ qd[N:]
        h[:N] += Fv * qd[:N] - law(t, q, qd)
        out[:nq] = qd
        out[nq:] = np.linalg.solve(M, -h)
        return out.copy()

    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (2 * nq,):
        raise FlexarmError(f"x0 must have {2 * nq} entries, got {x0.shape}")
    kw = {}
    if law_gains is not None:
        Kf = np.zeros((nq, nq))
        Kf[N:, N:] = K
        Df = np.zeros((nq, nq))
        Df[N:, N:] = D
        Df[:N, :N] += np.diag(Fv)
        Kf[:N] += np.asarray(law_gains[0], dtype=float).reshape(N, nq)
        Df[:N] += np.asarray(law_gains[1], dtype=float).reshape(N, nq)
        jac = np.zeros((2 * nq, 2 * nq))
        jac[:nq, nq:] = np.eye(nq)

        def jacobian(t, x):
            M, _ = terms(x[:nq], x[nq:])
            Mi = np.linalg.inv(M)
            jac[nq:, :nq] = -Mi @ Kf
            jac[nq:, nq:] = -Mi @ Df
            return jac.copy()

        kw["jac"] = jacobian
    ts = np.linspace(t0, t_end, n_out)
    sol = solve_ivp(f, (t0, t_end), x0, method=method, t_eval=ts, rtol=rtol, atol=atol, **kw)
    q, qd = sol.y[:nq], sol.y[nq:]
    tau = np.array([law(t, q[:, k], qd[:, k]) for k, t in enumerate(sol.t)]).T
    return LawRun(sol.t, q, qd, np.atleast_2d(tau), int(sol.status), str(sol.message))


def spline_of(t: np.ndarray, values: np.ndarray) -> Callable:
    """A cubic spline of ``values`` (..., K) on ``t`` (K,), held at its end values outside
    (for feedforward signals sampled once and evaluated by the integrator)."""
    sp = CubicSpline(t, values, axis=-1)
    lo, hi = float(t[0]), float(t[-1])
    return lambda s: sp(min(max(s, lo), hi))
