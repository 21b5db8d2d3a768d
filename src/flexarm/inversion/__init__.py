"""Inverse systems and feedforward for flexible arms.

- Silverman's structure algorithm and the filtered inverse (paper seed, section 5):
  :mod:`~flexarm.inversion.silverman`, :mod:`~flexarm.inversion.filtered`, and the
  identified model -> filtered inverse pipeline with its pole-zero check
  (:mod:`~flexarm.inversion.design`).
- Stable (non-causal) inversion in the time domain, inversion in the frequency domain,
  output regulation and rest-to-rest motion by flat outputs (lecture seed, end-effector
  tracking and rest-to-rest sections): :mod:`~flexarm.inversion.stable_inversion`,
  :mod:`~flexarm.inversion.frequency` (and its multi-link iterations,
  :mod:`~flexarm.inversion.frequency_multilink` with the inertia frozen and
  :mod:`~flexarm.inversion.frequency_newton` re-linearised along the trajectory),
  :mod:`~flexarm.inversion.output_regulation` (its
  controller: :class:`flexarm.control.RegulatorController`),
  :mod:`~flexarm.inversion.flat` (single link), :mod:`~flexarm.inversion.flat_two_link`.

The rest-to-rest profiles these take are in :mod:`flexarm.trajectory.rest_to_rest`; linear
simulation and the Schur/Sylvester split in :mod:`flexarm.lti`.
"""

from flexarm.inversion.filtered import (
    FilteredInverse,
    InverseStepper,
    filtered_inverse,
    interval_mean,
    lowpass_filter,
)
from flexarm.inversion.flat import (
    RestToRestPlan,
    flat_output_coefficients,
    plan_rest_to_rest,
    simulate_rest_to_rest,
)
from flexarm.inversion.flat_two_link import ForearmRestToRest, plan_forearm_rest_to_rest
from flexarm.inversion.frequency import frequency_inversion
from flexarm.inversion.frequency_multilink import multilink_frequency_inversion
from flexarm.inversion.frequency_newton import multilink_newton_inversion
from flexarm.inversion.output_regulation import (
    Exosystem,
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
    stable_inversion,
)

__all__ = [
    "Exosystem",
    "FilteredInverse",
    "ForearmRestToRest",
    "InverseStepper",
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
    "interval_mean",
    "invariant_zeros",
    "lowpass_filter",
    "multilink_frequency_inversion",
    "multilink_newton_inversion",
    "normal_form",
    "plan_forearm_rest_to_rest",
    "plan_rest_to_rest",
    "regulator_gain",
    "relative_degrees",
    "silverman_inverse",
    "simulate_rest_to_rest",
    "solve_regulator_equations",
    "stable_inversion",
]
