"""Forward kinematics of the flexible chain: frames, any point on any link, with deflection.

Same kinematic map as the kernels (lecture seed, "Kinematics: planar robots with multiple
flexible links", here in space): for body i the base frame is
``F_i = F_{i-1}^{out} · T_pre · Rot(axis, θ_i + offset) · T_post``, a point of the link at
abscissa x is ``r_i + R_i ((x + f(x)) e1 + w_y(x) e2 + w_z(x) e3)`` with the axial shortening
of the inextensible centre line ``f(x) = -½ ∫_0^x (w_y'² + w_z'²) ds`` and the next frame is the tip
frame rotated by ``Rz(w_y'(ℓ)) Ry(-w_z'(ℓ)) Rx(τ(ℓ))`` (τ: torsion) then ``T_tip``
(DH: Rx(α)).
"""

from __future__ import annotations

import math

import numpy as np

from flexarm.errors import FlexarmError


def _rot(e: np.ndarray, s: float) -> np.ndarray:
    e = np.asarray(e, dtype=float)
    K = np.array([[0, -e[2], e[1]], [e[2], 0, -e[0]], [-e[1], e[0], 0]])
    return np.eye(3) + math.sin(s) * K + (1 - math.cos(s)) * (K @ K)


def _deflection(model, qk: np.ndarray, i: int, x: float, deriv: int) -> tuple[float, float]:
    """(w_y, w_z) or their derivatives at x on body i from the stored shape functions."""
    info = next((ln for ln in model.built.links if ln.joint == i), None)
    if info is None:
        return 0.0, 0.0
    d = model.data
    out = [0.0, 0.0]
    a0 = 0
    for plane, modes in ((0, info.modes_in), (1, info.modes_out)):
        if modes is None:
            continue
        vals = modes.phi(np.array([x]), deriv)[:, 0]
        for k in range(modes.n):
            out[plane] += vals[k] * qk[d.midx[i, a0 + k]]
        a0 += modes.n
    return out[0], out[1]


def _shortening(model, qk: np.ndarray, i: int, x: float) -> float:
    """Axial shortening f(x) = -½ ∫_0^x (w_y'² + w_z'²) ds at x on body i [m]."""
    info = next((ln for ln in model.built.links if ln.joint == i), None)
    if info is None or x <= 0.0:
        return 0.0
    t, wq = np.polynomial.legendre.leggauss(64)
    s = 0.5 * x * (t + 1.0)
    wq = 0.5 * x * wq
    d = model.data
    total = 0.0
    a0 = 0
    for modes in (info.modes_in, info.modes_out):
        if modes is None:
            continue
        eta = np.array([qk[d.midx[i, a0 + k]] for k in range(modes.n)])
        slope = eta @ modes.phi(s, 1)
        total += float(slope**2 @ wq)
        a0 += modes.n
    return -0.5 * total


def _twist(model, qk: np.ndarray, i: int, x: float, deriv: int = 0) -> float:
    """Torsion angle (or its derivative) at x on body i [rad]."""
    info = next((ln for ln in model.built.links if ln.joint == i), None)
    if info is None or info.modes_tors is None:
        return 0.0
    vals = info.modes_tors.phi(np.array([x]), deriv)[:, 0]
    return float(sum(vals[b] * qk[model.data.tidx[i, b]] for b in range(vals.size)))


def frames(model, q: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """Base frames (R, r) of every body and, last, the final tip frame (public q)."""
    return _walk(model, model.to_kinematic(q), stop=None)[0]


def _walk(model, qk, stop=None):
    d = model.data
    R = np.eye(3)
    r = np.zeros(3)
    out = []
    for i in range(d.length.shape[0]):
        r = r + R @ d.pre_p[i]
        R = R @ d.pre_R[i]
        R = R @ _rot(d.axis[i], qk[d.jidx[i]] + d.offset[i])
        r = r + R @ d.post_p[i]
        R = R @ d.post_R[i]
        out.append((R.copy(), r.copy()))
        if stop == i:
            return out, (R, r)
        L = d.length[i]
        wy, wz = _deflection(model, qk, i, L, 0)
        sy, sz = _deflection(model, qk, i, L, 1)
        r = r + R @ np.array([L + _shortening(model, qk, i, L), wy, wz])
        R = R @ _rot(np.array([0, 0, 1.0]), sy) @ _rot(np.array([0, 1.0, 0]), -sz)
        R = R @ _rot(np.array([1.0, 0, 0]), _twist(model, qk, i, L))
        r = r + R @ d.tip_p[i]
        R = R @ d.tip_R[i]
    out.append((R, r))
    return out, (R, r)


def point_pose(model, q: np.ndarray, link: int, x: float) -> tuple[np.ndarray, np.ndarray]:
    """Position (3,) [m] and orientation (3, 3) of the section at ``x`` [m] of link
    ``link`` (0-based among the links), including bending deflection and slope."""
    if not 0 <= link < model.n_links:
        raise FlexarmError(f"link must be in 0..{model.n_links - 1}, got {link}")
    info = model.built.links[link]
    if not -1e-12 <= x <= info.length * (1 + 1e-12):
        raise FlexarmError(f"x must lie in [0, {info.length}] m on link {link}, got {x}")
    qk = model.to_kinematic(q)
    _, (R, r) = _walk(model, qk, stop=info.joint)
    wy, wz = _deflection(model, qk, info.joint, x, 0)
    sy, sz = _deflection(model, qk, info.joint, x, 1)
    p = r + R @ np.array([x + _shortening(model, qk, info.joint, x), wy, wz])
    Rx = R @ _rot(np.array([0, 0, 1.0]), sy) @ _rot(np.array([0, 1.0, 0]), -sz)
    Rx = Rx @ _rot(np.array([1.0, 0, 0]), _twist(model, qk, info.joint, x))
    return p, Rx
