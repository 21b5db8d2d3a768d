"""Speed of the compiled multi-link dynamics (gifu-3dof, 2 modes per bending plane per link).

Prints, measured side by side in one run:
- simulated seconds per wall-clock second for 10 s of motion at 1 kHz RK4 integration on
  one core (10 sub-steps per held 10 ms sample, all compiled);
- the cost of one forward-dynamics evaluation q̈(q, q̇, u) [µs];
- throughput of many independent runs over both cores versus one core;
- energy drift of free motion under gravity (no damping, τ = 0): fixed-step RK4 at 1 kHz
  beside the adaptive Dormand-Prince 5(4) at rtol = 1e-10.
"""

from __future__ import annotations

import json

import numpy as np


def energy_drift(seconds: float = 10.0) -> dict:
    """Relative total-energy drift over ``seconds`` of free motion, RK4 1 kHz vs DOPRI5."""
    from flexarm.dynamics import load_model
    from flexarm.robot import load_robot, parse_robot
    from flexarm.sim.simulator import ArmSimulator

    d = load_robot("gifu-3dof").model_dump()
    for j in d["joints"]:
        if j.get("link"):
            j["link"]["damping"] = 0.0
        j["motor"]["viscous"] = 0.0
    model = load_model(parse_robot(d), actuator="torque")
    q0 = model.equilibrium(np.asarray(model.description.home))
    qd0 = np.zeros(model.nq)
    qd0[:3] = (0.5, -0.3, 0.6)
    out = {}
    for name, kw in (("rk4_1khz", {"integrator": "rk4", "max_step": 1e-3}),
                     ("dopri5_rtol1e-10", {"integrator": "dopri5", "rtol": 1e-10,
                                           "atol": 1e-12})):
        sim = ArmSimulator(model, **kw)
        sim.reset(np.concatenate([q0, qd0]))
        E0 = model.energy(q0, qd0)["total"]
        sim.run(np.zeros((int(seconds / 0.01), 3)), 0.01)
        x = sim.state
        E1 = model.energy(x[: model.nq], x[model.nq :])["total"]
        out[name] = (E1 - E0) / abs(E0)
    return out


def main() -> int:
    from flexarm.dynamics import load_model
    from flexarm.dynamics.bench import eval_us, realtime_factor, throughput

    model = load_model("gifu-3dof")
    rt = realtime_factor(model, seconds=10.0)
    ev = eval_us(model)
    tp = throughput("gifu-3dof", runs=8, seconds=10.0)
    drift = energy_drift()
    res = {
        "robot": "gifu-3dof", "nq": model.nq,
        "realtime_factor_1core": rt["realtime_factor"],
        "eval_us": ev,
        "throughput_runs_per_s_2cores": tp["runs_per_s"],
        "throughput_runs_per_s_1core": tp["single_core_runs_per_s"],
        "aggregate_realtime_factor_2cores": tp["aggregate_realtime_factor"],
        "energy_drift_rk4_1khz": drift["rk4_1khz"],
        "energy_drift_dopri5": drift["dopri5_rtol1e-10"],
    }
    print(f"dynamics (gifu-3dof, nq={model.nq}): {rt['realtime_factor']:.0f}x real time on one "
          f"core (10 s at 1 kHz RK4), {ev:.2f} us per evaluation")
    print(f"throughput: {tp['runs_per_s']:.1f} runs/s on {tp['workers']} cores vs "
          f"{tp['single_core_runs_per_s']:.1f} runs/s on one (10 s runs) = "
          f"{tp['runs_per_s'] / tp['single_core_runs_per_s']:.2f}x")
    print(f"energy drift over 10 s free motion: RK4 1 kHz {drift['rk4_1khz']:.2e}, "
          f"DOPRI5 rtol 1e-10 {drift['dopri5_rtol1e-10']:.2e}")
    print(json.dumps(res))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
