"""Speed measurements of the compiled dynamics (used by ``flexarm bench`` and benchmarks/).

- :func:`realtime_factor` — simulated seconds per wall-clock second of the default
  integration under the 100 Hz joint P loop on one core: the paper's circle for the 3-joint
  arm, the joint task of :func:`flexarm.sim.accuracy.reference_task` otherwise, control
  law and integration compiled in one loop (:func:`flexarm.sim.batch.simulate_batch`).
- :func:`rk4_realtime_factor` — the same measure for fixed-step RK4 under a random input
  profile (the figure earlier versions reported, for comparisons side by side).
- :func:`eval_us` — cost of one forward-dynamics evaluation q̈(q, q̇, u) [µs] (M, c, g,
  actuator, Cholesky solve), called from compiled code.
- :func:`batch_throughput` — runs per second of K arms advanced in one compiled loop.
- :func:`throughput` — independent runs spread over worker processes (cores).

Timings are wall-clock minima over repeats (the least disturbed run).
"""

from __future__ import annotations

import os
import time

import numpy as np

from flexarm.dynamics import kernels as kn
from flexarm.dynamics.arm import ArmModel, load_model


def _profile(model: ArmModel, K: int, dt: float, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t = np.arange(K) * dt
    N = model.n_joints
    amp = 0.3 * (1 + rng.random(N))
    fr = 0.2 + 0.5 * rng.random(N)
    return (amp[None, :] * np.sin(2 * np.pi * fr[None, :] * t[:, None])).copy()


def _start(model: ArmModel) -> np.ndarray:
    q = model.equilibrium(np.asarray(model.description.home, float))
    return np.concatenate([model.to_kinematic(q), np.zeros(model.nq)])


def _psi(model: ArmModel) -> np.ndarray:
    """Servo integrators holding the arm at rest at its home equilibrium."""
    return model.servo_rest(model.equilibrium(np.asarray(model.description.home, float)))


def realtime_factor(model: ArmModel | None = None, seconds: float = 10.0,
                    sample_s: float = 0.01, repeats: int = 3) -> dict:
    """Simulated s per wall s of ``seconds`` of the reference task under its loop, default
    integration, one core.

    Returns {"realtime_factor", "wall_s", "samples", "nq", "method", "substeps",
    "evaluations_per_sample", "newton_iterations_per_step", "task"}.
    """
    from flexarm.sim.accuracy import reference_task
    from flexarm.sim.batch import simulate_batch
    from flexarm.sim.integrators import plan_integration

    model = model or load_model("gifu-3dof")
    task = reference_task(model, seconds, sample_s)
    x0 = np.r_[model.equilibrium(task.q_ref[0]), np.zeros(model.nq)]

    def run():
        return simulate_batch(model, task.q_ref, kp=task.kp, kd=task.kd,
                              feedforward=task.uff, x0=x0, period=sample_s)

    run()  # compile / load the cache
    best = None
    for _ in range(repeats):
        r = run()
        if not r.ok[0]:
            raise RuntimeError("benchmark run diverged")
        if best is None or r.wall_s < best.wall_s:
            best = r
    S = task.q_ref.shape[0]
    st = best.statistics
    plan = plan_integration(model, sample_s)
    return {"realtime_factor": task.duration / best.wall_s, "wall_s": best.wall_s,
            "samples": S, "nq": model.nq, "method": plan.method, "substeps": plan.substeps,
            "evaluations_per_sample": st["evaluations"] / S,
            "newton_iterations_per_step": st["newton_iterations"] / max(1.0, st["steps"]),
            "task": task.name}


def rk4_realtime_factor(model: ArmModel | None = None, seconds: float = 10.0,
                        rate_hz: float = 1000.0, sample_s: float = 0.01,
                        repeats: int = 3) -> dict:
    """Simulated s per wall s of ``seconds`` of a random joint-input profile at ``rate_hz``
    fixed-step RK4 (an open-loop run; raises RuntimeError when RK4 diverges at that rate).

    Returns {"realtime_factor", "wall_s", "steps", "nq"}.
    """
    model = model or load_model("gifu-3dof")
    K = int(round(seconds / sample_s))
    nsub = max(1, int(round(sample_s * rate_hz)))
    U = _profile(model, K, sample_s)
    X = np.zeros((K + 1, 2 * model.nq))
    tips = np.zeros((K + 1, 3))
    rw = kn.make_rk4work(model.data)
    ws = kn.make_workspace(model.data)
    x0 = _start(model)
    kn.rk4_run(model.data, x0.copy(), U[:2], _psi(model), sample_s, nsub, 1e6, X, tips, rw,
               ws)  # compile
    best = np.inf
    for _ in range(repeats):
        x = x0.copy()
        psi = _psi(model)
        t0 = time.perf_counter()
        st, _k = kn.rk4_run(model.data, x, U, psi, sample_s, nsub, 1e6, X, tips, rw, ws)
        best = min(best, time.perf_counter() - t0)
        if st:
            raise RuntimeError(f"RK4 at {rate_hz:g} Hz diverged on this arm")
    return {"realtime_factor": seconds / best, "wall_s": best, "steps": K * nsub,
            "nq": model.nq}


def eval_us(model: ArmModel | None = None, n: int = 20000, repeats: int = 5) -> float:
    """Cost of one q̈ evaluation [µs] (minimum over ``repeats`` batches of ``n``)."""
    model = model or load_model("gifu-3dof")
    x = _start(model)
    nq = model.nq
    q, qd = x[:nq].copy(), np.full(nq, 0.1)
    u = np.concatenate([np.zeros(model.n_joints), _psi(model)])
    rw = kn.make_rk4work(model.data)
    ws = kn.make_workspace(model.data)
    kn.eval_loop(model.data, q, qd, u, rw, ws, 10)
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        kn.eval_loop(model.data, q, qd, u, rw, ws, n)
        best = min(best, time.perf_counter() - t0)
    return best / n * 1e6


def batch_throughput(model: ArmModel | None = None, sizes=(1, 8, 64), seconds: float = 10.0,
                     sample_s: float = 0.01, repeats: int = 3) -> list[dict]:
    """Runs of the reference task per wall-clock second when K arms (K in ``sizes``) are
    advanced in one compiled loop on one core (:func:`flexarm.sim.batch.simulate_batch`);
    each run has its own P gain (K_p spread by ±10 %) so that no two are alike.

    Returns one {"K", "wall_s", "runs_per_s", "realtime_factor_per_core"} per size.
    """
    from flexarm.sim.accuracy import reference_task
    from flexarm.sim.batch import simulate_batch

    model = model or load_model("gifu-3dof")
    task = reference_task(model, seconds, sample_s)
    x0 = np.r_[model.equilibrium(task.q_ref[0]), np.zeros(model.nq)]
    out = []
    for K in sizes:
        kp = task.kp[None, :] * (1 + 0.1 * np.linspace(-1, 1, K))[:, None]
        Q = np.broadcast_to(task.q_ref, (K, *task.q_ref.shape))
        simulate_batch(model, Q[:1], kp=kp[:1], kd=task.kd, feedforward=task.uff, x0=x0,
                       period=sample_s)
        best = np.inf
        for _ in range(repeats):
            r = simulate_batch(model, Q, kp=kp, kd=task.kd, feedforward=task.uff, x0=x0,
                               period=sample_s)
            best = min(best, r.wall_s)
        out.append({"K": int(K), "wall_s": best, "runs_per_s": K / best,
                    "realtime_factor_per_core": K * task.duration / best})
    return out


_MODELS: dict[str, ArmModel] = {}


def _one_run(args) -> float:
    robot, seconds, seed = args
    if robot not in _MODELS:
        _MODELS[robot] = load_model(robot)
    model = _MODELS[robot]
    from flexarm.sim.accuracy import reference_task
    from flexarm.sim.batch import simulate_batch

    task = reference_task(model, seconds)
    kp = task.kp * (1 + 0.05 * (seed % 5))
    r = simulate_batch(model, task.q_ref, kp=kp, kd=task.kd, feedforward=task.uff)
    return float(r.tip[0, -1, 2]) if r.ok[0] else float("nan")


def throughput(robot: str = "gifu-3dof", runs: int = 8, seconds: float = 10.0,
               workers: int | None = None) -> dict:
    """Independent runs over ``workers`` processes (default: all cores, at most 2 here).

    Returns {"workers", "runs", "wall_s", "runs_per_s", "aggregate_realtime_factor",
    "single_core_runs_per_s"} — the last measured serially in this process, side by side.
    """
    import multiprocessing as mp

    workers = workers or min(2, os.cpu_count() or 1)
    jobs = [(robot, seconds, s) for s in range(runs)]
    _one_run(jobs[0])  # compile / load cache in this process
    t0 = time.perf_counter()
    for j in jobs[: max(1, runs // workers)]:
        _one_run(j)
    serial = (time.perf_counter() - t0) / max(1, runs // workers)
    ctx = mp.get_context("fork")
    with ctx.Pool(workers) as pool:
        pool.map(_one_run, jobs[:workers])  # warm the workers
        t0 = time.perf_counter()
        pool.map(_one_run, jobs)
        wall = time.perf_counter() - t0
    return {"workers": workers, "runs": runs, "wall_s": wall, "runs_per_s": runs / wall,
            "aggregate_realtime_factor": runs * seconds / wall,
            "single_core_runs_per_s": 1.0 / serial}
