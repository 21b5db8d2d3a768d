"""The speed-control servo's PI velocity loop: static loads held without droop."""

import numpy as np
import pytest

from flexarm.dynamics import load_model
from flexarm.robot import load_robot, parse_robot
from flexarm.sim.simulator import ArmSimulator


def _gifu(ki_scale: float, kv=None):
    d = load_robot("gifu-3dof").model_dump()
    for i, j in enumerate(d["joints"]):
        j["motor"]["velocity_integral_gain"] *= ki_scale
        if kv is not None:
            j["motor"]["velocity_gain"] = kv[i]
    return load_model(parse_robot(d))


def _hold(model, kp=3.0, seconds=4.0):
    """Outer P position loop u = Kp (θ_ref − θ) at the home pose, started from the
    equilibrium with the integrators at rest; returns the final joint error [rad]."""
    sim = ArmSimulator(model)
    sim.reset()
    theta_ref = np.asarray(model.description.home)
    for _ in range(int(seconds / 0.01)):
        theta = sim.outputs()["q"]
        sim.advance(kp * (theta_ref - theta) + model.rest_input(sim.state[: model.nq]), 0.01)
    return sim.outputs()["q"] - theta_ref


def test_pi_loop_holds_gravity_exactly():
    err = _hold(_gifu(1.0))
    assert np.max(np.abs(err)) < 1e-6


def test_p_loop_droops_by_g_over_kv_kp_when_disturbed():
    """With Ki = 0 a load change is resisted only by Kv Kp: perturb the rest input away
    and the joint settles g/(Kv Kp) below the reference (velocity loops Kv = 60, 60, 30;
    a soft loop, Kv = 7, would droop ~0.8 rad, outside the small-angle regime)."""
    model = _gifu(0.0, kv=(60.0, 60.0, 30.0))
    sim = ArmSimulator(model)
    sim.reset()
    theta_ref = np.asarray(model.description.home)
    for _ in range(400):
        theta = sim.outputs()["q"]
        sim.advance(3.0 * (theta_ref - theta), 0.01)  # no gravity feedforward
    err = sim.outputs()["q"] - theta_ref
    g = model.gravity_forces(model.equilibrium(theta_ref))[:3]
    expected = -g / (model.data.Kv * 3.0)
    assert err[1] == pytest.approx(expected[1], rel=0.1)
    assert abs(err[1]) > 0.02  # centimetres at the tip: why the amplifiers need the integral


def test_integrators_are_clamped_to_the_torque_limit():
    model = load_model("gifu-3dof")
    sim = ArmSimulator(model)
    sim.reset()
    for _ in range(100):  # a huge velocity command the arm cannot follow
        sim.advance(np.array([0.0, 50.0, 0.0]), 0.01)
    q = sim.state[: model.nq]
    qd = sim.state[model.nq :]
    tau = model.actuator_torque(qd, np.array([0.0, 50.0, 0.0]), q=q, psi=sim.servo_integrators)
    assert abs(tau[1]) <= model.data.tau_max[1] + 1e-9
    # back-calculation keeps ψ at the edge, not wound up far beyond it
    unsat = model.data.Kv[1] * (50.0 - qd[1]) + model.data.Ki[1] * (
        sim.servo_integrators[1] - q[1])
    assert unsat <= model.data.tau_max[1] + 1e-6
