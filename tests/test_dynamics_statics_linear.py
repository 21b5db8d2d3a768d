"""Static sag under gravity, linearisation and modal analysis; gifu-3dof calibration."""

from __future__ import annotations

import control
import numpy as np
import pytest

from flexarm.dynamics import circle_centre_pose, load_model, static_tip_deflection
from flexarm.dynamics.statics import linear_static_deflection
from flexarm.robot import load_robot, parse_robot


@pytest.fixture(scope="module")
def gifu():
    return load_model("gifu-3dof")


def _scaled_gravity(scale: float):
    d = load_robot("gifu-3dof").model_dump()
    d["gravity"] = [0.0, 0.0, -9.81 * scale]
    return load_model(parse_robot(d))


def test_nonlinear_equilibrium_agrees_with_linear_prediction_for_small_loads():
    th = np.array([0.3, 0.2, 0.9])
    small = _scaled_gravity(1e-3)
    d_nl = small.static_deflection(th)
    d_lin = linear_static_deflection(small, th)
    assert np.linalg.norm(d_nl) > 0
    assert np.allclose(d_nl, d_lin, rtol=1e-3, atol=1e-3 * np.abs(d_lin).max())
    # at full gravity the nonlinear correction is visible but still small
    full = _scaled_gravity(1.0)
    d_nl = full.static_deflection(th)
    d_lin = linear_static_deflection(full, th)
    rel = np.linalg.norm(d_nl - d_lin) / np.linalg.norm(d_lin)
    assert 1e-6 < rel < 0.1


def test_equilibrium_residual_is_zero(gifu):
    th = circle_centre_pose(gifu)
    d = gifu.static_deflection(th)
    N = gifu.n_joints
    r = gifu.stiffness @ d + gifu.gravity_forces(gifu.join(th, d))[N:]
    assert np.max(np.abs(r)) < 1e-9 * np.max(np.abs(gifu.stiffness @ d))


def test_gifu_calibration_targets(gifu):
    """Paper, sections 3-4: resonance near 3 Hz with a second peak near 7 Hz; tip sag
    under self-weight of a few millimetres. The preset is calibrated on the operated arm
    (examples/gifu-3dof_targets.yaml, tests/test_calibrate_gifu.py); held by the servos
    its first modes stay within the paper's printed digit, above the operated ones (the
    servo loops are springs in series with the links')."""
    th = circle_centre_pose(gifu)
    assert np.allclose(gifu.tip_position(gifu.join(th)), [0, 0.8, 0.5], atol=1e-9)
    f = gifu.modal_analysis(th).frequencies_hz
    assert abs(f[0] - 3.0) <= 0.5
    assert np.any(np.abs(f - 7.0) <= 0.5)
    sag = static_tip_deflection(gifu, th)
    assert 0.003 <= sag <= 0.009


def test_gifu_targets_hold_with_more_modes():
    """Convergence: with 4 bending modes per plane and 2 torsion modes per link the
    operated arm still meets the targets it was calibrated to with 3 + 3 + 1."""
    from pathlib import Path

    from flexarm.calibrate import model_targets

    targets = Path(__file__).resolve().parent.parent / "examples" / "gifu-3dof_targets.yaml"
    d = load_robot("gifu-3dof").model_dump()
    for j in d["joints"]:
        if j.get("link"):
            j["link"]["modes"] = {"in_plane": 4, "out_of_plane": 4, "torsion": 2}
    base = {t.name: t.model for t in model_targets(load_robot("gifu-3dof"), targets).targets}
    for t in model_targets(parse_robot(d), targets).targets:
        assert t.within_tolerance, (t.name, t.model)
        assert t.model == pytest.approx(base[t.name], rel=0.02)  # converged to 2 %


def test_linearize_state_space(gifu):
    th = circle_centre_pose(gifu)
    sys_v = gifu.linearize(th)  # servo model: velocity-command inputs
    assert isinstance(sys_v, control.StateSpace)
    # (Δq, Δq̇) and the three amplifier integrators Δψ of the PI velocity loops
    assert sys_v.nstates == 2 * gifu.nq + 3 and sys_v.ninputs == 3 and sys_v.noutputs == 3 + 3 + 6
    assert list(sys_v.input_labels) == ["u1", "u2", "u3"]
    assert list(sys_v.state_labels[-3:]) == ["psi1", "psi2", "psi3"]
    # with zero command the integrators are constant (three poles at 0: the servos' own
    # position references); the PI loops hold the joints, so every other pole is stable
    poles = sys_v.poles()
    at_zero = np.abs(poles) < 1e-6
    assert at_zero.sum() == 3
    assert np.all(poles.real[~at_zero] < 0)
    osc = poles[np.abs(poles.imag) > 1e-6]
    assert osc.size >= 2 * gifu.n_modes - 2
    sys_t = gifu.linearize(th, inputs="torque", outputs=("joints",))
    assert sys_t.noutputs == 3
    # tip output rows equal the numerical Jacobian of the tip
    sys_tip = gifu.linearize(th, outputs="tip")
    q = gifu.equilibrium(th)
    assert np.allclose(sys_tip.C[:, : gifu.nq], gifu.tip_jacobian(q), atol=1e-6)


def test_modal_analysis_shapes_and_damping(gifu):
    r = gifu.modal_analysis(circle_centre_pose(gifu))
    assert r.shapes.shape == (gifu.nq, gifu.n_modes)
    assert np.all(np.diff(r.frequencies_hz) >= 0)
    assert np.all((r.damping > 0) & (r.damping < 0.2))
    # first mode: out-of-plane (horizontal) bending of link 1 dominates
    k = int(np.argmax(np.abs(r.shapes[:, 0])))
    assert gifu.built.mode_labels[k - gifu.n_joints] == "link1.out1"
