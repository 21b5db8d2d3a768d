"""Physical data of one Euler–Bernoulli link (lecture seed, "Dynamic modeling")."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flexarm.errors import FlexarmError, require_nonnegative, require_positive


@dataclass(frozen=True)
class LinkParameters:
    """One uniform flexible link rotating about a joint at x = 0.

    Parameters
    ----------
    length : float
        Link length ℓ [m].
    rho : float
        Mass per unit length ρ [kg/m].
    EI : float
        Bending stiffness EI [N m²].
    J0 : float
        Hub (actuator) inertia at the joint [kg m²]. Must be 0 with ``clamped``.
    mp, Jp : float
        Payload mass [kg] and payload inertia [kg m²] at the tip.
    clamped : bool
        Clamped base (φ'(0) = 0): the limit J0 → ∞ of the lecture.
    damping : float or sequence of float
        Modal damping ratios ζ_i in [0, 1); a scalar applies to every mode.
    """

    length: float
    rho: float
    EI: float
    J0: float = 0.0
    mp: float = 0.0
    Jp: float = 0.0
    clamped: bool = False
    damping: float | tuple[float, ...] = field(default=0.0)

    def __post_init__(self) -> None:
        for name in ("length", "rho", "EI"):
            object.__setattr__(self, name, require_positive(name, getattr(self, name)))
        for name in ("J0", "mp", "Jp"):
            object.__setattr__(self, name, require_nonnegative(name, getattr(self, name)))
        if self.clamped and self.J0 != 0.0:
            raise FlexarmError("J0 cannot be given with clamped: a clamped base has no hub")
        d = np.atleast_1d(np.asarray(self.damping, dtype=float))
        if d.ndim != 1 or not np.all(np.isfinite(d)) or np.any(d < 0) or np.any(d >= 1):
            raise FlexarmError(f"damping must be in [0, 1), got {self.damping!r}")
        damping = float(d[0]) if d.size == 1 else tuple(float(v) for v in d)
        object.__setattr__(self, "damping", damping)

    @property
    def mass(self) -> float:
        """Link mass ρℓ [kg]."""
        return self.rho * self.length

    @property
    def inertia(self) -> float:
        """Total inertia about the joint J = J0 + ρℓ³/3 + J_p + m_p ℓ² [kg m²]."""
        return self.J0 + self.rho * self.length**3 / 3.0 + self.Jp + self.mp * self.length**2

    def zeta(self, n: int) -> np.ndarray:
        """Damping ratios of the first ``n`` modes; a short list repeats its last value."""
        d = np.atleast_1d(np.asarray(self.damping, dtype=float))
        if d.size >= n:
            return d[:n].copy()
        return np.concatenate([d, np.full(n - d.size, d[-1])])
