"""A robot description as an Exudyn model (benchmark fixture, needs ``exudyn``).

Each link: ``n`` 3D geometrically exact (Simo-Reissner, shear-deformable) beam elements
``ObjectBeamGeometricallyExact`` on Euler-parameter rigid-body nodes, section stiffness
diag(EA, κGA, κGA, GJ, EI_out, EI_in) in the link's axes (x along it, y in-plane), the
section's mass and rotary inertias, gravity on the elements. Hubs and counterweights are
one rigid body on the link's first node (its joint's body), the payload one on its last
node; a joint without a link is a rigid body of its own. Each joint is a generic joint
between the parent's marker and the child's, at the joint origin with local z along the
joint axis: all six axes constrained (``locked``) or the rotation about z free
(``servo``). Structural damping: the section's strain rates times β C (stiffness
proportional, β from the caller).

Servo (paper, section 2, as :func:`flexarm.dynamics.kernels.joint_torque`): per joint a
``TorsionalSpringDamper`` on the joint's two markers, stiffness Ki, damping Kv (+ the
joint's viscous friction), its offset set before every step to ψ_k + u_k (t - t_k) at the
step's end time and its velocity offset to u_k, so that τ = Ki (ψ + u s - θ) + Kv (u - θ̇)
with ψ = ∫u dt, as flexarm. The reflected rotor inertia J_rotor n² is a coordinate of its
own held equal to the joint angle (a coordinate constraint on the bodies' relative
rotation), so that it enters as flexarm's J_m on θ̈ alone. The torque limit is not
modelled.

Locked frequencies: static solve under gravity, then the eigenvalues of the system
linearised there (``ComputeODE2Eigenvalues``, constraints by null-space projection); in
the locked model a weight carried at an offset along a link's axis sits on a node of its
own joined by a stiff massless beam, so that its load stiffness is in Exudyn's tangent
(see :meth:`ExudynArm._arm`).
"""

from __future__ import annotations

import time

import numpy as np

from benchmarks.peers.skeleton import Beam, Skeleton, lump

ARM_STIFFNESS = 100.0
"""How much stiffer than a 20 mm square steel bar the offset arms of the locked model are."""


def _exu():
    import exudyn as exu
    import exudyn.itemInterface as ii
    from exudyn.rigidBodyUtilities import RotationMatrix2EulerParameters

    return exu, ii, RotationMatrix2EulerParameters


def _setting(s, new: str, old: str, value) -> None:
    """Set a simulation setting by its current dotted name (Exudyn >= 1.10) or, on older
    versions, by its former one."""
    *head, last = new.split(".")
    obj = s
    try:
        for part in head:
            obj = getattr(obj, part)
        getattr(obj, last)
    except AttributeError:
        *head, last = old.split(".")
        obj = s
        for part in head:
            obj = getattr(obj, part)
    setattr(obj, last, value)


def _frame_z(axis, R) -> np.ndarray:
    """A rotation (3, 3) whose third column is ``axis`` (R's own if it already is)."""
    a = np.asarray(axis, float)
    if abs(R[:, 2] @ a - 1.0) < 1e-12:
        return R.copy()
    t = R[:, 0] - (R[:, 0] @ a) * a
    if np.linalg.norm(t) < 1e-9:
        t = R[:, 1] - (R[:, 1] @ a) * a
    x = t / np.linalg.norm(t)
    return np.column_stack([x, np.cross(a, x), a])


class ExudynArm:
    """The Exudyn model of a :class:`Skeleton` (see the module notes).

    ``n_elements`` per link; ``mode`` "locked" or "servo"; ``beta`` [s] the stiffness-
    proportional damping factor; ``gravity`` False leaves it out.
    """

    def __init__(self, skel: Skeleton, n_elements: int, mode: str = "locked",
                 beta: float = 0.0, gravity: bool = True):
        if mode not in ("locked", "servo"):
            raise ValueError(f"mode must be 'locked' or 'servo', got {mode!r}")
        exu, ii, ep = _exu()
        self.exu, self.ii, self.skel, self.mode = exu, ii, skel, mode
        self.n_elements = int(n_elements)
        self.SC = exu.SystemContainer()
        mbs = self.mbs = self.SC.AddSystem()
        g = skel.gravity if gravity else np.zeros(3)
        self._gravity = bool(np.any(g))
        ground = mbs.AddObject(ii.ObjectGround())
        self._gnode = mbs.AddNode(ii.NodePointGround())
        self._gcoord = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=self._gnode, coordinate=0))
        # parent: (body or node index, kind, origin (3,), R (3, 3))
        parent = ("body", ground, np.zeros(3), np.eye(3))
        self.kv_share: list[float] = []
        self._rotors: list[tuple[int, int]] = []
        self.servos: list[int] = []
        self.beam_nodes: list[list[int]] = []
        self.n_dof_beams = 0
        for jt in skel.joints:
            if jt.link is not None:
                nodes = self._beam(jt.link, ep, g, beta)
                self.beam_nodes.append(nodes)
                child = ("node", nodes[0], jt.link.origin, jt.link.R)
                bodies = list(jt.bodies)
                cbody = self._rigid(nodes[0], bodies, jt.link.origin, jt.link.R, g, always=True)
                tip_bodies = [jt.payload] if jt.payload is not None else []
                tbody = self._rigid(nodes[-1], tip_bodies, jt.link.tip, jt.link.R, g, always=True)
                nxt = ("node", nodes[-1], jt.link.tip, jt.link.R, tbody)
            else:
                n = mbs.AddNode(ii.NodeRigidBodyEP(
                    referenceCoordinates=list(jt.origin) + list(ep(jt.R))))
                child = ("node", n, jt.origin, jt.R)
                cbody = self._rigid(n, list(jt.bodies), jt.origin, jt.R, g, always=True,
                                    floor=True)
                nxt = ("node", n, jt.origin, jt.R, cbody)
            self._joint(jt, parent, child, cbody)
            parent = nxt
        self.tip_node = self.beam_nodes[-1][-1] if self.beam_nodes else None
        self._tip_offset = (skel.tip - skel.joints[-1].link.tip) if skel.joints[-1].link else None
        mbs.Assemble()
        self._zero_rotors()
        self.n_coordinates = mbs.systemData.ODE2Size()

    # ------------------------------------------------------------------ building
    def _beam(self, b: Beam, ep, g, beta) -> list[int]:
        exu, ii, mbs = self.exu, self.ii, self.mbs
        sec = exu.BeamSection()
        C = np.diag([b.EA, b.GA, b.GA, b.GJ, b.EI_out, b.EI_in])
        sec.stiffnessMatrix = C
        sec.dampingMatrix = beta * C
        sec.inertia = np.diag([b.rhoIp, b.rhoI_out, b.rhoI_in])
        sec.massPerLength = b.rhoA
        n = self.n_elements
        h = b.length / n
        e = list(ep(b.R))
        nodes = [mbs.AddNode(ii.NodeRigidBodyEP(
            referenceCoordinates=list(b.origin + k * h * b.R[:, 0]) + e)) for k in range(n + 1)]
        for k in range(n):
            o = mbs.AddObject(ii.ObjectBeamGeometricallyExact(nodeNumbers=[nodes[k], nodes[k + 1]],
                                                             length=h, sectionData=sec))
            if np.any(g):
                mbs.AddLoad(ii.LoadMassProportional(markerNumber=mbs.AddMarker(
                    ii.MarkerBodyMass(bodyNumber=o)), loadVector=list(g)))
        return nodes

    def _rigid(self, node, bodies, origin, R, g, always=False, floor=False):
        """One rigid body on ``node`` (frame R at ``origin``) lumping ``bodies``; None if
        there is nothing (unless ``always``: a massless body for markers). In the locked
        model a body whose centre lies off the node on the node's x axis gets a node of
        its own, joined by a stiff massless beam element (see :meth:`_arm`)."""
        ii, mbs = self.ii, self.mbs
        if self.mode == "locked":
            kept = []
            for b in bodies:
                d = R.T @ (b.centre - origin)
                if np.linalg.norm(d) > 1e-12 and np.linalg.norm(d[1:]) < 1e-12 * abs(d[0]):
                    self._arm(node, b, origin, R, g)
                else:
                    kept.append(b)
            bodies = kept
        m, c, J = lump(bodies, origin)
        if m == 0 and not np.any(J) and not always:
            return None
        if floor and m == 0:
            m = 1e-9  # a joint body without link and without mass (its translation is held)
        cl = R.T @ (c - origin)
        Jref = R.T @ J @ R + m * (cl @ cl * np.eye(3) - np.outer(cl, cl))
        o = mbs.AddObject(ii.ObjectRigidBody(
            nodeNumber=node, mass=m, centerOfMass=list(cl),
            inertia=[Jref[0, 0], Jref[1, 1], Jref[2, 2], Jref[1, 2], Jref[0, 2], Jref[0, 1]]))
        if m > 0 and np.any(g):
            mbs.AddLoad(ii.LoadMassProportional(
                markerNumber=mbs.AddMarker(ii.MarkerBodyMass(bodyNumber=o)), loadVector=list(g)))
        return o

    def _arm(self, node, b, origin, R, g) -> None:
        """``b`` on a node of its own at its centre, joined to ``node`` by a massless beam
        element ARM_STIFFNESS times stiffer than steel of 20 mm square: Exudyn's analytic
        tangent leaves out the load stiffness of a weight carried at an offset from a
        node, but has the geometric stiffness of a beam's internal forces, so the
        linearisation about the gravity pre-load is then complete."""
        exu, ii, mbs = self.exu, self.ii, self.mbs
        _, _, ep = _exu()
        d = float((R.T @ (b.centre - origin))[0])
        nb = mbs.AddNode(ii.NodeRigidBodyEP(referenceCoordinates=list(b.centre) + list(ep(R))))
        # a point mass gets the rotary inertia of a 1 mm sphere about it (its node's mass
        # matrix must be regular; 4e-7 of the counterweight's m d² on gifu-3dof)
        J = R.T @ b.inertia @ R + 0.4 * b.mass * 1e-6 * np.eye(3)
        ob = mbs.AddObject(ii.ObjectRigidBody(nodeNumber=nb, mass=b.mass, inertia=[
            J[0, 0], J[1, 1], J[2, 2], J[1, 2], J[0, 2], J[0, 1]]))
        if b.mass > 0 and np.any(g):
            mbs.AddLoad(ii.LoadMassProportional(
                markerNumber=mbs.AddMarker(ii.MarkerBodyMass(bodyNumber=ob)), loadVector=list(g)))
        sec = exu.BeamSection()
        E, a = 210e9 * ARM_STIFFNESS, 0.02
        sec.stiffnessMatrix = np.diag([E * a * a, E * a * a, E * a * a, E * a**4 / 6,
                                       E * a**4 / 12, E * a**4 / 12])
        sec.massPerLength = 0.0
        ends = [nb, node] if d < 0 else [node, nb]
        mbs.AddObject(ii.ObjectBeamGeometricallyExact(nodeNumbers=ends, length=abs(d),
                                                     sectionData=sec))

    def _joint(self, jt, parent, child, cbody) -> None:
        exu, ii, mbs = self.exu, self.ii, self.mbs
        W = _frame_z(jt.axis, jt.R)
        markers = []
        for kind, idx, origin, R in (parent[:4], child[:4]):
            HT = exu.HT(rotation=R.T @ W, translation=R.T @ (jt.origin - origin))
            if kind == "body":
                markers.append(mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=idx, localHT=HT)))
            else:
                markers.append(mbs.AddMarker(ii.MarkerNodeRigid(nodeNumber=idx, localHT=HT)))
        axes = [1, 1, 1, 1, 1, 1] if self.mode == "locked" else [1, 1, 1, 1, 1, 0]
        mbs.AddObject(ii.GenericJoint(markerNumbers=markers, constrainedAxes=axes))
        if self.mode == "locked":
            return
        # the servo: a torsional spring-damper about the joint axis (see the module notes)
        self.servos.append(mbs.AddObject(ii.TorsionalSpringDamper(
            markerNumbers=markers, stiffness=jt.Ki, damping=jt.Kv + jt.viscous, offset=0.0,
            velocityOffset=0.0)))
        self.kv_share.append(jt.Kv / (jt.Kv + jt.viscous) if jt.Kv + jt.viscous > 0 else 0.0)
        if jt.Jm <= 0:
            return
        # the rotor: a coordinate of inertia J_rotor n² held equal to the joint's rotation
        # (the marker's offset, set in _zero_rotors, makes that rotation θ - θ₀)
        pbody = parent[1] if parent[0] == "body" else parent[4]
        Rp = parent[3]
        rel = mbs.AddMarker(ii.MarkerBodiesRelativeRotationCoordinate(
            bodyNumbers=[pbody, cbody], axis0=list(Rp.T @ jt.axis),
            localPosition0=list(Rp.T @ (jt.origin - parent[2])),
            localPosition1=list(child[3].T @ (jt.origin - child[2]))))
        probe = mbs.AddObject(ii.CoordinateSpringDamper(markerNumbers=[self._gcoord, rel],
                                                        stiffness=0.0))
        nr = mbs.AddNode(ii.NodeGenericODE2(referenceCoordinates=[0.0], initialCoordinates=[0.0],
                                            initialCoordinates_t=[0.0], numberOfODE2Coordinates=1))
        mbs.AddObject(ii.ObjectGenericODE2(nodeNumbers=[nr], massMatrix=[[jt.Jm]]))
        mr = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=nr, coordinate=0))
        mbs.AddObject(ii.CoordinateConstraint(markerNumbers=[rel, mr]))
        self._rotors.append((rel, probe))

    def _zero_rotors(self) -> None:
        """Offset each rotor's relative-rotation marker by its value in the build pose
        (read through a spring of zero stiffness on it, then switched off)."""
        mbs = self.mbs
        disp = self.exu.OutputVariableType.Displacement
        for rel, probe in self._rotors:
            mbs.SetMarkerParameter(rel, "offset", float(mbs.GetObjectOutput(probe, disp)))
            mbs.SetObjectParameter(probe, "activeConnector", False)
        if self._rotors:
            mbs.Assemble()

    # ------------------------------------------------------------------ analyses
    def settings(self, h: float = 1e-3, t_end: float = 1.0, rho_inf: float = 0.9,
                 sparse: bool = True, system_wide: bool = False):
        exu = self.exu
        s = exu.SimulationSettings()
        s.timeIntegration.numberOfSteps = max(1, int(round(t_end / h)))
        s.timeIntegration.endTime = t_end
        s.timeIntegration.generalizedAlpha.spectralRadius = rho_inf
        s.timeIntegration.verboseMode = 0
        s.staticSolver.verboseMode = 0
        _setting(s, "solution.file.write", "solutionSettings.writeSolutionToFile", False)
        _setting(s, "solution.sensors.writePeriod", "solutionSettings.sensorsWritePeriod", 1e9)
        _setting(s, "show.computationTime", "displayComputationTime", False)
        _setting(s, "show.statistics", "displayStatistics", False)
        if sparse:
            _setting(s, "linearSolver.solverType", "linearSolverType",
                     exu.LinearSolverType.EigenSparse)
        for nw in (s.timeIntegration.newton, s.staticSolver.newton):
            nw.numericalDifferentiation.doSystemWideDifferentiation = system_wide
        return s

    def static(self, sparse: bool = True) -> None:
        """Static equilibrium under gravity, written to the initial state."""
        if not self._gravity:
            return
        s = self.settings(sparse=sparse)
        s.staticSolver.newton.relativeTolerance = 1e-8
        s.staticSolver.newton.absoluteTolerance = 1e-7
        s.staticSolver.newton.maxIterations = 50
        if not self.mbs.SolveStatic(s, updateInitialValues=True):
            raise RuntimeError("Exudyn's static solve did not converge")

    def locked_frequencies(self, n_modes: int = 4) -> np.ndarray:
        """First ``n_modes`` locked-joint frequencies [Hz] at the static equilibrium."""
        if self.mode != "locked":
            raise ValueError("locked_frequencies needs mode='locked'")
        self.static()
        s = self.settings(sparse=False)
        f, _ = self.mbs.ComputeODE2Eigenvalues(s, useSparseSolver=False, convert2Frequencies=True,
                                               useAbsoluteValues=True)
        f = np.sort(np.asarray(f, float))
        f = f[f > 1e-3]
        return f[:n_modes]

    def tip(self) -> np.ndarray:
        """Tip position (3,) [m] in the current state."""
        exu = self.exu
        p = np.asarray(self.mbs.GetNodeOutput(self.tip_node, exu.OutputVariableType.Position))
        if self._tip_offset is not None and np.any(self._tip_offset):
            R = np.asarray(self.mbs.GetNodeOutput(
                self.tip_node, exu.OutputVariableType.RotationMatrix)).reshape(3, 3)
            R0 = self.skel.joints[-1].link.R
            p = p + R @ R0.T @ self._tip_offset
        return p

    def joint_angles(self) -> np.ndarray:
        """θ - θ₀ (N,) [rad]: the servos' relative rotations about the joint axes."""
        rot = self.exu.OutputVariableType.Rotation
        return np.array([float(np.ravel(self.mbs.GetObjectOutput(c, rot))[0])
                         for c in self.servos])

    def run_servo(self, q_ref: np.ndarray, kp, period: float, substeps: int,
                  rho_inf: float = 0.9, sparse: bool = True) -> dict:
        """The joint P loop u_k = kp (q_ref[k] - θ(t_k)) held over ``period``, ``substeps``
        generalized-α steps per sample, from the static equilibrium at the build pose with
        the amplifiers' integrators holding it. At each step the servos' spring offset is
        set to ψ_k + u_k (t - t_k) at the step's end and their velocity offset to u_k (a
        pre-step function, which Exudyn calls with the coming step's end time).
        Returns {"tip" (S+1, 3), "theta" (S+1, N), "wall_s", "steps", "callback_s" (the
        time spent in the pre-step function)}."""
        if self.mode != "servo":
            raise ValueError("run_servo needs mode='servo'")
        exu, mbs = self.exu, self.mbs
        N = len(self.servos)
        kp = np.broadcast_to(np.asarray(kp, float), (N,))
        q_ref = np.asarray(q_ref, float) - self.skel.theta[None, :]
        S = q_ref.shape[0]
        psi = self._hold()
        tips = np.zeros((S + 1, 3))
        thetas = np.zeros((S + 1, N))
        h = period / substeps
        st = {"k": 0, "u": np.zeros(N), "psi": psi.copy(), "t0": 0.0, "callback_s": 0.0}
        servos = self.servos
        share = self.kv_share

        def pre_step(mbs_, t):
            # Exudyn calls this with the time t at the end of the coming step
            c0 = time.perf_counter()
            k = st["k"]
            if k < S and t - h >= k * period - 0.25 * h:
                if k > 0:
                    st["psi"] = st["psi"] + st["u"] * period
                th = self.joint_angles()
                thetas[k] = th
                tips[k] = self.tip()
                st["u"] = kp * (q_ref[k] - th)
                st["t0"] = k * period
                st["k"] = k + 1
                for c, uk, sh in zip(servos, st["u"], share):
                    mbs_.SetObjectParameter(c, "velocityOffset", float(sh * uk))
            # the offset at the step's end (where generalized-α satisfies the equations)
            s_ = t - st["t0"]
            for c, p, uk in zip(servos, st["psi"], st["u"]):
                mbs_.SetObjectParameter(c, "offset", float(p + uk * s_))
            st["callback_s"] += time.perf_counter() - c0
            return True

        mbs.SetPreStepUserFunction(pre_step)
        s = self.settings(h=h, t_end=S * period, rho_inf=rho_inf, sparse=sparse)
        t0 = time.perf_counter()
        ok = mbs.SolveDynamic(s, solverType=exu.DynamicSolverType.GeneralizedAlpha)
        wall = time.perf_counter() - t0
        mbs.SetPreStepUserFunction(0)
        if not ok:
            raise RuntimeError("Exudyn's dynamic solve failed")
        thetas[S] = self.joint_angles()
        tips[S] = self.tip()
        return {"tip": tips, "theta": thetas, "wall_s": wall, "steps": S * substeps,
                "callback_s": st["callback_s"]}

    def _hold(self, iterations: int = 8) -> np.ndarray:
        """The servo integrators ψ (N,) that hold the build pose at rest under gravity
        (static solve, ψ moved by the joint's deviation from θ₀, repeated); the static
        state is left as the initial state."""
        mbs = self.mbs
        psi = np.zeros(len(self.servos))
        for _ in range(iterations):
            for c, p in zip(self.servos, psi):
                mbs.SetObjectParameter(c, "offset", float(p))
                mbs.SetObjectParameter(c, "velocityOffset", 0.0)
            self.static()
            th = self.joint_angles()
            if np.max(np.abs(th)) < 1e-12:
                break
            psi = psi - th
        return psi
