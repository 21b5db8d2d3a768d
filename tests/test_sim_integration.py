"""The default integration: chosen from the model, stable, accurate against DOPRI5, and the
batch mode.

Accuracy is stated for the task of :func:`flexarm.sim.accuracy.reference_task` (the
paper's circle under rigid IK + P for gifu-3dof) over its full 10 s, as the issue states
it (benchmarks/bench_dynamics.py prints the same figures): measured tip distances from the
DOPRI5 rtol 1e-10 reference are 0.8e-6 m (gifu-3dof), 2.1e-6 m (my_arm), 2.5e-6 and
1.6e-6 m (the planar presets).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from flexarm.dynamics import kernels as kn
from flexarm.dynamics import load_model
from flexarm.robot import load_robot, parse_robot
from flexarm.sim.accuracy import reference_task, tip_error_vs_reference
from flexarm.sim.batch import simulate_batch
from flexarm.sim.errors import SimulationDiverged
from flexarm.sim.integrators import plan_integration
from flexarm.sim.simulator import ArmSimulator

MY_ARM = str(Path(__file__).resolve().parents[1] / "examples" / "my_arm.yaml")
ROBOTS = ["gifu-3dof", "planar-2link", "planar-2link-horizontal", MY_ARM]


@pytest.fixture(scope="module")
def gifu():
    return load_model("gifu-3dof")


def test_plan_from_the_linearised_arm(gifu):
    p = plan_integration(gifu, 0.01)
    # the fastest pole (a servo loop or an elastic mode) is far outside RK4's stability
    # interval at 10 ms: an explicit method would need several sub-steps
    assert p.method == "gauss" and p.substeps == 1
    assert p.omega_max * 0.01 > 2.8 and p.rk4_substeps > 1
    assert p.omega_undamped == 0.0  # every mode is damped (structure, servo loops)
    rk4 = plan_integration(gifu, 0.01, "rk4")
    assert rk4.method == "rk4" and rk4.substeps == p.rk4_substeps
    assert p.omega_max * 0.01 / rk4.substeps <= 2.5
    # an arm without damping gets sub-steps that resolve its undamped modes
    pl = plan_integration(load_model("planar-2link"), 0.01)
    assert pl.method == "gauss" and pl.omega_undamped > 0
    assert pl.omega_undamped * 0.01 / pl.substeps <= 0.25 < pl.omega_undamped * 0.01 / (
        pl.substeps - 1)
    assert pl.unresolved_hz == 0.0


def test_plan_caps_the_substeps_of_an_absurdly_stiff_undamped_arm():
    """EI = 1e16 N m^2 (a fuzzed description) would ask for millions of sub-steps per
    sample: the plan stops at MAX_RESOLVED_SUBSTEPS and says which modes it leaves, and the
    run stays bounded."""
    from flexarm.sim.integrators import MAX_RESOLVED_SUBSTEPS

    d = load_robot("planar-2link").model_dump()
    d["joints"][1]["link"]["section"]["EI_in"] = 3.5e16
    model = load_model(parse_robot(d))
    p = plan_integration(model, 0.01)
    assert p.substeps == MAX_RESOLVED_SUBSTEPS
    assert p.omega_undamped / (2 * np.pi) > 1e6 > p.unresolved_hz > 100.0
    assert p.unresolved_hz * 2 * np.pi * 0.01 / p.substeps == pytest.approx(0.25)
    sim = ArmSimulator(model)
    log = sim.run(np.tile(model.rest_input(sim.rest_state()[: model.nq]), (5, 1)), 0.01)
    assert np.all(np.isfinite(log.q)) and np.max(np.abs(log.q - log.q[0])) < 1e-6  # at rest


def test_plan_takes_rk4_for_a_slow_rigid_arm():
    d = load_robot("planar-2link").model_dump()
    for j in d["joints"]:
        j["link"]["modes"] = {"in_plane": 0, "out_of_plane": 0}
    p = plan_integration(load_model(parse_robot(d)), 0.01)
    assert p.method == "rk4" and p.substeps == 1 and p.omega_max * 0.01 <= 0.1


@pytest.mark.parametrize("robot", ROBOTS)
def test_default_matches_dopri5_reference(robot):
    out = tip_error_vs_reference(load_model(robot), seconds=10.0)
    assert out["seconds"] == pytest.approx(10.0)
    assert out["tip_error_m"] < 1e-5, out


def test_circle_takes_one_step_per_sample(gifu):
    task = reference_task(gifu, 3.0)
    r = simulate_batch(gifu, task.q_ref)
    st = r.statistics
    # one step per sample; a sample after a velocity-command jump takes a graded first
    # sub-step (the servo's real pole) and so one step more
    assert r.ok.all() and st["samples"] == 300
    assert st["steps"] == st["samples"] + st["graded_samples"]
    assert st["graded_samples"] < 0.1 * st["samples"]
    # one Newton iteration (two evaluations) per step, one more for the step end, and a
    # second iteration now and then to measure the contraction
    assert st["newton_iterations"] / st["steps"] < 1.2
    assert st["evaluations"] / st["samples"] < 3.4


def test_my_arm_example_simulates_with_defaults():
    """The README's own-arm example (484 Hz torsion mode; RK4 at 1 kHz diverged)."""
    sim = ArmSimulator(MY_ARM)
    m = sim.model
    U = np.zeros((300, 1))
    U[50:, 0] = 0.2
    U += m.rest_input(sim.rest_state()[: m.nq])[None, :]
    log = sim.run(U, 0.01)
    assert np.all(np.isfinite(log.q)) and log.theta[-1, 0] > log.theta[0, 0] + 0.3
    ref = ArmSimulator(MY_ARM, integrator="dopri5", rtol=1e-10, atol=1e-12).run(U, 0.01)
    assert np.max(np.abs(log.tip - ref.tip)) < 1e-5


def test_cli_simulate_my_arm(tmp_path, capsys):
    from flexarm.cli import main

    assert main(["simulate", "--robot", MY_ARM, "--step", "1:0.2@0.5", "--duration", "3",
                 "--out", str(tmp_path)]) == 0
    assert (tmp_path / "simulation.csv").is_file()


def test_physical_divergence_reported_as_such(gifu):
    """A destabilising controller (positive joint feedback) makes the motion grow; the
    collocation meets its tests all along, so it is reported as a physical divergence."""
    task = reference_task(gifu, 2.0)
    r = simulate_batch(gifu, task.q_ref, kp=-30.0, bound=10.0)
    assert r.status[0] > 0 and r.failed_at[0] < 200
    sim = ArmSimulator(gifu, bound=10.0)
    U = np.zeros((300, 3))
    with pytest.raises(SimulationDiverged) as exc:
        for k in range(300):
            q = sim.outputs()["q"]
            U[k] = -30.0 * (task.q_ref[0] - q)
            sim.advance(U[k], 0.01)
    assert exc.value.kind == "physical" and "physical divergence" in str(exc.value)


def test_batch_equals_single_runs_and_the_python_loop(gifu):
    from flexarm.control import JointPController
    from flexarm.sim.loop import run_loop
    from flexarm.sim.sensors import Encoder

    task = reference_task(gifu, 1.5)
    kp = np.array([[3.0, 3.0, 3.0], [2.0, 4.0, 3.0], [3.5, 3.0, 2.5]])
    res = 2 * np.pi / 4000  # the paper's encoder: 1000 pulse/rev, x4
    batch = simulate_batch(gifu, task.q_ref, kp=kp, encoder_resolution=res)
    for k in range(3):
        one = simulate_batch(gifu, task.q_ref, kp=kp[k], encoder_resolution=res)
        assert np.array_equal(one.tip[0], batch.tip[k])
    # the same closed loop through run_loop (Python controller, encoder sensor, the
    # simulator's advance): the same numbers
    x0 = np.r_[gifu.equilibrium(task.q_ref[0]), np.zeros(gifu.nq)]
    ctrl = JointPController(lambda t: task.q_ref[min(int(round(t / 0.01)), 149)], kp=kp[1])
    log = run_loop(ArmSimulator(gifu), ctrl, 1.5, sensors=[Encoder()], x0=x0)
    assert np.max(np.abs(log.tip - batch.tip[1, :150])) < 1e-12
    assert not np.array_equal(batch.tip[0], batch.tip[1])


def test_complex_ldl_solve_matches_numpy(gifu):
    n = gifu.nq
    gw = kn.make_gausswork(gifu.data, 0.01)
    rng = np.random.default_rng(1)
    A = rng.standard_normal((n, n))
    Ms = A @ A.T + n * np.eye(n)
    mu = 0.01 * gw.ctab[4]
    S = Ms + mu * gw.Dt + mu * mu * gw.Kt
    Sr, Si = np.zeros((n, n)), np.zeros((n, n))
    assert kn._gauss_factor(Sr, Si, np.zeros(n), np.zeros(n), Ms, gw.Kt, gw.Dt, mu.real,
                            mu.imag, n)
    b = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    br, bi = b.real.copy(), b.imag.copy()
    kn._gauss_solve(Sr, Si, br, bi, n)
    x = np.linalg.solve(S, b)
    assert np.max(np.abs(br + 1j * bi - x)) < 1e-12 * np.max(np.abs(x))


def test_no_numerical_damping_of_a_stiff_mode():
    """A lightly damped kHz mode: one Gauss step per 10 ms (ω h ≈ 60) keeps its energy, as
    |R(iy)| = 1; RK4 at the same step would blow up and at its stability limit damps it."""
    for y in (0.1, 1.0, 60.0, 1e3):
        z = 1j * y
        R = (1 + z / 2 + z * z / 12) / (1 - z / 2 + z * z / 12)
        assert abs(abs(R) - 1.0) < 1e-12
    z = 2.5j
    r4 = 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24
    assert abs(r4) < 0.9


def test_a_max_step_too_small_to_run_is_a_user_error():
    from flexarm.dynamics import load_model
    from flexarm.errors import FlexarmError

    sim = ArmSimulator(load_model("planar-2link"), integrator="rk4", max_step=1e-300)
    with pytest.raises(FlexarmError, match="max_step 1e-300 s asks for"):
        sim.plan(0.01)


def test_a_reference_task_of_one_sample_is_a_user_error():
    from flexarm.dynamics import load_model
    from flexarm.errors import FlexarmError
    from flexarm.sim.accuracy import reference_task

    arm = load_model("planar-2link")  # torque-driven: the task's rates come from samples
    with pytest.raises(FlexarmError, match="needs at least 2"):
        reference_task(arm, seconds=0.01)
    assert reference_task(arm, seconds=0.02).q_ref.shape == (2, 2)


def test_a_subnormal_max_step_is_a_user_error_too():
    from flexarm.dynamics import load_model
    from flexarm.errors import FlexarmError

    sim = ArmSimulator(load_model("planar-2link"), integrator="rk4", max_step=5e-324)
    with pytest.raises(FlexarmError, match="asks for inf RK4 sub-steps"):
        sim.plan(0.01)
