"""A single link with a hub built through the multi-link code against flexarm.link's exact
modes (lecture seed: characteristic equation with hub J0, payload m_p, J_p)."""

from __future__ import annotations

import numpy as np
import pytest

from flexarm.dynamics import load_model
from flexarm.link import LinkParameters, link_modes
from flexarm.robot import parse_robot

L, RHO, EI, J0, MP, JP = 1.0, 0.5, 1.0, 0.002, 0.05, 0.001


def _single(n_modes: int):
    desc = {
        "gravity": False,
        "actuator": "torque",
        "joints": [{
            "dh": {"alpha": 0.0},
            "hub": {"mass": 0.0, "inertia": [0.0, 0.0, J0]},
            "link": {"length": L, "section": {"shape": "raw", "rhoA": RHO, "EI_in": EI,
                                              "EI_out": EI},
                     "modes": {"in_plane": n_modes, "out_of_plane": 0},
                     "payload": {"mass": MP, "inertia": [0.0, 0.0, JP]}},
        }],
    }
    return load_model(parse_robot(desc))


def _flexible_freqs(n_modes: int) -> np.ndarray:
    m = _single(n_modes)
    r = m.modal_analysis([0.0], joints="free")
    f = r.frequencies_hz
    return f[f > 1e-6]


@pytest.fixture(scope="module")
def exact():
    return link_modes(LinkParameters(length=L, rho=RHO, EI=EI, J0=J0, mp=MP, Jp=JP), 5).freq_hz


def test_matches_exact_pinned_hub_modes(exact):
    f = _flexible_freqs(8)
    assert f.size == 8
    assert np.allclose(f[:3], exact[:3], rtol=5e-3)


def test_converges_monotonically_from_above(exact):
    prev = None
    for n in (3, 4, 5, 6, 8):
        f = _flexible_freqs(n)[:3]
        assert np.all(f >= exact[:3] * (1 - 1e-9))  # Rayleigh-Ritz upper bounds
        if prev is not None:
            assert np.all(f <= prev * (1 + 1e-9))
        prev = f


def test_rigid_body_mode_at_zero():
    r = _single(3).modal_analysis([0.0], joints="free")
    assert r.frequencies_hz[0] == pytest.approx(0.0, abs=1e-6)
