"""The building blocks of the lecture experiment's new items, each against an independent
computation (flexarm.experiments.lecture_zeros, lecture_dma, lecture_gravity,
lecture_sim)."""

from pathlib import Path

import numpy as np
import pytest

from flexarm.dynamics import load_model
from flexarm.errors import FlexarmError
from flexarm.experiments import lecture_dma as dma
from flexarm.experiments import lecture_gravity as grav
from flexarm.experiments.lecture_sim import simulate_law
from flexarm.experiments.lecture_zeros import LINK, zero_locus
from flexarm.link import interlacing, link_modes, output_row, transfer_zeros
from flexarm.robot import load_robot, parse_robot
from flexarm.sim.simulator import ArmSimulator

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.mark.parametrize("n", [1, 3, 6])
def test_zero_locus_matches_the_transfer_function_zeros(n):
    m = link_modes(LINK, n)
    xs = [0.2, 0.55, 0.9, 1.0]
    u = zero_locus(m, xs)
    for x, row in zip(xs, u):
        z2 = np.sort_complex(transfer_zeros(m, x) ** 2)  # each u = s^2 twice (s and -s)
        mine = np.repeat(row[np.isfinite(row)], 2)
        assert mine.size == z2.size
        dist = np.abs(mine[:, None] - z2[None, :])
        tol = 1e-7 * np.max(np.abs(z2))
        assert np.all(dist.min(axis=1) < tol) and np.all(dist.min(axis=0) < tol)


def test_interlacing_holds_for_the_clamped_joint_not_the_tip():
    for n in (1, 4, 8):
        m = link_modes(LINK, n)
        ok, z, w = interlacing(m)
        assert ok and z.size == n and np.all(z < w) and np.all(z[1:] > w[:-1])
        assert not interlacing(m, "tip")[0]
    # a point past the first escape point has lost a pair to the real axis
    assert not interlacing(link_modes(LINK, 3), 0.5)[0]


def test_centre_of_mass_output_row_and_error_message():
    m = link_modes(LINK, 3)
    assert np.array_equal(output_row(m, "com"), [1.0, 0.0, 0.0, 0.0])
    with pytest.raises(FlexarmError, match="'com'"):
        output_row(m, "hub")


def test_dma_data_are_the_examples():
    from flexarm.calibrate.targets import load_targets

    assert parse_robot(dma.DMA_LINK).model_dump() == load_robot(
        EXAMPLES / "dma_link.yaml").model_dump()
    file_targets = load_targets(EXAMPLES / "dma_link_targets.yaml")
    code_targets = load_targets(dma.DMA_TARGETS)
    assert file_targets == code_targets


def test_dma_tip_mass_is_recovered_when_the_data_carry_one():
    """The hub + tip-mass calibration of the DMA link ends at a tip mass of 0: not the
    solver stuck at the bound it starts on, since the same start recovers a 20 g tip mass
    from the exact link's frequencies with that mass."""
    from flexarm.calibrate import calibrate

    f = dma._exact_hz(1.9e-3, 0.02)
    targets = [{**dma.DMA_TARGETS[0], "frequencies_hz": [float(v) for v in f]}]
    res = calibrate(parse_robot(dma.DMA_LINK), targets,
                    [dma.HUB, f"{dma.TIP_MASS}=0:0.1"])
    assert res.parameters[dma.TIP_MASS] == pytest.approx(0.02, rel=1e-3)
    assert res.parameters[dma.HUB] == pytest.approx(1.9e-3, rel=1e-3)
    assert not res.at_bounds


def test_lecture_arm_keeps_the_frequencies_and_reaches_alpha_17():
    desc, scale = grav.lecture_arm()
    model = load_model(desc)
    assert grav.lecture_alpha(model) == pytest.approx(17.0, abs=0.01)
    assert 0.3 < scale < 1.0
    preset = load_model("planar-2link")
    assert np.allclose(np.diag(model.stiffness), np.diag(preset.stiffness), rtol=1e-9)
    assert grav.lecture_alpha(preset) > 18.0


def test_closed_loop_equilibria_unique_above_alpha_several_below():
    desc, _ = grav.lecture_arm()
    model = load_model(desc)
    th_d = np.radians([-45.0, 0.0])
    above = grav.closed_loop_equilibria(model, th_d, 18.0)
    assert len(above) == 1 and np.allclose(above[0], th_d, atol=1e-8)
    below = grav.closed_loop_equilibria(model, th_d, 1.7)
    assert len(below) == 3
    # each is an equilibrium of the arm with its static deflection
    for th in below:
        q = model.join(th, model.static_deflection(th))
        reg_g = model.gravity_forces(model.join(th_d, model.static_deflection(th_d)))[:2]
        assert np.allclose(1.7 * (th_d - th) + reg_g, model.gravity_forces(q)[:2], atol=1e-7)


def test_sampled_spectral_radius_against_the_sampled_loop_verdicts():
    """The preset's loop at 1 ms converges (tests/test_control_lecture.py runs it); the
    lecture arm's lighter hub does not at 1 ms, and does at 0.1 ms."""
    th_d = np.radians([-45.0, 0.0])
    preset = load_model("planar-2link")
    assert grav.sampled_spectral_radius(preset, th_d, grav.KP, grav.KD, 1e-3) < 1.0
    desc, _ = grav.lecture_arm()
    arm = load_model(desc)
    assert grav.sampled_spectral_radius(arm, th_d, grav.KP, grav.KD, 1e-3) > 1.0
    assert grav.sampled_spectral_radius(arm, th_d, grav.KP, grav.KD, 1e-4) < 1.0


def test_simulate_law_agrees_with_the_simulator_and_conserves_energy():
    d = load_robot("planar-2link-horizontal").model_dump()
    for j in d["joints"]:
        j["link"]["damping"] = 0.0
    model = load_model(parse_robot(d))
    x0 = np.r_[0.1, -0.2, np.zeros(model.n_modes), 0.5, -0.4, np.zeros(model.n_modes)]
    run = simulate_law(model, lambda t, q, qd: np.zeros(2), x0, 2.0, n_out=3, rtol=1e-10,
                       atol=1e-12)
    E = [model.energy(run.q[:, k], run.qd[:, k])["total"] for k in range(3)]
    assert np.max(np.abs(np.diff(E))) < 1e-7 * abs(E[0])
    sim = ArmSimulator(model, integrator="dopri5", rtol=1e-10, atol=1e-12)
    sim.reset(x0)
    sim.run(np.zeros((200, 2)), 0.01)
    assert np.allclose(sim.state, np.r_[run.q[:, -1], run.qd[:, -1]], atol=1e-6)
