"""Energy conservation of the free, undamped arm under gravity (τ = 0), on every preset and
examples/my_arm.yaml.

gifu-3dof without damping, released at its home equilibrium with joint rates
(0.5, -0.3, 0.6) rad/s, 10 s of free motion (the joints swing up to ~10 rad/s): the exact
motion conserves the energy, so any drift is the integrator's. Measured: the default
(Gauss collocation, sub-steps resolving the undamped modes) about 2e-7; the adaptive
Dormand-Prince 5(4) at rtol 1e-10 about 1e-10; fixed-step RK4 at its stability limit damps
the fast modes numerically (benchmarks/bench_dynamics.py prints all side by side).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from flexarm.sim.accuracy import free_motion_energy_drift, undamped_torque_model

MY_ARM = str(Path(__file__).resolve().parents[1] / "examples" / "my_arm.yaml")
OTHERS = ["planar-2link", "planar-2link-horizontal", MY_ARM]


@pytest.fixture(scope="module")
def undamped():
    return undamped_torque_model("gifu-3dof")


def test_default_integration_conserves_energy_10s(undamped):
    out = free_motion_energy_drift(undamped, 10.0)
    assert abs(out["drift"]) < 1e-4
    # the default chose sub-steps for the undamped modes (no damping keeps their phase)
    assert out["statistics"]["mean_substeps"] > 1


@pytest.mark.parametrize("robot", OTHERS)
def test_default_integration_conserves_energy_10s_on_every_arm(robot):
    """The same release (joint rates (0.5, -0.3, ...) rad/s from the home equilibrium) on
    the other presets and the own-arm example: drift below 1e-4 of the initial energy."""
    out = free_motion_energy_drift(robot, 10.0)
    assert abs(out["drift"]) < 1e-4, out


def test_energy_conserved_adaptive_10s(undamped):
    out = free_motion_energy_drift(undamped, 10.0, integrator="dopri5", rtol=1e-10,
                                   atol=1e-12)
    assert abs(out["drift"]) < 1e-6


def test_rk4_damps_the_fast_modes(undamped):
    """RK4 at the stability-derived step loses energy (numerical damping of the fast modes,
    ω h near 2.5), the collocation does not: the gap the default integration closes."""
    rk4 = free_motion_energy_drift(undamped, 2.0, integrator="rk4")
    gauss = free_motion_energy_drift(undamped, 2.0)
    assert rk4["drift"] < -1e-5
    assert abs(gauss["drift"]) < abs(rk4["drift"]) / 10


def test_the_arm_really_moves(undamped):
    from flexarm.sim.simulator import ArmSimulator

    q0 = undamped.equilibrium(np.asarray(undamped.description.home))
    qd0 = np.zeros(undamped.nq)
    qd0[:3] = (0.5, -0.3, 0.6)
    sim = ArmSimulator(undamped)
    sim.reset(np.concatenate([q0, qd0]))
    log = sim.run(np.zeros((200, 3)), 0.01)
    assert np.ptp(log.theta[:, 0]) > 0.5
    assert np.ptp(log.tip[:, 2]) > 0.05


@pytest.mark.parametrize("robot", OTHERS)
def test_the_other_arms_really_move_and_bend(robot):
    """The released arms swing (every joint by more than 0.1 rad in 2 s) and their links
    bend (modal coordinates move): the drift above is measured on a real motion."""
    from flexarm.sim.simulator import ArmSimulator

    m = undamped_torque_model(robot)
    N = m.n_joints
    q0 = m.equilibrium(np.asarray(m.description.home, float))
    qd0 = np.zeros(m.nq)
    qd0[:N] = np.resize([0.5, -0.3, 0.6], N)
    sim = ArmSimulator(m)
    sim.reset(np.concatenate([q0, qd0]))
    log = sim.run(np.zeros((200, N)), 0.01)
    assert np.all(np.ptp(log.theta, axis=0) > 0.1)
    assert np.max(np.ptp(log.q[:, N:], axis=0)) > 1e-5
