"""Prestressed modal analysis and second-order statics of a :class:`FrameModel`.

1. Linear gravity pre-load: K u₀ = f_g gives each element's axial force N (mean of its end
   forces) and the force that each rigid offset carries.
2. Tangent stiffness K_T = K + K_G(N) + K_L: element geometric stiffness of N, and the
   load stiffness K_L = (F·d) I - ½ (F dᵀ + d Fᵀ) on the rotations of every node that
   carries a constant force F (a body's weight, or what an element passes through a rigid
   end offset) at an offset d (:func:`flexarm.fem.elements.offset_load_stiffness`).
3. Static deflection to second order (P-δ): K_T u = f_g; locked natural frequencies
   from K_T φ = ω² M φ, M the consistent element masses plus the rigid bodies.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from flexarm.errors import FlexarmError
from flexarm.fem import elements as el
from flexarm.fem.frame import FrameModel


@dataclass(frozen=True)
class FemResult:
    """Locked-joint modes and static sag of the frame.

    frequencies_hz (m,) [Hz]; shapes (6 n_nodes, m) nodal mode shapes; tip_displacement
    (3,) [m] the second-order static displacement of the tip under gravity and tip_sag_m its
    norm; tip_displacement_linear (3,) without geometric stiffness; axial_force (n_el,) [N]
    (tension > 0); n_dof the free degrees of freedom.
    """

    frequencies_hz: np.ndarray
    shapes: np.ndarray
    tip_displacement: np.ndarray
    tip_sag_m: float
    tip_displacement_linear: np.ndarray
    axial_force: np.ndarray
    n_dof: int


def _element_map(fm: FrameModel, e: el.Element):
    """(12, 12) local-from-node-DOF map T A and the 12 node DOF indices."""
    A = np.zeros((12, 12))
    A[0:6, 0:6] = el.offset_map(e.o1)
    A[6:12, 6:12] = el.offset_map(e.o2)
    idx = np.r_[6 * e.n1 : 6 * e.n1 + 6, 6 * e.n2 : 6 * e.n2 + 6]
    return el.rotation_12(e.E) @ A, idx


def _local(e: el.Element, N: float | None = None):
    p = e.props
    Ke = el.stiffness(e.length, p["EA"], p["GJ"], p["EI_in"], p["EI_out"])
    Me = el.mass(e.length, p["rhoA"], p["rhoIp"])
    rp2 = p["rhoIp"] / p["rhoA"] if p["rhoA"] > 0 else 0.0
    Kg = el.geometric_stiffness(e.length, N, rp2) if N is not None else None
    return Ke, Me, Kg


def assemble(fm: FrameModel, axial=None):
    """Global K, M, f_g (6 n_nodes) and, given element axial forces, K_G."""
    n = 6 * fm.n_nodes
    K = np.zeros((n, n))
    M = np.zeros((n, n))
    KG = np.zeros((n, n))
    f = np.zeros(n)
    g = fm.gravity
    for k, e in enumerate(fm.elements):
        TA, idx = _element_map(fm, e)
        Ke, Me, Kg = _local(e, None if axial is None else axial[k])
        ix = np.ix_(idx, idx)
        K[ix] += TA.T @ Ke @ TA
        M[ix] += TA.T @ Me @ TA
        if Kg is not None:
            KG[ix] += TA.T @ Kg @ TA
        f[idx] += TA.T @ el.gravity_load(e.length, e.props["rhoA"], e.E.T @ g)
    for b in fm.bodies:
        s = slice(6 * b.node, 6 * b.node + 6)
        M[s, s] += el.rigid_body_mass(b.mass, b.inertia, b.d)
        f[s] += el.offset_map(b.d).T @ np.r_[b.mass * g, 0.0, 0.0, 0.0]
    return K, M, f, KG


def _free(fm: FrameModel) -> np.ndarray:
    keep = np.ones(6 * fm.n_nodes, bool)
    for nd in fm.fixed:
        keep[6 * nd : 6 * nd + 6] = False
    return np.flatnonzero(keep)


def _load_stiffness(fm: FrameModel, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Element axial forces N (n_el,) [N] from the pre-load u, and K_L (6 n_nodes)²."""
    n = 6 * fm.n_nodes
    KL = np.zeros((n, n))
    N = np.zeros(len(fm.elements))
    g = fm.gravity
    for k, e in enumerate(fm.elements):
        TA, idx = _element_map(fm, e)
        Ke, _, _ = _local(e)
        p = Ke @ (TA @ u[idx]) - el.gravity_load(e.length, e.props["rhoA"], e.E.T @ g)
        N[k] = 0.5 * (p[6] - p[0])
        for end, o, nd in ((0, e.o1, e.n1), (6, e.o2, e.n2)):
            if np.any(o):
                F = -(e.E @ p[end : end + 3])  # what the element pushes on the offset point
                r = slice(6 * nd + 3, 6 * nd + 6)
                KL[r, r] += el.offset_load_stiffness(F, o)
    for b in fm.bodies:
        s = slice(6 * b.node + 3, 6 * b.node + 6)
        KL[s, s] += el.offset_load_stiffness(b.mass * g, b.d)
    return N, KL


def _tip(fm: FrameModel, u: np.ndarray) -> np.ndarray:
    node, o = fm.tip
    if node < 0:
        return np.zeros(3)
    return (el.offset_map(o) @ u[6 * node : 6 * node + 6])[:3]


def analyse(fm: FrameModel, n_modes: int = 8, geometric: bool = True) -> FemResult:
    """Locked-joint frequencies, mode shapes and second-order static sag of ``fm``
    (``geometric=False``: without K_G and K_L, the plain linear frame)."""
    K, M, f, _ = assemble(fm)
    free = _free(fm)
    ix = np.ix_(free, free)
    u0 = np.zeros(K.shape[0])
    u0[free] = np.linalg.solve(K[ix], f[free])
    N, KL = _load_stiffness(fm, u0)
    KT = K.copy()
    if geometric:
        _, _, _, KG = assemble(fm, N)
        KT = K + KG + KL
    u = np.zeros(K.shape[0])
    try:
        u[free] = np.linalg.solve(KT[ix], f[free])
    except np.linalg.LinAlgError:
        raise FlexarmError("the prestressed frame is singular (buckled under gravity)") from None
    lam, V = _lowest_modes(0.5 * (KT[ix] + KT[ix].T), M[ix], min(n_modes, free.size))
    m = lam.size
    shapes = np.zeros((K.shape[0], m))
    shapes[free] = V
    tip = _tip(fm, u)
    return FemResult(np.sqrt(lam) / (2 * np.pi), shapes, tip, float(np.linalg.norm(tip)),
                     _tip(fm, u0), N, int(free.size))


def _lowest_modes(K: np.ndarray, M: np.ndarray, m: int):
    """The m lowest eigenpairs of K φ = λ M φ by inversion: with K = L Lᵀ (Cholesky),
    the largest μ = 1/λ of L⁻¹ M L⁻ᵀ, which keeps the relative accuracy of the low modes
    whatever the stiffest (rigid-declared) directions (M may be singular there)."""
    try:
        Lc = scipy.linalg.cholesky(K, lower=True)
    except np.linalg.LinAlgError:
        raise FlexarmError("the prestressed frame is unstable under gravity (buckled): "
                           "its tangent stiffness is not positive definite") from None
    Y = scipy.linalg.solve_triangular(Lc, M, lower=True)
    C = scipy.linalg.solve_triangular(Lc, Y.T, lower=True)
    n = K.shape[0]
    mu, W = scipy.linalg.eigh(0.5 * (C + C.T), subset_by_index=[n - m, n - 1])
    mu, W = mu[::-1], W[:, ::-1]
    V = scipy.linalg.solve_triangular(Lc, W, lower=True, trans="T")
    return 1.0 / mu, V


def buckling_factor(fm: FrameModel) -> float:
    """Smallest load factor λ > 0 at which (K + λ (K_G + K_L)) is singular: the gravity
    multiple that buckles the frame (linearised buckling)."""
    K, _, f, _ = assemble(fm)
    free = _free(fm)
    ix = np.ix_(free, free)
    u0 = np.zeros(K.shape[0])
    u0[free] = np.linalg.solve(K[ix], f[free])
    N, KL = _load_stiffness(fm, u0)
    _, _, _, KG = assemble(fm, N)
    G = (KG + KL)[ix]
    lam = scipy.linalg.eigvals(K[ix], -0.5 * (G + G.T))
    lam = lam.real[(np.abs(lam.imag) < 1e-9 * np.abs(lam)) & (lam.real > 0)]
    if lam.size == 0:
        raise FlexarmError("gravity does not buckle this frame (no compressive load)")
    return float(lam.min())
