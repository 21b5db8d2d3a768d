"""Matrices of the 3D Euler-Bernoulli frame element and of rigid bodies on nodes.

Local element axes: x along the element (node 1 → node 2), y the in-plane bending direction
(bending stiffness EI_y = EI_in, deflection v, rotation θz = v'), z the out-of-plane
direction (EI_z = EI_out, deflection w, rotation θy = -w'). Nodal DOFs
``(u_x, u_y, u_z, θ_x, θ_y, θ_z)`` per node, 12 per element.

- Stiffness: axial EA/L, torsion GJ/L, Hermite-cubic bending (Przemieniecki, "Theory of
  Matrix Structural Analysis", 1968, eq. 5.115).
- Consistent mass: ρA L/420 (156, 22L, 54, -13L; 4L², 13L, -3L²) per bending plane, ρA L/6
  axially and ρI_p L/6 in torsion (section rotary inertia of bending left out: Euler-Bernoulli).
- Geometric stiffness of a constant axial force N (tension > 0): N/(30L) (36, 3L, 4L², -L²)
  per bending plane from ½∫N (v'² + w'²) dx, and N r_p²/L in torsion (r_p² = I_p/A, the
  Wagner term of the fibres' helix; Przemieniecki eq. 15.39).
"""

from __future__ import annotations

import numpy as np

_V = (1, 5, 7, 11)  # v1, θz1, v2, θz2
_W = (2, 4, 8, 10)  # w1, θy1, w2, θy2
_SW = np.array([1.0, -1.0, 1.0, -1.0])  # θy = -w': the w plane's rotation signs


def _place(K: np.ndarray, idx, B: np.ndarray, signs=None) -> None:
    if signs is not None:
        B = B * np.outer(signs, signs)
    K[np.ix_(idx, idx)] += B


def _pair(k: float) -> np.ndarray:
    return k * np.array([[1.0, -1.0], [-1.0, 1.0]])


def stiffness(L: float, EA: float, GJ: float, EI_y: float, EI_z: float) -> np.ndarray:
    """Local elastic stiffness (12, 12) [N/m, N, N m/rad]."""
    K = np.zeros((12, 12))
    _place(K, (0, 6), _pair(EA / L))
    _place(K, (3, 9), _pair(GJ / L))
    for idx, EI, sg in ((_V, EI_y, None), (_W, EI_z, _SW)):
        c = EI / L**3
        B = c * np.array([[12, 6 * L, -12, 6 * L], [6 * L, 4 * L * L, -6 * L, 2 * L * L],
                          [-12, -6 * L, 12, -6 * L], [6 * L, 2 * L * L, -6 * L, 4 * L * L]])
        _place(K, idx, B, sg)
    return K


def mass(L: float, rhoA: float, rhoIp: float) -> np.ndarray:
    """Local consistent mass (12, 12) [kg, kg m, kg m²]."""
    M = np.zeros((12, 12))
    _place(M, (0, 6), rhoA * L / 6.0 * np.array([[2.0, 1.0], [1.0, 2.0]]))
    _place(M, (3, 9), rhoIp * L / 6.0 * np.array([[2.0, 1.0], [1.0, 2.0]]))
    c = rhoA * L / 420.0
    B = c * np.array([[156, 22 * L, 54, -13 * L], [22 * L, 4 * L * L, 13 * L, -3 * L * L],
                      [54, 13 * L, 156, -22 * L], [-13 * L, -3 * L * L, -22 * L, 4 * L * L]])
    _place(M, _V, B)
    _place(M, _W, B, _SW)
    return M


def geometric_stiffness(L: float, N: float, rp2: float = 0.0) -> np.ndarray:
    """Local geometric stiffness (12, 12) of the axial force N [N] (tension positive)."""
    K = np.zeros((12, 12))
    c = N / (30.0 * L)
    B = c * np.array([[36, 3 * L, -36, 3 * L], [3 * L, 4 * L * L, -3 * L, -L * L],
                      [-36, -3 * L, 36, -3 * L], [3 * L, -L * L, -3 * L, 4 * L * L]])
    _place(K, _V, B)
    _place(K, _W, B, _SW)
    _place(K, (3, 9), _pair(N * rp2 / L))
    return K


def gravity_load(L: float, rhoA: float, g_local: np.ndarray) -> np.ndarray:
    """Consistent nodal load (12,) of the element's weight, g_local the gravity vector in
    element axes [m/s²]: ρA L/2 per node and ±ρA L²/12 end moments per bending plane."""
    f = np.zeros(12)
    w = rhoA * g_local
    f[0:3] += 0.5 * L * w
    f[6:9] += 0.5 * L * w
    f[5] += w[1] * L * L / 12.0  # θz1 from the y load
    f[11] -= w[1] * L * L / 12.0
    f[4] -= w[2] * L * L / 12.0  # θy1 from the z load (θy = -w')
    f[10] += w[2] * L * L / 12.0
    return f


def rotation_12(E: np.ndarray) -> np.ndarray:
    """T (12, 12) with local = T @ global, E = (e_x, e_y, e_z) columns in global axes."""
    T = np.zeros((12, 12))
    for k in range(4):
        T[3 * k : 3 * k + 3, 3 * k : 3 * k + 3] = E.T
    return T


def skew(d) -> np.ndarray:
    """[d]× (3, 3): [d]× v = d × v."""
    return np.array([[0.0, -d[2], d[1]], [d[2], 0.0, -d[0]], [-d[1], d[0], 0.0]])


def offset_map(d) -> np.ndarray:
    """(6, 6) map of a node's (u, φ) to the motion (u + φ × d, φ) of a point rigidly
    attached at the offset d [m] (global axes)."""
    T = np.eye(6)
    T[0:3, 3:6] = -skew(d)
    return T


def rigid_body_mass(m: float, J: np.ndarray, d) -> np.ndarray:
    """(6, 6) mass of a rigid body (mass m [kg], central inertia J (3, 3) [kg m²] in global
    axes) whose centre sits at the offset d from the node."""
    Mb = np.zeros((6, 6))
    Mb[0:3, 0:3] = m * np.eye(3)
    Mb[3:6, 3:6] = J
    T = offset_map(d)
    return T.T @ Mb @ T


def offset_load_stiffness(F, d) -> np.ndarray:
    """(3, 3) rotational stiffness of a constant force F [N] acting at the offset d [m]
    from a node: the Hessian of U = -F·½ φ×(φ×d), the second-order motion of the offset
    point under the node's rotation vector φ, i.e. (F·d) I - ½ (F dᵀ + d Fᵀ) [N m/rad]
    (a mass m hanging a distance ℓ below the node: m g ℓ, the pendulum)."""
    F = np.asarray(F, float)
    d = np.asarray(d, float)
    return float(F @ d) * np.eye(3) - 0.5 * (np.outer(F, d) + np.outer(d, F))
