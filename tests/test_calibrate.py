"""flexarm.calibrate: recovering known parameters, identifiability, pairing, the model side."""

from __future__ import annotations

import json
import math
from pathlib import Path

import control
import numpy as np
import pytest

from flexarm.calibrate import calibrate, mac, model_targets
from flexarm.calibrate.free import parse_free
from flexarm.dynamics import circle_centre_pose, load_model, modal_analysis, static_tip_deflection
from flexarm.errors import FlexarmError
from flexarm.io import dumps
from flexarm.robot import load_robot
from flexarm.robot.paths import get_value, with_values

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
DMA = EXAMPLES / "dma_link.yaml"
DMA_TARGETS = EXAMPLES / "dma_link_targets.yaml"


@pytest.fixture(scope="module")
def gifu():
    return load_robot("gifu-3dof")


def _perturbed(desc, factors):
    return with_values(desc, {p: get_value(desc, p) * f for p, f in factors.items()})


def _held_targets(desc, n=4, **extra):
    """Measured = the model's own held frequencies (computed, not hard-coded)."""
    comp = model_targets(desc, [{"name": "held", "loop": "held", "frequencies_hz": [1.0] * n,
                                 **extra}])
    return [{"name": "held", "loop": "held", "frequencies_hz": [t.model for t in comp.targets
                                                               if t.kind == "frequency"]}]


def test_recovers_a_two_parameter_perturbation_of_gifu(gifu):
    factors = {"joints[1].link.section.height": 1.04, "joints[2].link.payload.mass": 0.9}
    truth = _perturbed(gifu, factors)
    res = calibrate(gifu, _held_targets(truth), list(factors))
    assert res.success and res.converged and res.identifiable and res.targets_met
    for p in factors:
        assert res.parameters[p] == pytest.approx(get_value(truth, p), rel=5e-3)
        assert res.initial[p] == get_value(gifu, p)
    assert res.condition_number < 1e2
    assert res.cost < 1e-12 < res.initial_cost
    # the calibrated description is the truth at the free paths and the preset elsewhere
    assert (get_value(res.description, "joints[1].link.section.width")
            == get_value(gifu, "joints[1].link.section.width"))


def test_recovers_a_random_perturbation_it_was_not_tuned_on(gifu):
    rng = np.random.default_rng(20240611)
    paths = ["joints[1].link.section.height", "joints[2].link.section.height"]
    factors = dict(zip(paths, rng.uniform(0.8, 1.2, size=2)))
    truth = _perturbed(gifu, factors)
    res = calibrate(gifu, _held_targets(truth), paths)
    assert res.success
    for p in paths:
        assert res.parameters[p] == pytest.approx(get_value(truth, p), rel=5e-3)


def test_one_frequency_cannot_pin_two_parameters(gifu):
    factors = {"joints[1].link.section.height": 1.04, "joints[2].link.payload.mass": 0.9}
    targets = _held_targets(_perturbed(gifu, factors))
    targets[0]["frequencies_hz"] = targets[0]["frequencies_hz"][:1]
    res = calibrate(gifu, targets, list(factors))
    assert not res.identifiable and not res.success
    assert math.isinf(res.condition_number)
    assert any("cannot pin the parameters down" in w for w in res.warnings)
    assert json.loads(dumps(res.to_dict()))["condition_number"] is None  # strict JSON: null


def test_parameters_that_enter_as_a_product_are_reported():
    # the reflected rotor inertia J_rotor n^2 is all the joint sees: any J_rotor n^2 fits
    desc = with_values(load_robot(DMA), {"joints[0].hub.inertia[2]": 0.0,
                                         "joints[0].motor.rotor_inertia": 1e-4,
                                         "joints[0].motor.gear_ratio": 4.0})
    res = calibrate(desc, DMA_TARGETS, "joints[0].motor.rotor_inertia,"
                                       "joints[0].motor.gear_ratio")
    assert res.condition_number > 1e6 and not res.identifiable and not res.success
    # the undetermined direction is ln J_rotor - 2 ln n (J_rotor n^2 fixed): (2, -1)/sqrt 5
    w = np.array(list(res.weakest.values()))
    assert abs(w @ np.array([2.0, -1.0]) / math.sqrt(5)) == pytest.approx(1.0, abs=1e-4)
    jr = res.parameters["joints[0].motor.rotor_inertia"]
    n = res.parameters["joints[0].motor.gear_ratio"]
    hub_only = calibrate(DMA, DMA_TARGETS, "joints[0].hub.inertia[2]")
    assert jr * n**2 == pytest.approx(hub_only.parameters["joints[0].hub.inertia[2]"], rel=1e-5)


def test_servo_gains_from_the_operated_loop_need_its_damping(gifu):
    """The velocity-loop gains move the operated arm's frequencies less than its damping
    (the servo + arm modes' damping comes from Kv): with damping targets they are
    recovered, and pinned down several times tighter than by the frequencies alone."""
    factors = {"joints[1].motor.velocity_gain": 1.3, "joints[2].motor.velocity_gain": 0.8}
    truth = _perturbed(gifu, factors)
    cond = {"name": "op", "tip": [0.0, 0.8, 0.5], "loop": "operated", "kp": 3.0,
            "band_hz": [1.0, 25.0], "frequencies_hz": [1.0] * 4, "damping": [1.0] * 4}
    comp = model_targets(truth, [cond])
    measured = {**cond,
                "frequencies_hz": [t.model for t in comp.targets if t.kind == "frequency"],
                "damping": [t.model for t in comp.targets if t.kind == "damping"]}
    res = calibrate(gifu, [measured], list(factors))
    assert res.success
    for p in factors:
        assert res.parameters[p] == pytest.approx(get_value(truth, p), rel=5e-3)
    freq_only = calibrate(gifu, [{**measured, "damping": []}], list(factors))
    assert freq_only.condition_number <= 1e3
    for p in factors:
        assert freq_only.uncertainty[p] > 3 * res.uncertainty[p]


def test_tip_mass_from_the_static_sag(gifu):
    truth = _perturbed(gifu, {"joints[2].link.payload.mass": 1.25})
    cond = {"tip": [0.0, 0.8, 0.5], "loop": "held", "static_tip_deflection_m": 1.0}
    sag = model_targets(truth, [cond]).targets[0].model
    res = calibrate(gifu, [{**cond, "static_tip_deflection_m": sag}],
                    "joints[2].link.payload.mass")
    assert res.success and res.targets[0].kind == "static_tip_deflection"
    assert res.parameters["joints[2].link.payload.mass"] == pytest.approx(
        get_value(truth, "joints[2].link.payload.mass"), rel=5e-3)


# ---------------------------------------------------------------------- DMA link example
def _exact_hub_fit():
    """Independent fit: least squares on the exact pinned-link frequencies (flexarm.link)."""
    from scipy.optimize import least_squares

    from flexarm.link import LinkParameters, link_modes

    f_meas = np.array([14.4, 34.2, 69.3])

    def r(p):
        m = link_modes(LinkParameters(length=0.655, rho=0.7733, EI=6.22, J0=math.exp(p[0])), 3)
        return m.freq_hz / f_meas - 1

    s = least_squares(r, [math.log(1e-3)], xtol=1e-14, ftol=1e-14)
    return math.exp(s.x[0]), r(s.x)


def test_dma_link_hub_inertia_matches_the_exact_link_model():
    res = calibrate(DMA, DMA_TARGETS, "joints[0].hub.inertia[2]")
    J0_exact, r_exact = _exact_hub_fit()
    J0 = res.parameters["joints[0].hub.inertia[2]"]
    # 5 assumed (clamped-mass) modes against the exact characteristic roots
    assert J0 == pytest.approx(J0_exact, rel=2e-4)
    assert np.allclose([t.residual for t in res.targets], r_exact, atol=2e-5)
    assert res.converged and res.identifiable and not res.at_bounds


def test_dma_link_does_not_reach_the_lectures_1_percent():
    """The lecture claims its model matches 14.4 / 34.2 / 69.3 Hz within 1 %. A pinned link
    with hub inertia J0 (least squares over the three) reaches -1.23 / +0.58 / +0.16 %:
    f1 misses the 1 % tolerance, so the calibration is not a success."""
    res = calibrate(DMA, DMA_TARGETS, "joints[0].hub.inertia[2]")
    assert res.parameters["joints[0].hub.inertia[2]"] == pytest.approx(1.886e-3, abs=1e-6)
    resid = [100 * t.residual for t in res.targets]
    assert resid == pytest.approx([-1.23, 0.58, 0.16], abs=0.01)
    assert [t.within_tolerance for t in res.targets] == [False, True, True]
    assert not res.targets_met and not res.success
    assert any(w.startswith("dma.f1:") and "outside its 1 % tolerance" in w
               for w in res.warnings)


def test_dma_link_a_tip_mass_does_not_help():
    res = calibrate(DMA, DMA_TARGETS, "joints[0].hub.inertia[2],joints[0].link.payload.mass=0:0.1")
    hub_only = calibrate(DMA, DMA_TARGETS, "joints[0].hub.inertia[2]")
    assert res.at_bounds == ("joints[0].link.payload.mass",)
    assert res.parameters["joints[0].link.payload.mass"] < 1e-8
    assert res.cost == pytest.approx(hub_only.cost, rel=1e-6)
    assert not res.success and any("lower bound" in w for w in res.warnings)


def test_dma_link_best_worst_case_with_hub_inertia_alone_is_just_over_1_percent():
    """Not even the J0 that minimises the largest of the three errors (instead of their
    squares) brings all three within 1 %: the best worst case is 1.01 % (exact link)."""
    from scipy.optimize import minimize_scalar

    from flexarm.link import LinkParameters, link_modes

    f_meas = np.array([14.4, 34.2, 69.3])

    def worst(log_j0):
        m = link_modes(LinkParameters(length=0.655, rho=0.7733, EI=6.22, J0=math.exp(log_j0)), 3)
        return float(np.max(np.abs(m.freq_hz / f_meas - 1)))

    best = minimize_scalar(worst, bounds=(math.log(1e-3), math.log(3e-3)), method="bounded",
                           options={"xatol": 1e-10})
    assert 100 * best.fun == pytest.approx(1.01, abs=0.005)
    assert math.exp(best.x) == pytest.approx(1.854e-3, abs=1e-6)


def test_dma_link_boundary_condition_a_clamped_hub_cannot_match():
    """Held (clamped) joint: the hub inertia does not enter the link's modes (3.70, 23.2,
    64.9 Hz whatever J0): the targets cannot determine it and the frequencies miss by far;
    the pinned hub (loop: free) is the boundary condition that matches."""
    held = [{"name": "dma", "pose": [0.0], "loop": "held",
             "frequencies_hz": [14.4, 34.2, 69.3]}]
    res = calibrate(DMA, held, "joints[0].hub.inertia[2]")
    assert not res.identifiable and not res.success
    assert [t.model for t in res.targets] == pytest.approx([3.699, 23.18, 64.91], rel=1e-3)
    free = calibrate(DMA, DMA_TARGETS, "joints[0].hub.inertia[2]")
    assert free.cost < 1e-2 * res.cost


# ---------------------------------------------------------------------- the model side
def test_free_loop_dma_modes_converge_to_the_exact_link():
    from flexarm.link import LinkParameters, link_modes

    J0 = 1.9e-3
    exact = link_modes(LinkParameters(length=0.655, rho=0.7733, EI=6.22, J0=J0), 3).freq_hz
    errors = []
    for n in (3, 5, 8):
        desc = with_values(load_robot(DMA), {"joints[0].hub.inertia[2]": J0})
        desc = desc.model_copy(update={"joints": [desc.joints[0].model_copy(update={
            "link": desc.joints[0].link.model_copy(update={
                "modes": desc.joints[0].link.modes.model_copy(update={"in_plane": n})})})]})
        comp = model_targets(desc, DMA_TARGETS)
        f = np.array([t.model for t in comp.targets])
        errors.append(np.max(np.abs(f / exact - 1)))
        assert np.all(f >= exact * (1 - 1e-12))  # Rayleigh-Ritz: assumed modes bound above
        # the rigid-body mode at 0 Hz is below the band: model mode 1 is the first bending
        assert [p.model_mode for p in comp.pairing] == [0, 1, 2]
    assert errors[0] > errors[1] > errors[2] and errors[2] < 2e-6


def test_held_loop_and_sag_are_what_flexarm_modes_reports(gifu):
    model = load_model(gifu)
    theta = circle_centre_pose(model)
    ref = modal_analysis(model, theta)
    comp = model_targets(gifu, [{"tip": [0.0, 0.8, 0.5], "loop": "held",
                                 "frequencies_hz": [1.0, None, 1.0],
                                 "static_tip_deflection_m": 0.01}])
    vals = {t.name: t.model for t in comp.targets}
    assert vals["condition1.f1"] == pytest.approx(ref.frequencies_hz[0], rel=1e-9)
    assert "condition1.f2" not in vals  # null skips mode 2 ...
    assert vals["condition1.f3"] == pytest.approx(ref.frequencies_hz[2], rel=1e-9)  # ... in order
    assert vals["condition1.static_tip_deflection"] == pytest.approx(
        static_tip_deflection(model, theta), rel=1e-9)


def test_operated_loop_poles_match_python_control(gifu):
    model = load_model(gifu)
    theta = circle_centre_pose(model)
    lin = model.linearize(theta, outputs=("joints",))
    cl = control.feedback(lin, 3.0 * np.eye(3))
    lam = cl.poles()
    lam = lam[lam.imag > 1e-6]
    f_ref = np.sort(np.abs(lam)) / (2 * np.pi)
    comp = model_targets(gifu, [{"pose": theta.tolist(), "loop": "operated", "kp": 3.0,
                                 "frequencies_hz": [1.0] * 4}])
    assert np.allclose(comp.modes["condition1"].frequencies_hz, f_ref, rtol=1e-8)
    # sampled at 100 Hz with a zero-order hold: control.c2d, unit feedback in discrete time
    T = 0.01
    cld = control.feedback(control.c2d(lin, T, "zoh"), 3.0 * np.eye(3))
    z = cld.poles()
    s = np.log(z[(np.abs(np.angle(z)) < np.pi - 1e-9) & (z.imag > 1e-9)].astype(complex)) / T
    comp_d = model_targets(gifu, [{"pose": theta.tolist(), "loop": "operated", "kp": 3.0,
                                   "sample_period": T, "frequencies_hz": [1.0] * 2}])
    fd = comp_d.modes["condition1"].frequencies_hz
    assert np.allclose(fd, np.sort(np.abs(s)) / (2 * np.pi), rtol=1e-7)
    # the 3 Hz modes move by less than 1 % through the 100 Hz sampling, but do move
    assert 0 < abs(fd[1] / comp.modes["condition1"].frequencies_hz[1] - 1) < 0.01


def test_mac_pairing_finds_shuffled_modes(gifu):
    model = load_model(gifu)
    theta = circle_centre_pose(model)
    ref = modal_analysis(model, theta)
    C = model.linearize(theta, outputs=("strain",)).C[:, : model.nq]
    shapes = (C @ ref.shapes)[:, [2, 0, 1]]  # modes 3, 1, 2 of the model, in that order
    cond = {"pose": theta.tolist(), "loop": "held",
            "frequencies_hz": [float(ref.frequencies_hz[k]) for k in (2, 0, 1)],
            "shapes": {"outputs": ["strain"], "modes": (-2.0 * shapes).T.tolist()}}
    comp = model_targets(gifu, [cond])
    assert [p.model_mode for p in comp.pairing] == [2, 0, 1]
    assert all(p.mac == pytest.approx(1.0, abs=1e-9) for p in comp.pairing)
    assert np.allclose(comp.residuals, 0.0, atol=1e-12)
    by_order = model_targets(gifu, [{**cond, "pairing": "order"}])
    assert [p.model_mode for p in by_order.pairing] == [0, 1, 2]
    assert by_order.pairing[0].mac < 0.9 and abs(by_order.residuals[0]) > 0.1


def test_mac_is_scale_and_sign_free():
    a = np.array([1.0, -2.0, 0.5])
    assert mac(a, -3 * a) == pytest.approx(1.0)
    assert mac(a, 1j * a) == pytest.approx(1.0)
    assert mac([1.0, 0.0], [0.0, 1.0]) == 0.0


def test_too_many_measured_modes_for_the_band_is_an_error(gifu):
    model = load_model(gifu)
    f = modal_analysis(model, model.description.home).frequencies_hz
    in_band = int(np.sum((f >= 1.0) & (f <= 8.0)))
    measured = [2.0 + k for k in range(in_band + 1)]    # one more than the band holds
    with pytest.raises(FlexarmError, match="fewer modes in the condition's band"):
        calibrate(gifu, [{"loop": "held", "band_hz": [1.0, 8.0],
                          "frequencies_hz": measured}], "joints[2].link.payload.mass")


def test_free_parameter_scaling_and_bounds(gifu):
    h, m, cw = parse_free("joints[1].link.section.height,joints[2].link.payload.mass=0:2,"
                          "joints[1].counterweight.mass=1:", gifu)
    assert (h.scale, h.lower, h.upper) == ("log", pytest.approx(2e-5), pytest.approx(20.0))
    assert (m.scale, m.unit, m.lower, m.upper) == (
        "linear", get_value(gifu, "joints[2].link.payload.mass"), 0.0, 2.0)
    assert (cw.scale, cw.lower, cw.upper) == ("log", 1.0, pytest.approx(3000.0))
    assert h.physical(h.scaled(0.0213)) == pytest.approx(0.0213)
    zero = parse_free({"joints[0].hub.mass": (0.0, 0.5)}, gifu)[0]
    assert (zero.scale, zero.unit) == ("linear", 0.5)
