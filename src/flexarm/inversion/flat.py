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

The two-link arm with a flexible forearm has flat outputs too:
:mod:`flexarm.inversion.flat_two_link`.

References
----------
Lecture "Robots with flexible links: modeling and control" (seeds/002), sections
"Rest-to-rest motion" (problem formulation, algorithm for a single flexible link,
numerical results, remarks, numerical results on FLEXARM).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import BPoly

from flexarm.errors import FlexarmError, require_finite_array, require_positive
from flexarm.trajectory.rest_to_rest import bang_bang_profile, rest_to_rest_bernstein

__all__ = [
    "RestToRestCheck",
    "RestToRestPlan",
    "damped_flat_output",
    "flat_output_coefficients",
    "plan_rest_to_rest",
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
        pp = rest_to_rest_bernstein(theta0, thetaf, T, n_zero)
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

    Open loop (``kp = kd = 0``) the torque is ``plan.tau``; otherwise a PD on the
    clamped-joint reference closes the loop (lecture, "Rest-to-rest motion — remarks"):
    ``tau = tau_d + K_P (theta_c,d - theta_c) + K_D (theta_c,d' - theta_c')`` with the
    model's clamped angle ``theta_c = theta + sum phi_i'(0) delta_i`` (all its modes). The
    motion interval is integrated exactly for a cubic-Hermite input
    (:func:`flexarm.lti.simulate_exact`: the torque, the references and their rates are
    known in closed form, error O(h^4)), piece by piece of the profile with one-sided end
    values, so the torque's jumps at ``0``, ``T`` and the breakpoints are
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

    from flexarm.link import output_row, state_space
    from flexarm.lti import simulate_exact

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
