"""Integrators of the arm's equations of motion with a held (zero-order-hold) input.

- :func:`rk4_hold` — fixed-step classical Runge-Kutta 4 with ``nsub`` sub-steps over one
  held sample, compiled (numba) together with the dynamics.
- :func:`dopri5_hold` — adaptive Dormand-Prince 5(4) (embedded error estimate, PI-free
  standard step control), also compiled: the accurate reference.
- :func:`scipy_hold` — any ``scipy.integrate.solve_ivp`` method (``"DOP853"``,
  ``"Radau"``, ``"LSODA"``, ...) at chosen tolerances, on the compiled right-hand side.

States are in the kernels' kinematic order (see :mod:`flexarm.dynamics.kernels`).
"""

from __future__ import annotations

import numpy as np

from flexarm.dynamics import kernels as kn

# Dormand-Prince 5(4) tableau
_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
_A = np.zeros((7, 7))
_A[1, :1] = [1 / 5]
_A[2, :2] = [3 / 40, 9 / 40]
_A[3, :3] = [44 / 45, -56 / 15, 32 / 9]
_A[4, :4] = [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729]
_A[5, :5] = [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656]
_A[6, :6] = [35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84]
_B5 = _A[6].copy()
_B4 = np.array([5179 / 57600, 0.0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40])
_E = _B5 - _B4


class Dopri5State:
    """Buffers and the last accepted step size of :func:`dopri5_hold`."""

    def __init__(self, data) -> None:
        self.rw = kn.make_rk4work(data)
        self.ws = kn.make_workspace(data)
        self.K = np.zeros((7, 2 * data.K.shape[0]))
        self.h = 1e-4
        self.n_steps = 0


def dopri5_hold(data, x, u, dt, state: Dopri5State, rtol=1e-9, atol=1e-12,
                bound=1e6) -> int:
    """Advance x (kinematic order) in place over ``dt`` [s] with ``u`` held, adaptively.

    ``u`` (2N,): the input, then the servo integrators ψ at the start of the sample
    (:func:`flexarm.dynamics.kernels.joint_torque`); the same for the other integrators.

    Returns 0, 1 (mass matrix lost positive definiteness / NaN inside a stage) or
    2 + the index of the first coordinate beyond ``bound`` or NaN.
    """
    st, h, n = kn.dopri5_advance(data, x, np.asarray(u, float), float(dt), rtol, atol, state.h,
                                 bound, _A, _E, state.rw, state.ws, state.K)
    state.h = h
    state.n_steps += n
    return int(st)


def rk4_hold(data, x, u, dt, nsub, rw, ws, bound=1e6) -> int:
    """Advance x (kinematic order) in place by ``nsub`` RK4 steps over ``dt`` [s], u held.

    Returns 0, or 1 + the index of the first coordinate that became NaN or beyond
    ``bound`` (x is left at the last good sub-step; the failing sub-step in rw.xs[0]).
    """
    return int(kn.rk4_hold(data, x, np.asarray(u, float), float(dt), int(nsub), float(bound),
                           rw, ws))


def scipy_hold(data, x, u, dt, method="DOP853", rtol=1e-9, atol=1e-12, bound=1e6) -> int:
    """Advance x in place over ``dt`` with ``scipy.integrate.solve_ivp(method)``; u held.

    Returns 0 or 1 + index of the first bad coordinate (as :func:`rk4_hold`)."""
    from scipy.integrate import solve_ivp

    rw = kn.make_rk4work(data)
    ws = kn.make_workspace(data)
    u = np.asarray(u, float)

    def f(t, y):
        out = np.empty_like(y)
        kn._deriv(data, y, u, float(t), out, rw, ws)
        return out

    sol = solve_ivp(f, (0.0, float(dt)), x, method=method, rtol=rtol, atol=atol)
    y = sol.y[:, -1]
    bad = np.flatnonzero(~(np.abs(y) <= bound))
    if bad.size or not sol.success:
        return 1 + int(bad[0]) if bad.size else 1
    x[:] = y
    return 0
