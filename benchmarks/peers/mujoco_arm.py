"""A robot description as a MuJoCo model (benchmark fixture, needs ``mujoco``).

Each link of length ℓ: ``n`` rigid finite elements of length h = ℓ/n (Wittbrodt,
Adamiec-Wójcik & Wojciech, "Dynamics of Flexible Multibody Systems. Rigid Finite Element
Method", 2006): the link is cut at x = (k + ½) h, k = 0 … n-1, into a root piece [0, h/2]
(part of its joint's body), n - 1 pieces of length h and a tip piece [ℓ - h/2, ℓ]; each cut
is a spring-damper of three hinges (about the link's z, y and x axes: in-plane bending
EI_in/h, out-of-plane bending EI_out/h, torsion GJ/h; a direction the description holds
rigid has no hinge). Each piece is a rigid body with the bar's mass and rotary inertia.
Hubs and counterweights belong to their joint's body, the payload to the tip piece.
Structural damping: each hinge's damping is β times its stiffness (β from the caller).

Arm joints are hinges with ``armature`` J_rotor n² (the reflected rotor inertia, as
flexarm's J_m) and the servo (paper, section 2) as two actuators sharing the command u:
a ``general`` actuator Kv u - Kv θ̇ and an ``integrator`` actuator Ki ψ - Ki θ with
ψ̇ = u, together τ = Kv (u - θ̇) + Ki (ψ - θ) as
:func:`flexarm.dynamics.kernels.joint_torque` (the torque limit is not modelled).
Joint coordinates are measured from the build pose θ₀.

Locked frequencies: the arm joints held at θ₀, static equilibrium of the segment hinges
by Newton's method on MuJoCo's generalized forces (qfrc_passive - qfrc_bias), tangent
stiffness by central differences of those forces, mass matrix from ``mj_fullM``.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.linalg

from benchmarks.peers.skeleton import Body, Skeleton, bar_segment, lump

MASS_FLOOR = 1e-9
"""Mass [kg] given to a moving body that has none (MuJoCo needs positive masses)."""


def _quat(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of the rotation matrix R."""
    import mujoco

    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R).ravel())
    return q


def _f(x) -> str:
    return " ".join(repr(float(v)) for v in np.ravel(x))


def _inertial(bodies, p: np.ndarray, R: np.ndarray) -> str:
    m, c, J = lump(bodies, p)
    if m <= 0:
        m = MASS_FLOOR
    Jl = R.T @ J @ R
    ev = np.linalg.eigvalsh(Jl)
    if ev.min() <= 1e-12 * max(ev.max(), 1e-30):  # a point mass: MuJoCo needs J > 0
        Jl = Jl + 0.4 * m * 1e-6 * np.eye(3)
    full = [Jl[0, 0], Jl[1, 1], Jl[2, 2], Jl[0, 1], Jl[0, 2], Jl[1, 2]]
    return f'<inertial pos="{_f(R.T @ (c - p))}" mass="{m!r}" fullinertia="{_f(full)}"/>'


def mjcf(skel: Skeleton, n_segments: int, beta: float = 0.0, timestep: float = 1e-3,
         integrator: str = "implicitfast", gravity: bool = True) -> str:
    """The MJCF text of ``skel`` with ``n_segments`` rigid elements per link."""
    n, beta = int(n_segments), float(beta)
    if n < 1:
        raise ValueError("n_segments must be >= 1")
    g = skel.gravity if gravity else np.zeros(3)
    out: list[str] = []
    closes = 0
    frame = (np.zeros(3), np.eye(3))  # world frame of the current parent body

    def open_body(name, p, R):
        nonlocal frame, closes
        p0, R0 = frame
        out.append(f'<body name="{name}" pos="{_f(R0.T @ (p - p0))}" quat="{_f(_quat(R0.T @ R))}">')
        frame = (p, R)
        closes += 1

    actuators = []
    for jt in skel.joints:
        open_body(f"j{jt.index}", jt.origin, jt.R)
        ax = jt.R.T @ jt.axis
        out.append(f'<joint name="q{jt.index}" type="hinge" axis="{_f(ax)}" '
                   f'armature="{jt.Jm!r}" damping="{jt.viscous!r}"/>')
        if skel.servo:
            actuators.append(f'<general name="kv{jt.index}" joint="q{jt.index}" '
                             f'gainprm="{jt.Kv!r}" biastype="affine" biasprm="0 0 {-jt.Kv!r}"/>')
            if jt.Ki > 0:
                actuators.append(f'<general name="ki{jt.index}" joint="q{jt.index}" '
                                 f'dyntype="integrator" gainprm="{jt.Ki!r}" biastype="affine" '
                                 f'biasprm="0 {-jt.Ki!r} 0"/>')
        else:
            actuators.append(f'<motor name="tau{jt.index}" joint="q{jt.index}" gear="1"/>')
        bodies: list[Body] = list(jt.bodies)
        b = jt.link
        if b is None:
            out.append(_inertial(bodies, jt.origin, jt.R))
            continue
        h = b.length / n
        out.append(_inertial(bodies + [bar_segment(b, 0.0, h / 2)], b.origin, b.R))
        stiff = [(b.flexible[0], "z", (0, 0, 1), b.EI_in),
                 (b.flexible[1], "y", (0, 1, 0), b.EI_out),
                 (b.flexible[2], "x", (1, 0, 0), b.GJ)]
        for k in range(n):
            x0 = (k + 0.5) * h
            x1 = min(x0 + h, b.length)
            open_body(f"l{jt.index}s{k + 1}", b.origin + x0 * b.R[:, 0], b.R)
            for flex, nm, axis, EI in stiff:
                if flex:
                    kk = EI / h
                    out.append(f'<joint name="e{jt.index}_{k + 1}{nm}" type="hinge" '
                               f'axis="{_f(axis)}" stiffness="{kk!r}" '
                               f'damping="{beta * kk!r}"/>')
            pieces = [bar_segment(b, x0, x1)]
            if k == n - 1 and jt.payload is not None:
                pieces.append(jt.payload)
            out.append(_inertial(pieces, b.origin + x0 * b.R[:, 0], b.R))
    p0, R0 = frame
    out.append(f'<site name="tip" pos="{_f(R0.T @ (skel.tip - p0))}"/>')
    out.extend(["</body>"] * closes)
    return "\n".join([
        f'<mujoco model="{skel.name}-n{n}">',
        '<compiler angle="radian" autolimits="true"/>',
        f'<option timestep="{timestep!r}" integrator="{integrator}" gravity="{_f(g)}">',
        '<flag contact="disable" equality="disable" frictionloss="disable" limit="disable"/>',
        "</option>",
        "<worldbody>", *out, "</worldbody>",
        "<actuator>", *actuators, "</actuator>",
        "</mujoco>"])


class MujocoArm:
    """The MuJoCo model of a :class:`Skeleton` (see the module notes)."""

    def __init__(self, skel: Skeleton, n_segments: int, beta: float = 0.0,
                 timestep: float = 1e-3, integrator: str = "implicitfast", gravity: bool = True):
        import mujoco

        self.mj, self.skel, self.n_segments = mujoco, skel, int(n_segments)
        self.xml = mjcf(skel, n_segments, beta, timestep, integrator, gravity)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        m = self.model
        jid = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"q{j.index}") for j in skel.joints]
        self.arm_dofs = np.array([m.jnt_dofadr[i] for i in jid])
        self.elastic = np.setdiff1d(np.arange(m.nv), self.arm_dofs)
        self.tip_site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tip")
        self.n_joints = len(skel.joints)
        # the joint each actuator belongs to (its command u_j is the actuator's ctrl)
        self.ctrl_joint = np.array([int(m.actuator(a).name[2:] if m.actuator(a).name[:2] in
                                        ("kv", "ki") else m.actuator(a).name[3:])
                                    for a in range(m.nu)], dtype=int)

    def _force(self, qpos: np.ndarray) -> np.ndarray:
        """qfrc_passive - qfrc_bias (nv,) at rest at ``qpos``."""
        mj, m, d = self.mj, self.model, self.data
        d.qpos[:] = qpos
        d.qvel[:] = 0.0
        mj.mj_forward(m, d)
        return d.qfrc_passive - d.qfrc_bias

    def _tangent(self, qpos, dofs, eps=1e-6):
        K = np.zeros((dofs.size, dofs.size))
        for c, j in enumerate(dofs):
            qp, qm = qpos.copy(), qpos.copy()
            qp[j] += eps
            qm[j] -= eps
            K[:, c] = -(self._force(qp)[dofs] - self._force(qm)[dofs]) / (2 * eps)
        return 0.5 * (K + K.T)

    def equilibrium(self, tol: float = 1e-11, max_iter: int = 20) -> np.ndarray:
        """qpos (nq,) of the static equilibrium with the arm joints at θ₀ (Newton's method
        on the segment hinges; hinge qpos are their dofs)."""
        m = self.model
        if m.nq != m.nv:
            raise RuntimeError("the fixture uses hinges only (nq = nv)")
        q = np.zeros(m.nq)
        e = self.elastic
        for _ in range(max_iter):
            r = self._force(q)[e]
            if np.max(np.abs(r)) < tol:
                break
            q[e] += np.linalg.solve(self._tangent(q, e), r)
        return q

    def locked_frequencies(self, n_modes: int = 4) -> np.ndarray:
        """First ``n_modes`` locked-joint frequencies [Hz] at the static equilibrium."""
        q = self.equilibrium()
        e = self.elastic
        K = self._tangent(q, e)
        self._force(q)
        M = self.mass_matrix()
        lam = scipy.linalg.eigh(K, M[np.ix_(e, e)], eigvals_only=True,
                                subset_by_index=[0, min(n_modes, e.size) - 1])
        return np.sqrt(np.abs(lam)) / (2 * np.pi)

    def mass_matrix(self) -> np.ndarray:
        """The dense mass matrix (nv, nv) at the current state (after ``mj_forward``)."""
        mj, m, d = self.mj, self.model, self.data
        M = np.zeros((m.nv, m.nv))
        if hasattr(d, "qM"):  # MuJoCo 3: mj_fullM(m, dst, qM)
            mj.mj_fullM(m, M, d.qM)
        else:  # MuJoCo 4: mj_fullM(m, d, dst)
            mj.mj_fullM(m, d, M)
        return M

    def tip(self) -> np.ndarray:
        return self.data.site_xpos[self.tip_site].copy()

    def run_servo(self, q_ref: np.ndarray, kp, period: float, substeps: int) -> dict:
        """The joint P loop u_k = kp (q_ref[k] - θ(t_k)) held over ``period`` with
        ``substeps`` MuJoCo steps per sample (the model's timestep must be period/substeps),
        from the static equilibrium at θ₀ with the integrator actuators holding it.
        Returns {"tip" (S+1, 3), "theta" (S+1, N), "wall_s", "steps"}."""
        mj, m, d = self.mj, self.model, self.data
        if abs(m.opt.timestep * substeps - period) > 1e-12 * period:
            raise ValueError("timestep * substeps must equal period")
        N = self.n_joints
        kp = np.broadcast_to(np.asarray(kp, float), (N,))
        q_ref = np.asarray(q_ref, float) - self.skel.theta[None, :]
        S = q_ref.shape[0]
        q0 = self.equilibrium()
        hold = -self._force(q0)[self.arm_dofs]  # the joint torques that hold the pose
        mj.mj_resetData(m, d)
        d.qpos[:] = q0
        ki = [j.Ki for j in self.skel.joints]
        if m.na:
            d.act[:] = [h / k for h, k in zip(hold, ki) if k > 0]
        mj.mj_forward(m, d)
        tips = np.zeros((S + 1, 3))
        thetas = np.zeros((S + 1, N))
        arm = self.arm_dofs
        cj = self.ctrl_joint
        t0 = time.perf_counter()
        for k in range(S):
            th = d.qpos[arm]
            thetas[k] = th
            tips[k] = d.site_xpos[self.tip_site]
            u = kp * (q_ref[k] - th)
            d.ctrl[:] = u[cj]
            mj.mj_step(m, d, nstep=substeps)
        mj.mj_forward(m, d)
        wall = time.perf_counter() - t0
        thetas[S] = d.qpos[arm]
        tips[S] = d.site_xpos[self.tip_site]
        if not np.all(np.isfinite(tips)):
            raise RuntimeError("MuJoCo's run diverged")
        return {"tip": tips, "theta": thetas, "wall_s": wall, "steps": S * substeps}
