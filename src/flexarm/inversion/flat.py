"""Rest-to-rest motion by flat outputs (outputs without zero dynamics).

Single link, modal model (undamped or with modal damping)::

    J theta'' = tau,      delta_i'' + 2 zeta_i omega_i delta_i' + omega_i^2 delta_i = phi_i'(0) tau

The output ``y = theta + sum c_i delta_i`` has maximum relative degree ``2 (n_e + 1)`` when
``V diag(phi_i'(0)) c = (-1/J, 0, ..., 0)^T`` with ``V`` the Vandermonde matrix of
``omega_i^2`` (``V_ki = omega_i^(2k)``). Then ``y(s) = (prod omega_i^2) / (J s^2 prod
(s^2 + omega_i^2)) tau(s)`` has no zeros and every signal is a finite combination of
derivatives of ``y``::

    tau     = J / W  s^2 P(s) y,        theta = P(s)/W y,
    delta_i = J phi_i'(0) / W  s^2 P(s)/p_i(s) y,     W = prod omega_i^2,  P = prod p_i

(``p_i = s^2 + 2 zeta_i omega_i s + omega_i^2``). With modal damping the output is
``y = theta + sum c_i delta_i + gamma theta' + sum d_i delta_i'`` (the ``2 n_e + 1``
coefficients make the numerator constant). A desired ``y_d`` with ``y_d^(i) = 0`` at both
ends for ``i = 1..2 n_e + 1`` (a polynomial of degree ``4 n_e + 3``, or more for smoother
torques) gives a torque that moves the link from rest to rest with no residual
vibration of the designed modes at ``T``.

Two-link planar arm with a flexible forearm (one mode, state dimension 6): the flat
outputs ``y_1 = theta_1`` and ``y_2 = theta_2 + delta / w`` (``w = int rho x phi dx``) have
relative degrees 4 + 4 after a dynamic extension with two integrators; the whole state
and the torques follow from ``y`` up to its 4th derivative (see :class:`ForearmArm`,
:func:`plan_forearm_rest_to_rest`).

References
----------
Lecture "Robots with flexible links: modeling and control" (seeds/002), sections
"Rest-to-rest motion" (problem formulation, algorithm for a single flexible link,
numerical results, remarks, numerical results on FLEXARM).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from math import comb

import numpy as np
from scipy.interpolate import BPoly

from flexarm.errors import FlexarmError, require_finite_array, require_positive

__all__ = [
    "ClampedJointPD",
    "ForearmArm",
    "ForearmRestToRest",
    "RestToRestCheck",
    "RestToRestPlan",
    "bang_bang_profile",
    "damped_flat_output",
    "flat_output_coefficients",
    "plan_forearm_rest_to_rest",
    "plan_rest_to_rest",
    "polynomial_profile",
    "simulate_rest_to_rest",
]


# --------------------------------------------------------------------------- coefficients


def flat_output_coefficients(omega, dphi0, J: float) -> np.ndarray:
    """Coefficients ``c`` of the zero-free output ``y = theta + c^T delta`` (undamped).

    Solves ``V diag(phi'(0)) c = (-1/J, 0, ..., 0)^T``, ``V_ki = omega_i^(2k)``.

    Parameters
    ----------
    omega : (n,) array
        Natural frequencies [rad/s], distinct.
    dphi0 : (n,) array
        ``phi_i'(0)`` [1/m/sqrt(kg)] (mode-shape slopes at the hub).
    J : float
        Total inertia [kg m^2].
    """
    w = require_finite_array("omega", omega).ravel()
    f = require_finite_array("dphi0", dphi0).ravel()
    J = require_positive("J", J)
    if w.size != f.size or w.size == 0:
        raise FlexarmError("omega and dphi0 must have the same non-zero length")
    if np.any(f == 0):
        raise FlexarmError("a mode with phi'(0) = 0 is not controllable: drop it")
    if np.unique(np.round(w, 12)).size != w.size:
        raise FlexarmError("natural frequencies must be distinct for the Vandermonde system")
    # scale omega^2 by the largest for conditioning: V_s = V diag-scaled rows
    s = np.max(w) ** 2
    V = np.vander(w**2 / s, increasing=True).T  # V_ki = (omega_i^2/s)^k
    rhs = np.zeros(w.size)
    rhs[0] = -1.0 / J
    return np.linalg.solve(V, rhs) / f


def _poly_products(omega, zeta):
    """``p_i(s)`` (ascending coefficients), ``P = prod p_i`` and ``P_i^- = prod_{j != i} p_j``."""
    p = [np.array([w * w, 2.0 * z * w, 1.0]) for w, z in zip(omega, zeta)]
    P = np.array([1.0])
    for pi in p:
        P = np.polynomial.polynomial.polymul(P, pi)
    Pm = []
    for i in range(len(p)):
        q = np.array([1.0])
        for j, pj in enumerate(p):
            if j != i:
                q = np.polynomial.polynomial.polymul(q, pj)
        Pm.append(q)
    return p, P, Pm


def damped_flat_output(omega, zeta, dphi0, J: float):
    """Coefficients ``(c, gamma, d)`` of ``y = theta + c^T delta + gamma theta' + d^T delta'``.

    The transfer function ``tau -> y`` of the damped modal model has the numerator
    ``N(s) = (1 + gamma s) P(s) + J s^2 sum_i (c_i + d_i s) phi_i'(0) P_i^-(s)``; the
    ``2 n + 1`` coefficients are fixed by ``N(s) = N(0) = prod omega_i^2`` (no zeros).
    With ``zeta = 0`` this gives ``gamma = d = 0`` and the Vandermonde ``c``.

    Returns
    -------
    c : (n,) array, gamma : float [s], d : (n,) array [s]
    """
    w = require_finite_array("omega", omega).ravel()
    z = np.broadcast_to(require_finite_array("zeta", zeta), w.shape).astype(float)
    f = require_finite_array("dphi0", dphi0).ravel()
    J = require_positive("J", J)
    n = w.size
    _, P, Pm = _poly_products(w, z)
    deg = 2 * n + 1
    sc = np.max(w)  # frequency scaling: coefficient k multiplied by sc^k

    def pad(a):
        out = np.zeros(deg + 1)
        out[: a.size] = a
        return out * sc ** np.arange(deg + 1)

    cols = [pad(np.concatenate([[0.0], P]))]  # gamma: s P
    for i in range(n):
        cols.append(pad(J * f[i] * np.concatenate([[0.0, 0.0], Pm[i]])))  # c_i: J phi s^2 P_i^-
    for i in range(n):
        cols.append(pad(J * f[i] * np.concatenate([[0.0, 0.0, 0.0], Pm[i]])))  # d_i
    A = np.column_stack(cols)[1:]  # coefficients s^1..s^deg
    b = -pad(P)[1:]
    x = np.linalg.solve(A, b)
    gamma, c, d = float(x[0]), x[1 : n + 1], x[n + 1 :]
    return c, gamma, d


# --------------------------------------------------------------------------- profiles


def _smoothstep(k: int) -> np.ndarray:
    """Ascending coefficients of ``s(u)`` on [0, 1], ``s(0) = 0``, ``s(1) = 1``, derivatives
    1..k zero at both ends (degree ``2k + 1``)."""
    u = np.polynomial.Polynomial([0.0, 1.0])
    s = np.polynomial.Polynomial([0.0])
    for j in range(k + 1):
        s = s + comb(k + j, j) * (1 - u) ** j
    s = s * u ** (k + 1)
    c = np.zeros(2 * k + 2)
    c[: s.coef.size] = s.coef
    return c


def polynomial_profile(y0: float, yf: float, T: float, n_zero: int) -> BPoly:
    """Rest-to-rest polynomial on ``[0, T]`` of degree ``2 n_zero + 1`` [rad].

    ``y^(i)(0) = y^(i)(T) = 0`` for ``i = 1..n_zero`` (``n_zero = 2 n_e + 1`` gives the
    lecture's degree ``4 n_e + 3``; ``2 n_e + 3`` gives degree 19 for three modes and a
    torque with a continuous first derivative).

    Notes
    -----
    In Bernstein form the polynomial is exact and well conditioned: coefficients ``y0`` for
    ``j <= n_zero`` and ``yf`` for ``j > n_zero`` (a scipy ``BPoly``, whose high
    derivatives stay accurate).
    """
    T = require_positive("T", T)
    n = int(n_zero)
    if n < 0:
        raise FlexarmError(f"n_zero must be >= 0, got {n_zero}")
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


# --------------------------------------------------------------------------- plan


@dataclass
class RestToRestPlan:
    """Feedforward rest-to-rest motion of a single link designed on its flat output.

    All signals are combinations of the derivatives of ``y_d`` (exact, no integration);
    before ``0`` and after ``T`` the link is at rest (``theta = y0`` resp. ``yf``,
    ``delta = 0``, ``tau = 0``) in the design model.

    Attributes
    ----------
    J, omega, zeta, dphi0 : design model [kg m^2], [rad/s], [-], [1/(m sqrt(kg))]
    c, gamma, d : flat-output coefficients
    profile : scipy.interpolate.BPoly
        ``y_d(t)`` on ``[0, T]`` [rad].
    T : float
        Transfer time [s].
    """

    J: float
    omega: np.ndarray
    zeta: np.ndarray
    dphi0: np.ndarray
    c: np.ndarray
    gamma: float
    d: np.ndarray
    profile: BPoly
    T: float
    _derivs: list = field(default_factory=list, repr=False)

    def __post_init__(self) -> None:
        order = 2 * self.omega.size + 5
        self._derivs = [self.profile] + [self.profile.derivative(k) for k in range(1, order)]
        _, self._P, self._Pm = _poly_products(self.omega, self.zeta)
        self._W = float(np.prod(self.omega**2))

    @property
    def n_modes(self) -> int:
        return int(self.omega.size)

    @property
    def relative_degree(self) -> int:
        return 2 * (self.n_modes + 1)

    def y(self, t, k: int = 0) -> np.ndarray:
        """``y_d^(k)(t)`` [rad/s^k], constant outside ``[0, T]``."""
        t = np.asarray(t, dtype=float)
        if k >= len(self._derivs):
            raise FlexarmError(f"derivative order {k} beyond the profile's {len(self._derivs) - 1}")
        tc = np.clip(t, 0.0, self.T)
        v = self._derivs[k](tc)
        if k > 0:
            v = np.where((t < 0) | (t > self.T), 0.0, v)
        return v

    def _combo(self, coeffs: np.ndarray, t, shift: int = 0) -> np.ndarray:
        """``sum_k coeffs[k] y^(k + shift)(t)``."""
        t = np.asarray(t, dtype=float)
        out = np.zeros_like(t)
        for k, a in enumerate(coeffs):
            if a != 0.0:
                out = out + a * self.y(t, k + shift)
        return out

    def tau(self, t) -> np.ndarray:
        """Feedforward torque ``tau_d = J/W s^2 P(s) y_d`` [N m] (closed form)."""
        return self.J / self._W * self._combo(self._P, t, 2)

    def tau_rate(self, t) -> np.ndarray:
        """Time derivative of the feedforward torque [N m/s]."""
        return self.J / self._W * self._combo(self._P, t, 3)

    def theta(self, t, k: int = 0) -> np.ndarray:
        """Rigid angle ``theta_d^(k) = P(s)/W y_d^(k)`` [rad/s^k]."""
        return self._combo(self._P, t, k) / self._W

    def delta(self, t, k: int = 0) -> np.ndarray:
        """Modal coordinates ``delta_i,d^(k)`` (shape ``(n, len(t))``)."""
        return np.vstack(
            [
                self.J * self.dphi0[i] / self._W * self._combo(self._Pm[i], t, 2 + k)
                for i in range(self.n_modes)
            ]
        )

    def state(self, t) -> np.ndarray:
        """Design state ``(theta, delta, theta', delta')`` of the modal model, ``(2n+2, K)``."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        return np.vstack([self.theta(t), self.delta(t), self.theta(t, 1), self.delta(t, 1)])

    def clamped(self, t, k: int = 0) -> np.ndarray:
        """Clamped-joint reference ``theta_c,d^(k) = theta_d^(k) + phi'(0)^T delta_d^(k)``."""
        return self.theta(t, k) + self.dphi0 @ self.delta(t, k)

    def output(self, t) -> np.ndarray:
        """The flat output evaluated on the design state (equals ``y_d``, a self-check)."""
        return (
            self.theta(t)
            + self.c @ self.delta(t)
            + self.gamma * self.theta(t, 1)
            + self.d @ self.delta(t, 1)
        )


def plan_rest_to_rest(
    modes=None,
    theta0: float = 0.0,
    thetaf: float = np.pi / 2,
    T: float = 2.0,
    n_modes: int | None = None,
    extra_smoothness: int = 0,
    profile: str = "polynomial",
    ramp: float = 0.1,
    *,
    J: float | None = None,
    omega=None,
    dphi0=None,
    zeta=None,
) -> RestToRestPlan:
    """Plan a rest-to-rest slew of a single flexible link on its flat output.

    Parameters
    ----------
    modes : flexarm.link.LinkModes, optional
        Source of ``J``, ``omega``, ``zeta``, ``dphi0`` (else pass them as keywords).
    theta0, thetaf : float
        Initial and final angle [rad].
    T : float
        Transfer time [s].
    n_modes : int, optional
        Number of modes designed for (the first ones; default all).
    extra_smoothness : int
        Extra vanishing derivatives at the ends beyond ``2 n_e + 1`` (``2``: the lecture's
        19th-degree polynomial for three modes, continuous torque derivative).
    profile : {"polynomial", "bang-bang"}
        Polynomial of degree ``4 n_e + 3 + 2 extra`` or a smoothed bang-bang acceleration
        (:func:`bang_bang_profile`, phases of relative length ``ramp``).

    Returns
    -------
    RestToRestPlan

    References
    ----------
    Lecture seeds/002, "Rest-to-rest motion — algorithm for a single flexible link".
    """
    if modes is not None:
        J = modes.J
        omega = modes.omega
        dphi0 = modes.dphi0
        zeta = modes.zeta
    if J is None or omega is None or dphi0 is None:
        raise FlexarmError("pass link modes or J, omega and dphi0")
    omega = require_finite_array("omega", omega).ravel()
    dphi0 = require_finite_array("dphi0", dphi0).ravel()
    zeta = np.zeros_like(omega) if zeta is None else np.broadcast_to(
        require_finite_array("zeta", zeta), omega.shape
    ).astype(float)
    if n_modes is not None:
        if not 1 <= n_modes <= omega.size:
            raise FlexarmError(f"n_modes must be in 1..{omega.size}, got {n_modes}")
        omega, dphi0, zeta = omega[:n_modes], dphi0[:n_modes], zeta[:n_modes]
    J = require_positive("J", J)
    T = require_positive("T", T)
    ne = omega.size
    if np.all(zeta == 0):
        c = flat_output_coefficients(omega, dphi0, J)
        gamma, d = 0.0, np.zeros(ne)
    else:
        c, gamma, d = damped_flat_output(omega, zeta, dphi0, J)
    n_zero = 2 * ne + 1 + int(extra_smoothness)
    if profile == "polynomial":
        pp = polynomial_profile(theta0, thetaf, T, n_zero)
    elif profile == "bang-bang":
        pp = bang_bang_profile(theta0, thetaf, T, n_zero - 1, ramp)
    else:
        raise FlexarmError(f"profile must be 'polynomial' or 'bang-bang', got {profile!r}")
    return RestToRestPlan(J=J, omega=omega, zeta=zeta, dphi0=dphi0, c=c, gamma=gamma, d=d,
                          profile=pp, T=T)


@dataclass(frozen=True)
class RestToRestCheck:
    """Response of a linear link model to a plan's torque (open loop or with clamped PD).

    Attributes
    ----------
    t : (K,) array
        Time [s], ``0 .. T + t_after``.
    x : (2 n + 2, K) array
        State ``(theta, delta, theta', delta')`` of the simulated model.
    theta_error : float
        ``|theta(T) - theta_f|`` [rad].
    theta_rate : float
        ``|theta'(T)|`` [rad/s].
    residual : (n,) array
        Residual vibration of each mode after ``T`` [modal units]: open loop (undamped),
        the free-oscillation amplitude ``sqrt(delta_i(T)^2 + (delta_i'(T)/omega_i)^2)``;
        with feedback, ``max |delta_i(t)|`` over ``[T, T + t_after]``.
    tip_error : float
        ``max |theta_t(t) - theta_f|`` over ``[T, T + t_after]`` [rad] (tip angle).
    """

    t: np.ndarray
    x: np.ndarray
    theta_error: float
    theta_rate: float
    residual: np.ndarray
    tip_error: float = 0.0


def simulate_rest_to_rest(
    modes, plan: RestToRestPlan, h: float = 5e-4, t_after: float = 1.0,
    kp: float = 0.0, kd: float = 0.0,
) -> RestToRestCheck:
    """Apply the plan to the linear model of ``modes`` (any number of modes) from rest.

    Open loop (``kp = kd = 0``) the torque is ``plan.tau``; otherwise the clamped-joint PD
    of :class:`ClampedJointPD` closes the loop on the model's clamped angle
    ``theta_c = theta + sum phi_i'(0) delta_i`` (all its modes). The motion interval is
    integrated exactly for a cubic-Hermite input (the torque, the references and their
    rates are known in closed form, error O(h^4)), piece by piece of the profile with
    one-sided end values, so the torque's jumps at ``0``, ``T`` and the breakpoints are
    handled exactly; after ``T`` the input is constant.

    Parameters
    ----------
    modes : flexarm.link.LinkModes
        The simulated link (it may have more modes, or other parameters, than the plan).
    plan : RestToRestPlan
    h : float
        Step [s].
    t_after : float
        Time simulated after ``T`` [s].
    kp, kd : float
        Clamped-joint PD gains [N m/rad], [N m s/rad].
    """
    import control

    from flexarm.inversion.stable_inversion import simulate_exact
    from flexarm.link import output_row, state_space

    h = require_positive("h", h)
    sys = state_space(modes, ("clamped", "tip"))
    A, B = np.asarray(sys.A), np.asarray(sys.B)
    n = modes.n
    nq = n + 1
    cc = output_row(modes, "clamped")
    ctip = output_row(modes, "tip")
    Kc = np.concatenate([kp * cc, kd * cc])[None, :]
    Acl = A - B @ Kc
    sim = control.ss(Acl, B, np.eye(2 * nq), np.zeros((2 * nq, 1)))
    kp, kd = float(kp), float(kd)

    def u_eff(te):
        u = plan.tau(te)
        du = plan.tau_rate(te)
        if kp or kd:
            u = u + kp * plan.clamped(te) + kd * plan.clamped(te, 1)
            du = du + kp * plan.clamped(te, 1) + kd * plan.clamped(te, 2)
        return u, du

    x0 = np.zeros(2 * nq)
    x0[0] = float(plan.y(0.0))
    bps = np.unique(np.clip(np.asarray(plan.profile.x, dtype=float), 0.0, plan.T))
    ts, xs = [np.array([0.0])], [x0[:, None]]
    cur = x0
    eps = 1e-12 * plan.T
    for a, b in zip(bps[:-1], bps[1:]):
        N = max(2, int(np.ceil((b - a) / h)))
        tk = np.linspace(a, b, N + 1)
        te = tk.copy()
        te[0], te[-1] = a + eps, b - eps
        u, du = u_eff(te)
        Xk, _ = simulate_exact(sim, tk, u[None], cur, du[None])
        ts.append(tk[1:])
        xs.append(Xk[:, 1:])
        cur = Xk[:, -1]
    t1 = np.concatenate(ts)
    X1 = np.hstack(xs)
    xT = X1[:, -1]
    n2 = max(1, int(np.ceil(t_after / h)))
    t2 = plan.T + h * np.arange(0, n2 + 1)
    uf = kp * float(plan.y(plan.T))
    X2, _ = simulate_exact(sim, t2, np.full((1, t2.size), uf), xT, np.zeros((1, t2.size)))
    X2 = X2[:, 1:]
    yf = float(plan.y(plan.T))
    if kp or kd:
        res = np.max(np.abs(X2[1:nq]), axis=1)
    else:
        res = np.sqrt(xT[1:nq] ** 2 + (xT[nq + 1 :] / modes.omega) ** 2)
    return RestToRestCheck(
        t=np.concatenate([t1, t2[1:]]), x=np.hstack([X1, X2]),
        theta_error=float(abs(xT[0] - yf)), theta_rate=float(abs(xT[nq])),
        residual=res, tip_error=float(np.max(np.abs(ctip @ X2[:nq] - yf))),
    )


class ClampedJointPD:
    """Feedforward plus PD on the clamped-joint reference (a by-product of the plan).

    ``tau = tau_d(t) + K_P (theta_c,d(t) - theta_c) + K_D (theta_c,d'(t) - theta_c')`` with
    ``theta_c = theta + phi'(0)^T delta`` [rad]. ``step(t, measurement)`` takes the modal
    state ``x = (theta, delta, theta', delta')`` (array, or a dict with ``"x"``), or a dict
    with the clamped angle and rate under ``"theta_c"`` and ``"theta_c_dot"``.

    References
    ----------
    Lecture seeds/002, "Rest-to-rest motion — remarks".
    """

    def __init__(self, plan: RestToRestPlan, kp: float, kd: float, dphi0=None):
        self.plan = plan
        self.kp = float(kp)
        self.kd = float(kd)
        self.dphi0 = plan.dphi0 if dphi0 is None else np.asarray(dphi0, dtype=float)

    def reset(self) -> None:
        """No internal state."""

    def step(self, t: float, measurement) -> np.ndarray:
        """Torque [N m] at time ``t`` [s]."""
        if isinstance(measurement, Mapping) and "theta_c" in measurement:
            thc = float(np.asarray(measurement["theta_c"]).ravel()[0])
            thcd = float(np.asarray(measurement["theta_c_dot"]).ravel()[0])
        else:
            x = measurement["x"] if isinstance(measurement, Mapping) else measurement
            x = np.asarray(x, dtype=float).ravel()
            n = self.dphi0.size
            if x.size < 2 * (n + 1):
                raise FlexarmError(f"state must hold (theta, {n} deltas, rates), got {x.size}")
            nq = x.size // 2
            thc = x[0] + self.dphi0 @ x[1 : 1 + n]
            thcd = x[nq] + self.dphi0 @ x[nq + 1 : nq + 1 + n]
        tt = np.array([t])
        ref = float(self.plan.clamped(tt)[0])
        dref = float(self.plan.clamped(tt, 1)[0])
        tau = float(self.plan.tau(tt)[0]) + self.kp * (ref - thc) + self.kd * (dref - thcd)
        return np.array([tau])


# --------------------------------------------------------------------------- two-link FLEXARM


class ForearmArm:
    """Planar two-link arm, rigid upper arm and flexible forearm with one clamped mode.

    A simplified stand-in for the lecture's two-link FLEXARM (horizontal plane, no
    gravity), with the ``flexarm.dynamics`` model interface (``n_joints``, ``n_modes``,
    ``mass_matrix``, ``bias_forces``, ``gravity_forces``, ``stiffness``, ``damping``,
    ``forward_dynamics``). ``q = (theta_1, theta_2, delta)``, ``theta_2`` relative.

    The forearm deflection is ``w(x, t) = phi(x) delta(t)`` with the first clamped-free
    Euler-Bernoulli mode (``rho int phi^2 = 1``, stiffness ``omega^2``). Kinetic energy
    (small deflection: the ``delta^2`` term of the forearm inertia is neglected)::

        M11 = A1 + 2 h + I2,  M12 = h + I2,  M22 = I2,
        M13 = l1 v cos(theta_2) + w,  M23 = w,  M33 = 1,
        h = l1 (d2 cos(theta_2) - v delta sin(theta_2))

    with ``A1 = I1 + (m2 + m_h2) l1^2``, ``I2 = rho l2^3 / 3 + J_h2``, ``d2 = rho l2^2 / 2``,
    ``v = rho int phi``, ``w = rho int x phi``.

    Parameters
    ----------
    l1 : float
        Upper-arm length [m].
    I1 : float
        Upper-arm inertia about joint 1, motor included [kg m^2].
    m_h2, J_h2 : float
        Elbow motor mass [kg] and hub inertia [kg m^2].
    l2, rho2, EI2 : float
        Forearm length [m], linear density [kg/m], bending stiffness [N m^2].
    zeta : float
        Modal damping ratio of the forearm mode.
    """

    n_joints = 2
    n_modes = 1
    nq = 3

    def __init__(self, l1=0.3, I1=0.2, m_h2=1.0, J_h2=0.005, l2=0.7, rho2=1.0, EI2=17.0,
                 zeta=0.0):
        from flexarm.link import LinkParameters, link_modes

        self.l1, self.l2 = float(l1), float(l2)
        m = link_modes(LinkParameters(length=l2, rho=rho2, EI=EI2, clamped=True), n=1)
        self.modes = m
        x = np.linspace(0.0, l2, 2001)
        phi = m.phi(x)[0]
        wq = np.full(x.size, x[1] - x[0])
        wq[0] = wq[-1] = 0.5 * wq[0]
        self.v = float(rho2 * np.sum(wq * phi))
        self.w = float(rho2 * np.sum(wq * x * phi))
        self.phi_tip = float(m.phiL[0])
        self.omega = float(m.omega[0])
        m2 = rho2 * l2
        self.A1 = float(I1 + (m2 + m_h2) * l1**2)
        self.I2 = float(rho2 * l2**3 / 3.0 + J_h2)
        self.d2 = float(rho2 * l2**2 / 2.0)
        self.L = self.l1 * self.v
        self.stiffness = np.array([[self.omega**2]])
        self.damping = np.array([[2.0 * zeta * self.omega]])

    @property
    def tip_output_matrix(self) -> np.ndarray:
        """``C_e`` of the tip angles ``y = theta + C_e delta`` (``phi(l2)/l2`` on joint 2)."""
        return np.array([[0.0], [self.phi_tip / self.l2]])

    def mass_matrix(self, q) -> np.ndarray:
        """``M(q)`` [kg m^2 and modal units]."""
        th2, dl = q[1], q[2]
        c2, s2 = np.cos(th2), np.sin(th2)
        h = self.l1 * (self.d2 * c2 - self.v * dl * s2)
        m13 = self.L * c2 + self.w
        return np.array(
            [
                [self.A1 + 2 * h + self.I2, h + self.I2, m13],
                [h + self.I2, self.I2, self.w],
                [m13, self.w, 1.0],
            ]
        )

    def _dM(self, q):
        th2, dl = q[1], q[2]
        c2, s2 = np.cos(th2), np.sin(th2)
        h2 = -self.l1 * (self.d2 * s2 + self.v * dl * c2)
        hd = -self.l1 * self.v * s2
        d_th2 = np.array([[2 * h2, h2, -self.L * s2], [h2, 0, 0], [-self.L * s2, 0, 0]])
        d_dl = np.array([[2 * hd, hd, 0], [hd, 0, 0], [0, 0, 0]])
        return [np.zeros((3, 3)), d_th2, d_dl]

    def bias_forces(self, q, qd) -> np.ndarray:
        """Coriolis/centrifugal ``c(q, q')`` from the Christoffel symbols [N m]."""
        dM = self._dM(q)
        qd = np.asarray(qd, dtype=float)
        Mdot = sum(dM[k] * qd[k] for k in range(3))
        return Mdot @ qd - 0.5 * np.array([qd @ dM[i] @ qd for i in range(3)])

    def gravity_forces(self, q) -> np.ndarray:
        """Zero: the arm moves in the horizontal plane."""
        return np.zeros(3)

    def forward_dynamics(self, q, qd, tau) -> np.ndarray:
        """``q''`` for joint torques ``tau`` [N m]."""
        K = np.zeros(3)
        K[2] = self.stiffness[0, 0] * q[2] + self.damping[0, 0] * qd[2]
        rhs = np.array([tau[0], tau[1], 0.0]) - self.bias_forces(q, qd) - K
        return np.linalg.solve(self.mass_matrix(q), rhs)


@dataclass
class ForearmRestToRest:
    """Rest-to-rest plan of :class:`ForearmArm` on its flat outputs.

    Flat outputs ``y_1 = theta_1``, ``y_2 = theta_2 + delta / w``. The deflection equation
    becomes algebraic in ``delta``::

        omega^2 delta + (l1 v cos(theta_2) + w) y_1'' + w y_2'' + l1 v sin(theta_2) y_1'^2 = 0,
        theta_2 = y_2 - delta / w

    (solved by Newton at each time), so ``q`` depends on ``y`` up to its 2nd derivative,
    ``q''`` and the torques ``tau = [M q'' + c + K q]_(1,2)`` up to the 4th: relative
    degrees 4 + 4 after a dynamic extension with two integrators on the torques (state
    dimension 6 + 2 = 8). ``delta(t)`` is represented by a Chebyshev interpolant on
    ``[0, T]`` (spectrally accurate derivatives).
    """

    arm: ForearmArm
    T: float
    y0: np.ndarray
    yf: np.ndarray
    profiles: list
    delta_cheb: object

    def y(self, t, k: int = 0) -> np.ndarray:
        """Flat outputs' ``k``-th derivative, shape ``(2, len(t))``."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        tc = np.clip(t, 0.0, self.T)
        out = np.vstack([(p.derivative(k) if k else p)(tc) for p in self.profiles])
        if k:
            out[:, (t < 0) | (t > self.T)] = 0.0
        return out

    def delta(self, t, k: int = 0) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        f = self.delta_cheb.deriv(k) if k else self.delta_cheb
        out = f(np.clip(t, 0.0, self.T))
        out[(t < 0) | (t > self.T)] = 0.0
        return out

    def q(self, t, k: int = 0) -> np.ndarray:
        """Joint/modal trajectory ``q^(k)(t)``, shape ``(3, len(t))``."""
        Y = self.y(t, k)
        d = self.delta(t, k)
        return np.vstack([Y[0], Y[1] - d / self.arm.w, d])

    def tau(self, t) -> np.ndarray:
        """Joint torques [N m], shape ``(2, len(t))``."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        Q, Qd, Qdd = self.q(t), self.q(t, 1), self.q(t, 2)
        out = np.zeros((2, t.size))
        for j in range(t.size):
            f = self.arm.mass_matrix(Q[:, j]) @ Qdd[:, j] + self.arm.bias_forces(Q[:, j], Qd[:, j])
            out[:, j] = f[:2]
        return out

    def deflection_residual(self, t) -> float:
        """max |third equation of motion| along ``t`` (checks the Chebyshev representation)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        Q, Qd, Qdd = self.q(t), self.q(t, 1), self.q(t, 2)
        worst = 0.0
        for j in range(t.size):
            f = self.arm.mass_matrix(Q[:, j]) @ Qdd[:, j] + self.arm.bias_forces(Q[:, j], Qd[:, j])
            r = f[2] + self.arm.stiffness[0, 0] * Q[2, j] + self.arm.damping[0, 0] * Qd[2, j]
            worst = max(worst, abs(r))
        return float(worst)


def plan_forearm_rest_to_rest(
    arm: ForearmArm, y0=(0.0, 0.0), yf=(np.pi / 2, np.pi / 2), T: float = 2.0,
    n_zero: int = 5, cheb_degree: int = 120,
) -> ForearmRestToRest:
    """Rest-to-rest motion of the two-link arm on its flat outputs.

    ``y_i`` are rest-to-rest polynomials of degree ``2 n_zero + 1`` (11 for the lecture's
    ``n_zero = 5``: the torques and their first derivative are continuous), from ``y0`` to
    ``yf`` [rad] in ``T`` [s]; at rest ``delta = 0`` so ``y = (theta_1, theta_2)``.

    Requires an undamped forearm (with modal damping ``delta'`` enters the algebraic
    relation and the outputs are no longer flat in this form).

    References
    ----------
    Lecture seeds/002, "Rest-to-rest motion — numerical results on FLEXARM".
    """
    if arm.damping[0, 0] != 0.0:
        raise FlexarmError("the forearm flat outputs assume an undamped mode (zeta = 0)")
    T = require_positive("T", T)
    y0 = np.asarray(y0, dtype=float)
    yf = np.asarray(yf, dtype=float)
    profiles = [polynomial_profile(a, b, T, n_zero) for a, b in zip(y0, yf)]
    k = arm.stiffness[0, 0]
    w, L = arm.w, arm.L

    def delta_of_t(t):
        t = np.asarray(t, dtype=float)
        y1d = profiles[0].derivative(1)(t)
        y1dd = profiles[0].derivative(2)(t)
        y2 = profiles[1](t)
        y2dd = profiles[1].derivative(2)(t)
        d = np.zeros_like(t)
        for _ in range(50):
            th2 = y2 - d / w
            G = k * d + (L * np.cos(th2) + w) * y1dd + w * y2dd + L * np.sin(th2) * y1d**2
            dG = k + (L * np.sin(th2) / w) * y1dd - (L * np.cos(th2) / w) * y1d**2
            step = G / dG
            d = d - step
            if np.max(np.abs(step)) < 1e-15:
                break
        return d

    cheb = np.polynomial.Chebyshev.interpolate(delta_of_t, cheb_degree, domain=[0.0, T])
    return ForearmRestToRest(arm=arm, T=T, y0=y0, yf=yf, profiles=profiles, delta_cheb=cheb)
