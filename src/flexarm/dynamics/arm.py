"""The multi-link flexible arm model: M(q), c(q, q̇), g(q), K, D, kinematics and strains.

Public coordinate order (docs/INTERFACES.md, "Multi-link arm model"):
``q = [θ_1..θ_N, δ_1..δ_M]``, the modal coordinates link by link, in-plane modes first.
Equations of motion (lecture seed, "Planar robots with multiple flexible links: dynamic
model", here in space):

    M(q) q̈ + c(q, q̇) + g(q) + [0; D δ̇ + K δ] + τ_f(θ̇) = B τ,   B = [I_N; 0],

with the joint friction τ_f = F_v θ̇ + F_c tanh(θ̇ / v_s) (viscous and regularised Coulomb).

The reflected motor inertia J_rotor n² of each joint is part of M's joint diagonal.

Model and data (as in Pinocchio): an :class:`ArmModel` is immutable and holds only what
the description fixes; every evaluation writes into an :class:`ArmData` workspace owned by
the caller (``model.create_data()``, one per thread or simulator). Methods taking
``data=None`` allocate a fresh workspace for that call.
"""

from __future__ import annotations

import os
from functools import cached_property

import numpy as np

from flexarm.dynamics import kernels as kn
from flexarm.dynamics.build import BuiltArm, build
from flexarm.errors import FlexarmError, require_finite_array
from flexarm.robot.description import RobotDescription, load_robot


class ArmData:
    """Workspace of one caller's evaluations of an :class:`ArmModel`.

    Holds the kernels' scratch buffers and the last evaluation (kinematic coordinate
    order): ``M`` (without the reflected motor inertias), ``c``, ``g``; after
    :meth:`ArmModel.evaluate`, :attr:`tip` and :attr:`potential` belong to the same state.
    """

    __slots__ = ("M", "c", "g", "ws")

    def __init__(self, model: ArmModel) -> None:
        n = model.nq
        self.ws = kn.make_workspace(model.data)
        self.M = np.zeros((n, n))
        self.c = np.zeros(n)
        self.g = np.zeros(n)

    @property
    def tip(self) -> np.ndarray:
        """Tip position (3,) in the base frame [m] of the last evaluation (a copy)."""
        return self.ws.out[:3].copy()

    @property
    def potential(self) -> float:
        """Gravitational potential energy U_g [J] of the last evaluation."""
        return float(self.ws.out[3])


class ArmModel:
    """A spatial open chain of flexible links (build with :func:`load_model`); immutable.

    Attributes
    ----------
    description : RobotDescription
    n_joints, n_modes, nq : int
        N, M and N + M.
    n_links : int
        Number of links (joints that carry a beam).
    actuator : str
        ``"torque"`` (inputs are joint torques [N m]) or ``"servo"`` (inputs are joint
        velocity commands [rad/s] to the speed-control servo amplifiers).
    data : KernelData
        The compiled kernels' constants (read only); the evaluation workspace is an
        :class:`ArmData` from :meth:`create_data`.
    """

    def __init__(self, description: RobotDescription, actuator: str | None = None) -> None:
        s = object.__setattr__
        s(self, "description", description)
        s(self, "built", build(description, actuator))
        built: BuiltArm = self.built
        s(self, "data", built.data)
        s(self, "actuator", actuator or description.actuator)
        s(self, "n_joints", built.n_joints)
        s(self, "n_modes", built.n_modes)
        s(self, "nq", built.n_joints + built.n_modes)
        s(self, "n_links", len(built.links))
        s(self, "perm", built.perm)
        _require_well_conditioned(self)

    def __setattr__(self, name, value) -> None:
        raise AttributeError(f"ArmModel is immutable (cannot set {name!r}); evaluation state "
                             "lives in an ArmData from create_data()")

    def __delattr__(self, name) -> None:
        raise AttributeError(f"ArmModel is immutable (cannot delete {name!r})")

    def create_data(self) -> ArmData:
        """A new evaluation workspace for this model, owned by the caller."""
        return ArmData(self)

    # ------------------------------------------------------------------ ordering
    def to_kinematic(self, v: np.ndarray) -> np.ndarray:
        """Public-order vector (nq,) → kinematic order used by the kernels."""
        out = np.empty(self.nq)
        out[self.perm] = v
        return out

    def to_public(self, v: np.ndarray) -> np.ndarray:
        """Kinematic-order vector (nq,) → public order."""
        return np.asarray(v)[self.perm]

    def _q(self, q, name="q") -> np.ndarray:
        q = require_finite_array(name, q)
        if q.shape != (self.nq,):
            raise FlexarmError(f"{name} must have {self.nq} entries (N={self.n_joints} joint "
                               f"angles then M={self.n_modes} modal coordinates), got {q.shape}")
        return q

    def split(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(θ, δ) parts of a public-order vector."""
        return q[: self.n_joints], q[self.n_joints :]

    def join(self, theta, delta=None) -> np.ndarray:
        """Public q from joint angles θ [rad] and modal coordinates δ (zeros if None)."""
        theta = require_finite_array("theta", theta)
        if theta.shape != (self.n_joints,):
            raise FlexarmError(f"theta must have {self.n_joints} joint angles, got {theta.shape}")
        d = np.zeros(self.n_modes) if delta is None else require_finite_array("delta", delta)
        return np.concatenate([theta, d])

    # ------------------------------------------------------------------ dynamics
    def _evaluate(self, qk: np.ndarray, qdk: np.ndarray, data: ArmData | None) -> ArmData:
        d = self.create_data() if data is None else data
        kn.evaluate(self.data, qk, qdk, d.M, d.c, d.g, d.ws)
        return d

    def evaluate(self, q, qd=None, data: ArmData | None = None) -> ArmData:
        """Evaluate M, c, g, the tip position and U_g at (q, q̇) (q̇ = 0 if None) into
        ``data`` (a new :class:`ArmData` if None) and return it."""
        qk = self.to_kinematic(self._q(q))
        qdk = self.to_kinematic(self._q(qd, "qd")) if qd is not None else np.zeros(self.nq)
        return self._evaluate(qk, qdk, data)

    def _mass_of(self, d: ArmData) -> np.ndarray:
        P = self.perm
        M = d.M[np.ix_(P, P)].copy()
        M[np.diag_indices(self.nq)] += self.data.Jm[P]
        return M

    def mass_matrix(self, q, data: ArmData | None = None) -> np.ndarray:
        """M(q) (nq, nq) [kg, kg m, kg m²], symmetric positive definite, including the
        reflected motor inertias on the joint diagonal."""
        return self._mass_of(self.evaluate(q, None, data))

    def bias_forces(self, q, qd, data: ArmData | None = None) -> np.ndarray:
        """c(q, q̇) (nq,): Coriolis and centrifugal generalised forces [N m or N]."""
        return self.evaluate(q, qd, data).c[self.perm].copy()

    def gravity_forces(self, q, data: ArmData | None = None) -> np.ndarray:
        """g(q) = ∂U_g/∂q (nq,) [N m or N] (lecture: gravitational energy of hubs, links
        and payload)."""
        return self.evaluate(q, None, data).g[self.perm].copy()

    @cached_property
    def stiffness(self) -> np.ndarray:
        """K (M, M): EI∫ψ_a''ψ_b'' dx, acting on δ."""
        return self.built.K_pub.copy()

    @cached_property
    def damping(self) -> np.ndarray:
        """D (M, M): modal damping 2 ζ_a ω_a on the clamped-mass modes, acting on δ̇."""
        return self.built.D_pub.copy()

    @cached_property
    def input_matrix(self) -> np.ndarray:
        """B (nq, N) = [I_N; 0]: joint torques enter the joint equations."""
        B = np.zeros((self.nq, self.n_joints))
        B[: self.n_joints] = np.eye(self.n_joints)
        return B

    @cached_property
    def joint_viscous(self) -> np.ndarray:
        """Viscous joint friction F_v (N,) [N m s/rad]."""
        return self.data.visc[self.data.jidx].copy()

    @cached_property
    def joint_coulomb(self) -> np.ndarray:
        """Coulomb joint friction torques F_c (N,) [N m] (``motor.coulomb``)."""
        return self.data.coul[self.data.jidx].copy()

    @cached_property
    def joint_coulomb_velocity(self) -> np.ndarray:
        """Smoothing velocities v_s (N,) [rad/s] of the regularised Coulomb law."""
        return self.data.vstr[self.data.jidx].copy()

    @cached_property
    def joint_rest_damping(self) -> np.ndarray:
        """The joint friction's slope at rest (N,) [N m s/rad], F_v + F_c / v_s: the joint
        damping of the model linearised about rest (:func:`flexarm.dynamics.linearize`)."""
        return self.joint_viscous + self.joint_coulomb / self.joint_coulomb_velocity

    def joint_friction(self, theta_dot) -> np.ndarray:
        """Joint friction torques τ_f (N,) [N m] at the joint rates θ̇ [rad/s], opposing
        them: τ_f = F_v θ̇ + F_c tanh(θ̇ / v_s) (viscous plus regularised Coulomb)."""
        w = require_finite_array("theta_dot", theta_dot)
        if w.shape != (self.n_joints,):
            raise FlexarmError(f"theta_dot must have {self.n_joints} joint rates, got {w.shape}")
        return (self.joint_viscous * w
                + self.joint_coulomb * np.tanh(w / self.joint_coulomb_velocity))

    def generalized_forces(self, q, qd, data: ArmData | None = None) -> np.ndarray:
        """All non-inertial terms h = c + g + [0; Dδ̇ + Kδ] + τ_f(θ̇) (nq,), τ_f the joint
        friction :meth:`joint_friction`."""
        q = self._q(q)
        qd = self._q(qd, "qd")
        data = self.create_data() if data is None else data
        h = self.bias_forces(q, qd, data) + self.gravity_forces(q, data)
        N = self.n_joints
        h[N:] += self.stiffness @ q[N:] + self.damping @ qd[N:]
        h[:N] += self.joint_friction(qd[:N])
        return h

    def forward_dynamics(self, q, qd, tau, data: ArmData | None = None) -> np.ndarray:
        """q̈ (nq,) for joint torques ``tau`` (N,) [N m]: M⁻¹(Bτ - h)."""
        tau = require_finite_array("tau", tau)
        if tau.shape != (self.n_joints,):
            raise FlexarmError(f"tau must have {self.n_joints} joint torques, got {tau.shape}")
        data = self.create_data() if data is None else data
        h = self.generalized_forces(q, qd, data)
        return np.linalg.solve(self.mass_matrix(q, data), self.input_matrix @ tau - h)

    def actuator_torque(self, qd, u, q=None, psi=None) -> np.ndarray:
        """Joint torques [N m] the actuators produce for input ``u`` at rates ``qd``: the
        law the integrator evaluates (:func:`flexarm.dynamics.kernels.joint_torque`).

        Torque actuator (lecture, "Dynamic model: equations of motion"): τ = u. Servo
        (paper, section 2: speed-control servo amplifiers commanded in velocity, u in
        rad/s): a PI velocity loop τ = sat(Kv (u − θ̇) + Ki (ψ − θ), ±τ_max) with the
        amplifier's integrators ψ = ∫u dt [rad] (Ki (ψ − θ) = Ki ∫(u − θ̇) dt). Ki = 0 is a
        P loop, which lets a static load pull the joint away by τ/(Kv Kp) under an outer P
        position loop; the integral holds static loads exactly. The velocity loop's
        bandwidth is about Kv / J with J the joint inertia including the reflected motor
        inertia J_rotor n². The integral term is left out unless ``q`` and ``psi`` are
        given; joint friction (:meth:`joint_friction`) is part of :meth:`generalized_forces`."""
        qdk = self.to_kinematic(self._q(qd, "qd"))
        N = self.n_joints
        if q is None or psi is None:
            qk = np.zeros(self.nq)
            psi = np.zeros(N)
        else:
            qk = self.to_kinematic(self._q(q))
            psi = require_finite_array("psi", psi)
        ue = np.concatenate([np.asarray(u, dtype=float).reshape(N), np.asarray(psi, float)])
        tau = np.zeros(N)
        kn.joint_torque(self.data, qk, qdk, ue, 0.0, tau)
        return tau

    def rest_input(self, q) -> np.ndarray:
        """The input (N,) that holds the arm at rest at ``q``: the gravity torque g_θ(q)
        [N m] for torque actuators; for servos the velocity command [rad/s] g_θ/Kv of a P
        velocity loop, 0 on joints whose PI loop holds the load through its integrator
        (with the integrators at :meth:`servo_rest`)."""
        q = self._q(q)
        N = self.n_joints
        g = self.gravity_forces(q)[:N]
        if self.actuator != "servo":
            return g
        return np.where(self.data.Ki > 0, 0.0, g / self.data.Kv)

    def servo_rest(self, q) -> np.ndarray:
        """Servo integrators ψ (N,) [rad] that hold the arm at rest at ``q`` with u = 0.

        With a PI velocity loop the holding torque g_θ(q) comes from the integral term:
        ψ = θ + g_θ(q)/Ki (clipped to the torque limit); joints without integral action
        (and torque actuators) get ψ = θ."""
        q = self._q(q)
        N = self.n_joints
        theta = q[:N].copy()
        Ki = self.data.Ki
        if self.actuator != "servo" or not np.any(Ki > 0):
            return theta
        tau = np.clip(self.gravity_forces(q)[:N], -self.data.tau_max, self.data.tau_max)
        return theta + np.divide(tau, Ki, out=np.zeros(N), where=Ki > 0)

    def energy(self, q, qd, data: ArmData | None = None) -> dict[str, float]:
        """Kinetic, gravitational, elastic and total energy [J] at (q, q̇)."""
        q = self._q(q)
        qd = self._q(qd, "qd")
        d = self.evaluate(q, None, data)
        T = 0.5 * qd @ self._mass_of(d) @ qd
        Ug = d.potential
        dl = q[self.n_joints :]
        Ue = 0.5 * dl @ self.stiffness @ dl
        return {"kinetic": float(T), "gravity": Ug, "elastic": float(Ue),
                "total": float(T + Ug + Ue)}

    # ------------------------------------------------------------------ kinematics
    def tip_position(self, q, data: ArmData | None = None, check: bool = True) -> np.ndarray:
        """Tip position (3,) in the base frame [m], with deflection. ``check=False`` skips
        the input validation (NaN passes through; for logs of diverged runs)."""
        if check:
            return self.evaluate(q, None, data).tip
        qk = self.to_kinematic(np.asarray(q, dtype=float))
        return self._evaluate(qk, np.zeros(self.nq), data).tip

    def link_frames(self, q) -> list[tuple[np.ndarray, np.ndarray]]:
        """Base frames (R, r) of every joint's body and, last, the tip frame."""
        from flexarm.dynamics.frames import frames

        return frames(self, self._q(q))

    def tip_frame(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Tip position (3,) [m] and orientation (3, 3) (rotation from the tip frame to the
        base frame), with deflection and tip slopes."""
        R, r = self.link_frames(q)[-1]
        return r, R

    def point_pose(self, q, link: int, x: float) -> tuple[np.ndarray, np.ndarray]:
        """Position (3,) [m] and orientation (3, 3) of the section at abscissa ``x`` [m]
        of link ``link`` (0-based among the links), with deflection."""
        from flexarm.dynamics.frames import point_pose

        return point_pose(self, self._q(q), link, x)

    def tip_jacobian(self, q, eps: float = 1e-7, data: ArmData | None = None) -> np.ndarray:
        """∂ tip / ∂q (3, nq) [m per unit q] by central differences."""
        q = self._q(q)
        data = self.create_data() if data is None else data
        J = np.empty((3, self.nq))
        for k in range(self.nq):
            dq = np.zeros(self.nq)
            dq[k] = eps
            J[:, k] = (self.tip_position(q + dq, data)
                       - self.tip_position(q - dq, data)) / (2 * eps)
        return J

    @cached_property
    def strain_matrix(self) -> np.ndarray:
        """S (n_links*3, M): root surface strains = S δ, per link (in-plane bending,
        out-of-plane bending, torsional shear): ε = (h/2) w''(0) (paper, section 2:
        strain gauges at the link roots)."""
        S = np.zeros((self.n_links * 3, self.n_modes))
        N = self.n_joints
        for j, ln in enumerate(self.built.links):
            for row, modes, idx, h in ((0, ln.modes_in, ln.public_in, ln.props.get("h_in", 0)),
                                       (1, ln.modes_out, ln.public_out,
                                        ln.props.get("h_out", 0))):
                if modes is None:
                    continue
                S[3 * j + row, np.asarray(idx) - N] = 0.5 * h * modes.phi(0.0, 2)[:, 0]
            if ln.modes_tors is not None:  # surface shear strain gamma = r tau'(0)
                r_t = ln.props.get("r_tors", 0.0)
                S[3 * j + 2, np.asarray(ln.public_tors) - N] = r_t * ln.modes_tors.phi(0.0, 1)[:, 0]
        return S

    @cached_property
    def tip_angle_matrix(self) -> np.ndarray:
        """C_e (N, M) of the in-plane tip angles ``y_i = θ_i + Σ_a φ_a(ℓ_i)/ℓ_i δ_a`` of a
        planar arm (from its links' in-plane mode shapes; joints without a link: 0)."""
        N, M = self.n_joints, self.n_modes
        C = np.zeros((N, M))
        for link in self.built.links:
            if link.modes_in is None:
                continue
            for k, idx in enumerate(link.public_in):
                C[link.joint, idx - N] = link.modes_in.phiL[k] / link.length
        return C

    def root_strains(self, q) -> np.ndarray:
        """Root surface strains (n_links, 3) [-]: in-plane bending, out-of-plane bending,
        torsional shear γ = r τ'(0) (0 without torsion modes)."""
        q = self._q(q)
        return (self.strain_matrix @ q[self.n_joints :]).reshape(self.n_links, 3)

    # ------------------------------------------------------------------ statics / linear
    def static_deflection(self, theta, tol: float = 1e-12, max_iter: int = 50) -> np.ndarray:
        """δ_e solving K δ + g_δ(θ, δ) = 0 at joint angles θ [rad] (Newton)."""
        from flexarm.dynamics.statics import static_deflection

        return static_deflection(self, theta, tol=tol, max_iter=max_iter)

    def equilibrium(self, theta) -> np.ndarray:
        """Public q_e = (θ, δ_e(θ))."""
        return self.join(theta, self.static_deflection(theta))

    def linearize(self, theta, inputs: str | None = None, outputs=("joints", "tip", "strain"),
                  delta=None):
        """Linearisation about the equilibrium at θ as a ``control.StateSpace``.

        See :func:`flexarm.dynamics.linearize.linearize`."""
        from flexarm.dynamics.linearize import linearize

        return linearize(self, theta, inputs=inputs, outputs=outputs, delta=delta)

    def modal_analysis(self, theta, joints: str = "held"):
        """Frequencies [Hz], damping and mode shapes of the arm linearised at θ.

        See :func:`flexarm.dynamics.linearize.modal_analysis`."""
        from flexarm.dynamics.linearize import modal_analysis

        return modal_analysis(self, theta, joints=joints)


#: Largest condition number of the home-pose mass matrix a description may give: beyond it
#: a solve with M keeps fewer than 4 significant digits in double precision.
MAX_MASS_CONDITION = 1e12


def _require_well_conditioned(model: ArmModel) -> None:
    """Raise :class:`FlexarmError` when M(q_home) is singular to working precision.

    A description whose scales differ by many orders (a 6e7 m link beside a 0.01 kg m^2
    hub) gives a mass matrix no solve can use: every command would fail inside a
    factorisation. The message names the links' length and mass range, where such a
    mistake usually sits (units).
    """
    q = np.zeros(model.nq)
    home = model.description.home
    if home is not None:
        q[:model.n_joints] = np.asarray(home, dtype=float)[:model.n_joints]
    with np.errstate(all="ignore"):
        M = model.mass_matrix(q)
        cond = float(np.linalg.cond(M)) if np.all(np.isfinite(M)) else float("inf")
    if cond <= MAX_MASS_CONDITION:
        return
    joints = model.description.joints
    lengths = [(j.link.length, i) for i, j in enumerate(joints) if j.link is not None]
    where = ""
    if lengths:
        (lo, ilo), (hi, ihi) = min(lengths), max(lengths)
        where = (f"; link lengths range from {lo:.3g} m (joints[{ilo}]) to {hi:.3g} m "
                 f"(joints[{ihi}]): check the units")
    raise FlexarmError(
        f"the description is numerically singular: its mass matrix at the home pose has "
        f"condition number {cond:.2g} (at most {MAX_MASS_CONDITION:.0e} is usable){where}")


def load_model(robot: str | os.PathLike[str] | RobotDescription = "gifu-3dof",
               actuator: str | None = None) -> ArmModel:
    """Build an :class:`ArmModel` from a preset name, YAML path or description."""
    return ArmModel(load_robot(robot), actuator)


def tip_pose(model: ArmModel, p) -> np.ndarray:
    """Joint angles [rad] that put the rigid tip of a 3-joint ``model`` with the paper's
    kinematics at ``p`` (3,) [m]: eq. (3.13), θ3 = +acos branch (``elbow="down"``), with
    the link lengths of the model's description
    (:func:`flexarm.trajectory.rigid_kinematics.arm_link_lengths`)."""
    from flexarm.trajectory.rigid_kinematics import arm_link_lengths, inverse_kinematics

    a1, a2 = arm_link_lengths(model.description)
    return np.asarray(inverse_kinematics(np.asarray(p, dtype=float), a1, a2, elbow="down"),
                      float)


def circle_centre_pose(model: ArmModel) -> np.ndarray:
    """Joint angles [rad] of ``model`` with its rigid tip at the paper's circle centre
    (0, 0.8, 0.5) m (:func:`tip_pose`)."""
    from flexarm.trajectory.tip_circle import PAPER_CENTRE

    return tip_pose(model, PAPER_CENTRE)
