"""Inverse systems: Silverman's structure algorithm and the filtered inverse (seed 000, §5).

Other inversion methods (stable inversion, frequency-domain inversion, output regulation,
flat outputs; seed 002) live in their own modules of this package.
"""

from flexarm.inversion.filtered import (
    FilteredInverse,
    InverseStepper,
    filtered_inverse,
    lowpass_filter,
)
from flexarm.inversion.silverman import (
    SilvermanInverse,
    closest_minimum_phase,
    invariant_zeros,
    relative_degrees,
    silverman_inverse,
)

__all__ = [
    "FilteredInverse",
    "InverseStepper",
    "SilvermanInverse",
    "closest_minimum_phase",
    "filtered_inverse",
    "invariant_zeros",
    "lowpass_filter",
    "relative_degrees",
    "silverman_inverse",
]
