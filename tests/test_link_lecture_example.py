"""The lecture's numerical example reproduced to every printed digit.

Lecture seed, "A numerical example": J0 = 0.002, ℓ = 1, ρ = 0.5, EI = 1, five modes.
"""

import numpy as np
import pytest

from flexarm.link import LinkParameters, link_modes

OMEGA2 = [421.585, 3122.603, 10273.194, 31562.286, 82049.350]
DPHI0 = [7.8259, 14.6803, 12.1284, 6.4761, 3.7648]
PHIL = [-2.6954, 2.3268, -2.4970, 2.7380, -2.7982]
F_HZ = [3.2678, 8.8936, 16.1314, 28.2751]


@pytest.fixture(scope="module")
def modes():
    return link_modes(LinkParameters(length=1.0, rho=0.5, EI=1.0, J0=0.002), 5)


def test_squared_frequencies_to_printed_digits(modes):
    # the lecture truncates Ω² to three decimals (82049.3509 is printed 82049.350)
    diff = modes.omega**2 - np.array(OMEGA2)
    assert np.all(diff >= 0.0) and np.all(diff < 0.001)


def test_mode_slopes_at_joint_to_printed_digits(modes):
    np.testing.assert_allclose(modes.dphi0, DPHI0, atol=0.00005 + 1e-9, rtol=0)


def test_tip_deflections_to_printed_digits_with_alternating_signs(modes):
    np.testing.assert_allclose(modes.phiL, PHIL, atol=0.00005 + 1e-9, rtol=0)
    assert np.all(np.sign(modes.phiL[:-1]) != np.sign(modes.phiL[1:]))


def test_frequencies_in_hz(modes):
    # the lecture truncates f_1 = 3.26785... to 3.2678; the others are rounded
    assert abs(modes.freq_hz[0] - 3.26785) < 1e-5
    np.testing.assert_allclose(modes.freq_hz[1:4], F_HZ[1:], atol=0.00005 + 1e-9, rtol=0)


def test_angular_frequencies_of_pole_zero_slides(modes):
    # "ω1 = 20.5325, ω2 = 55.8801, ω3 = 101.3565 [rad/s]" (the last two differ from
    # sqrt of the printed Ω² in the fifth digit; both agree with ours to 1e-5 relative)
    np.testing.assert_allclose(modes.omega[:3], [20.5325, 55.8801, 101.3565], rtol=1e-5)


def test_total_inertia(modes):
    assert modes.J == pytest.approx(0.002 + 0.5 / 3.0)
