"""Eigenfrequencies and normalised mode shapes of the exact link.

Lecture seed, "Eigenvalues (frequencies) and eigenvectors (modes)": ω_i = sqrt(EI β_i⁴/ρ),
φ_i(x) from the null vector of 𝒜(β_i), normalised so that

    ρ∫φ_i² dx + J0 φ_i'(0)² + m_p φ_i(ℓ)² + J_p φ_i'(ℓ)² = 1,   φ_i'(0) > 0

(clamped base: φ_i''(0) > 0). These are orthonormal in the inertia inner product of the
link with its hub and payload, i.e. ⟨φ_i, φ_j⟩ = δ_ij.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np

from flexarm.errors import FlexarmError
from flexarm.link.characteristic import boundary_matrix, characteristic_roots
from flexarm.link.parameters import LinkParameters


@dataclass(frozen=True)
class LinkModes:
    """The first n modes of one link (build with :func:`link_modes`).

    Attributes
    ----------
    params : LinkParameters
    beta : ndarray (n,)
        Roots β_i [1/m].
    coeffs : ndarray (n, 4)
        Normalised coefficients (A, B, E, F) of φ_i in the bounded basis.
    """

    params: LinkParameters
    beta: np.ndarray
    coeffs: np.ndarray

    @property
    def n(self) -> int:
        """Number of modes."""
        return int(self.beta.size)

    @property
    def omega(self) -> np.ndarray:
        """Eigenfrequencies ω_i = sqrt(EI β_i⁴ / ρ) [rad/s]."""
        p = self.params
        return np.sqrt(p.EI / p.rho) * self.beta**2

    @property
    def freq_hz(self) -> np.ndarray:
        """Eigenfrequencies f_i = ω_i / 2π [Hz]."""
        return self.omega / (2.0 * np.pi)

    @property
    def zeta(self) -> np.ndarray:
        """Modal damping ratios ζ_i [-]."""
        return self.params.zeta(self.n)

    @property
    def J(self) -> float:
        """Total inertia about the joint [kg m²]."""
        return self.params.inertia

    def phi(self, x: float | np.ndarray, deriv: int = 0) -> np.ndarray:
        """Mode shapes (or their ``deriv``-th derivative, 0..4) at abscissae x [m].

        Returns an array of shape (n, len(x)); φ in [m/√(kg m²)] units such that the
        normalisation above holds.
        """
        if deriv not in (0, 1, 2, 3, 4):
            raise FlexarmError(f"deriv must be 0..4, got {deriv!r}")
        x = np.atleast_1d(np.asarray(x, dtype=float))
        ell = self.params.length
        if x.size and (x.min() < -1e-12 * ell or x.max() > ell * (1 + 1e-12)):
            raise FlexarmError(f"x must lie in [0, {ell}] m")
        b = self.beta[:, None]
        bx = b * x[None, :]
        s, c = np.sin(bx), np.cos(bx)
        em, ep = np.exp(-bx), np.exp(b * (x[None, :] - ell))
        A, B, E, F = (self.coeffs[:, k : k + 1] for k in range(4))
        # d/dx cycles (sin, cos) -> (cos, -sin); e^{-bx} -> -e^{-bx}; e^{b(x-l)} -> itself
        trig = [(A * s + B * c), (A * c - B * s), -(A * s + B * c), -(A * c - B * s)]
        val = trig[deriv % 4] + ((-1) ** deriv) * E * em + F * ep
        return val * b**deriv

    @cached_property
    def dphi0(self) -> np.ndarray:
        """φ_i'(0) [1/√(kg m²)]; the input weights Φ' of the modal model."""
        return self.phi(0.0, 1)[:, 0]

    @cached_property
    def phiL(self) -> np.ndarray:
        """φ_i(ℓ): tip deflections of the modes, Φ_ℓ."""
        return self.phi(self.params.length, 0)[:, 0]

    @cached_property
    def dphiL(self) -> np.ndarray:
        """φ_i'(ℓ): tip slopes of the modes."""
        return self.phi(self.params.length, 1)[:, 0]

    def inner_products(self, n_quad: int | None = None) -> np.ndarray:
        """The n×n matrix of inertia inner products ⟨φ_i, φ_j⟩ (identity when orthonormal).

        ⟨φ_i, φ_j⟩ = ρ∫φ_iφ_j dx + J0φ_i'(0)φ_j'(0) + m_pφ_i(ℓ)φ_j(ℓ) + J_pφ_i'(ℓ)φ_j'(ℓ),
        the integral by Gauss–Legendre quadrature with enough points for the last mode.
        """
        p = self.params
        x, w = _quadrature(p.length, self.beta[-1], n_quad)
        ph = self.phi(x)
        g = p.rho * (ph * w) @ ph.T
        g += p.J0 * np.outer(self.dphi0, self.dphi0)
        g += p.mp * np.outer(self.phiL, self.phiL) + p.Jp * np.outer(self.dphiL, self.dphiL)
        return g

    def stiffness_products(self, n_quad: int | None = None) -> np.ndarray:
        """EI∫φ_i''φ_j'' dx (equals diag(ω_i²) for exact modes)."""
        p = self.params
        x, w = _quadrature(p.length, self.beta[-1], n_quad)
        d2 = self.phi(x, 2)
        return p.EI * (d2 * w) @ d2.T


def _quadrature(
    length: float, beta_max: float, n_quad: int | None
) -> tuple[np.ndarray, np.ndarray]:
    n_q = n_quad or int(max(48, 6 * beta_max * length))
    t, w = _gauss_legendre(n_q)
    return 0.5 * length * (t + 1.0), 0.5 * length * w


@lru_cache(maxsize=64)
def _gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights on [-1, 1] (numpy's ``leggauss``), kept per n:
    every link of every model built asks for the same few sizes."""
    t, w = np.polynomial.legendre.leggauss(n)
    t.setflags(write=False)
    w.setflags(write=False)
    return t, w


def link_modes(params: LinkParameters, n: int = 5) -> LinkModes:
    """Compute the first ``n`` exact modes of the link (lecture: modes and frequencies).

    Parameters
    ----------
    params : LinkParameters
    n : int
        Number of modes n_e >= 1.
    """
    beta = characteristic_roots(params, n)
    coeffs = np.empty((beta.size, 4))
    for i, b in enumerate(beta):
        _, _, vt = np.linalg.svd(boundary_matrix(params, b))
        coeffs[i] = vt[-1]
    modes = LinkModes(params, beta, coeffs)
    # normalise: unit inertia norm, then the sign convention of the lecture
    norms = np.sqrt(np.diag(modes.inner_products()))
    coeffs = coeffs / norms[:, None]
    ref = LinkModes(params, beta, coeffs).phi(0.0, 2 if params.clamped else 1)[:, 0]
    coeffs = coeffs * np.where(ref < 0, -1.0, 1.0)[:, None]
    return LinkModes(params, beta, coeffs)
