"""The nonlinear multi-link arm as a simulated plant (implements :class:`flexarm.sim.plant.Plant`).

Integrates M(q) q̈ + c + g + [0; Dδ̇ + Kδ] + τ_f(θ̇) = B τ(u) (lecture seed, "Planar robots
with multiple flexible links: dynamic model", here spatial) with the actuator of the
model (torque or the paper's speed-control servo), the input held over each call of
:meth:`ArmSimulator.advance` (zero-order hold, paper section 2: dSPACE D/A outputs).
"""

from __future__ import annotations

import numpy as np

from flexarm.dynamics import kernels as kn
from flexarm.dynamics.arm import ArmModel, load_model
from flexarm.errors import FlexarmError, require_finite_array, require_positive
from flexarm.sim.errors import SimulationDiverged
from flexarm.sim.integrators import (
    Dopri5State,
    GaussStepper,
    dopri5_hold,
    plan_integration,
    scipy_hold,
)
from flexarm.sim.log import SimulationLog

INTEGRATORS = ("auto", "gauss", "rk4", "dopri5", "DOP853", "Radau", "RK45", "LSODA", "BDF")


class ArmSimulator:
    """Simulated flexible arm (a :class:`flexarm.sim.plant.Plant`).

    Parameters
    ----------
    model : ArmModel or robot spec (preset name / YAML path)
    actuator : {"torque", "servo"} or None
        Overrides the description's actuator when ``model`` is a spec.
    integrator : str
        ``"auto"`` (default: chosen from the linearised arm by
        :func:`flexarm.sim.integrators.plan_integration`, Gauss collocation for any arm
        with stiff elastic modes or servo loops), ``"gauss"`` (2-stage Gauss-Legendre
        collocation, compiled, A-stable, no numerical damping), ``"rk4"`` (fixed step,
        compiled), ``"dopri5"`` (adaptive, compiled) or a ``scipy.integrate.solve_ivp``
        method name (``"DOP853"``, ``"Radau"``, ...).
    max_step : float or None
        RK4 sub-step bound [s]; None: from the stability limit of the arm's fastest mode.
    rtol, atol : float
        Tolerances of the adaptive integrators.
    newton_atol : float
        Gauss collocation: Newton tolerance on each coordinate's displacement amplitude
        per 10 ms [m or rad].
    bound : float
        Blow-up bound on any state coordinate (|x_i| > bound counts as divergence).
    record : bool
        Keep a log of every :meth:`advance` (time, state, input) for :meth:`log`.
    home : array_like or None
        Joint angles [rad] of the default rest state (static equilibrium under gravity);
        None: the description's ``home`` pose.
    """

    def __init__(self, model: ArmModel | str = "gifu-3dof", actuator: str | None = None,
                 integrator: str = "auto", max_step: float | None = None, rtol: float = 1e-9,
                 atol: float = 1e-12, bound: float = 1e6, record: bool = False,
                 home=None, newton_atol: float = 1e-7) -> None:
        self.model = model if isinstance(model, ArmModel) else load_model(model, actuator)
        if integrator not in INTEGRATORS:
            raise FlexarmError(f"integrator must be one of {', '.join(INTEGRATORS)}, "
                               f"got {integrator!r}")
        self.integrator = integrator
        self.max_step = None if max_step is None else require_positive("max_step", max_step)
        self.newton_atol = require_positive("newton_atol", newton_atol)
        self.rtol = require_positive("rtol", rtol)
        self.atol = require_positive("atol", atol)
        self.bound = require_positive("bound", bound)
        self.record = bool(record)
        m = self.model
        self.n_inputs = m.n_joints
        self.home = (np.asarray(m.description.home, float) if home is None
                     else require_finite_array("home", home))
        self._data = m.data
        self._rw = kn.make_rk4work(m.data)
        self._ws = kn.make_workspace(m.data)
        self._dp = Dopri5State(m.data)
        self._plans: dict[float, object] = {}
        self._gauss: GaussStepper | None = None
        self._omega: tuple[float, float] | None = None
        self._eval = m.create_data()  # this simulator's workspace for outputs and logs
        self._n = m.nq
        self._x = np.zeros(2 * m.nq)
        self._psi = np.zeros(m.n_joints)
        self._ue = np.zeros(2 * m.n_joints)
        self.t = 0.0
        self._rows: list[tuple[float, np.ndarray, np.ndarray]] = []
        self._rest: np.ndarray | None = None
        self.reset()

    # ---------------------------------------------------------------- state
    def rest_state(self) -> np.ndarray:
        """Default rest state (public order): static equilibrium at ``home``, at rest."""
        if self._rest is None:
            q = self.model.equilibrium(self.home)
            self._rest = np.concatenate([q, np.zeros(self._n)])
        return self._rest.copy()

    def reset(self, x0=None, t0: float = 0.0, psi0=None) -> None:
        """Set the state ``x0 = (q, q̇)`` (public order, 2 nq) or the rest state at ``t0``.

        ``psi0`` (N,): the servo amplifiers' integrators [rad]; None: the values that hold
        the arm at rest at ``x0``'s joint angles with zero command (:meth:`ArmModel.servo_rest`),
        as when the amplifiers have been holding the pose."""
        x = self.rest_state() if x0 is None else require_finite_array("x0", x0)
        if x.shape != (2 * self._n,):
            raise FlexarmError(f"x0 must have 2*nq = {2 * self._n} entries (q then qd), "
                               f"got {x.shape}")
        n = self._n
        self._x = np.concatenate([self.model.to_kinematic(x[:n]), self.model.to_kinematic(x[n:])])
        N = self.model.n_joints
        self._psi = (self.model.servo_rest(x[:n]) if psi0 is None
                     else require_finite_array("psi0", psi0).reshape(N).copy())
        self.t = float(t0)
        self._dp.h = 1e-4 if self.max_step is None else min(1e-4, self.max_step)
        if self._gauss is not None:
            self._gauss.restart()
        self._rows = []

    @property
    def servo_integrators(self) -> np.ndarray:
        """The servo amplifiers' integrators ψ (N,) [rad] (PI velocity loops)."""
        return self._psi.copy()

    @property
    def state(self) -> np.ndarray:
        """Current state (q, q̇) in public order."""
        n = self._n
        return np.concatenate([self.model.to_public(self._x[:n]),
                               self.model.to_public(self._x[n:])])

    def coordinate_name(self, k: int) -> str:
        """Name of kinematic-order state index ``k`` (e.g. ``"theta2"``, ``"delta3_dot"``)."""
        n, N = self._n, self.model.n_joints
        vel = k >= n
        kk = k - n if vel else k
        p = int(np.flatnonzero(self.model.perm == kk)[0])
        if p < N:
            name = f"theta{p + 1}"
        else:
            name = f"delta{p - N + 1} ({self.model.built.mode_labels[p - N]})"
        return name + ("_dot" if vel else "")

    # ---------------------------------------------------------------- Plant protocol
    def advance(self, u, dt: float) -> None:
        """Integrate over ``dt`` [s] with ``u`` (N,) held (torques [N m] or, with the
        servo, velocity commands [rad/s]). Raises :class:`SimulationDiverged`."""
        u = np.ascontiguousarray(u, dtype=float).reshape(-1)
        if u.shape != (self.n_inputs,):
            raise FlexarmError(f"u must have {self.n_inputs} entries, got {u.shape}")
        if not np.all(np.isfinite(u)):
            raise FlexarmError("u contains NaN or infinite values")
        dt = float(dt)
        if not dt > 0:
            raise FlexarmError(f"dt must be positive, got {dt}")
        if self.record:
            self._rows.append((self.t, self.state, u.copy()))
        x = self._x
        N = self.n_inputs
        ue = self._ue
        ue[:N] = u
        ue[N:] = self._psi
        method, nsub = self._method(dt)
        if method == "gauss":
            g = self._gauss_for(dt)
            st = g.hold(x, ue, dt, self.bound)
            if st:
                x[:] = g.gw.xs
                g.restart()
                self._gauss_failed(st, self.t, dt, g)
        elif method == "rk4":
            st = int(kn.rk4_hold(self._data, x, ue, dt, nsub, self.bound, self._rw, self._ws))
            if st:
                t_bad = self.t + (self._rw.xs[0] + 1) * dt / nsub
                self._diverged(st - 1, t_bad)
        else:
            x_old = x.copy()
            if self.integrator == "dopri5":
                st = dopri5_hold(self._data, x, ue, dt, self._dp, self.rtol, self.atol,
                                 self.bound)
                bad = st - 2 if st >= 2 else 0
            else:
                st = scipy_hold(self._data, x, ue, dt, self.integrator, self.rtol, self.atol,
                                self.bound)
                bad = st - 1 if st else 0
            if st:
                self._x = x_old
                self._diverged(bad, self.t + dt)
        kn.servo_integrate(self._data, self._x, ue, self._psi, dt)
        self.t += dt

    # ---------------------------------------------------------------- integration choice
    @property
    def rates(self) -> tuple[float, float]:
        """(ω_max, ω_undamped) of the arm linearised at its home pose [rad/s] (cached,
        :func:`flexarm.sim.integrators.linear_rates`)."""
        if self._omega is None:
            from flexarm.sim.integrators import linear_rates

            self._omega = linear_rates(self.model)
        return self._omega

    def plan(self, dt: float = 0.01):
        """The :class:`flexarm.sim.integrators.IntegrationPlan` over held samples of ``dt``
        [s] (for ``"auto"``, ``"gauss"`` and ``"rk4"``; None for the others)."""
        if self.integrator not in ("auto", "gauss", "rk4"):
            return None
        key = round(float(dt), 12)
        if key not in self._plans:
            self._plans[key] = plan_integration(self.model, dt, self.integrator,
                                                self.max_step, rates=self.rates)
        return self._plans[key]

    def _method(self, dt: float) -> tuple[str, int]:
        p = self.plan(dt)
        return (self.integrator, 0) if p is None else (p.method, p.substeps)

    def _gauss_for(self, dt: float) -> GaussStepper:
        if self._gauss is None:
            self._gauss = GaussStepper(self._data, period=dt, atol=self.newton_atol,
                                       m_min=self.plan(dt).substeps)
        return self._gauss

    def integration_statistics(self) -> dict[str, float]:
        """Work of the Gauss stepper so far (evaluations, steps, Newton iterations, ...);
        empty for the other integrators."""
        return {} if self._gauss is None else self._gauss.statistics()

    def _gauss_failed(self, st: int, t0: float, dt: float, g: GaussStepper) -> None:
        log = self.log() if self.record else None
        if st > 0:
            name = self.coordinate_name(st - 1)
            raise SimulationDiverged(
                f"simulation diverged at t = {t0 + dt:.6g} s in {name}: |x| > {self.bound:g} "
                "(or NaN) although every collocation step met its convergence test (Gauss "
                "collocation is A-stable): a physical divergence of the arm under this input "
                f"or controller, not a numerical one; state kept at t = {self.t:.6g} s",
                time=t0 + dt, coordinate=name, log=log, kind="physical")
        reason = "Newton did not converge" if g.gw.ist[7] == 1 else "non-finite values"
        slope = self.model.joint_coulomb / self.model.joint_coulomb_velocity
        friction = ""
        if np.any(slope > 0):
            k = int(np.argmax(slope))
            friction = (f", or the joints' Coulomb friction is too stiff for the steps "
                        f"(F_c / v_s = {slope[k]:.3g} N m s/rad at joint {k + 1}: a larger "
                        "motor.coulomb_velocity softens it)")
        raise SimulationDiverged(
            f"simulation failed numerically at t = {t0:.6g} s: the collocation steps failed "
            f"down to {int(g.gw.ist[4])} sub-steps per sample ({reason}); the state may have "
            "left the range of the model (deflections so large that the mass matrix is no "
            f"longer positive definite) rather than diverged physically{friction}; state kept "
            f"at t = {self.t:.6g} s", time=t0 + dt, coordinate="", log=log, kind="numerical")

    def _diverged(self, k: int, t_bad: float) -> None:
        name = self.coordinate_name(k)
        log = self.log() if self.record else None
        raise SimulationDiverged(
            f"simulation diverged at t = {t_bad:.6g} s in {name} (NaN, |x| > {self.bound:g} or "
            f"mass matrix not positive definite); state kept at t = {self.t:.6g} s",
            time=t_bad, coordinate=name, log=log)

    def outputs(self) -> dict[str, np.ndarray]:
        """Signals now: q (N) [rad], qd (N) [rad/s], delta (M), tip (3) [m], strain
        (n_links, 3) [-], x (2 nq) public-order state."""
        x = self.state
        m = self.model
        n, N = self._n, m.n_joints
        q = x[:n]
        return {"q": q[:N].copy(), "qd": x[n : n + N].copy(), "delta": q[N:].copy(),
                "tip": m.tip_position(q, self._eval), "strain": m.root_strains(q), "x": x}

    # ---------------------------------------------------------------- batch runs
    def log(self) -> SimulationLog:
        """The recorded :meth:`advance` history (plus the current state) as a log."""
        rows = list(self._rows)
        last_u = rows[-1][2] if rows else np.zeros(self.n_inputs)
        if not rows or self.t > rows[-1][0]:
            rows.append((self.t, self.state, last_u))
        return self._make_log(np.array([r[0] for r in rows]), np.array([r[1] for r in rows]),
                              np.array([r[2] for r in rows]))

    def _make_log(self, t, X, U, tips=None) -> SimulationLog:
        """The log of states X (public order) at times t; ``tips``: the tip positions the
        compiled run computed at those states (else evaluated here, one by one)."""
        m = self.model
        n = self._n
        q = X[:, :n]
        if tips is None:
            tips = (np.array([m.tip_position(qi, self._eval, check=False) for qi in q])
                    if len(q) else np.zeros((0, 3)))
        strain = (q[:, m.n_joints :] @ m.strain_matrix.T).reshape(len(q), m.n_links, 3)
        return SimulationLog(t=t, q=q, qd=X[:, n:], tip=tips, strain=strain, u=U,
                             n_joints=m.n_joints, meta={"robot": m.description.name,
                                                        "actuator": m.actuator,
                                                        "integrator": self.integrator})

    def run(self, U, dt: float) -> SimulationLog:
        """Apply the input sequence ``U`` (K, N), ``U[k]`` held over [k dt, (k+1) dt), from
        the current state; returns the log at the K+1 sample instants.

        The Gauss and RK4 paths run entirely compiled. On divergence raises
        :class:`SimulationDiverged` whose ``log`` holds the samples up to the failure.
        """
        U = require_finite_array("U", U)
        if U.ndim != 2 or U.shape[1] != self.n_inputs:
            raise FlexarmError(f"U must have shape (K, {self.n_inputs}), got {U.shape}")
        dt = require_positive("dt", dt)
        K = U.shape[0]
        t0 = self.t
        method, nsub = self._method(dt)
        if method == "gauss":
            return self._run_gauss(U, dt)
        if method != "rk4":
            Xs = [self.state]
            try:
                for k in range(K):
                    self.advance(U[k], dt)
                    Xs.append(self.state)
            except SimulationDiverged as exc:
                kk = len(Xs)
                exc.log = self._make_log(t0 + dt * np.arange(kk), np.array(Xs),
                                         U[:kk] if kk <= K else U)
                raise
            return self._make_log(t0 + dt * np.arange(K + 1), np.array(Xs),
                                  np.vstack([U, U[-1:]]) if K else np.zeros((1, self.n_inputs)))
        Xk = np.zeros((K + 1, 2 * self._n))
        tips = np.zeros((K + 1, 3))
        U = np.ascontiguousarray(U)
        st, kk = kn.rk4_run(self._data, self._x, U, self._psi, dt, nsub, self.bound, Xk, tips,
                            self._rw, self._ws)
        n = self._n
        P = self.model.perm
        Xp = np.hstack([Xk[:, :n][:, P], Xk[:, n:][:, P]])
        if st:
            t_bad = t0 + kk * dt + (self._rw.xs[0] + 1) * dt / nsub
            self.t = t0 + kk * dt
            log = self._make_log(t0 + dt * np.arange(kk + 1), Xp[: kk + 1], U[: kk + 1],
                                 tips[: kk + 1])
            name = self.coordinate_name(int(st) - 1)
            raise SimulationDiverged(
                f"simulation diverged at t = {t_bad:.6g} s in {name} (NaN, |x| > "
                f"{self.bound:g} or mass matrix not positive definite); log kept up to "
                f"t = {self.t:.6g} s", time=t_bad, coordinate=name, log=log)
        self.t = t0 + K * dt
        return self._make_log(t0 + dt * np.arange(K + 1), Xp,
                              np.vstack([U, U[-1:]]) if K else np.zeros((1, self.n_inputs)),
                              tips)

    def _run_gauss(self, U: np.ndarray, dt: float) -> SimulationLog:
        K = U.shape[0]
        t0 = self.t
        g = self._gauss_for(dt)
        Xk = np.zeros((K + 1, 2 * self._n))
        tips = np.zeros((K + 1, 3))
        U = np.ascontiguousarray(U)
        st, kk = kn.gauss_run(self._data, self._x, U, self._psi, dt, self.bound, Xk, tips,
                              g.gw, g.ws, self._ue)
        n = self._n
        P = self.model.perm
        Xp = np.hstack([Xk[:, :n][:, P], Xk[:, n:][:, P]])
        if st:
            self._x[:] = g.gw.xs
            g.restart()
            self.t = t0 + kk * dt
            try:
                self._gauss_failed(int(st), self.t, dt, g)
            except SimulationDiverged as exc:
                exc.log = self._make_log(t0 + dt * np.arange(kk + 1), Xp[: kk + 1],
                                         U[: kk + 1], tips[: kk + 1])
                raise
        self.t = t0 + K * dt
        return self._make_log(t0 + dt * np.arange(K + 1), Xp,
                              np.vstack([U, U[-1:]]) if K else np.zeros((1, self.n_inputs)),
                              tips)
