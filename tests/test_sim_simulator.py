"""The simulated arm as a Plant: protocol, outputs, integrators, divergence, logs."""

from __future__ import annotations

import numpy as np
import pytest

from flexarm.errors import FlexarmError
from flexarm.sim.errors import SimulationDiverged
from flexarm.sim.log import SimulationLog
from flexarm.sim.plant import Plant
from flexarm.sim.simulator import ArmSimulator


@pytest.fixture(scope="module")
def sim():
    return ArmSimulator("gifu-3dof", record=True)


def test_plant_protocol_and_outputs(sim):
    sim.reset()
    assert isinstance(sim, Plant)
    out = sim.outputs()
    assert set(out) == {"q", "qd", "delta", "tip", "strain", "x"}
    assert out["q"].shape == (3,) and out["delta"].shape == (14,) and out["strain"].shape == (2, 3)
    assert np.allclose(out["q"], sim.model.description.home)
    # rest state is the static equilibrium: the tip hangs a few mm below the rigid target
    assert np.allclose(out["tip"][:2], [0.0, 0.8], atol=1e-2)
    assert -0.015 < out["tip"][2] - 0.5 < -0.003


def test_rest_state_is_held_by_the_rest_input(sim):
    sim.reset()
    m = sim.model
    u_rest = m.rest_input(sim.state[: m.nq])
    for _ in range(50):
        sim.advance(u_rest, 0.01)
    assert sim.t == pytest.approx(0.5)
    assert np.allclose(sim.outputs()["q"], m.description.home, atol=1e-9)


def test_advance_matches_run_and_dopri5():
    U = np.zeros((100, 3))
    U[:, 0] = 0.3
    a = ArmSimulator("gifu-3dof")
    log = a.run(U, 0.01)
    b = ArmSimulator("gifu-3dof")
    for u in U:
        b.advance(u, 0.01)
    assert np.allclose(log.q[-1], b.state[: b.model.nq], atol=1e-12)
    c = ArmSimulator("gifu-3dof", integrator="dopri5", rtol=1e-9)
    log_c = c.run(U, 0.01)
    assert np.max(np.abs(log_c.theta - log.theta)) < 1e-5
    assert log.theta[-1, 0] - log.theta[0, 0] == pytest.approx(0.3, rel=0.05)


def test_divergence_message_and_partial_log():
    s = ArmSimulator("gifu-3dof", actuator="torque", bound=3.0)
    U = np.zeros((300, 3))
    U[:, 2] = 40.0  # large elbow torque: theta3_dot exceeds the bound after a while
    with pytest.raises(SimulationDiverged) as exc:
        s.run(U, 0.01)
    e = exc.value
    assert isinstance(e, FlexarmError)
    assert "diverged at t = " in str(e) and e.coordinate in str(e)
    assert e.coordinate.startswith(("theta", "delta"))
    assert 0 < e.time < 3.0
    assert isinstance(e.log, SimulationLog) and 1 <= len(e.log) <= 300
    assert e.log.t[-1] <= e.time
    assert np.all(np.abs(e.log.q) <= 3.0)


def test_divergence_on_nan_via_advance():
    s = ArmSimulator("gifu-3dof", record=True, bound=1e3)
    s.advance(np.zeros(3), 0.01)
    s._x[5] = np.nan  # corrupt the state
    with pytest.raises(SimulationDiverged) as exc:
        s.advance(np.zeros(3), 0.01)
    assert 0.01 < exc.value.time <= 0.02  # within the sample that started from the NaN
    assert len(exc.value.log) == 2


def test_log_roundtrip(tmp_path):
    s = ArmSimulator("planar-2link")
    log = s.run(np.zeros((20, 2)), 0.01)
    log.save(tmp_path / "a.npz")
    back = SimulationLog.load(tmp_path / "a.npz")
    assert np.array_equal(back.q, log.q) and back.n_joints == 2
    log.save(tmp_path / "a.csv")
    data = np.genfromtxt(tmp_path / "a.csv", delimiter=",", names=True)
    assert np.allclose(data["tip_x"], log.tip[:, 0])
    with pytest.raises(FlexarmError, match="must end in"):
        log.save(tmp_path / "a.txt")


def test_user_errors():
    with pytest.raises(FlexarmError, match="integrator"):
        ArmSimulator("planar-2link", integrator="euler")
    s = ArmSimulator("planar-2link")
    with pytest.raises(FlexarmError, match="u must have 2"):
        s.advance(np.zeros(3), 0.01)
    with pytest.raises(FlexarmError, match="x0 must have"):
        s.reset(np.zeros(3))


def test_servo_actuator_law():
    m = ArmSimulator("gifu-3dof").model
    assert m.actuator == "servo"
    tau = m.actuator_torque(np.zeros(m.nq), np.array([1e3, 0.01, -1e3]))
    assert tau[0] == m.data.tau_max[0] and tau[2] == -m.data.tau_max[2]
    assert tau[1] == pytest.approx(m.data.Kv[1] * 0.01)


def test_scipy_integrator_agrees_with_rk4():
    U = np.full((10, 2), 0.05)
    a = ArmSimulator("planar-2link", integrator="DOP853", rtol=1e-9, atol=1e-12).run(U, 0.01)
    b = ArmSimulator("planar-2link", integrator="rk4", max_step=2.5e-4).run(U, 0.01)
    assert np.max(np.abs(a.q - b.q)) < 1e-7
    assert np.ptp(a.theta[:, 0]) > 1e-4
