"""Inverse systems and feedforward for flexible arms.

- Silverman's structure algorithm and the filtered inverse (paper seed, section 5):
  :mod:`~flexarm.inversion.silverman`, :mod:`~flexarm.inversion.filtered`.
- Stable (non-causal) inversion in the time domain, inversion in the frequency domain,
  output regulation and rest-to-rest motion by flat outputs (lecture seed, end-effector
  tracking and rest-to-rest sections): :mod:`~flexarm.inversion.stable_inversion`,
  :mod:`~flexarm.inversion.frequency`, :mod:`~flexarm.inversion.output_regulation`,
  :mod:`~flexarm.inversion.flat`.
"""

from flexarm.inversion.filtered import (
    FilteredInverse,
    InverseStepper,
    filtered_inverse,
    lowpass_filter,
)
from flexarm.inversion.flat import (
    ClampedJointPD,
    ForearmArm,
    RestToRestPlan,
    flat_output_coefficients,
    plan_forearm_rest_to_rest,
    plan_rest_to_rest,
    simulate_rest_to_rest,
)
from flexarm.inversion.frequency import frequency_inversion, multilink_frequency_inversion
from flexarm.inversion.output_regulation import (
    Exosystem,
    RegulatorController,
    exo_exponential,
    exo_polynomial,
    exo_ramp,
    exo_sinusoid,
    exo_step,
    regulator_gain,
    solve_regulator_equations,
)
from flexarm.inversion.silverman import (
    SilvermanInverse,
    closest_minimum_phase,
    invariant_zeros,
    relative_degrees,
    silverman_inverse,
)
from flexarm.inversion.stable_inversion import (
    StableInversionResult,
    causal_inversion,
    exponential_trajectory,
    normal_form,
    rest_to_rest_trajectory,
    stable_inversion,
)

__all__ = [
    "ClampedJointPD",
    "Exosystem",
    "FilteredInverse",
    "ForearmArm",
    "InverseStepper",
    "RegulatorController",
    "RestToRestPlan",
    "SilvermanInverse",
    "StableInversionResult",
    "causal_inversion",
    "closest_minimum_phase",
    "exo_exponential",
    "exo_polynomial",
    "exo_ramp",
    "exo_sinusoid",
    "exo_step",
    "exponential_trajectory",
    "filtered_inverse",
    "flat_output_coefficients",
    "frequency_inversion",
    "invariant_zeros",
    "lowpass_filter",
    "multilink_frequency_inversion",
    "normal_form",
    "plan_forearm_rest_to_rest",
    "plan_rest_to_rest",
    "regulator_gain",
    "relative_degrees",
    "rest_to_rest_trajectory",
    "silverman_inverse",
    "simulate_rest_to_rest",
    "solve_regulator_equations",
    "stable_inversion",
]
