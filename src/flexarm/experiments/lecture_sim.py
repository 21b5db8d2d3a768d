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
                 t0: float = 0.0) -> LawRun:
    """Integrate the arm under the torque law ``law(t, q, qd) -> tau`` (N,) from the state
    ``x0 = (q, qd)`` over ``[t0, t_end]``; ``n_out`` samples of the solution. A run that
    fails (divergence) ends early with ``status < 0``."""
    N, nq = int(model.n_joints), int(model.nq)
    K = np.asarray(model.stiffness, dtype=float)
    D = np.asarray(model.damping, dtype=float)
    Fv = np.asarray(model.joint_viscous, dtype=float).ravel()
    terms = model_terms(model, model.create_data())

    def f(t, x):
        q, qd = x[:nq], x[nq:]
        M, rest = terms(q, qd)
        h = rest.copy()
        h[N:] += K @ q[N:] + D @ qd[N:]
        h[:N] += Fv * qd[:N]
        h[:N] -= law(t, q, qd)
        return np.concatenate([qd, np.linalg.solve(M, -h)])

    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (2 * nq,):
        raise FlexarmError(f"x0 must have {2 * nq} entries, got {x0.shape}")
    ts = np.linspace(t0, t_end, n_out)
    sol = solve_ivp(f, (t0, t_end), x0, method=method, t_eval=ts, rtol=rtol, atol=atol)
    q, qd = sol.y[:nq], sol.y[nq:]
    tau = np.array([law(t, q[:, k], qd[:, k]) for k, t in enumerate(sol.t)]).T
    return LawRun(sol.t, q, qd, np.atleast_2d(tau), int(sol.status), str(sol.message))


def spline_of(t: np.ndarray, values: np.ndarray) -> Callable:
    """A cubic spline of ``values`` (..., K) on ``t`` (K,), held at its end values outside
    (for feedforward signals sampled once and evaluated by the integrator)."""
    sp = CubicSpline(t, values, axis=-1)
    lo, hi = float(t[0]), float(t[-1])
    return lambda s: sp(min(max(s, lo), hi))
