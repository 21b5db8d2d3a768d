"""Torsion modes: exact shaft frequencies, energy conservation, shear strain."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flexarm.dynamics import load_model
from flexarm.dynamics.build import torsion_modes
from flexarm.robot import load_robot, parse_robot
from flexarm.sim.simulator import ArmSimulator

L, RHOIP, GJ, JT = 0.5, 2e-4, 5.0, 1e-4


def _shaft(n: int):
    desc = {"gravity": False, "actuator": "torque", "joints": [{
        "dh": {"alpha": 0.0}, "hub": {"inertia": [0.0, 0.0, 0.01]},
        "link": {"length": L,
                 "section": {"shape": "raw", "rhoA": 1.0, "EI_in": 1.0, "EI_out": 1.0, "GJ": GJ,
                             "rhoIp": RHOIP, "r_tors": 0.01},
                 "modes": {"in_plane": 0, "out_of_plane": 0, "torsion": n},
                 "payload": {"inertia": [JT, 0.0, 0.0]}}}]}
    return load_model(parse_robot(desc))


def test_torsion_modes_solve_the_characteristic_equation():
    tm = torsion_modes(L, RHOIP, GJ, JT, 4)
    z = tm.beta * L
    assert np.allclose(np.cos(z), JT / (RHOIP * L) * z * np.sin(z), atol=1e-12)
    free = torsion_modes(L, RHOIP, GJ, 0.0, 2)
    assert free.freq_hz[0] == pytest.approx(math.sqrt(GJ / RHOIP) / (4 * L) , rel=1e-12)


def test_held_shaft_frequencies_are_exact():
    m = _shaft(3)
    f = m.modal_analysis([0.0], joints="held").frequencies_hz
    assert np.allclose(f, torsion_modes(L, RHOIP, GJ, JT, 3).freq_hz, rtol=1e-9)


def test_twist_gives_shear_strain_and_rotates_the_tip():
    m = _shaft(2)
    q = m.join([0.0], [1e-3, 0.0])
    s = m.root_strains(q)
    tm = m.built.links[0].modes_tors
    assert s[0, 2] == pytest.approx(0.01 * tm.phi(0.0, 1)[0, 0] * 1e-3)
    assert s[0, 0] == 0 and s[0, 1] == 0
    _, R = m.tip_frame(q)
    assert math.atan2(R[2, 1], R[1, 1]) == pytest.approx(tm.phiL[0] * 1e-3, rel=1e-9)


def test_energy_conserved_with_torsion_and_bending_under_gravity():
    d = load_robot("gifu-3dof").model_dump()
    for j in d["joints"]:
        if j.get("link"):
            j["link"]["damping"] = 0.0
            j["link"]["modes"] = {"in_plane": 1, "out_of_plane": 1, "torsion": 1}
    m = load_model(parse_robot(d), actuator="torque")
    q0 = m.equilibrium([0.3, 0.4, 0.9])
    qd0 = np.zeros(m.nq)
    qd0[:3] = (0.5, -0.3, 0.6)
    sim = ArmSimulator(m, integrator="dopri5", rtol=1e-10, atol=1e-12)
    sim.reset(np.concatenate([q0, qd0]))
    E0 = m.energy(q0, qd0)["total"]
    log = sim.run(np.zeros((50, 3)), 0.01)
    x = sim.state
    assert abs(m.energy(x[: m.nq], x[m.nq :])["total"] - E0) < 1e-8 * abs(E0)
    assert np.max(np.abs(log.strain[:, :, 2])) > 0  # the links twisted
