"""Energy conservation of the free, undamped arm under gravity (τ = 0).

Measured (gifu-3dof, 2 modes per plane per link, 10 s of free motion from the circle-centre
equilibrium with joint rates (0.5, -0.3, 0.6) rad/s): the adaptive Dormand-Prince 5(4) at
rtol 1e-10 drifts by about 6e-10 relative; fixed-step RK4 at 1 kHz loses about 1.5e-2
(numerical damping of the highest modes near 200 Hz, ω h ≈ 1.2). benchmarks/bench_dynamics.py
prints both side by side.
"""

from __future__ import annotations

import numpy as np
import pytest

from flexarm.dynamics import load_model
from flexarm.robot import load_robot, parse_robot
from flexarm.sim.simulator import ArmSimulator


def _undamped():
    d = load_robot("gifu-3dof").model_dump()
    for j in d["joints"]:
        if j.get("link"):
            j["link"]["damping"] = 0.0
        j["motor"]["viscous"] = 0.0
    return load_model(parse_robot(d), actuator="torque")


@pytest.fixture(scope="module")
def undamped():
    return _undamped()


def _free_run(model, seconds, **kw):
    q0 = model.equilibrium(np.asarray(model.description.home))
    qd0 = np.zeros(model.nq)
    qd0[:3] = (0.5, -0.3, 0.6)
    sim = ArmSimulator(model, **kw)
    sim.reset(np.concatenate([q0, qd0]))
    E0 = model.energy(q0, qd0)["total"]
    log = sim.run(np.zeros((int(round(seconds / 0.01)), 3)), 0.01)
    x = sim.state
    E1 = model.energy(x[: model.nq], x[model.nq :])["total"]
    return (E1 - E0) / abs(E0), log


def test_energy_conserved_adaptive_10s(undamped):
    drift, log = _free_run(undamped, 10.0, integrator="dopri5", rtol=1e-10, atol=1e-12)
    assert abs(drift) < 1e-6
    # the arm really moved (joint 1 turned, the links swung under gravity)
    assert np.ptp(log.theta[:, 0]) > 1.0
    assert np.ptp(log.tip[:, 2]) > 0.1


def test_rk4_1khz_drift_is_reported_and_bounded(undamped):
    drift, _ = _free_run(undamped, 2.0, integrator="rk4", max_step=1e-3)
    assert abs(drift) < 5e-2
    drift_fine, _ = _free_run(undamped, 2.0, integrator="rk4", max_step=1e-4)
    assert abs(drift_fine) < abs(drift)
