"""The peer-engine fixtures of benchmarks/bench_peers.py (MuJoCo, Exudyn).

Without the peers (the optional ``peers`` extra): the description walk they share
(``benchmarks.peers.skeleton``) is held against flexarm's rigid kinematics and its
finite-element frame (mass and centre of mass), and the level choices of
``benchmarks.peers.task`` are checked. With them: each converter's coarse model (4
segments / elements per link) has its first two locked frequencies within 2 % of the FE
reference (converged in the benchmark: within 0.35 %), and its servo holds the arm at rest.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from benchmarks.peers.skeleton import bar_segment, skeleton
from benchmarks.peers.task import coarsest_converged, coarsest_within, tip_error

from flexarm.dynamics import load_model
from flexarm.fem import frame_model, reference_modes
from flexarm.robot.description import load_robot

ROBOTS = ("gifu-3dof", "planar-2link", "planar-2link-horizontal",
          str(Path(__file__).resolve().parents[1] / "examples" / "my_arm.yaml"))


@pytest.mark.parametrize("robot", ROBOTS)
def test_skeleton_tip_is_flexarms_rigid_forward_kinematics(robot):
    model = load_model(robot)
    rng = np.random.default_rng(7)
    for _ in range(3):
        th = np.asarray(load_robot(robot).home, float) + rng.uniform(-0.8, 0.8, model.n_joints)
        tip = skeleton(robot, th).tip
        assert np.allclose(tip, model.tip_position(model.join(th)), atol=1e-12)


def _skeleton_mass(sk):
    """Mass and centre of what moves when the joints are locked (the bodies of the joints
    up to the first link's sit on the clamped root: the FE frame leaves them out)."""
    first = min(j.index for j in sk.joints if j.link is not None)
    items = []
    for jt in sk.joints:
        if jt.index > first:
            items += [(b.mass, b.centre) for b in jt.bodies]
        if jt.link is not None:
            seg = bar_segment(jt.link, 0.0, jt.link.length)
            items.append((seg.mass, seg.centre))
        if jt.payload is not None:
            items.append((jt.payload.mass, jt.payload.centre))
    m = sum(a for a, _ in items)
    return m, sum(a * c for a, c in items) / m


def _frame_mass(fm):
    items = [(b.mass, fm.coords[b.node] + b.d) for b in fm.bodies if b.node >= 0]
    for e in fm.elements:
        ends = (fm.coords[e.n1] + e.o1) + (fm.coords[e.n2] + e.o2)
        items.append((e.props["rhoA"] * e.length, 0.5 * ends))
    m = sum(a for a, _ in items)
    return m, sum(a * c for a, c in items) / m


@pytest.mark.parametrize("robot", ROBOTS[:3])
def test_skeleton_mass_and_centre_agree_with_the_fe_frame(robot):
    desc = load_robot(robot)
    th = np.asarray(desc.home, float) + 0.3
    m_s, c_s = _skeleton_mass(skeleton(robot, th))
    m_f, c_f = _frame_mass(frame_model(desc, th, 8))
    assert m_s == pytest.approx(m_f, rel=1e-12)
    assert np.allclose(c_s, c_f, atol=1e-12)


def test_coarsest_converged_takes_the_first_level_within_tolerance():
    ref = [1.0, 2.0]
    table = {2: [1.05, 2.1], 4: [1.008, 2.02], 8: [1.002, 2.004]}
    level, seen = coarsest_converged((2, 4, 8), lambda n: table[n], ref, 2, 0.01)
    assert level == 8 and list(seen) == [2, 4, 8]
    level, seen = coarsest_converged((2, 4, 8), lambda n: table[n], ref, 1, 0.01)
    assert level == 4 and list(seen) == [2, 4]
    with pytest.raises(ValueError, match="no level"):
        coarsest_converged((2, 4), lambda n: table[n], ref, 2, 0.001)


def test_coarsest_within_needs_every_finer_level_within():
    errors = {64: 1e-6, 32: 4e-6, 16: 2e-4, 8: 5e-5, 4: 1e-3}
    assert coarsest_within(errors, 1e-5) == 32
    assert coarsest_within(errors, 1e-4) == 32  # 8 is within, but 16 is not
    assert coarsest_within(errors, 1e-7) is None


def test_tip_error_is_the_largest_distance_and_inf_for_a_diverged_run():
    a = np.zeros((4, 3))
    b = a.copy()
    b[2] = [0.0, 3e-3, 4e-3]
    assert tip_error(a, b) == pytest.approx(5e-3)
    b[3, 0] = np.nan
    assert tip_error(a, b) == float("inf")
    with pytest.raises(ValueError, match="shape"):
        tip_error(a, b[:3])


# ------------------------------------------------------------------ with the peers


@pytest.fixture(scope="module")
def gifu():
    th = np.asarray(load_robot("gifu-3dof").home, float)
    return skeleton("gifu-3dof", th), reference_modes("gifu-3dof", th).frequencies_hz[:2]


def _static_tip(theta):
    """flexarm's tip (3,) [m] in the static equilibrium at θ."""
    model = load_model("gifu-3dof")
    return model.tip_position(model.equilibrium(theta))


def test_mujoco_coarse_model_first_frequencies_near_the_fe_reference(gifu):
    pytest.importorskip("mujoco")
    from benchmarks.peers.mujoco_arm import MujocoArm

    sk, fe = gifu
    f4 = MujocoArm(sk, 4).locked_frequencies(2)
    f8 = MujocoArm(sk, 8).locked_frequencies(2)
    assert np.all(np.abs(f4 / fe - 1) < 0.02)
    assert abs(f8[0] / fe[0] - 1) < abs(f4[0] / fe[0] - 1)  # refining moves toward it


def test_exudyn_coarse_model_first_frequencies_near_the_fe_reference(gifu, tmp_path,
                                                                    monkeypatch):
    pytest.importorskip("exudyn")
    from benchmarks.peers.exudyn_arm import ExudynArm

    sk, fe = gifu
    monkeypatch.chdir(tmp_path)  # Exudyn writes its solution files into the working folder
    f4 = ExudynArm(sk, 4).locked_frequencies(2)
    assert np.all(np.abs(f4 / fe - 1) < 0.02)
    assert not list(tmp_path.iterdir())  # no solution files left behind


def test_mujoco_servo_holds_the_arm_at_rest(gifu):
    pytest.importorskip("mujoco")
    from benchmarks.peers.mujoco_arm import MujocoArm

    sk, _ = gifu
    arm = MujocoArm(sk, 4, beta=1e-3, timestep=0.01 / 16)
    r = arm.run_servo(np.tile(sk.theta, (20, 1)), 3.0, 0.01, 16)
    assert np.max(np.abs(r["theta"])) < 1e-9
    assert np.max(np.linalg.norm(r["tip"] - r["tip"][0], axis=1)) < 1e-8
    sag = np.linalg.norm(_static_tip(sk.theta) - sk.tip)  # 5.9 mm
    assert np.linalg.norm(r["tip"][0] - _static_tip(sk.theta)) < 0.02 * sag


def test_exudyn_servo_holds_the_arm_at_rest(gifu, tmp_path, monkeypatch):
    pytest.importorskip("exudyn")
    from benchmarks.peers.exudyn_arm import ExudynArm

    sk, _ = gifu
    monkeypatch.chdir(tmp_path)
    r = ExudynArm(sk, 4, mode="servo", beta=1e-3).run_servo(
        np.tile(sk.theta, (20, 1)), 3.0, 0.01, 2)
    assert np.max(np.abs(r["theta"])) < 1e-8
    assert np.max(np.linalg.norm(r["tip"] - r["tip"][0], axis=1)) < 1e-8
    sag = np.linalg.norm(_static_tip(sk.theta) - sk.tip)
    assert np.linalg.norm(r["tip"][0] - _static_tip(sk.theta)) < 0.02 * sag
