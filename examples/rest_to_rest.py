"""Rest-to-rest motion of the single link by its flat output (lecture, 'Rest-to-rest motion').

Run: python examples/rest_to_rest.py
"""

import numpy as np

from flexarm.inversion import plan_rest_to_rest, simulate_rest_to_rest
from flexarm.link import LinkParameters, link_modes


def main() -> None:
    m = link_modes(LinkParameters(length=1.0, rho=0.5, EI=1.0, J0=0.002), n=3)
    plan = plan_rest_to_rest(m, theta0=0.0, thetaf=np.pi / 2, T=2.0)  # 90 degrees in 2 s
    check = simulate_rest_to_rest(m, plan)
    print("flat-output coefficients c:", plan.c)
    print("joint error at T [rad]:", check.theta_error)
    print("residual vibration after T:", check.residual)
    more = link_modes(m.params, n=6)  # the same torque on a model with more modes
    print("residual with 6 modes:", simulate_rest_to_rest(more, plan).residual)


if __name__ == "__main__":
    main()
