"""The exact Euler–Bernoulli flexible link (lecture seed, "Dynamic modeling: single flexible link").

>>> from flexarm.link import LinkParameters, link_modes
>>> m = link_modes(LinkParameters(length=1.0, rho=0.5, EI=1.0, J0=0.002), n=5)
>>> round(float(m.omega[0] ** 2), 3)
421.585
"""

from flexarm.link.characteristic import (
    boundary_matrix,
    characteristic_function,
    characteristic_roots,
    lecture_characteristic,
)
from flexarm.link.modes import LinkModes, link_modes
from flexarm.link.parameters import LinkParameters
from flexarm.link.transfer import (
    clamped_model,
    interlacing,
    modal_model,
    output_row,
    state_space,
    transfer_function,
    transfer_zeros,
    zero_crossings,
    zero_free_point,
)

__all__ = [
    "LinkModes",
    "LinkParameters",
    "boundary_matrix",
    "characteristic_function",
    "characteristic_roots",
    "clamped_model",
    "interlacing",
    "lecture_characteristic",
    "link_modes",
    "modal_model",
    "output_row",
    "state_space",
    "transfer_function",
    "transfer_zeros",
    "zero_crossings",
    "zero_free_point",
]
