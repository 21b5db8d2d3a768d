"""Integrators of the arm's equations of motion with a held (zero-order-hold) input.

- :class:`GaussStepper` — the default: 2-stage Gauss-Legendre collocation (order 4,
  A-stable, no numerical damping) with the elastic and servo stiffness inside its Newton
  matrix, one step per held sample unless the nonlinear motion asks for more
  (:func:`flexarm.dynamics.kernels.gauss_hold`).
- :func:`plan_integration` — the method and sub-steps chosen from the linearised arm.
- :func:`rk4_hold` — fixed-step classical Runge-Kutta 4 with ``nsub`` sub-steps over one
  held sample, compiled (numba) together with the dynamics.
- :func:`dopri5_hold` — adaptive Dormand-Prince 5(4) (embedded error estimate, PI-free
  standard step control), also compiled: the accurate reference.
- :func:`scipy_hold` — any ``scipy.integrate.solve_ivp`` method (``"DOP853"``,
  ``"Radau"``, ``"LSODA"``, ...) at chosen tolerances, on the compiled right-hand side.

States are in the kernels' kinematic order (see :mod:`flexarm.dynamics.kernels`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flexarm.dynamics import kernels as kn
from flexarm.errors import FlexarmError

RK4_STABILITY = 2.5
"""Largest ω h of a classical RK4 step kept inside its stability interval (|R(iy)| <= 1
for y <= 2.83) with a margin [-]."""
RK4_ACCURATE = 0.1
"""ω_max dt up to which ``"auto"`` takes one RK4 step per held sample: the energy an
undamped mode loses per step, (ω h)^6 / 72, stays below 2e-8 [-]."""
UNDAMPED_ZETA = 1e-3
"""Damping ratio below which a mode counts as undamped [-]."""
UNDAMPED_RESOLUTION = 0.25
"""ω h of the fastest undamped mode that Gauss collocation resolves by default [-]: the
phase error of a mode per step, (ω h)^5 / 720 = 1.4e-6 rad here, is never damped away
when nothing damps the mode (an arm without structural damping or servo loops), so the
default resolves every such mode."""


@dataclass(frozen=True)
class IntegrationPlan:
    """How an arm is integrated over held samples of ``dt``, and why.

    Attributes
    ----------
    method : {"gauss", "rk4"}
    substeps : int
        Sub-steps per held sample (RK4: fixed; Gauss: the initial and smallest count, more
        when the nonlinear motion or an excited, unresolved mode asks for them).
    omega_max : float
        Largest |λ| of the arm linearised at its home pose (elastic modes and servo
        loops) [rad/s].
    omega_undamped : float
        Largest |λ| of its undamped modes [rad/s] (0: none).
    rk4_substeps : int
        Sub-steps RK4 would need for stability, ceil(ω_max dt / 2.5).
    reason : str
    unresolved_hz : float
        Undamped modes above this frequency [Hz] are not resolved (the sub-step count hit
        :data:`MAX_RESOLVED_SUBSTEPS`: Gauss keeps them bounded, their phase is wrong);
        0 when every mode is resolved.
    """

    method: str
    substeps: int
    omega_max: float
    rk4_substeps: int
    reason: str
    omega_undamped: float = 0.0
    unresolved_hz: float = 0.0


def linear_rates(model) -> tuple[float, float]:
    """(ω_max, ω_undamped) [rad/s] of the arm linearised at its home pose (inputs held: the
    servo loops closed, torques fixed): the largest |λ(A)| (its fastest elastic mode or
    servo pole) and the largest |λ| of the modes with damping ratio below
    :data:`UNDAMPED_ZETA` (0 if none)."""
    import control

    theta = np.asarray(model.description.home, float)
    inputs = "velocity" if model.actuator == "servo" else "torque"
    sys = model.linearize(theta, inputs=inputs, outputs=("joints",))
    A = control.ssdata(sys)[0]
    if not A.size:
        return 0.0, 0.0
    lam = np.linalg.eigvals(A)
    w = np.abs(lam)
    zeta = np.where(w > 0, -lam.real / np.where(w > 0, w, 1.0), 1.0)
    und = w[(zeta < UNDAMPED_ZETA) & (w > 1e-6)]
    return float(np.max(w)), float(np.max(und)) if und.size else 0.0


def highest_rate(model) -> float:
    """ω_max [rad/s] of :func:`linear_rates`."""
    return linear_rates(model)[0]


MAX_SUBSTEPS = 10**9
"""Most RK4 sub-steps per held sample a ``max_step`` may ask for (a run beyond would not
finish; the compiled loop counts in 64-bit integers)."""

def max_step_substeps(dt: float, max_step: float) -> float:
    """RK4 sub-steps per held sample of ``dt`` [s] with sub-steps of at most ``max_step``
    [s]: ceil(dt / max_step), at least 1 (a float: ``inf`` for a subnormal ``max_step``)."""
    n = dt / max_step
    return float(max(1, math.ceil(n - 1e-9))) if math.isfinite(n) else math.inf


MAX_RESOLVED_SUBSTEPS = 256
"""Most Gauss sub-steps per held sample spent on resolving undamped modes (at 100 Hz
sampling: modes up to 1 kHz); beyond, the work of a run would grow without bound with the
stiffness of a description (EI of 1e16 gives millions of sub-steps per sample)."""


def plan_integration(model, dt: float, integrator: str = "auto",
                     max_step: float | None = None, rates: tuple[float, float] | None = None
                     ) -> IntegrationPlan:
    """The integration of ``model`` over held samples of ``dt`` [s].

    ``"auto"``: one RK4 step per sample when ω_max dt <= :data:`RK4_ACCURATE` (a slow,
    non-stiff arm), otherwise Gauss collocation, whose stability does not depend on ω_max
    (an explicit method would need ceil(ω_max dt / 2.5) sub-steps, and more to keep the
    fast modes undamped): one step per sample, or ceil(ω_u dt / 0.25) when the arm has
    undamped modes up to ω_u (:data:`UNDAMPED_RESOLUTION`). ``"rk4"``: ``max_step`` [s]
    if given, else the stability-derived sub-step count. ``rates``: :func:`linear_rates`
    of the model if already known.
    """
    dt = float(dt)
    w, wu = linear_rates(model) if rates is None else (float(rates[0]), float(rates[1]))
    n_rk4 = max(1, math.ceil(w * dt / RK4_STABILITY - 1e-9))
    if integrator == "rk4":
        if max_step is not None:
            n = max_step_substeps(dt, max_step)
            if n > MAX_SUBSTEPS:
                raise FlexarmError(f"max_step {max_step:g} s asks for {n:.3g} RK4 sub-steps "
                                   f"per {dt:g} s sample, more than {MAX_SUBSTEPS:.0e}: "
                                   "raise max_step")
            n = int(n)
            return IntegrationPlan("rk4", n, w, n_rk4, f"max_step {max_step:g} s", wu)
        return IntegrationPlan("rk4", n_rk4, w, n_rk4,
                               f"stability: omega_max dt / {RK4_STABILITY:g} = "
                               f"{w * dt / RK4_STABILITY:.3g}", wu)
    if integrator not in ("auto", "gauss"):
        raise FlexarmError(f"no integration plan for integrator {integrator!r}")
    if integrator == "auto" and w * dt <= RK4_ACCURATE:
        return IntegrationPlan("rk4", 1, w, n_rk4,
                               f"non-stiff: omega_max dt = {w * dt:.3g} <= {RK4_ACCURATE:g}", wu)
    m = max(1, math.ceil(wu * dt / UNDAMPED_RESOLUTION - 1e-9))
    why = (f"stiff: omega_max dt = {w * dt:.3g} (RK4 would need {n_rk4} sub-steps for "
           "stability); Gauss collocation is A-stable")
    unresolved = 0.0
    if m > MAX_RESOLVED_SUBSTEPS:
        m = MAX_RESOLVED_SUBSTEPS
        unresolved = m * UNDAMPED_RESOLUTION / dt / (2 * math.pi)
        why += (f"; {m} sub-steps (the most, MAX_RESOLVED_SUBSTEPS) resolve the undamped "
                f"modes up to {unresolved:.4g} Hz of {wu / (2 * math.pi):.4g} Hz: those above "
                "stay bounded but their phase is not resolved")
    elif m > 1:
        why += (f"; {m} sub-steps resolve the undamped modes up to {wu / (2 * math.pi):.4g} "
                f"Hz (omega h <= {UNDAMPED_RESOLUTION:g})")
    return IntegrationPlan("gauss", m, w, n_rk4, why, wu, unresolved)


class GaussStepper:
    """The Gauss collocation stepper of one arm (buffers, history, statistics).

    Parameters
    ----------
    data : KernelData
    period : float
        Held sample length [s] (the time scale of the tolerance).
    atol : float
        Newton tolerance on each coordinate's displacement amplitude per held sample
        [m or rad] (a sub-step of h gets h / period of it).
    """

    def __init__(self, data, period: float = 0.01, atol: float = 1e-7,
                 **options) -> None:
        self.data = data
        self.gw = kn.make_gausswork(data, float(period), atol=float(atol), **options)
        self.ws = kn.make_workspace(data)

    def restart(self) -> None:
        """Forget the history (after the state was set from outside)."""
        self.gw.ist[0] = 0

    def hold(self, x, u, dt: float, bound: float = 1e6) -> int:
        """Advance x (kinematic order) in place over ``dt`` [s] with u (2N) held; status as
        :func:`flexarm.dynamics.kernels.gauss_hold` (0, 1 + index beyond the bound, -1)."""
        return int(kn.gauss_hold(self.data, x, np.asarray(u, float), float(dt), float(bound),
                                 self.gw, self.ws))

    @property
    def tip(self) -> np.ndarray:
        """Tip position [m] at the last evaluated end point (the current state)."""
        return self.gw.tip.copy()

    def statistics(self) -> dict[str, float]:
        """Counts since construction: evaluations, steps, Newton iterations,
        factorisations, rejected samples, samples, largest and mean sub-steps, samples
        whose first sub-step was graded after a velocity command jump."""
        s = self.gw.stats
        samples = max(1.0, s[5])
        return {"evaluations": float(s[0]), "steps": float(s[1]), "newton_iterations": float(s[2]),
                "factorisations": float(s[3]), "rejected_samples": float(s[4]),
                "samples": float(s[5]), "max_substeps": float(s[6]),
                "mean_substeps": float(s[7] / samples), "graded_samples": float(s[8])}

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
