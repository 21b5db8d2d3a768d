"""How accurate the default integration is: against an adaptive Dormand-Prince reference,
and energy conservation of free, undamped motion.

- :func:`reference_task` — the task the accuracy is stated for: the paper's circle under
  rigid IK + joint P control (sections 2-3: r = 0.15 m about (0, 0.8, 0.5) m at
  1.25 rad/s, K_p = 3, 100 Hz) for the 3-joint arm; for other arms a joint motion of the
  same rate (0.15 rad sinusoids at 1.25 rad/s about the home pose), under the same P loop
  when the joints have velocity servos, under its rigid computed torque (no feedback) when
  they are torque-driven.
- :func:`tip_error_vs_reference` — the task run with the default integration (compiled,
  :func:`flexarm.sim.batch.simulate_batch`) and with DOPRI5 at rtol 1e-10 (the same
  control law in a Python loop); the largest tip distance [m] between them.
- :func:`free_motion_energy_drift` — the arm without damping, torque inputs held at zero,
  released from its home equilibrium with joint rates; relative change of the total
  energy (kinetic + gravity + elastic).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from flexarm.errors import FlexarmError, require_positive

SETTLE = 1.0
"""Rest at the first reference point before the motion starts [s] (as the experiments)."""
JOINT_AMPLITUDE = 0.15
"""Amplitude of the joint motion of arms other than the paper's [rad]."""
PAPER_RATE = 1.25
"""The paper's angular rate along the circle [rad/s] (section 3)."""

FREE_RATES = (0.5, -0.3, 0.6)
"""Joint rates [rad/s] the free motion starts with (first N of them, repeated)."""


@dataclass(frozen=True)
class ReferenceTask:
    """A closed-loop run: u_k = kp (q_ref[k] - θ(t_k)) - kd θ̇(t_k) + uff[k], held over
    ``period``.

    Attributes: ``name``; ``q_ref`` (S, N) [rad]; ``uff`` (S, N) feedforward (0 for the
    paper's velocity servos, the gravity torques at the reference for torque actuators);
    ``kp``, ``kd`` (N,) (kd = 0 for servos: the paper's P control); ``period`` [s].
    """

    name: str
    q_ref: np.ndarray
    uff: np.ndarray
    kp: np.ndarray
    kd: np.ndarray
    period: float

    @property
    def duration(self) -> float:
        """Simulated time [s]."""
        return self.q_ref.shape[0] * self.period


def reference_task(model, seconds: float = 10.0, period: float = 0.01,
                   settle: float = SETTLE) -> ReferenceTask:
    """The task the accuracy of an arm's integration is stated for (see the module notes)."""
    from flexarm.control.joint import PAPER_KP

    seconds = require_positive("seconds", seconds)
    S = max(1, int(round(seconds / period)))
    if S < 2:
        raise FlexarmError(f"seconds = {seconds:g} s holds {S} sample of {period:g} s: the "
                           "task needs at least 2 (its rates are differences of samples)")
    t = np.arange(S) * period
    N = model.n_joints
    if N == 3:
        from flexarm.experiments.config import ELBOW
        from flexarm.trajectory import CircleTrajectory, DelayedTrajectory, IKJointTrajectory

        ref = DelayedTrajectory(IKJointTrajectory(CircleTrajectory(), elbow=ELBOW), settle)
        Q = np.asarray(ref.sample(t)[0], float).reshape(S, N)
        name = "the paper's circle under rigid IK + joint P control"
    else:
        home = np.asarray(model.description.home, float)
        s = np.sin(PAPER_RATE * np.clip(t - settle, 0.0, None))
        signs = np.where(np.arange(N) % 2 == 0, 1.0, -1.0)
        Q = home[None, :] + JOINT_AMPLITUDE * s[:, None] * signs[None, :]
        name = (f"joint sinusoids of {JOINT_AMPLITUDE:g} rad at {PAPER_RATE:g} rad/s about "
                "home under joint P control")
    kd = np.zeros(N)
    if model.actuator == "servo":
        kp = np.full(N, PAPER_KP)
        uff = np.zeros((S, N))
    else:
        # torque-driven links without damping are not stabilised by a P (or PD) loop
        # through a 10 ms hold: such arms get the rigid computed torque of the reference
        # M(q_r) q̈_r + c(q_r, q̇_r) + g(q_r) at each sample instead, no feedback
        kp = np.zeros(N)
        qd = np.gradient(Q, period, axis=0)
        qdd = np.gradient(qd, period, axis=0)
        uff = np.empty((S, N))
        for k in range(S):
            qk = model.join(Q[k])
            qdk = model.join(qd[k])
            tau = (model.mass_matrix(qk) @ model.join(qdd[k]) + model.bias_forces(qk, qdk)
                   + model.gravity_forces(qk))
            uff[k] = tau[:N] + model.joint_friction(qd[k])
        name = name.replace("under joint P control", "under their rigid computed torque")
    return ReferenceTask(name, Q, uff, kp, kd, float(period))


def dopri5_reference_run(model, task: ReferenceTask, x0: np.ndarray, rtol: float, atol: float):
    """The task's control law in a Python loop on the DOPRI5 simulator; tips (S+1, 3)."""
    from flexarm.sim.simulator import ArmSimulator

    sim = ArmSimulator(model, integrator="dopri5", rtol=rtol, atol=atol)
    sim.reset(x0)
    N = model.n_joints
    S = task.q_ref.shape[0]
    tips = np.zeros((S + 1, 3))
    for k in range(S):
        out = sim.outputs()
        tips[k] = out["tip"]
        u = task.kp * (task.q_ref[k] - out["q"][:N]) - task.kd * out["qd"][:N] + task.uff[k]
        sim.advance(u, task.period)
    tips[S] = sim.outputs()["tip"]
    return tips


def tip_error_vs_reference(model, seconds: float = 10.0, period: float = 0.01,
                           rtol: float = 1e-10, atol: float = 1e-12) -> dict:
    """Largest tip distance [m] between the default integration and DOPRI5 (``rtol``) over
    :func:`reference_task`, with both runs' wall times and the default's work counts.

    Returns {"tip_error_m", "task", "seconds", "default_wall_s", "reference_wall_s",
    "statistics"}.
    """
    from flexarm.sim.batch import simulate_batch

    task = reference_task(model, seconds, period)
    nq = model.nq
    x0 = np.r_[model.equilibrium(task.q_ref[0]), np.zeros(nq)]
    res = simulate_batch(model, task.q_ref, kp=task.kp, kd=task.kd, feedforward=task.uff,
                         x0=x0, period=period)
    if not res.ok[0]:
        raise FlexarmError(f"the default integration stopped at sample {res.failed_at[0]} "
                           f"(status {res.status[0]}) on {task.name}")
    t0 = time.perf_counter()
    ref = dopri5_reference_run(model, task, x0, rtol, atol)
    wall_ref = time.perf_counter() - t0
    err = float(np.max(np.linalg.norm(res.tip[0] - ref, axis=1)))
    return {"tip_error_m": err, "task": task.name, "seconds": task.duration,
            "default_wall_s": res.wall_s, "reference_wall_s": wall_ref,
            "statistics": res.statistics}


def undamped_torque_model(robot):
    """The description ``robot`` without structural damping and joint friction, driven by
    joint torques (for energy checks)."""
    from flexarm.dynamics import load_model
    from flexarm.robot import load_robot, parse_robot

    desc = robot.description if hasattr(robot, "description") else load_robot(robot)
    d = desc.model_dump()
    for j in d["joints"]:
        if j.get("link"):
            j["link"]["damping"] = 0.0
        if j.get("motor"):
            j["motor"]["viscous"] = 0.0
            j["motor"]["coulomb"] = 0.0
    return load_model(parse_robot(d), actuator="torque")


def free_motion_energy_drift(robot="gifu-3dof", seconds: float = 10.0, period: float = 0.01,
                             rates=FREE_RATES, **simulator_options) -> dict:
    """Relative total-energy change (E(T) - E(0)) / |E(0)| over ``seconds`` of free motion.

    The arm (:func:`undamped_torque_model`) starts at its static equilibrium at home with
    joint rates ``rates`` [rad/s] and zero torques; it swings under gravity. The exact
    motion conserves the energy, so the drift is the integrator's. ``simulator_options``
    go to :class:`flexarm.sim.simulator.ArmSimulator` (default: its default integration).

    Returns {"drift", "energy_j", "seconds", "wall_s", "statistics"}.
    """
    from flexarm.sim.simulator import ArmSimulator

    model = robot if getattr(robot, "actuator", None) == "torque" else undamped_torque_model(robot)
    N = model.n_joints
    q0 = model.equilibrium(np.asarray(model.description.home, float))
    qd0 = np.zeros(model.nq)
    qd0[:N] = np.resize(np.asarray(rates, float), N)
    sim = ArmSimulator(model, **simulator_options)
    sim.reset(np.concatenate([q0, qd0]))
    E0 = model.energy(q0, qd0)["total"]
    t0 = time.perf_counter()
    sim.run(np.zeros((int(round(seconds / period)), N)), period)
    wall = time.perf_counter() - t0
    x = sim.state
    E1 = model.energy(x[: model.nq], x[model.nq :])["total"]
    return {"drift": float((E1 - E0) / abs(E0)), "energy_j": float(E0), "seconds": seconds,
            "wall_s": wall, "statistics": sim.integration_statistics()}
