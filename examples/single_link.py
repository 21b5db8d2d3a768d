"""The lecture's single flexible link: exact modes, zeros and figures.

Run: python examples/single_link.py [OUT_DIR]
"""

import sys

from flexarm.link import (
    LinkParameters,
    link_modes,
    transfer_function,
    transfer_zeros,
    zero_crossings,
)
from flexarm.link.plots import plot_all


def main(out: str = "out/examples/single_link") -> None:
    p = LinkParameters(length=1.0, rho=0.5, EI=1.0, J0=0.002)  # lecture, 'A numerical example'
    m = link_modes(p, n=5)
    print("omega^2 =", m.omega**2)
    print("phi'(0) =", m.dphi0)
    print("P_t(s)  =", transfer_function(m, "tip"))
    print("tip zeros [rad/s]:", transfer_zeros(m, "tip"))
    print("zero pairs escape to infinity at x =", zero_crossings(m), "m")
    print("figures:", plot_all(m, out))


if __name__ == "__main__":
    main(*sys.argv[1:])
