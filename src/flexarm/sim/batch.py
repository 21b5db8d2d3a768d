"""Many closed-loop runs of one arm in one compiled loop: the batch mode of the simulator.

:func:`simulate_batch` advances K copies of an arm, each from its own start state under
its own joint reference, P gains, feedforward and encoder resolution, through the
100 Hz joint P loop of the paper (section 2: u = K_p (q_ref - q_enc), a velocity command
to the speed servos, or a torque), all in one numba loop with the default Gauss
collocation (:func:`flexarm.dynamics.kernels.gauss_batch_p`). It is what a parameter
sweep calls for the points that share one description; different descriptions need one
call each (their compiled data differ).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from flexarm.dynamics import kernels as kn
from flexarm.errors import FlexarmError, require_positive

DEFAULT_PERIOD = 0.01
"""Sample period of the paper's loop [s] (section 2)."""


@dataclass
class BatchResult:
    """The outcome of :func:`simulate_batch` (K runs of S samples each).

    Attributes
    ----------
    t : (S+1,) sample times [s] (the last is the end state)
    tip : (K, S+1, 3) tip positions [m]
    x : (K, S+1, 2 nq) states (q, q̇) in public order
    u : (K, S, N) the commands computed at each sample (velocity [rad/s] or torque [N m])
    status : (K,) 0 ok, > 0 the motion diverged (physical), -1 numerical failure
    failed_at : (K,) the sample where a run stopped (S if it finished)
    wall_s : wall-clock time of the compiled loop [s]
    statistics : the stepper's counts (evaluations, steps, Newton iterations, ...)
    """

    t: np.ndarray
    tip: np.ndarray
    x: np.ndarray
    u: np.ndarray
    status: np.ndarray
    failed_at: np.ndarray
    wall_s: float
    statistics: dict = field(default_factory=dict)

    @property
    def ok(self) -> np.ndarray:
        """(K,) True for the runs that finished."""
        return self.status == 0

    @property
    def realtime_factor(self) -> float:
        """Simulated seconds of all K runs per wall-clock second."""
        return float(self.tip.shape[0] * (self.t[-1] - self.t[0]) / self.wall_s)


def _per_run(name: str, value, K: int, shape: tuple[int, ...]) -> np.ndarray:
    """``value`` broadcast to (K, *shape) float64, C-contiguous."""
    a = np.asarray(value, dtype=float)
    try:
        a = np.broadcast_to(a, (K, *shape)) if a.shape != (K, *shape) else a
    except ValueError:
        raise FlexarmError(f"{name} must broadcast to {(K, *shape)}, got {a.shape}") from None
    if not np.all(np.isfinite(a)):
        raise FlexarmError(f"{name} contains NaN or infinite values")
    return np.ascontiguousarray(a, dtype=float)


def simulate_batch(model, references, kp=3.0, kd=0.0, feedforward=0.0, x0=None, psi0=None,
                   period: float = DEFAULT_PERIOD, encoder_resolution=0.0,
                   bound: float = 1e6, newton_atol: float = 1e-7) -> BatchResult:
    """K joint-P-controlled runs of ``model`` in one compiled loop.

    Parameters
    ----------
    model : ArmModel
    references : array_like, (K, S, N) or (S, N)
        Joint reference q_ref at each sample instant [rad] (S samples of ``period``); one
        (S, N) reference serves all runs, K then comes from the other arguments.
    kp : float or array_like broadcast to (K, N)
        P gains: [(rad/s)/rad] for velocity servos (paper: 3), [N m/rad] for torques.
    kd : float or array_like broadcast to (K, N)
        Joint rate feedback, u -= kd θ̇ ([N m s/rad] for torques; 0: P control).
    feedforward : float or array_like broadcast to (K, S, N)
        Added to the command (reference rates [rad/s] for servos, gravity torques [N m]
        for torque actuators; 0: the paper's plain P control).
    x0 : array_like (K, 2 nq) or (2 nq,) or None
        Start states (q, q̇) in public order; None: the static equilibrium at each run's
        first reference sample, at rest.
    psi0 : array_like (K, N) or None
        Servo integrators at the start; None: those holding each start state at rest
        (:meth:`flexarm.dynamics.arm.ArmModel.servo_rest`).
    period : float
        Sample period [s] (the command is held over it, zero-order hold).
    encoder_resolution : float or array_like broadcast to (K, N)
        Joint angle per encoder count [rad] (the measured angles are rounded to it);
        0: exact angles.
    newton_atol : float
        Newton tolerance of the Gauss collocation [m or rad per sample].

    Returns
    -------
    BatchResult
    """
    T = require_positive("period", period)
    Q = np.asarray(references, dtype=float)
    if Q.ndim == 2:  # one reference for all runs: K from the per-run arguments
        K = max([1] + [np.shape(a)[0] for a, nd in ((kp, 2), (kd, 2), (feedforward, 3),
                                                    (x0, 2), (psi0, 2),
                                                    (encoder_resolution, 2))
                       if a is not None and np.ndim(a) == nd])
        Q = np.broadcast_to(Q[None], (K, *Q.shape))
    N, nq = model.n_joints, model.nq
    if Q.ndim != 3 or Q.shape[2] != N or Q.shape[1] < 1:
        raise FlexarmError(f"references must have shape (K, S, {N}) or (S, {N}), got "
                           f"{np.shape(references)}")
    if not np.all(np.isfinite(Q)):
        raise FlexarmError("references contain NaN or infinite values")
    K, S = Q.shape[:2]
    Q = np.ascontiguousarray(Q)
    KP = _per_run("kp", kp, K, (N,))
    KD = _per_run("kd", kd, K, (N,))
    UFF = _per_run("feedforward", feedforward, K, (S, N))
    RES = _per_run("encoder_resolution", encoder_resolution, K, (N,))
    if np.any(RES < 0):
        raise FlexarmError("encoder_resolution must be >= 0")
    if x0 is None:
        eq: dict[tuple, np.ndarray] = {}  # runs that start at the same pose share it
        X0p = np.empty((K, 2 * nq))
        for k in range(K):
            key = tuple(Q[k, 0])
            if key not in eq:
                eq[key] = np.r_[model.equilibrium(Q[k, 0]), np.zeros(nq)]
            X0p[k] = eq[key]
    else:
        X0p = _per_run("x0", x0, K, (2 * nq,))
    if psi0 is None:
        rest: dict[tuple, np.ndarray] = {}
        PSI = np.empty((K, N))
        for k in range(K):
            key = tuple(X0p[k, :nq])
            if key not in rest:
                rest[key] = model.servo_rest(X0p[k, :nq])
            PSI[k] = rest[key]
    else:
        PSI = _per_run("psi0", psi0, K, (N,))
    perm = model.perm
    X0 = np.empty_like(X0p)
    X0[:, perm] = X0p[:, :nq]
    X0[:, nq + perm] = X0p[:, nq:]
    X = np.zeros((K, S + 1, 2 * nq))
    tips = np.zeros((K, S + 1, 3))
    U = np.zeros((K, S, N))
    status = np.zeros(K, np.int64)
    failed = np.zeros(K, np.int64)
    from flexarm.sim.integrators import plan_integration

    plan = plan_integration(model, T, "gauss")
    gw = kn.make_gausswork(model.data, T, atol=newton_atol, m_min=plan.substeps)
    ws = kn.make_workspace(model.data)
    t0 = time.perf_counter()
    kn.gauss_batch_p(model.data, X0, PSI, Q, UFF, KP, KD, RES, T, float(bound), X, tips, U,
                     status, failed, gw, ws, np.zeros(2 * N), np.zeros(2 * nq), np.zeros(N))
    wall = time.perf_counter() - t0
    Xp = np.concatenate([X[:, :, :nq][:, :, perm], X[:, :, nq:][:, :, perm]], axis=2)
    s = gw.stats
    stats = {"evaluations": float(s[0]), "steps": float(s[1]), "newton_iterations": float(s[2]),
             "factorisations": float(s[3]), "rejected_samples": float(s[4]),
             "samples": float(s[5]), "max_substeps": float(s[6]),
             "graded_samples": float(s[8])}
    return BatchResult(t=T * np.arange(S + 1), tip=tips, x=Xp, u=U, status=status,
                       failed_at=failed, wall_s=wall, statistics=stats)
