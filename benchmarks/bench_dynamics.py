"""Speed and accuracy of the compiled multi-link dynamics and its default integration.

Prints, measured side by side in one run (gifu-3dof with its default modes, unless noted):
- simulated seconds per wall-clock second of the default integration (Gauss collocation,
  chosen from the linearised arm) under the 100 Hz joint P loop on the paper's circle,
  control law and integration compiled in one loop, one core; beside it the same for
  fixed-step RK4 at its stability-derived sub-step (an open-loop input profile, the Gauss
  default on the same profile);
- the cost of one forward-dynamics evaluation q̈(q, q̇, u) [µs];
- the batch mode: runs per second with K = 1, 8, 64 arms advanced in one compiled loop;
- throughput of independent runs over both cores versus one core;
- accuracy: for every preset and examples/my_arm.yaml, the largest tip distance over 10 s
  of the reference task from DOPRI5 at rtol 1e-10, and the realtime factor;
- energy drift of 10 s of free motion under gravity (no damping, τ = 0): the default, RK4
  at its stability limit and DOPRI5 at rtol 1e-10.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

ROBOTS = ("gifu-3dof", "planar-2link", "planar-2link-horizontal",
          str(Path(__file__).resolve().parents[1] / "examples" / "my_arm.yaml"))


def _load(os_=None):
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return round(load, 2)


def open_loop_side_by_side(model, seconds: float = 10.0) -> dict:
    """Realtime factors of RK4 at its stability-derived sub-step and of the Gauss default
    on the same open-loop input profile (:func:`flexarm.dynamics.bench._profile`)."""
    import time

    from flexarm.dynamics import kernels as kn
    from flexarm.dynamics.bench import _profile, _psi, _start
    from flexarm.sim.integrators import GaussStepper, plan_integration

    plan = plan_integration(model, 0.01, "rk4")
    K = int(round(seconds / 0.01))
    U = _profile(model, K, 0.01)
    X = np.zeros((K + 1, 2 * model.nq))
    tips = np.zeros((K + 1, 3))
    rw = kn.make_rk4work(model.data)
    ws = kn.make_workspace(model.data)
    out = {"rk4_substeps": plan.substeps}
    for name in ("rk4", "gauss"):
        best = np.inf
        for _ in range(4):
            x = _start(model)
            psi = _psi(model)
            if name == "rk4":
                t0 = time.perf_counter()
                st, _ = kn.rk4_run(model.data, x, U, psi, 0.01, plan.substeps, 1e6, X, tips,
                                   rw, ws)
            else:
                g = GaussStepper(model.data, 0.01)
                t0 = time.perf_counter()
                st, _ = kn.gauss_run(model.data, x, U, psi, 0.01, 1e6, X, tips, g.gw, g.ws,
                                     np.zeros(2 * model.n_joints))
            best = min(best, time.perf_counter() - t0)
            if st:
                raise RuntimeError(f"{name} diverged on the open-loop profile")
        out[f"{name}_realtime_factor"] = seconds / best
    return out


def energy_drift(seconds: float = 10.0) -> dict:
    """Relative total-energy drift over ``seconds`` of free motion: default, RK4 at its
    stability limit, DOPRI5 rtol 1e-10."""
    from flexarm.sim.accuracy import free_motion_energy_drift, undamped_torque_model

    model = undamped_torque_model("gifu-3dof")
    out = {}
    for name, kw in (("default", {}), ("rk4_stability_limit", {"integrator": "rk4"}),
                     ("dopri5_rtol1e-10", {"integrator": "dopri5", "rtol": 1e-10,
                                           "atol": 1e-12})):
        r = free_motion_energy_drift(model, seconds, **kw)
        out[name] = r["drift"]
        out[name + "_wall_s"] = r["wall_s"]
    return out


def main() -> int:
    from flexarm.dynamics import load_model
    from flexarm.dynamics.bench import batch_throughput, eval_us, realtime_factor, throughput
    from flexarm.sim.accuracy import tip_error_vs_reference

    model = load_model("gifu-3dof")
    load0 = _load()
    rt = realtime_factor(model, seconds=10.0, repeats=5)
    ev = eval_us(model)
    ol = open_loop_side_by_side(model)
    batch = batch_throughput(model, sizes=(1, 8, 64))
    tp = throughput("gifu-3dof", runs=8, seconds=10.0)
    acc = {}
    for robot in ROBOTS:
        m = load_model(robot)
        a = tip_error_vs_reference(m, seconds=10.0)
        r = realtime_factor(m, seconds=10.0)
        acc[Path(robot).stem] = {"nq": m.nq, "tip_error_m": a["tip_error_m"],
                                 "realtime_factor": r["realtime_factor"],
                                 "substeps": r["substeps"],
                                 "evaluations_per_sample": r["evaluations_per_sample"],
                                 "reference_wall_s": a["reference_wall_s"]}
    drift = energy_drift()
    res = {
        "robot": "gifu-3dof", "nq": model.nq, "load_average": [load0, _load()],
        "realtime_factor_1core": rt["realtime_factor"],
        "evaluations_per_sample": rt["evaluations_per_sample"],
        "eval_us": ev,
        "open_loop": ol,
        "batch": batch,
        "throughput_runs_per_s_2cores": tp["runs_per_s"],
        "throughput_runs_per_s_1core": tp["single_core_runs_per_s"],
        "aggregate_realtime_factor_2cores": tp["aggregate_realtime_factor"],
        "accuracy_10s": acc,
        "energy_drift": drift,
    }
    print(f"dynamics (gifu-3dof, nq={model.nq}): {rt['realtime_factor']:.0f}x real time on one "
          f"core (default integration, circle under the 100 Hz P loop, "
          f"{rt['evaluations_per_sample']:.2f} evaluations per sample), {ev:.2f} us per "
          "evaluation")
    print(f"open-loop profile: RK4 at its stability limit ({ol['rk4_substeps']} sub-steps) "
          f"{ol['rk4_realtime_factor']:.0f}x, Gauss default {ol['gauss_realtime_factor']:.0f}x")
    print("batch: " + ", ".join(f"K={b['K']}: {b['runs_per_s']:.1f} runs/s "
                                f"({b['realtime_factor_per_core']:.0f}x per core)" for b in batch))
    print(f"throughput: {tp['runs_per_s']:.1f} runs/s on {tp['workers']} cores vs "
          f"{tp['single_core_runs_per_s']:.1f} runs/s on one (10 s runs)")
    for name, a in acc.items():
        print(f"accuracy {name} (nq={a['nq']}): tip within {a['tip_error_m']:.2g} m of DOPRI5 "
              f"over 10 s, {a['realtime_factor']:.0f}x, {a['substeps']} sub-steps")
    print(f"energy drift over 10 s free motion: default {drift['default']:.2e}, RK4 at its "
          f"stability limit {drift['rk4_stability_limit']:.2e}, DOPRI5 rtol 1e-10 "
          f"{drift['dopri5_rtol1e-10']:.2e}")
    print(json.dumps(res))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
