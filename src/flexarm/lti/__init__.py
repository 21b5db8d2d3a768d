"""Linear time-invariant systems: the state-space helpers every other folder shares.

- :mod:`~flexarm.lti.statespace` — matrices of a system (``control.StateSpace``,
  ``TransferFunction``, a tuple or an object with ``to_statespace()``), the checks the
  inversion algorithms need, steady states, frequency responses, second-order mechanical
  models in state-space form.
- :mod:`~flexarm.lti.dichotomy` — the ordered real Schur form and Sylvester equation that
  split a system into its stable and antistable parts.
- :mod:`~flexarm.lti.simulate` — the one way to simulate a linear model: exact
  cubic-Hermite stepping, the bounded (non-causal) response of a system with unstable
  poles, and the response of a discrete model started in its steady state.
"""

from flexarm.lti.dichotomy import SchurSplit, schur_split
from flexarm.lti.simulate import (
    bounded_response,
    discrete_response,
    propagate_cubic,
    simulate_exact,
    uniform_step,
)
from flexarm.lti.statespace import (
    StateMatrices,
    abcd,
    freqresp,
    second_order_system,
    steady_state,
    strictly_proper_abc,
)

__all__ = [
    "SchurSplit",
    "StateMatrices",
    "abcd",
    "bounded_response",
    "discrete_response",
    "freqresp",
    "propagate_cubic",
    "schur_split",
    "second_order_system",
    "simulate_exact",
    "steady_state",
    "strictly_proper_abc",
    "uniform_step",
]
