"""Compiled (numba) kernels of the spatial assumed-modes arm: M(q), c(q, q̇), g(q), q̈ and RK4.

All kernels work in the *kinematic* coordinate order
``[θ_1, δ(link 1), θ_2, δ(link 2), ...]`` so that body i only touches the first
``ncol[i]`` columns (its own joint, its own modes and everything upstream). The model
object (:mod:`flexarm.dynamics.arm`) permutes to the public order ``[θ, δ]``.

Formulation (lecture seed, "Planar robots with multiple flexible links": kinematics,
kinetic/potential energy, Euler-Lagrange equations; extended to space). For body i, a
point at abscissa x is ``p(x) = r_i + R_i u_i(x)``, ``u_i = Σ_k b_k(x) v_k`` with the basis
``b_0 = 1, b_1 = x, b_{1+a} = ψ_a(x)`` and vectors ``c_0 = r_i, c_1 = R_i e_1,
c_{1+a} = η_a R_i e_{d(a)}``. With the precomputed ``G_kl = ∫ρ b_k b_l dx`` (+ point
masses) and the Jacobians ``J_k`` / bias accelerations ``a_k = J̇_k q̇`` of ``c_k``:

    M = Σ_kl G_kl J_kᵀ J_l,   c = Σ_kl G_kl J_kᵀ a_l,   g = -Σ_k G_0k J_kᵀ g_vec

(d'Alembert, exact for any q), plus ``Jωᵀ I Jω`` and ``Jωᵀ (I α + ω × I ω)`` for the rigid
rotary inertias of hubs and payloads. Since ``J_{1+a} = η_a A_d + n_d e_idxᵀ`` with
``A_d = -[n_d]× Jω`` shared by all modes of a plane, the sums are contracted to four 3×n
Jacobians ``J̃ = (J_r, A_1, A_y, A_z)`` before the products: each body reduces to its
6 x 6 spatial inertia (mass, first moment, inertia tensor of the deformed body), its bias
wrench, and per mode the wrench of its own deformation against the rigid motion of its base.

The Jacobian columns are spatial twists ``S_j = (ω_j, v_j)``, v_j being the velocity of
the point at the world origin: then a column is the same for every body it moves (a
translation along the chain changes nothing), and the products are accumulated
composite-rigid-body style from the last body back to the first,
``M_jk = S_jᵀ I_c(k) S_k`` (j ≤ k), ``c_k = S_kᵀ W_c(k)``, with I_c(k), W_c(k) the sums
of the spatial inertias about the origin and bias wrenches of all bodies column k moves
(plus the own-deformation wrench of mode k against the columns of its link's base; the
inertia between a link's own modes is constant, ``KernelData.M0``). The torsional inertia
of the sections joins its body's inertia tensor the same way.

The next link's base frame is the tip frame rotated by ``Rz(w_y'(ℓ)) Ry(-w_z'(ℓ))``; each
rotation is about a fixed local axis by an angle linear in q, so its angular-velocity map
is exact and the whole model conserves energy exactly (up to the integrator).

Geometric stiffness (axial loads): the centre line is inextensible, so a bent link's
sections move back along its axis by ``f(x) = -½ ηᵀ H(x) η``, ``H_ab(x) = ∫_0^x ψ_a'ψ_b' ds``
(:func:`flexarm.dynamics.build.foreshortening_moments`). The tip, and so everything
downstream, moves by ``f(ℓ) n_1`` exactly (its Jacobian column ``-(H(ℓ)η)_a n_1`` and bias
``-η̇ᵀH(ℓ)η̇ n_1``): the weight and the inertial forces of the carried bodies then do work on
the shortening, which is the geometric stiffness ``∫ N(x) ψ_a'ψ_b' dx`` of the axial force
N they cause, in statics, linearisation and the dynamics alike. For the link's own mass the
kinetic energy keeps the terms of second order in the deflection,
``ΔT = ṙ·d/dt(F_0 n_1) + F_1 |ω × n_1|²`` with the first and second moments of the
shortening ``F_0 = ∫ρ f dx = -½ ηᵀH_mη``, ``F_1 = ∫ρ x f dx = -½ ηᵀH_xη`` (payload included),
and the potential ``-g·F_0 n_1``: its own weight's axial force and the centrifugal
stiffening ``(H_x η)_a |ω × n_1|²`` of a spinning link. The model is a Lagrangian system in
these terms (energy conserved exactly); it is exact to second order in the deflection,
and M stays positive definite over the elastic range (tested to 1 % root strain).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

_FM = {"contract", "reassoc", "nsz", "arcp"}


class KernelData(NamedTuple):
    """Constant arrays of one arm (built by :func:`flexarm.dynamics.build.build_kernel_data`).

    Shapes: N bodies, A = max modes per body, K = 2 + A, n = nq.
    """

    pre_R: np.ndarray  # (N,3,3) fixed rotation before the joint
    pre_p: np.ndarray  # (N,3) fixed translation before the joint (in the previous frame)
    axis: np.ndarray  # (N,3) joint axis (local, unit)
    offset: np.ndarray  # (N,) joint angle offset [rad]
    post_R: np.ndarray  # (N,3,3)
    post_p: np.ndarray  # (N,3)
    tip_R: np.ndarray  # (N,3,3) fixed transform after the link's tip
    tip_p: np.ndarray  # (N,3)
    length: np.ndarray  # (N,) link length (0: no link)
    nm: np.ndarray  # (N,) int modes per body
    mdir: np.ndarray  # (N,A) int, 0: in-plane (local y), 1: out-of-plane (local z)
    midx: np.ndarray  # (N,A) int, kinematic-order index of each mode
    jidx: np.ndarray  # (N,) int, kinematic-order index of each joint angle
    ncol: np.ndarray  # (N,) int, active prefix length of body i
    psiL: np.ndarray  # (N,A) ψ_a(ℓ)
    dpsiL: np.ndarray  # (N,A) ψ_a'(ℓ)
    G: np.ndarray  # (N,K,K) mass moments ∫ρ b_k b_l (+ point masses)
    hubI: np.ndarray  # (N,3,3) rotary inertia fixed to the base frame (hub, counterweight)
    tipI: np.ndarray  # (N,3,3) rotary inertia fixed to the tip frame (payload)
    K: np.ndarray  # (n,n) stiffness (kinematic order; zero on joint rows)
    D: np.ndarray  # (n,n) damping
    Jm: np.ndarray  # (n,) reflected motor inertia on joint diagonals
    visc: np.ndarray  # (n,) viscous joint friction [N m s/rad]
    gvec: np.ndarray  # (3,) gravity [m/s^2]
    servo: np.ndarray  # (1,) int: 0 torque input, 1 velocity-servo input
    Kv: np.ndarray  # (N,) servo velocity gains [N m s/rad]
    tau_max: np.ndarray  # (N,) torque limits [N m]
    flags: np.ndarray  # (N,5) int: pre, post, tip transforms non-identity; hubI, tipI non-zero
    nt: np.ndarray  # (N,) int torsion modes per body
    tidx: np.ndarray  # (N,T) int, kinematic-order index of each torsion mode
    P: np.ndarray  # (N,T+1,T+1) torsional inertia moments ∫ρI_p χ_k χ_l, χ = (1, φ_1..φ_T)
    tL: np.ndarray  # (N,T) torsion mode values at the tip φ_b(ℓ)
    Ki: np.ndarray  # (N,) servo velocity-loop integral gains [N m/rad] (0: P loop)
    M0: np.ndarray  # (n,n) constant part of M: G, P between a link's modes of one plane
    Hf: np.ndarray  # (N,3,A,A) foreshortening moments H(ℓ), Hm, Hx (build.foreshortening_moments)
    coul: np.ndarray  # (n,) Coulomb joint friction F_c [N m] (0 off the joints)
    vstr: np.ndarray  # (n,) its smoothing velocity v_s [rad/s] (τ_f = F_c tanh(q̇ / v_s))


@njit(cache=True, inline="always")
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True, inline="always")
def _bias_axis(l0, l1, l2, w0, w1, w2, n0, n1, n2):
    """α × n + ω × (ω × n)."""
    e0, e1, e2 = _cross(l0, l1, l2, n0, n1, n2)
    f0, f1, f2 = _cross(w0, w1, w2, n0, n1, n2)
    h0, h1, h2 = _cross(w0, w1, w2, f0, f1, f2)
    return e0 + h0, e1 + h1, e2 + h2


@njit(cache=True, inline="always")
def _mul_rot(R, x, y, z, s):
    """R ← R · Rot(e, s): Rodrigues rotation about the unit axis e = (x, y, z) by the angle s, in
    registers (no scratch matrices, whose stores the compiler cannot keep apart from R).

    Small angles (|s| < 0.05, e.g. tip slopes) use the Taylor series of sin and cos to
    machine precision (error < 1e-19), which is cheaper than two libm calls."""
    if abs(s) < 0.05:
        s2 = s * s
        sn = s * (1.0 - s2 / 6.0 * (1.0 - s2 / 20.0 * (1.0 - s2 / 42.0 * (1.0 - s2 / 72.0))))
        c = 1.0 - s2 / 2.0 * (1.0 - s2 / 12.0 * (1.0 - s2 / 30.0 * (1.0 - s2 / 56.0
                                                                      * (1.0 - s2 / 90.0))))
    else:
        c = math.cos(s)
        sn = math.sin(s)
    v = 1.0 - c
    a00 = c + x * x * v
    a01 = x * y * v - z * sn
    a02 = x * z * v + y * sn
    a10 = y * x * v + z * sn
    a11 = c + y * y * v
    a12 = y * z * v - x * sn
    a20 = z * x * v - y * sn
    a21 = z * y * v + x * sn
    a22 = c + z * z * v
    for i in range(3):
        r0, r1, r2 = R[i, 0], R[i, 1], R[i, 2]
        R[i, 0] = r0 * a00 + r1 * a10 + r2 * a20
        R[i, 1] = r0 * a01 + r1 * a11 + r2 * a21
        R[i, 2] = r0 * a02 + r1 * a12 + r2 * a22


@njit(cache=True, inline="always")
def _fixed(R, r, w, alb, ab, Rf, pf):
    """Frame ← frame · (Rf, pf): translation then rotation, and the bias acceleration of
    the new origin (the spatial Jacobian columns do not change)."""
    d0 = R[0, 0] * pf[0] + R[0, 1] * pf[1] + R[0, 2] * pf[2]
    d1 = R[1, 0] * pf[0] + R[1, 1] * pf[1] + R[1, 2] * pf[2]
    d2 = R[2, 0] * pf[0] + R[2, 1] * pf[1] + R[2, 2] * pf[2]
    if d0 != 0.0 or d1 != 0.0 or d2 != 0.0:
        r[0] += d0
        r[1] += d1
        r[2] += d2
        e0, e1, e2 = _cross(alb[0], alb[1], alb[2], d0, d1, d2)
        f0, f1, f2 = _cross(w[0], w[1], w[2], d0, d1, d2)
        g0, g1, g2 = _cross(w[0], w[1], w[2], f0, f1, f2)
        ab[0] += e0 + g0
        ab[1] += e1 + g1
        ab[2] += e2 + g2
    f00, f01, f02 = Rf[0, 0], Rf[0, 1], Rf[0, 2]
    f10, f11, f12 = Rf[1, 0], Rf[1, 1], Rf[1, 2]
    f20, f21, f22 = Rf[2, 0], Rf[2, 1], Rf[2, 2]
    for i in range(3):
        r0, r1, r2 = R[i, 0], R[i, 1], R[i, 2]
        R[i, 0] = r0 * f00 + r1 * f10 + r2 * f20
        R[i, 1] = r0 * f01 + r1 * f11 + r2 * f21
        R[i, 2] = r0 * f02 + r1 * f12 + r2 * f22


@njit(cache=True, inline="always")
def _twist(R, r, e0, e1, e2):
    """World axis n = R e of the local unit axis e and its moment r × n about the origin:
    the spatial twist (n, r × n) of a unit-rate rotation about e through the frame origin r."""
    n0 = R[0, 0] * e0 + R[0, 1] * e1 + R[0, 2] * e2
    n1 = R[1, 0] * e0 + R[1, 1] * e1 + R[1, 2] * e2
    n2 = R[2, 0] * e0 + R[2, 1] * e1 + R[2, 2] * e2
    m0, m1, m2 = _cross(r[0], r[1], r[2], n0, n1, n2)
    return n0, n1, n2, m0, m1, m2


@njit(cache=True, inline="always")
def _rotate(R, w, alb, e0, e1, e2, n0, n1, n2, s, sdot):
    """Frame ← frame · Rot(e, s) at the rate ṡ, n = R e (from :func:`_twist`; the callers
    add the twist to the columns of s = Σ w_k q_k, an exact angular velocity map)."""
    c0, c1, c2 = _cross(w[0], w[1], w[2], n0, n1, n2)
    alb[0] += c0 * sdot
    alb[1] += c1 * sdot
    alb[2] += c2 * sdot
    w[0] += n0 * sdot
    w[1] += n1 * sdot
    w[2] += n2 * sdot
    _mul_rot(R, e0, e1, e2, s)


@njit(cache=True, inline="always")
def _rotary(R, w, alb, Iloc, out):
    """A rigid rotary inertia Iloc (in frame R) as world-frame inertia I = R Iloc Rᵀ and
    moment I α + ω × I ω; out = (I_00, I_11, I_22, I_01, I_02, I_12, moment)."""
    # I = R Iloc R^T, in registers
    l00, l01, l02 = Iloc[0, 0], Iloc[0, 1], Iloc[0, 2]
    l10, l11, l12 = Iloc[1, 0], Iloc[1, 1], Iloc[1, 2]
    l20, l21, l22 = Iloc[2, 0], Iloc[2, 1], Iloc[2, 2]
    R00, R01, R02 = R[0, 0], R[0, 1], R[0, 2]
    R10, R11, R12 = R[1, 0], R[1, 1], R[1, 2]
    R20, R21, R22 = R[2, 0], R[2, 1], R[2, 2]
    p00 = R00 * l00 + R01 * l10 + R02 * l20
    p01 = R00 * l01 + R01 * l11 + R02 * l21
    p02 = R00 * l02 + R01 * l12 + R02 * l22
    p10 = R10 * l00 + R11 * l10 + R12 * l20
    p11 = R10 * l01 + R11 * l11 + R12 * l21
    p12 = R10 * l02 + R11 * l12 + R12 * l22
    p20 = R20 * l00 + R21 * l10 + R22 * l20
    p21 = R20 * l01 + R21 * l11 + R22 * l21
    p22 = R20 * l02 + R21 * l12 + R22 * l22
    i00 = p00 * R00 + p01 * R01 + p02 * R02
    i01 = p00 * R10 + p01 * R11 + p02 * R12
    i02 = p00 * R20 + p01 * R21 + p02 * R22
    i11 = p10 * R10 + p11 * R11 + p12 * R12
    i12 = p10 * R20 + p11 * R21 + p12 * R22
    i22 = p20 * R20 + p21 * R21 + p22 * R22
    w0, w1, w2 = w[0], w[1], w[2]
    Iw0 = i00 * w0 + i01 * w1 + i02 * w2
    Iw1 = i01 * w0 + i11 * w1 + i12 * w2
    Iw2 = i02 * w0 + i12 * w1 + i22 * w2
    g0, g1, g2 = _cross(w0, w1, w2, Iw0, Iw1, Iw2)
    out[0] = i00
    out[1] = i11
    out[2] = i22
    out[3] = i01
    out[4] = i02
    out[5] = i12
    out[6] = i00 * alb[0] + i01 * alb[1] + i02 * alb[2] + g0
    out[7] = i01 * alb[0] + i11 * alb[1] + i12 * alb[2] + g1
    out[8] = i02 * alb[0] + i12 * alb[1] + i22 * alb[2] + g2


@njit(cache=True, inline="always")
def _torsion(tidx, P, nt, R, w, alb, qd, ib, wb, Fo, c):
    """Distributed torsional inertia of one link, added to its body (``ib``, ``wb`` as in
    :class:`Workspace`).

    The sections rotate only about the axis n1 = R e1, at the rate n1·ω + Σ_b φ_b η̇_b; with
    the moments P of χ = (1, φ_1..φ_T), the body's inertia tensor gains P00 n1 n1ᵀ and its
    bias moment P00 (n1·α) n1 - Ω n1 × ω, Ω = P00 n1·ω + Σ_b P0b η̇_b (Euler's equations
    of the thin sections); torsion mode b has the own-deformation wrench (P0b n1, 0) and
    the bias P0b n1·α (the terms P_bc between the modes are constant: ``KernelData.M0``)."""
    n0, n1_, n2 = R[0, 0], R[1, 0], R[2, 0]
    beta = n0 * alb[0] + n1_ * alb[1] + n2 * alb[2]
    p00 = P[0, 0]
    Om = p00 * (n0 * w[0] + n1_ * w[1] + n2 * w[2])
    for b in range(nt):
        Om += P[0, 1 + b] * qd[tidx[b]]
    x0, x1, x2 = _cross(n0, n1_, n2, w[0], w[1], w[2])
    ib[4] += p00 * n0 * n0
    ib[5] += p00 * n1_ * n1_
    ib[6] += p00 * n2 * n2
    ib[7] += p00 * n0 * n1_
    ib[8] += p00 * n0 * n2
    ib[9] += p00 * n1_ * n2
    pb = p00 * beta
    wb[0] += pb * n0 - Om * x0
    wb[1] += pb * n1_ - Om * x1
    wb[2] += pb * n2 - Om * x2
    for b in range(nt):
        cb = tidx[b]
        p0b = P[0, 1 + b]
        c[cb] += p0b * beta
        fo = Fo[cb]
        fo[0] = p0b * n0
        fo[1] = p0b * n1_
        fo[2] = p0b * n2
        fo[3] = 0.0
        fo[4] = 0.0
        fo[5] = 0.0


class Workspace(NamedTuple):
    """Preallocated buffers of one evaluation."""

    R: np.ndarray
    r: np.ndarray
    Jw: np.ndarray  # (n,3) angular part of the spatial Jacobian columns
    Jv: np.ndarray  # (n,3) linear part: velocity of the point at the world origin
    w: np.ndarray
    alb: np.ndarray
    ab: np.ndarray
    out: np.ndarray  # (4,) tip position + gravity potential
    Ib: np.ndarray  # (N,10) body spatial inertia about the origin: m, S (3), Θ (6)
    Wb: np.ndarray  # (N,6) body bias wrench about the origin: moment, force
    Tb: np.ndarray  # (N,9) payload rotary inertia Θ (6) and its bias moment (3)
    Fo: np.ndarray  # (n,6) own-deformation wrench of each mode: moment, force


def make_workspace(data: KernelData) -> Workspace:
    """Allocate the buffers for ``data``."""
    n = data.K.shape[0]
    N = data.jidx.shape[0]
    return Workspace(
        np.eye(3), np.zeros(3), np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(3), np.zeros(3),
        np.zeros(3), np.zeros(4),
        np.zeros((N, 10)), np.zeros((N, 6)), np.zeros((N, 9)), np.zeros((n, 6)),
    )


@njit(cache=True, fastmath=_FM, error_model="numpy", _nrt=False)
def evaluate(d, q, qd, M, c, g, ws):
    """Fill M (upper and lower), c (bias: Coriolis/centrifugal) and g (gravity) at (q, q̇).

    Kinematic coordinate order. M excludes the reflected motor inertia (added by
    :func:`accel`). Also leaves the tip position in ``out[:3]`` and the gravitational
    potential energy U_g [J] in ``out[3]``.
    """
    _evaluate_lower(d, q, qd, M, c, g, ws)
    n = q.shape[0]
    for j in range(n):
        for i in range(j):
            M[i, j] = M[j, i]


@njit(cache=True, fastmath=_FM, error_model="numpy", _nrt=False)
def _evaluate_lower(d, q, qd, M, c, g, ws):
    """:func:`evaluate` with only the lower triangle of M filled (all the Cholesky solve
    reads); the upper triangle is left untouched."""
    n = q.shape[0]
    R, r, Jw, Jv, w, alb, ab = ws.R, ws.r, ws.Jw, ws.Jv, ws.w, ws.alb, ws.ab
    Ib, Wb, Tb, Fo = ws.Ib, ws.Wb, ws.Tb, ws.Fo
    gv = d.gvec
    _midx = d.midx
    _mdir = d.mdir
    _psiL = d.psiL
    _dpsiL = d.dpsiL
    _length = d.length
    _tip_p = d.tip_p
    _tip_R = d.tip_R
    _tipI = d.tipI
    _pre_p = d.pre_p
    _pre_R = d.pre_R
    _post_p = d.post_p
    _post_R = d.post_R
    _offset = d.offset
    _nm = d.nm
    _ncol = d.ncol
    _hubI = d.hubI
    _flags = d.flags
    _axis = d.axis
    _G = d.G
    _jidx = d.jidx
    M0 = d.M0
    out = ws.out
    for i in range(n):
        c[i] = 0.0
        g[i] = 0.0
        for j in range(3):
            Jw[i, j] = 0.0
            Jv[i, j] = 0.0
    for i in range(3):
        r[i] = 0.0
        w[i] = 0.0
        alb[i] = 0.0
        ab[i] = 0.0
        for j in range(3):
            R[i, j] = 1.0 if i == j else 0.0
    Ug = 0.0
    N = _length.shape[0]
    for i in range(N):
        if _flags[i, 0]:
            _fixed(R, r, w, alb, ab, _pre_R[i], _pre_p[i])
        ji = _jidx[i]
        e0, e1, e2 = _axis[i, 0], _axis[i, 1], _axis[i, 2]
        n0, n1, n2, m0, m1, m2 = _twist(R, r, e0, e1, e2)
        Jw[ji, 0] = n0
        Jw[ji, 1] = n1
        Jw[ji, 2] = n2
        Jv[ji, 0] = m0
        Jv[ji, 1] = m1
        Jv[ji, 2] = m2
        _rotate(R, w, alb, e0, e1, e2, n0, n1, n2, q[ji] + _offset[i], qd[ji])
        if _flags[i, 1]:
            _fixed(R, r, w, alb, ab, _post_R[i], _post_p[i])
        # ---- distributed + point masses of body i (link, hub, counterweight, payload)
        nm = _nm[i]
        # bias accelerations a~ = (ab, alb x n_m + w x (w x n_m)), n_m = R e_m
        # (in registers: stores to the work arrays would force reloads of w, alb, R)
        w0, w1, w2 = w[0], w[1], w[2]
        l0, l1, l2 = alb[0], alb[1], alb[2]
        a00, a01, a02 = ab[0], ab[1], ab[2]
        a10, a11, a12 = _bias_axis(l0, l1, l2, w0, w1, w2, R[0, 0], R[1, 0], R[2, 0])
        a20, a21, a22 = _bias_axis(l0, l1, l2, w0, w1, w2, R[0, 1], R[1, 1], R[2, 1])
        a30, a31, a32 = _bias_axis(l0, l1, l2, w0, w1, w2, R[0, 2], R[1, 2], R[2, 2])
        R00, R01, R02 = R[0, 0], R[0, 1], R[0, 2]
        R10, R11, R12 = R[1, 0], R[1, 1], R[1, 2]
        R20, R21, R22 = R[2, 0], R[2, 1], R[2, 2]
        r0, r1, r2 = r[0], r[1], r[2]
        # ---- modal sums, one pass over the modes with everything in registers. With T
        # mapping the K basis vectors onto (r, e1, e2, e3), Gh = G T has the rows
        # (G_k0, G_k1, gy_k, gz_k), gy_k = sum_{b in-plane} G_k,2+b eta_b (gz_k: out-of-plane),
        # Gt = T^T G T; the same sums of etadot (dy_k, dz_k) give the bias
        # s_k = sum_m Gh_km a~_m + 2 dy_k (w x n_2) + 2 dz_k (w x n_3)
        fy0, fy1, fy2 = _cross(w0, w1, w2, 2.0 * R01, 2.0 * R11, 2.0 * R21)
        fz0, fz1, fz2 = _cross(w0, w1, w2, 2.0 * R02, 2.0 * R12, 2.0 * R22)
        gy0 = gz0 = gy1 = gz1 = dy0 = dz0 = dy1 = dz1 = 0.0  # rows 0, 1 of Gh and its rate
        t22 = t33 = t23 = 0.0  # Gt_22, Gt_33, Gt_23
        y0 = y1 = y2 = z0 = z1 = z2 = 0.0  # sum_a eta_a s_2+a, in-plane (y), out-of-plane (z)
        # axial shortening f(x) = -1/2 eta^T H(x) eta (see build.foreshortening_moments):
        # tip fL, first moment F0, second moment 2 F1, their rates and the eta-dot bias terms
        fL = fLd = fLb = F0 = F0d = F0b = F1 = F1d = 0.0
        Hf = d.Hf[i]
        ww = w0 * w0 + w1 * w1 + w2 * w2
        wn = w0 * R00 + w1 * R10 + w2 * R20
        wperp = ww - wn * wn  # |w x n1|^2
        an1 = a00 * R00 + a01 * R10 + a02 * R20  # n1 . (bias acceleration of r)
        gn1 = gv[0] * R00 + gv[1] * R10 + gv[2] * R20
        for a in range(nm):
            ca = _midx[i, a]
            dd = _mdir[i, a]
            eta = q[ca]
            etd = qd[ca]
            gk0 = _G[i, 2 + a, 0]
            gk1 = _G[i, 2 + a, 1]
            gy = gz = dy = dz = 0.0
            hl = hm = hx = hld = hmd = 0.0
            for b in range(nm):
                cb = _midx[i, b]
                gab = _G[i, 2 + a, 2 + b]
                qb = q[cb]
                qdb = qd[cb]
                if _mdir[i, b] == 0:
                    gy += gab * qb
                    dy += gab * qdb
                else:
                    gz += gab * qb
                    dz += gab * qdb
                h0 = Hf[0, a, b]
                h1 = Hf[1, a, b]
                hl += h0 * qb
                hld += h0 * qdb
                hm += h1 * qb
                hmd += h1 * qdb
                hx += Hf[2, a, b] * qb
            fL -= 0.5 * eta * hl
            fLd -= etd * hl
            fLb -= etd * hld
            F0 -= 0.5 * eta * hm
            F0d -= etd * hm
            F0b -= etd * hmd
            F1 -= 0.5 * eta * hx
            F1d -= etd * hx
            # the shortening's own-mode forces: -hm n1 . (r-double-dot bias - g) against the
            # base acceleration and gravity, hx |w x n1|^2 the centrifugal stiffening
            c[ca] += hx * wperp - hm * an1
            g[ca] += hm * gn1
            Jv[ca, 0] = -hl * R00  # the tip moves back along n1 (set again at the tip)
            Jv[ca, 1] = -hl * R10
            Jv[ca, 2] = -hl * R20
            sa0 = gk0 * a00 + gk1 * a10 + gy * a20 + gz * a30 + dy * fy0 + dz * fz0
            sa1 = gk0 * a01 + gk1 * a11 + gy * a21 + gz * a31 + dy * fy1 + dz * fz1
            sa2 = gk0 * a02 + gk1 * a12 + gy * a22 + gz * a32 + dy * fy2 + dz * fz2
            if dd == 0:  # e_d = e2
                gy0 += gk0 * eta
                gy1 += gk1 * eta
                dy0 += gk0 * etd
                dy1 += gk1 * etd
                t22 += eta * gy
                t23 += eta * gz
                y0 += eta * sa0
                y1 += eta * sa1
                y2 += eta * sa2
                e0, e1, e2 = R01, R11, R21
                # kappa = sum_m Gh_am (e_m x e_2) = (-gz, 0, Gh_a1)
                kw0 = gk1 * R02 - gz * R00
                kw1 = gk1 * R12 - gz * R10
                kw2 = gk1 * R22 - gz * R20
            else:  # e_d = e3: kappa = (gy, -Gh_a1, 0)
                gz0 += gk0 * eta
                gz1 += gk1 * eta
                dz0 += gk0 * etd
                dz1 += gk1 * etd
                t33 += eta * gz
                z0 += eta * sa0
                z1 += eta * sa1
                z2 += eta * sa2
                e0, e1, e2 = R02, R12, R22
                kw0 = gy * R00 - gk1 * R01
                kw1 = gy * R10 - gk1 * R11
                kw2 = gy * R20 - gk1 * R21
            c[ca] += e0 * sa0 + e1 * sa1 + e2 * sa2
            g[ca] -= gk0 * (e0 * gv[0] + e1 * gv[1] + e2 * gv[2])
            # own deformation against the rigid columns: the wrench (kappa_w + r x nd, nd),
            # nd = Gh_a0 n_d, kappa_w = R kappa
            nd0, nd1, nd2 = gk0 * e0, gk0 * e1, gk0 * e2
            # the shortening adds the force -hm n1 at r (first moment F0 n1)
            nd0 -= hm * R00
            nd1 -= hm * R10
            nd2 -= hm * R20
            x0, x1, x2 = _cross(r0, r1, r2, nd0, nd1, nd2)
            fo = Fo[ca]
            fo[0] = kw0 + x0
            fo[1] = kw1 + x1
            fo[2] = kw2 + x2
            fo[3] = nd0
            fo[4] = nd1
            fo[5] = nd2
        # spatial inertia of the deformed body about its base: mass, first moment S,
        # inertia tensor Theta = tr(Gamma) I - Gamma (+ hub), Gamma = int rho u u^T
        G0 = _G[i]
        mass = G0[0, 0]
        g11 = G0[1, 1] + 2.0 * F1
        trg = g11 + t22 + t33
        # h = R X R^T with X = Theta (body frame, symmetric: upper triangle), in registers
        H = _hubI[i]
        x00 = trg - g11 + H[0, 0]
        x01 = -gy1 + H[0, 1]
        x02 = -gz1 + H[0, 2]
        x11 = trg - t22 + H[1, 1]
        x12 = -t23 + H[1, 2]
        x22 = trg - t33 + H[2, 2]
        p0 = R00 * x00 + R01 * x01 + R02 * x02
        p1 = R00 * x01 + R01 * x11 + R02 * x12
        p2 = R00 * x02 + R01 * x12 + R02 * x22
        h00 = p0 * R00 + p1 * R01 + p2 * R02
        h01 = p0 * R10 + p1 * R11 + p2 * R12
        h02 = p0 * R20 + p1 * R21 + p2 * R22
        p0 = R10 * x00 + R11 * x01 + R12 * x02
        p1 = R10 * x01 + R11 * x11 + R12 * x12
        p2 = R10 * x02 + R11 * x12 + R12 * x22
        h11 = p0 * R10 + p1 * R11 + p2 * R12
        h12 = p0 * R20 + p1 * R21 + p2 * R22
        p0 = R20 * x00 + R21 * x01 + R22 * x02
        p1 = R20 * x01 + R21 * x11 + R22 * x12
        p2 = R20 * x02 + R21 * x12 + R22 * x22
        h22 = p0 * R20 + p1 * R21 + p2 * R22
        g01 = G0[0, 1] + F0
        S0 = R00 * g01 + R01 * gy0 + R02 * gz0
        S1 = R10 * g01 + R11 * gy0 + R12 * gz0
        S2 = R20 * g01 + R21 * gy0 + R22 * gz0
        # spatial inertia about the world origin (composite accumulation after the chain):
        # S_O = S + m r, Theta_O = Theta + 2 (r . v) 1 - (r v^T + v r^T), v = S + m r / 2
        v0 = S0 + 0.5 * mass * r0
        v1 = S1 + 0.5 * mass * r1
        v2 = S2 + 0.5 * mass * r2
        rv2 = 2.0 * (r0 * v0 + r1 * v1 + r2 * v2)
        ib = Ib[i]
        ib[0] = mass
        ib[1] = S0 + mass * r0
        ib[2] = S1 + mass * r1
        ib[3] = S2 + mass * r2
        ib[4] = h00 + rv2 - 2.0 * r0 * v0
        ib[5] = h11 + rv2 - 2.0 * r1 * v1
        ib[6] = h22 + rv2 - 2.0 * r2 * v2
        ib[7] = h01 - (r0 * v1 + v0 * r1)
        ib[8] = h02 - (r0 * v2 + v0 * r2)
        ib[9] = h12 - (r1 * v2 + v1 * r2)
        # bias force s_0 at r and moment about r: n_1 x s_1 + n_2 x y + n_3 x z
        g00 = G0[0, 0]
        s00 = g00 * a00 + g01 * a10 + gy0 * a20 + gz0 * a30 + dy0 * fy0 + dz0 * fz0
        s01 = g00 * a01 + g01 * a11 + gy0 * a21 + gz0 * a31 + dy0 * fy1 + dz0 * fz1
        s02 = g00 * a02 + g01 * a12 + gy0 * a22 + gz0 * a32 + dy0 * fy2 + dz0 * fz2
        s10 = g01 * a00 + g11 * a10 + gy1 * a20 + gz1 * a30 + dy1 * fy0 + dz1 * fz0
        s11 = g01 * a01 + g11 * a11 + gy1 * a21 + gz1 * a31 + dy1 * fy1 + dz1 * fz1
        s12 = g01 * a02 + g11 * a12 + gy1 * a22 + gz1 * a32 + dy1 * fy2 + dz1 * fz2
        if nm > 0:  # rates of the shortening's moments: F0-dot, F1-dot (2 w x n1), F0 bias
            fx0, fx1, fx2 = _cross(w0, w1, w2, 2.0 * R00, 2.0 * R10, 2.0 * R20)
            s00 += F0d * fx0 + F0b * R00
            s01 += F0d * fx1 + F0b * R10
            s02 += F0d * fx2 + F0b * R20
            s10 += F1d * fx0
            s11 += F1d * fx1
            s12 += F1d * fx2
        t0, t1, t2 = _cross(R00, R10, R20, s10, s11, s12)
        x0, x1, x2 = _cross(R01, R11, R21, y0, y1, y2)
        t0 += x0
        t1 += x1
        t2 += x2
        x0, x1, x2 = _cross(R02, R12, R22, z0, z1, z2)
        t0 += x0
        t1 += x1
        t2 += x2
        # hub rotary inertia: I alpha + w x I w (its M part is inside Theta), evaluated in
        # the body frame: R (H R^T alpha + (R^T w) x H R^T w)
        if _flags[i, 3]:
            wb0 = R[0, 0] * w[0] + R[1, 0] * w[1] + R[2, 0] * w[2]
            wb1 = R[0, 1] * w[0] + R[1, 1] * w[1] + R[2, 1] * w[2]
            wb2 = R[0, 2] * w[0] + R[1, 2] * w[1] + R[2, 2] * w[2]
            ab0 = R[0, 0] * alb[0] + R[1, 0] * alb[1] + R[2, 0] * alb[2]
            ab1 = R[0, 1] * alb[0] + R[1, 1] * alb[1] + R[2, 1] * alb[2]
            ab2 = R[0, 2] * alb[0] + R[1, 2] * alb[1] + R[2, 2] * alb[2]
            Iw0 = H[0, 0] * wb0 + H[0, 1] * wb1 + H[0, 2] * wb2
            Iw1 = H[1, 0] * wb0 + H[1, 1] * wb1 + H[1, 2] * wb2
            Iw2 = H[2, 0] * wb0 + H[2, 1] * wb1 + H[2, 2] * wb2
            x0, x1, x2 = _cross(wb0, wb1, wb2, Iw0, Iw1, Iw2)
            x0 += H[0, 0] * ab0 + H[0, 1] * ab1 + H[0, 2] * ab2
            x1 += H[1, 0] * ab0 + H[1, 1] * ab1 + H[1, 2] * ab2
            x2 += H[2, 0] * ab0 + H[2, 1] * ab1 + H[2, 2] * ab2
            t0 += R[0, 0] * x0 + R[0, 1] * x1 + R[0, 2] * x2
            t1 += R[1, 0] * x0 + R[1, 1] * x1 + R[1, 2] * x2
            t2 += R[2, 0] * x0 + R[2, 1] * x1 + R[2, 2] * x2
        # bias wrench about the origin (force s_0, moment t + r x s_0); gravity acts on the
        # composite mass and first moment
        x0, x1, x2 = _cross(r0, r1, r2, s00, s01, s02)
        wb = Wb[i]
        wb[0] = t0 + x0
        wb[1] = t1 + x1
        wb[2] = t2 + x2
        wb[3] = s00
        wb[4] = s01
        wb[5] = s02
        # gravity potential U = -g . (m r + S)
        Ug -= gv[0] * (mass * r[0] + S0) + gv[1] * (mass * r[1] + S1) + gv[2] * (mass * r[2] + S2)
        # ---- torsion: T = 1/2 ∫ρI_p (n1·ω + Σφ_b η̇_b)² dx (sections rotate about the axis)
        ntb = d.nt[i]
        if ntb > 0:
            _torsion(d.tidx[i], d.P[i], ntb, R, w, alb, qd, Ib[i], Wb[i], Fo, c)
        # ---- tip of the link: position, then slope rotations
        L = _length[i]
        u0 = L + fL
        u1 = 0.0
        u2 = 0.0
        ud0 = fLd
        ud1 = 0.0
        ud2 = 0.0
        for a in range(nm):
            pa = _psiL[i, a]
            if _mdir[i, a] == 0:
                u1 += pa * q[_midx[i, a]]
                ud1 += pa * qd[_midx[i, a]]
            else:
                u2 += pa * q[_midx[i, a]]
                ud2 += pa * qd[_midx[i, a]]
        if L != 0.0 or nm > 0:
            Ru0 = R[0, 0] * u0 + R[0, 1] * u1 + R[0, 2] * u2
            Ru1 = R[1, 0] * u0 + R[1, 1] * u1 + R[1, 2] * u2
            Ru2 = R[2, 0] * u0 + R[2, 1] * u1 + R[2, 2] * u2
            Rd0 = R[0, 0] * ud0 + R[0, 1] * ud1 + R[0, 2] * ud2
            Rd1 = R[1, 0] * ud0 + R[1, 1] * ud1 + R[1, 2] * ud2
            Rd2 = R[2, 0] * ud0 + R[2, 1] * ud1 + R[2, 2] * ud2
            r[0] += Ru0
            r[1] += Ru1
            r[2] += Ru2
            for a in range(nm):  # tip translation psi_a(l) n_d of everything downstream
                ca = _midx[i, a]
                dd = 1 + _mdir[i, a]
                pa = _psiL[i, a]
                Jv[ca, 0] += pa * R[0, dd]
                Jv[ca, 1] += pa * R[1, dd]
                Jv[ca, 2] += pa * R[2, dd]
            e0, e1, e2 = _cross(alb[0], alb[1], alb[2], Ru0, Ru1, Ru2)
            f0, f1, f2 = _cross(w[0], w[1], w[2], Ru0, Ru1, Ru2)
            h0, h1, h2 = _cross(w[0], w[1], w[2], f0, f1, f2)
            k0, k1, k2 = _cross(w[0], w[1], w[2], Rd0, Rd1, Rd2)
            ab[0] += e0 + h0 + 2.0 * k0 + fLb * R[0, 0]
            ab[1] += e1 + h1 + 2.0 * k1 + fLb * R[1, 0]
            ab[2] += e2 + h2 + 2.0 * k2 + fLb * R[2, 0]
        # slopes: in-plane about local z (angle w_y'), out-of-plane about local y (-w_z')
        for dd in range(2):
            e1 = 1.0 if dd == 1 else 0.0
            e2 = 1.0 - e1
            sign = 1.0 if dd == 0 else -1.0
            n0, n1, n2, m0, m1, m2 = _twist(R, r, 0.0, e1, e2)
            sang = 0.0
            sdot = 0.0
            moved = False
            for a in range(nm):
                if _mdir[i, a] == dd:
                    ca = _midx[i, a]
                    wk = sign * _dpsiL[i, a]
                    sang += wk * q[ca]
                    sdot += wk * qd[ca]
                    Jw[ca, 0] += n0 * wk
                    Jw[ca, 1] += n1 * wk
                    Jw[ca, 2] += n2 * wk
                    Jv[ca, 0] += m0 * wk
                    Jv[ca, 1] += m1 * wk
                    Jv[ca, 2] += m2 * wk
                    moved = True
            if moved:
                _rotate(R, w, alb, 0.0, e1, e2, n0, n1, n2, sang, sdot)
        if ntb > 0:  # tip twist about the local link axis
            n0, n1, n2, m0, m1, m2 = _twist(R, r, 1.0, 0.0, 0.0)
            sang = 0.0
            sdot = 0.0
            for b in range(ntb):
                cb = d.tidx[i, b]
                wk = d.tL[i, b]
                sang += wk * q[cb]
                sdot += wk * qd[cb]
                Jw[cb, 0] = n0 * wk
                Jw[cb, 1] = n1 * wk
                Jw[cb, 2] = n2 * wk
                Jv[cb, 0] = m0 * wk
                Jv[cb, 1] = m1 * wk
                Jv[cb, 2] = m2 * wk
            _rotate(R, w, alb, 1.0, 0.0, 0.0, n0, n1, n2, sang, sdot)
        if _flags[i, 4]:
            _rotary(R, w, alb, _tipI[i], Tb[i])
        if _flags[i, 2]:
            _fixed(R, r, w, alb, ab, _tip_R[i], _tip_p[i])
    # ---- composite-rigid-body projection, from the last body back to the first: column k
    # (spatial twist S_k = (Jw_k, Jv_k)) moves every body from its first one on, so
    # M[k, j] = S_j . (I_c S_k) for j <= k and c_k = S_k . W_c, g_k = -S_k . W_g with the
    # composite inertia I_c, bias wrench W_c and gravity wrench W_g of those bodies
    cm = 0.0
    cs0 = cs1 = cs2 = 0.0
    t00 = t11 = t22 = t01 = t02 = t12 = 0.0
    wm0 = wm1 = wm2 = wf0 = wf1 = wf2 = 0.0
    for i in range(N - 1, -1, -1):
        ji = _jidx[i]
        if _flags[i, 4]:  # the payload moves with the link's modes but not with joint i+1
            tb = Tb[i]
            t00 += tb[0]
            t11 += tb[1]
            t22 += tb[2]
            t01 += tb[3]
            t02 += tb[4]
            t12 += tb[5]
            wm0 += tb[6]
            wm1 += tb[7]
            wm2 += tb[8]
        for k in range(_ncol[i] - 1, ji - 1, -1):
            if k == ji:  # the joint moves body i itself
                ib = Ib[i]
                cm += ib[0]
                cs0 += ib[1]
                cs1 += ib[2]
                cs2 += ib[3]
                t00 += ib[4]
                t11 += ib[5]
                t22 += ib[6]
                t01 += ib[7]
                t02 += ib[8]
                t12 += ib[9]
                wb = Wb[i]
                wm0 += wb[0]
                wm1 += wb[1]
                wm2 += wb[2]
                wf0 += wb[3]
                wf1 += wb[4]
                wf2 += wb[5]
            o0, o1, o2 = Jw[k, 0], Jw[k, 1], Jw[k, 2]
            v0, v1, v2 = Jv[k, 0], Jv[k, 1], Jv[k, 2]
            # F = I_c S_k: moment Theta o + S x v, force m v + o x S
            x0, x1, x2 = _cross(cs0, cs1, cs2, v0, v1, v2)
            y0, y1, y2 = _cross(o0, o1, o2, cs0, cs1, cs2)
            fm0 = t00 * o0 + t01 * o1 + t02 * o2 + x0
            fm1 = t01 * o0 + t11 * o1 + t12 * o2 + x1
            fm2 = t02 * o0 + t12 * o1 + t22 * o2 + x2
            ff0 = cm * v0 + y0
            ff1 = cm * v1 + y1
            ff2 = cm * v2 + y2
            gm0, gm1, gm2 = _cross(cs0, cs1, cs2, gv[0], gv[1], gv[2])
            c[k] += o0 * wm0 + o1 * wm1 + o2 * wm2 + v0 * wf0 + v1 * wf1 + v2 * wf2
            g[k] -= (o0 * gm0 + o1 * gm1 + o2 * gm2
                     + cm * (v0 * gv[0] + v1 * gv[1] + v2 * gv[2]))
            for j in range(ji + 1, k + 1):  # later columns of body i: its modes
                M[k, j] = M0[k, j] + (Jw[j, 0] * fm0 + Jw[j, 1] * fm1 + Jw[j, 2] * fm2
                            + Jv[j, 0] * ff0 + Jv[j, 1] * ff1 + Jv[j, 2] * ff2)
            if k > ji:  # a mode also deforms body i against the columns that move it
                fo = Fo[k]
                fm0 += fo[0]
                fm1 += fo[1]
                fm2 += fo[2]
                ff0 += fo[3]
                ff1 += fo[4]
                ff2 += fo[5]
            for j in range(ji + 1):
                M[k, j] = M0[k, j] + (Jw[j, 0] * fm0 + Jw[j, 1] * fm1 + Jw[j, 2] * fm2
                            + Jv[j, 0] * ff0 + Jv[j, 1] * ff1 + Jv[j, 2] * ff2)
    out[0] = r[0]
    out[1] = r[1]
    out[2] = r[2]
    out[3] = Ug


@njit(cache=True, fastmath=_FM, error_model="numpy", _nrt=False, inline="always")
def _cholesky_solve(M, b, n):
    """Solve M x = b in place (b ← x) by Cholesky; only the lower triangle of M is read, and
    overwritten by L (its diagonal keeps 1/L_jj). Returns False if M is not positive
    definite."""
    for j in range(n):  # column j of L, and row j of the forward substitution L y = b
        s = M[j, j]
        t = b[j]
        for k in range(j):
            s -= M[j, k] * M[j, k]
            t -= M[j, k] * b[k]
        if not s > 0.0:
            return False
        inv = 1.0 / math.sqrt(s)
        M[j, j] = inv
        b[j] = t * inv
        for i in range(j + 1, n):
            t = M[i, j]
            for k in range(j):
                t -= M[i, k] * M[j, k]
            M[i, j] = t * inv
    for i in range(n - 1, -1, -1):
        t = b[i]
        for k in range(i + 1, n):
            t -= M[k, i] * b[k]
        b[i] = t * M[i, i]
    return True


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def joint_torque(d, q, qd, u, s, tau):
    """Actuator torques τ [N m] at the joints (kinematic order positions of θ).

    ``u`` (2N,): the input (N,) held over the sample, then the servo integrators ψ (N,)
    at the start of the sample; ``s`` [s] is the time since that start.
    Torque input: τ = u. Velocity servo (paper, section 2: speed-control servo
    amplifiers) with a PI velocity loop: τ = sat(Kv (u − θ̇) + Ki (ψ + u s − θ), ±τ_max),
    u in rad/s; ψ = ∫u dt is the amplifier's integral of the velocity command, so that
    Ki (ψ − θ) = Ki ∫(u − θ̇) dt is the loop's integral action (Ki = 0: a P loop).
    Viscous friction is added in :func:`accel`.
    """
    jidx = d.jidx
    Kv = d.Kv
    Ki = d.Ki
    tmax = d.tau_max
    servo = d.servo[0] == 1
    N = jidx.shape[0]
    for i in range(N):
        ji = jidx[i]
        if servo:
            t = Kv[i] * (u[i] - qd[ji])
            if Ki[i] > 0.0:
                t += Ki[i] * (u[N + i] + u[i] * s - q[ji])
            if t > tmax[i]:
                t = tmax[i]
            elif t < -tmax[i]:
                t = -tmax[i]
            tau[i] = t
        else:
            tau[i] = u[i]


@njit(cache=True, error_model="numpy", _nrt=False)
def servo_integrate(d, x, u, psi, dt):
    """Advance the servo integrators ψ (N,) in place over a held sample: ψ += u dt, then
    clamp ψ so that the PI torque at the end state x = (q, q̇) stays within ±τ_max
    (back-calculation anti-windup). ``u`` as in :func:`joint_torque`."""
    if d.servo[0] != 1:
        return
    n = x.shape[0] // 2
    jidx = d.jidx
    for i in range(jidx.shape[0]):
        psi[i] += u[i] * dt
        ki = d.Ki[i]
        if ki > 0.0:
            ji = jidx[i]
            tp = d.Kv[i] * (u[i] - x[n + ji])
            lo = x[ji] + (-d.tau_max[i] - tp) / ki
            hi = x[ji] + (d.tau_max[i] - tp) / ki
            if psi[i] < lo:
                psi[i] = lo
            elif psi[i] > hi:
                psi[i] = hi


@njit(cache=True, fastmath=_FM, error_model="numpy", _nrt=False, inline="always")
def accel(d, q, qd, u, s, qdd, M, c, g, tau, ws):
    """q̈ of M q̈ + c + g + K q + D q̇ + F_v θ̇ + F_c tanh(θ̇ / v_s) = B τ(u) (kinematic
    order; the last term the regularised Coulomb joint friction). False if M not SPD.

    ``u`` and ``s`` as in :func:`joint_torque`."""
    n = q.shape[0]
    _evaluate_lower(d, q, qd, M, c, g, ws)
    joint_torque(d, q, qd, u, s, tau)
    visc = d.visc
    Kk = d.K
    Dk = d.D
    Jm = d.Jm
    jidx = d.jidx
    for i in range(n):
        qdd[i] = -c[i] - g[i] - visc[i] * qd[i]
        M[i, i] += Jm[i]
    # K and D are block-diagonal per link and plane (bending, then torsion modes)
    nm = d.nm
    midx = d.midx
    for b in range(nm.shape[0]):
        for a1 in range(nm[b]):
            i = midx[b, a1]
            acc = 0.0
            for a2 in range(nm[b]):
                j = midx[b, a2]
                acc += Kk[i, j] * q[j] + Dk[i, j] * qd[j]
            qdd[i] -= acc
        nt = d.nt
        tidx = d.tidx
        for a1 in range(nt[b]):
            i = tidx[b, a1]
            acc = 0.0
            for a2 in range(nt[b]):
                j = tidx[b, a2]
                acc += Kk[i, j] * q[j] + Dk[i, j] * qd[j]
            qdd[i] -= acc
    coul = d.coul
    for i in range(jidx.shape[0]):
        ji = jidx[i]
        qdd[ji] += tau[i]
        if coul[ji] > 0.0:  # regularised Coulomb friction F_c tanh(θ̇ / v_s)
            qdd[ji] -= coul[ji] * math.tanh(qd[ji] / d.vstr[ji])
    return _cholesky_solve(M, qdd, n)


class RK4Work(NamedTuple):
    """Buffers of the RK4 integrator."""

    M: np.ndarray
    c: np.ndarray
    g: np.ndarray
    tau: np.ndarray
    k: np.ndarray  # (4, 2n)
    xs: np.ndarray  # (2n,)
    qdd: np.ndarray
    ue: np.ndarray  # (2N,) input then servo integrators, for batch runs
    tip0: np.ndarray  # (3,) tip position at the start of the last rk4_hold call


def make_rk4work(data: KernelData) -> RK4Work:
    """Allocate the RK4 buffers for ``data``."""
    n = data.K.shape[0]
    N = data.jidx.shape[0]
    return RK4Work(np.zeros((n, n)), np.zeros(n), np.zeros(n), np.zeros(N), np.zeros((4, 2 * n)),
                   np.zeros(2 * n), np.zeros(n), np.zeros(2 * N), np.zeros(3))


@njit(cache=True, error_model="numpy", _nrt=False)
def _deriv(d, x, u, s, out, rw, ws):
    n = x.shape[0] // 2
    ok = accel(d, x[:n], x[n:], u, s, rw.qdd, rw.M, rw.c, rw.g, rw.tau, ws)
    for i in range(n):
        out[i] = x[n + i]
        out[n + i] = rw.qdd[i]
    return ok


@njit(cache=True, fastmath=_FM, error_model="numpy", _nrt=False)
def rk4_hold(d, x, u, dt, nsub, bound, rw, ws):
    """Advance state x = (q, q̇) (kinematic order) in place over dt with u held, by nsub
    classical RK4 steps (``u`` (2N,): input and servo integrators, see
    :func:`joint_torque`; the integrators themselves advance in :func:`servo_integrate`).
    The tip position at the start state is left in ``rw.tip0``. Returns 0 on success, or
    1 + the index of the first state coordinate that became
    NaN/inf or exceeded ``bound`` in magnitude (x left at the last good sub-step), with the
    sub-step number in ``rw.xs[0]`` on failure."""
    m = x.shape[0]
    n = m // 2
    h = dt / nsub
    k = rw.k
    xs = rw.xs
    qdd = rw.qdd
    for step in range(nsub):
        ok = True
        for st in range(4):
            # stage argument: x + c_st h k_{st-1}; one call site keeps the code small
            cst = 0.0
            if st == 0:
                for i in range(m):
                    xs[i] = x[i]
            else:
                cst = h if st == 3 else 0.5 * h
                for i in range(m):
                    xs[i] = x[i] + cst * k[st - 1, i]
            ok = ok and accel(d, xs[:n], xs[n:], u, step * h + cst, qdd, rw.M, rw.c, rw.g,
                              rw.tau, ws)
            if step == 0 and st == 0:  # the first stage evaluates at the start state
                rw.tip0[0] = ws.out[0]
                rw.tip0[1] = ws.out[1]
                rw.tip0[2] = ws.out[2]
            for i in range(n):
                k[st, i] = xs[n + i]
                k[st, n + i] = qdd[i]
        bad = -1
        for i in range(m):
            xs[i] = x[i] + h / 6.0 * (k[0, i] + 2.0 * k[1, i] + 2.0 * k[2, i] + k[3, i])
            if bad < 0 and not (abs(xs[i]) <= bound):
                bad = i
        if bad >= 0 or not ok:
            if bad < 0:
                bad = 0
            xs[0] = step
            return 1 + bad
        for i in range(m):
            x[i] = xs[i]
    return 0


@njit(cache=True, error_model="numpy", _nrt=False)
def rk4_run(d, x, U, psi, dt, nsub, bound, X, tips, rw, ws):
    """Integrate over len(U) samples of length dt with U[k] held in sample k.

    X[k] receives the state at the start of sample k and X[len(U)] the final one; tips
    the tip positions there. Returns (status, k) with status as :func:`rk4_hold` and k the
    failing sample (X rows after k untouched).
    """
    n = x.shape[0] // 2
    K = U.shape[0]
    m = x.shape[0]
    for kk in range(K):
        for i in range(m):
            X[kk, i] = x[i]
        N = psi.shape[0]
        for i in range(N):
            rw.ue[i] = U[kk, i]
            rw.ue[N + i] = psi[i]
        if nsub < 1:
            evaluate(d, x[:n], x[n:], rw.M, rw.c, rw.g, ws)
            for i in range(3):
                rw.tip0[i] = ws.out[i]
        # the tip at the start of the sample comes from the first RK4 stage (same state)
        st = rk4_hold(d, x, rw.ue, dt, nsub, bound, rw, ws)
        tips[kk, 0] = rw.tip0[0]
        tips[kk, 1] = rw.tip0[1]
        tips[kk, 2] = rw.tip0[2]
        if st != 0:
            return st, kk
        servo_integrate(d, x, rw.ue, psi, dt)
    for i in range(m):
        X[K, i] = x[i]
    evaluate(d, x[:n], x[n:], rw.M, rw.c, rw.g, ws)
    tips[K, 0] = ws.out[0]
    tips[K, 1] = ws.out[1]
    tips[K, 2] = ws.out[2]
    return 0, K


@njit(cache=True, error_model="numpy")
def dopri5_advance(d, x, u, T, rtol, atol, h0, bound, A, E, rw, ws, K):
    """Adaptive Dormand-Prince 5(4) over T with u held (tableau A, error weights E from
    :mod:`flexarm.sim.integrators`); returns (status, h_last, n_steps). Kept in this file
    so that numba's cache is invalidated together with the dynamics it inlines."""
    m = x.shape[0]
    t = 0.0
    h = min(h0, T)
    xs = np.empty(m)
    xn = np.empty(m)
    ok = _deriv(d, x, u, 0.0, K[0], rw, ws)
    if not ok:
        return 1, h, 0
    nsteps = 0
    while t < T * (1.0 - 1e-14):
        if t + h > T:
            h = T - t
        for st in range(1, 7):
            c_st = 0.0
            for j in range(st):
                c_st += A[st, j]
            for i in range(m):
                acc = x[i]
                for j in range(st):
                    acc += h * A[st, j] * K[j, i]
                xs[i] = acc
            ok = _deriv(d, xs, u, t + c_st * h, K[st], rw, ws)
            if not ok:
                break
        if not ok:  # a stage left the model's range (M not positive definite): smaller step
            if h < 1e-14:
                return 1, h, nsteps
            h *= 0.2
            continue
        # 5th-order solution is the last stage's argument (FSAL)
        err = 0.0
        for i in range(m):
            xn[i] = xs[i]
            e = 0.0
            for j in range(7):
                e += E[j] * K[j, i]
            e *= h
            sc = atol + rtol * max(abs(x[i]), abs(xn[i]))
            err += (e / sc) ** 2
        err = math.sqrt(err / m)
        if not (err < 1e300):  # NaN or overflow in the stages: reject
            if h < 1e-14:
                return 1, h, nsteps
            h *= 0.2
            continue
        if err <= 1.0 or h < 1e-14:
            t += h
            nsteps += 1
            bad = -1
            for i in range(m):
                x[i] = xn[i]
                if bad < 0 and not (abs(x[i]) <= bound):
                    bad = i
            if bad >= 0:
                return 2 + bad, h, nsteps
            for i in range(m):
                K[0, i] = K[6, i]
            fac = 5.0 if err == 0.0 else min(5.0, max(0.2, 0.9 * err ** (-0.2)))
        else:
            fac = max(0.2, 0.9 * err ** (-0.2))
        h = h * fac
    return 0, h, nsteps


@njit(cache=True, fastmath=_FM, error_model="numpy", _nrt=False)
def eval_loop(d, q, qd, u, rw, ws, n):
    """Call :func:`accel` n times (for timing one evaluation from compiled code)."""
    acc = 0.0
    for _ in range(n):
        accel(d, q, qd, u, 0.0, rw.qdd, rw.M, rw.c, rw.g, rw.tau, ws)
        acc += rw.qdd[0]
    return acc


# ============================================================================================
# Gauss-Legendre collocation (2 stages, order 4) for the stiff, lightly damped arm.
#
# The equations of motion are split into a linear part with constant matrices, the elastic
# and servo stiffness K~ = K + B Ki Bᵀ and damping D~ = D + F_v + C_f + B Kv Bᵀ, and the rest
# eta = (M(q) + J_m - Ms) q̈ + c + g (+ the saturation of the servo torque, + the Coulomb
# friction less its part C_f θ̇ in D~), Ms a recent mass matrix (with the motor inertias J_m):
#
#     Ms q̈ + D~ q̇ + K~ q = p_u(t) - eta,   p_u = B (Kv u + Ki (ψ + u s))  (servo) or B u.
#
# One step of h solves the collocation equations at the Gauss nodes c_1,2 = 1/2 ∓ √3/6 for
# the stage accelerations α_1,2 by a simplified Newton iteration whose matrix holds the
# linear part exactly, I ⊗ Ms + h A ⊗ D~ + h² A² ⊗ K~ (A the Gauss matrix). With
# A = T diag(λ, λ̄) T⁻¹ it splits into one complex n x n system S = Ms + μ D~ + μ² K~, μ = h λ
# (complex symmetric with a positive definite real part: LDLᵀ without pivoting). The start
# value of the iteration solves the linear collocation equations with eta extrapolated
# (quadratically, through the two stages and the end point of the last step), so the stiff
# elastic and servo dynamics are solved exactly by the linear algebra and the Newton
# corrections only see the slow nonlinear forces. Gauss collocation is A-stable with
# |R(iy)| = 1 (no numerical damping of any mode, however stiff) and symmetric; converged,
# its energy error does not drift (Hairer, Lubich & Wanner, Geometric Numerical
# Integration, ch. II.1 and XI).
#
# Regularised Coulomb friction F_c tanh(θ̇ / v_s) has the slope c(θ̇) = F_c / v_s sech²(θ̇ / v_s),
# large near rest (F_c / v_s) and vanishing in sliding. The Newton matrix carries the slope
# C_f = c(θ̇_lo) at the smallest |θ̇| the joint is predicted to reach before the next
# factorisation, θ̇_lo = max(0, |θ̇| - 2 H |θ̈|) (H the steps until then), so that
# 0 <= c <= C_f over the step and the simplified Newton iteration contracts however stiff the
# friction, |μ (c - C_f)| / |Ms + μ C_f| < 1 (Re μ > 0); a stuck joint is then the linear
# viscous F_c / v_s of the matrix, a sliding one a nearly constant force. Where a stage
# meets a slope far from C_f (a stick or slip the prediction missed) the contraction can
# approach 1 with small corrections: such a step converges only on its own measured
# contraction (:func:`_friction_stiffer`); where the slope there exceeds C_f the matrix takes
# the stages' slope (Newton on the friction, up to 3 times a step). A step that does not
# converge fails, and the sample is retried with shorter steps.
# ============================================================================================

_KAPPA_EVERY = 8  # a second Newton iteration (to measure the contraction) at least every ... steps
_KMAX = 10  # Newton iterations per step before the step counts as failed


class GaussWork(NamedTuple):
    """Buffers and state of the Gauss collocation stepper (:func:`gauss_hold`).

    The start value of each step extrapolates, through the two stages and the end point of
    the last step (k = 0, 1, 2), eta = F + (M + J_m) α - Ms α with F = c + g + (saturation).

    ``ist`` (int): 0 valid history points (0: not started), 1 sub-steps per held sample m,
    2 steps since the contraction was measured, 3 minimum m, 4 maximum m, 5 steps since
    the last factorisation, 6 refactor every ... steps, 7 last failure (1: Newton did not
    converge, 2: not finite), 8 K~ and D~ diagonal.
    ``fst`` (float): 0 Newton contraction κ, 1 largest κ of the current sample, 2 step of
    the factorisation (negative: refactor), 3 atol, 4 rtol, 5 κ above which m doubles,
    6 sample period (time scale of the joint coordinates in the norm), 7 κ above which an
    older matrix is refactored, 8 largest ratio of the step error estimate to its share of
    ``defect_tol`` in the sample, 9 the coordinate it came from, 10 ``defect_tol``.
    ``stats``: 0 dynamics evaluations, 1 steps, 2 Newton iterations, 3 factorisations,
    4 rejected samples, 5 samples, 6 largest m, 7 sum of m over the samples, 8 samples
    whose first sub-step was graded (a velocity command jump).
    """

    M: np.ndarray  # (n,n) mass matrix of the current evaluation (lower triangle)
    c: np.ndarray
    g: np.ndarray
    tau: np.ndarray  # (N,)
    Ms: np.ndarray  # (n,n) mass matrix with motor inertias inside the factorisation
    Sr: np.ndarray  # (n,n) L (strict lower) and 1/D (diagonal) of Ms + μ D~ + μ² K~: real
    Si: np.ndarray  # (n,n) and imaginary part
    wr: np.ndarray  # (n,) scratch of the factorisation (real, imaginary)
    wi: np.ndarray
    rr: np.ndarray  # (n,) right-hand side / solution (real, imaginary)
    ri: np.ndarray
    al: np.ndarray  # (2,n) stage accelerations
    fh: np.ndarray  # (3,n) history: F at the points k
    wh: np.ndarray  # (3,n) (M + J_m) α at the points k
    ah: np.ndarray  # (3,n) α at the points k
    th: np.ndarray  # (3,) their times relative to the start of the current step [s]
    rho: np.ndarray  # (2,n) residuals
    Qs: np.ndarray  # (2,n) stage positions
    Vs: np.ndarray  # (2,n) stage velocities
    pu: np.ndarray  # (2,n) linear input forcing at the stages
    w: np.ndarray  # (n,) scratch
    w2: np.ndarray  # (n,) scratch
    Kt: np.ndarray  # (n,n) K~
    Dt: np.ndarray  # (n,n) D~
    kd: np.ndarray  # (n,) diagonal of K~
    dd: np.ndarray  # (n,) diagonal of D~
    om: np.ndarray  # (n,) rate of each coordinate in the norm [1/s]
    tip: np.ndarray  # (3,) tip position at the last end point
    xs: np.ndarray  # (2n,) saved at the sample start (to retry with smaller steps)
    ist: np.ndarray  # (8,) int64
    fst: np.ndarray  # (8,)
    stats: np.ndarray  # (8,)
    tab: np.ndarray  # (7,2): rows 0-1 A, 2-3 A², 4 c, 5 b, 6 bᵀA
    ctab: np.ndarray  # (5,) complex: row 1 of T⁻¹ (2), column 1 of T (2), λ
    dn: np.ndarray  # (8,) correction norms of the Newton iterations of the last step
    up: np.ndarray  # (N,) input of the previous held sample
    lin: np.ndarray  # (N,) int64: 1 if the joint's actuator is in the linear model
    cf: np.ndarray  # (n,) Coulomb friction slope C_f in D~ [N m s/rad] (0 off the joints)


def gauss_tableau() -> tuple[np.ndarray, np.ndarray]:
    """The 2-stage Gauss-Legendre tableau packed for the kernels: ``tab`` (7, 2) with A,
    A², c, b, bᵀA and ``ctab`` (5,) with row 1 of T⁻¹, column 1 of T and λ, where
    A = T diag(λ, λ̄) T⁻¹ (λ = (3 + i√3)/12)."""
    s3 = math.sqrt(3.0)
    A = np.array([[0.25, 0.25 - s3 / 6], [0.25 + s3 / 6, 0.25]])
    c = np.array([0.5 - s3 / 6, 0.5 + s3 / 6])
    b = np.array([0.5, 0.5])
    lam, T = np.linalg.eig(A)
    k = int(np.argmax(lam.imag))
    Tc = np.empty((2, 2), complex)
    Tc[:, 0] = T[:, k]
    Tc[:, 1] = np.conj(T[:, k])
    Ti = np.linalg.inv(Tc)
    tab = np.vstack([A, A @ A, c, b, b @ A])
    ctab = np.array([Ti[0, 0], Ti[0, 1], Tc[0, 0], Tc[1, 0], lam[k]])
    return tab, ctab


def make_gausswork(data: KernelData, period: float, atol: float = 1e-7, rtol: float = 0.0,
                   kappa_hi: float = 0.1, m_min: int = 1, m_max: int = 4096,
                   refactor_every: int = 2, kappa_refactor: float = 0.05,
                   defect_tol: float = 1e-4) -> GaussWork:
    """Allocate the Gauss stepper for ``data``: the linear model K~, D~ (with the servo
    gains when the arm has velocity servos), Newton tolerances ``atol`` [m or rad] and
    ``rtol`` on the displacement amplitude of each coordinate, sub-steps per held sample
    between ``m_min`` and ``m_max`` (doubled while the Newton contraction exceeds
    ``kappa_hi`` or the estimated error of the linear dynamics exceeds ``defect_tol``
    [m or rad per held sample]), the matrix refactored every ``refactor_every`` steps (or
    when the contraction exceeds ``kappa_refactor``); ``period`` [s] is the held sample
    length."""
    n = data.K.shape[0]
    N = data.jidx.shape[0]
    Kt = data.K.copy()
    Dt = data.D.copy()
    Dt[np.diag_indices(n)] += data.visc
    cf = data.coul / data.vstr  # the rest slope F_c / v_s until the first factorisation
    Dt[np.diag_indices(n)] += cf
    if data.servo[0] == 1:
        for a in range(N):
            ja = data.jidx[a]
            if data.Ki[a] > 0:
                Kt[ja, ja] += data.Ki[a]
            Dt[ja, ja] += data.Kv[a]
    tab, ctab = gauss_tableau()
    ist = np.zeros(10, np.int64)
    ist[1] = ist[3] = max(1, int(m_min))
    # clamped-mass modes make K and D diagonal up to rounding (|K_ab| ~ 1e-15 K_aa): such
    # entries are dropped, so that K~ q + D~ v takes O(n)
    for A in (Kt, Dt):
        dg = np.sqrt(np.abs(np.diag(A)))
        A[np.abs(A) <= 1e-12 * np.outer(dg, dg)] = 0.0
    ist[8] = int(np.count_nonzero(Kt - np.diag(np.diag(Kt))) == 0
                 and np.count_nonzero(Dt - np.diag(np.diag(Dt))) == 0)
    ist[4] = max(int(m_max), ist[3])
    ist[6] = max(1, int(refactor_every))
    fst = np.array([0.5, 0.0, -1.0, atol, rtol, kappa_hi, period, kappa_refactor, 0.0, 0.0,
                    defect_tol, 0.0])
    z = np.zeros
    return GaussWork(
        z((n, n)), z(n), z(n), z(N), z((n, n)), z((n, n)), z((n, n)), z(n), z(n), z(n), z(n),
        z((2, n)), z((3, n)), z((3, n)), z((3, n)), z(3), z((2, n)), z((2, n)), z((2, n)),
        z((2, n)), z(n), z(n), Kt, Dt, np.diag(Kt).copy(), np.diag(Dt).copy(), np.ones(n), z(3),
        z(2 * n), ist, fst, z(10), tab, ctab, z(8), z(N), np.ones(N, np.int64), cf)


@njit(cache=True, fastmath={"contract"}, error_model="numpy", _nrt=False)
def _gauss_factor(Sr, Si, wr, wi, Ms, Kt, Dt, mur, mui, n):
    """LDLᵀ of the complex symmetric S = Ms + μ Dt + μ² Kt, left-looking, with real and
    imaginary parts in separate arrays (Sr, Si: L in the strict lower triangle, 1/D on the
    diagonal; wr, wi scratch). False if a pivot vanishes or is not finite."""
    m2r = mur * mur - mui * mui
    m2i = 2.0 * mur * mui
    for i in range(n):
        for j in range(i + 1):
            Sr[i, j] = Ms[i, j] + mur * Dt[i, j] + m2r * Kt[i, j]
            Si[i, j] = mui * Dt[i, j] + m2i * Kt[i, j]
    for j in range(n):
        dr = Sr[j, j]
        di = Si[j, j]
        for k in range(j):  # w_k = L_jk D_k; d = S_jj - sum_k L_jk w_k
            lr = Sr[j, k]
            li = Si[j, k]
            Dr = Sr[k, k]
            Di = Si[k, k]
            tr = lr * Dr - li * Di
            ti = lr * Di + li * Dr
            wr[k] = tr
            wi[k] = ti
            dr -= lr * tr - li * ti
            di -= lr * ti + li * tr
        den = dr * dr + di * di
        if not (den > 0.0 and den < 1e300):
            return False
        Sr[j, j] = dr
        Si[j, j] = di
        ir = dr / den
        ii = -di / den
        for i in range(j + 1, n):  # L_ij = (S_ij - sum_k L_ik w_k) / d
            tr = Sr[i, j]
            ti = Si[i, j]
            for k in range(j):
                ar = Sr[i, k]
                ai = Si[i, k]
                tr -= ar * wr[k] - ai * wi[k]
                ti -= ar * wi[k] + ai * wr[k]
            Sr[i, j] = tr * ir - ti * ii
            Si[i, j] = tr * ii + ti * ir
    for j in range(n):
        dr = Sr[j, j]
        di = Si[j, j]
        den = dr * dr + di * di
        Sr[j, j] = dr / den
        Si[j, j] = -di / den
    return True


@njit(cache=True, fastmath={"contract"}, error_model="numpy", _nrt=False)
def _gauss_solve(Sr, Si, br, bi, n):
    """Solve (L D Lᵀ) x = b in place (b = br + i bi) with the factor of
    :func:`_gauss_factor`."""
    for i in range(n):  # L y = b
        tr = br[i]
        ti = bi[i]
        for k in range(i):
            tr -= Sr[i, k] * br[k] - Si[i, k] * bi[k]
            ti -= Sr[i, k] * bi[k] + Si[i, k] * br[k]
        br[i] = tr
        bi[i] = ti
    for i in range(n):  # y <- D^-1 y
        tr = br[i]
        ti = bi[i]
        dr = Sr[i, i]
        di = Si[i, i]
        br[i] = tr * dr - ti * di
        bi[i] = tr * di + ti * dr
    for i in range(n - 1, -1, -1):  # Lᵀ x = y
        tr = br[i]
        ti = bi[i]
        for k in range(i + 1, n):
            tr -= Sr[k, i] * br[k] - Si[k, i] * bi[k]
            ti -= Sr[k, i] * bi[k] + Si[k, i] * br[k]
        br[i] = tr
        bi[i] = ti


@njit(cache=True, error_model="numpy", _nrt=False)
def _lin_force(gw, q, v, out):
    """out = K~ q + D~ v (diagonal K~, D~, the usual case with clamped-mass modes, in
    O(n); else dense)."""
    n = q.shape[0]
    kd = gw.kd
    dd = gw.dd
    if gw.ist[8] == 1:
        for i in range(n):
            out[i] = kd[i] * q[i] + dd[i] * v[i]
    else:
        Kt = gw.Kt
        Dt = gw.Dt
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += Kt[i, j] * q[j] + Dt[i, j] * v[j]
            out[i] = acc


@njit(cache=True, error_model="numpy", _nrt=False)
def _input_forcing(d, lin, u, s, pu):
    """The linear input forcing p_u = B (Kv u + Ki (ψ + u s)) (servo) or B u (torque), for
    the joints whose actuator is in the linear model (``lin[a]`` = 1; a saturated servo
    is not)."""
    n = pu.shape[0]
    for i in range(n):
        pu[i] = 0.0
    jidx = d.jidx
    N = jidx.shape[0]
    servo = d.servo[0] == 1
    for a in range(N):
        if lin[a] == 0:
            continue
        if servo:
            p = d.Kv[a] * u[a]
            if d.Ki[a] > 0.0:
                p += d.Ki[a] * (u[N + a] + u[a] * s)
        else:
            p = u[a]
        pu[jidx[a]] = p


@njit(cache=True, error_model="numpy", _nrt=False)
def _joint_forcing(d, lin, q, v, u, s, tau, pu, eta):
    """Actuator torques τ at (q, q̇) (:func:`joint_torque`), the linear input forcing p_u
    (:func:`_input_forcing`) into ``pu`` and the part of Bτ the linear model misses added
    to ``eta``: p_u - Kv θ̇ - Ki θ - τ for a joint in the linear model (zero unless its
    servo saturates), -τ for one that is not. Returns True if the joints at their torque
    limit are not those ``lin`` takes out of the linear model."""
    joint_torque(d, q, v, u, s, tau)
    _input_forcing(d, lin, u, s, pu)
    jidx = d.jidx
    N = jidx.shape[0]
    servo = d.servo[0] == 1
    other = False
    for a in range(N):
        ja = jidx[a]
        if servo and (abs(tau[a]) >= d.tau_max[a]) == (lin[a] == 1):
            other = True
        if lin[a] == 0:
            eta[ja] -= tau[a]
            continue
        if servo:
            li = d.Kv[a] * v[ja]
            if d.Ki[a] > 0.0:
                li += d.Ki[a] * q[ja]
        else:
            li = 0.0
        eta[ja] += pu[ja] - li - tau[a]
    return other


@njit(cache=True, fastmath=_FM, error_model="numpy", _nrt=False)
def _inertia_force(M, Jm, a, out):
    """out = (M + J_m) a with M's lower triangle (symmetric)."""
    n = a.shape[0]
    for i in range(n):
        out[i] = 0.0
    for i in range(n):
        ai = a[i]
        acc = (M[i, i] + Jm[i]) * ai
        for j in range(i):
            mij = M[i, j]
            acc += mij * a[j]
            out[j] += mij * ai
        out[i] += acc


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _friction_rest(d, gw, V, F):
    """F += F_c tanh(θ̇ / v_s) - C_f θ̇ at the Coulomb joints: the friction D~ misses."""
    jidx = d.jidx
    coul = d.coul
    for a in range(jidx.shape[0]):
        ja = jidx[a]
        if coul[ja] > 0.0:
            F[ja] += coul[ja] * math.tanh(V[ja] / d.vstr[ja]) - gw.cf[ja] * V[ja]


@njit(cache=True, error_model="numpy", _nrt=False)
def _friction_slope(d, gw, v, h, stage):
    """Set C_f of each Coulomb joint (module comment above) for steps of h from the point
    with rates v and accelerations gw.ah[2] (``stage`` False), or to the largest slope at
    the current stage rates gw.Vs (``stage`` True, within a step), with D~ and the
    history's F (the stages and v) to match."""
    jidx = d.jidx
    coul = d.coul
    H = (gw.ist[6] + 1) * h
    for a in range(jidx.shape[0]):
        ja = jidx[a]
        if not coul[ja] > 0.0:
            continue
        c0 = coul[ja] / d.vstr[ja]
        if stage:
            t0 = math.tanh(gw.Vs[0, ja] / d.vstr[ja])
            t1 = math.tanh(gw.Vs[1, ja] / d.vstr[ja])
            cn = c0 * (1.0 - min(t0 * t0, t1 * t1))
        else:
            vlo = abs(v[ja]) - 2.0 * H * abs(gw.ah[2, ja])
            t = math.tanh(vlo / d.vstr[ja]) if vlo > 0.0 else 0.0
            cn = c0 * (1.0 - t * t)
        dc = gw.cf[ja] - cn
        if dc == 0.0:
            continue
        gw.cf[ja] = cn
        on = d.servo[0] == 1 and gw.lin[a] == 1
        gw.Dt[ja, ja] = d.D[ja, ja] + d.visc[ja] + cn + (d.Kv[a] if on else 0.0)
        gw.dd[ja] = gw.Dt[ja, ja]
        # the history's F = ... - C_f θ̇ at its points: stages (Vs) and end point (v)
        gw.fh[0, ja] += dc * gw.Vs[0, ja]
        gw.fh[1, ja] += dc * gw.Vs[1, ja]
        gw.fh[2, ja] += dc * v[ja]


@njit(cache=True, error_model="numpy", _nrt=False)
def _friction_stiffer(d, gw, h):
    """1 if at a stage velocity (gw.Vs) a Coulomb joint's friction slope c is below the
    matrix's C_f by more than 0.1 Ms_jj / h (its own share of the Newton contraction above
    ~0.03: a slowly contracting iteration with small corrections), 2 if one is above it so
    (the iteration may diverge), else 0. Either way the contraction of earlier steps says
    nothing about this one."""
    jidx = d.jidx
    coul = d.coul
    out = 0
    for a in range(jidx.shape[0]):
        ja = jidx[a]
        if not coul[ja] > 0.0:
            continue
        for st in range(2):
            t = math.tanh(gw.Vs[st, ja] / d.vstr[ja])
            c = coul[ja] / d.vstr[ja] * (1.0 - t * t)
            e = h * (c - gw.cf[ja])
            if e > 0.1 * gw.Ms[ja, ja]:
                return 2
            if -e > 0.1 * gw.Ms[ja, ja]:
                out = 1
    return out


@njit(cache=True, error_model="numpy", _nrt=False)
def _gauss_residual(d, gw, ws, st, s, u):
    """Evaluate the dynamics at stage ``st`` (Qs, Vs, α) and store the collocation
    residual rho[st] = (M + J_m) α + F + K~ Q + D~ V - p_u (force units); F, (M + J_m) α
    and α go to the history point ``st``."""
    Q = gw.Qs[st]
    V = gw.Vs[st]
    a = gw.al[st]
    n = Q.shape[0]
    _evaluate_lower(d, Q, V, gw.M, gw.c, gw.g, ws)
    F = gw.fh[st]
    W = gw.wh[st]
    ah = gw.ah[st]
    for i in range(n):
        F[i] = gw.c[i] + gw.g[i]
        ah[i] = a[i]
    _friction_rest(d, gw, V, F)
    _joint_forcing(d, gw.lin, Q, V, u, s, gw.tau, gw.pu[st], F)
    _inertia_force(gw.M, d.Jm, a, W)
    w = gw.w
    _lin_force(gw, Q, V, w)
    rho = gw.rho[st]
    pu = gw.pu[st]
    for i in range(n):
        rho[i] = W[i] + F[i] + w[i] - pu[i]
    gw.stats[0] += 1


@njit(cache=True, error_model="numpy", _nrt=False)
def _gauss_endpoint(d, gw, ws, x, u, s, ac):
    """Evaluate at the step end x = (q, q̇) with the acceleration ``ac`` of the collocation
    polynomial there: history point 2 and the tip position (M stays in gw.M). Returns True
    if a servo's saturation changed the linear model (:func:`_servo_model`)."""
    n = x.shape[0] // 2
    q = x[:n]
    v = x[n:]
    _evaluate_lower(d, q, v, gw.M, gw.c, gw.g, ws)
    F = gw.fh[2]
    ah = gw.ah[2]
    for i in range(n):
        F[i] = gw.c[i] + gw.g[i]
        ah[i] = ac[i]
    _friction_rest(d, gw, v, F)
    switched = False
    if _joint_forcing(d, gw.lin, q, v, u, s, gw.tau, gw.w2, F):
        # a servo reached or left its torque limit: switch the linear model and form F
        # again with it
        _servo_model(d, gw)
        for i in range(n):
            F[i] = gw.c[i] + gw.g[i]
        _friction_rest(d, gw, v, F)
        _joint_forcing(d, gw.lin, q, v, u, s, gw.tau, gw.w2, F)
        switched = True
    _inertia_force(gw.M, d.Jm, ac, gw.wh[2])
    gw.th[2] = 0.0
    gw.tip[0] = ws.out[0]
    gw.tip[1] = ws.out[1]
    gw.tip[2] = ws.out[2]
    gw.stats[0] += 1
    return switched


@njit(cache=True, error_model="numpy", _nrt=False)
def _servo_model(d, gw):
    """Take the servo gains of the joints at their torque limit (gw.tau) out of the linear
    model (K~, D~ and p_u: a saturated servo gives a constant torque) and put those of
    the others in; the matrix is refactored at the next step."""
    if d.servo[0] != 1:
        return
    jidx = d.jidx
    tau = gw.tau
    for a in range(jidx.shape[0]):
        ja = jidx[a]
        on = 0 if abs(tau[a]) >= d.tau_max[a] else 1
        gw.lin[a] = on
        gw.Kt[ja, ja] = d.K[ja, ja] + (d.Ki[a] if (on == 1 and d.Ki[a] > 0.0) else 0.0)
        gw.Dt[ja, ja] = d.D[ja, ja] + d.visc[ja] + gw.cf[ja] + (d.Kv[a] if on == 1 else 0.0)
        gw.kd[ja] = gw.Kt[ja, ja]
        gw.dd[ja] = gw.Dt[ja, ja]
    gw.fst[2] = -1.0


@njit(cache=True, error_model="numpy", _nrt=False)
def _gauss_refactor(d, gw, h, from_m, v, stage):
    """Factor S for the step h; with ``from_m`` first take Ms = M + J_m from the last
    evaluation (gw.M, lower triangle); the Coulomb slopes C_f from the rates ``v`` of the
    end point, or with ``stage`` from the current stages (:func:`_friction_slope`)."""
    n = gw.Ms.shape[0]
    _friction_slope(d, gw, v, h, stage)
    Ms = gw.Ms
    if from_m:
        M = gw.M
        for i in range(n):
            for j in range(i):
                Ms[i, j] = M[i, j]
                Ms[j, i] = M[i, j]
            Ms[i, i] = M[i, i] + d.Jm[i]
    mu = h * gw.ctab[4]
    ok = _gauss_factor(gw.Sr, gw.Si, gw.wr, gw.wi, Ms, gw.Kt, gw.Dt, mu.real, mu.imag, n)
    T = gw.fst[6]
    for i in range(n):
        k = gw.Kt[i, i]
        w = math.sqrt(k / Ms[i, i]) if k > 0.0 and Ms[i, i] > 0.0 else 0.0
        gw.om[i] = w if w * T > 1.0 else 1.0 / T
    gw.fst[2] = h
    gw.ist[5] = 0
    gw.stats[3] += 1
    return ok


@njit(cache=True, error_model="numpy", _nrt=False)
def gauss_begin(d, x, u, gw, ws):
    """Start the stepper at state x (kinematic order) with input ``u`` (2N: input, servo
    integrators): evaluate there and take its mass matrix; no history yet."""
    n = x.shape[0] // 2
    for i in range(n):
        gw.w[i] = 0.0
    _gauss_endpoint(d, gw, ws, x, u, 0.0, gw.w)
    Ms = gw.Ms
    M = gw.M
    for i in range(n):
        for j in range(i):
            Ms[i, j] = M[i, j]
            Ms[j, i] = M[i, j]
        Ms[i, i] = M[i, i] + d.Jm[i]
    for a in range(gw.up.shape[0]):  # a velocity command at the joint rates is no jump
        gw.up[a] = x[n + d.jidx[a]]
    gw.ist[0] = 1
    gw.ist[2] = 0
    gw.fst[2] = -1.0


@njit(cache=True, inline="always")
def _lag3(t, t0, t1, t2):
    """Lagrange weights of the nodes t0, t1, t2 at t."""
    return ((t - t1) * (t - t2) / ((t0 - t1) * (t0 - t2)),
            (t - t0) * (t - t2) / ((t1 - t0) * (t1 - t2)),
            (t - t0) * (t - t1) / ((t2 - t0) * (t2 - t1)))


@njit(cache=True, error_model="numpy", _nrt=False)
def _gauss_step(d, x, u, s0, h, gw, ws):
    """One collocation step of h from x (in place) with input u held, s0 [s] the time since
    the start of the held sample. Returns 0, 1 (Newton did not converge) or 2 (non-finite)."""
    n = x.shape[0] // 2
    q = x[:n]
    v = x[n:]
    tab = gw.tab
    ct = gw.ctab
    ist = gw.ist
    fst = gw.fst
    if fst[2] != h:
        if not _gauss_refactor(d, gw, h, False, v, False):
            return 2
    fresh = ist[5] == 0  # the matrix was factored for this step
    c0 = tab[4, 0]
    c1 = tab[4, 1]
    # row 1 of T⁻¹ (u0, u1) and 2 x column 1 of T (t0, t1), real and imaginary parts
    u0r = ct[0].real
    u0i = ct[0].imag
    u1r = ct[1].real
    u1i = ct[1].imag
    t0r = 2.0 * ct[2].real
    t0i = 2.0 * ct[2].imag
    t1r = 2.0 * ct[3].real
    t1i = 2.0 * ct[3].imag
    rr = gw.rr
    ri = gw.ri
    al = gw.al
    Qs = gw.Qs
    Vs = gw.Vs
    w = gw.w
    Ms = gw.Ms
    fh = gw.fh
    wh = gw.wh
    ah = gw.ah
    th = gw.th
    rho = gw.rho
    # ---- start value: the linear collocation equations with eta extrapolated
    for i in range(n):
        rr[i] = 0.0
        ri[i] = 0.0
    full = ist[0] >= 3
    ta = c0 * h
    tb = c1 * h
    if full:
        la0, la1, la2 = _lag3(ta, th[0], th[1], th[2])
        lb0, lb1, lb2 = _lag3(tb, th[0], th[1], th[2])
    else:
        la0, la1, la2 = 0.0, 0.0, 1.0
        lb0, lb1, lb2 = 0.0, 0.0, 1.0
    for i in range(n):  # the extrapolated α at the two stages
        Vs[0, i] = la0 * ah[0, i] + la1 * ah[1, i] + la2 * ah[2, i]
        Vs[1, i] = lb0 * ah[0, i] + lb1 * ah[1, i] + lb2 * ah[2, i]
    for i in range(n):  # Ms times both in one pass
        acc0 = 0.0
        acc1 = 0.0
        for j in range(n):
            mij = Ms[i, j]
            acc0 += mij * Vs[0, j]
            acc1 += mij * Vs[1, j]
        rho[0, i] = acc0
        rho[1, i] = acc1
    for st in range(2):
        tt = ta if st == 0 else tb
        l0 = la0 if st == 0 else lb0
        l1 = la1 if st == 0 else lb1
        l2 = la2 if st == 0 else lb2
        for i in range(n):
            Qs[st, i] = q[i] + tt * v[i]
        _lin_force(gw, Qs[st], v, w)
        pu = gw.pu[st]
        _input_forcing(d, gw.lin, u, s0 + tt, pu)
        ur = u0r if st == 0 else u1r
        ui = u0i if st == 0 else u1i
        for i in range(n):
            e = (l0 * (fh[0, i] + wh[0, i]) + l1 * (fh[1, i] + wh[1, i])
                 + l2 * (fh[2, i] + wh[2, i]) - rho[st, i])
            b = pu[i] - e - w[i]
            rr[i] += ur * b
            ri[i] += ui * b
    _gauss_solve(gw.Sr, gw.Si, rr, ri, n)
    for i in range(n):
        al[0, i] = t0r * rr[i] - t0i * ri[i]
        al[1, i] = t1r * rr[i] - t1i * ri[i]
    # ---- simplified Newton on the collocation equations
    # tolerance per unit time: a step of h gets h / T of the sample's tolerance
    tf = h / fst[6] if h < fst[6] else 1.0
    atol = fst[3] * tf
    rtol = fst[4] * tf
    kap = fst[0]
    measured = False
    sharp = False
    conv = False
    dn0 = 0.0
    ba0 = tab[6, 0]
    ba1 = tab[6, 1]
    b0 = tab[5, 0]
    b1 = tab[5, 1]
    om = gw.om
    stiff = False  # a Coulomb joint stiffer than the matrix (:func:`_friction_stiffer`)
    it0 = 0  # the iteration the contraction is measured from (after the last new matrix)
    nupd = 0
    for it in range(_KMAX):
        for st in range(2):
            for i in range(n):
                a0 = al[0, i]
                a1 = al[1, i]
                Vs[st, i] = v[i] + h * (tab[st, 0] * a0 + tab[st, 1] * a1)
                Qs[st, i] = q[i] + h * tab[4, st] * v[i] + h * h * (tab[2 + st, 0] * a0
                                                                 + tab[2 + st, 1] * a1)
        _gauss_residual(d, gw, ws, 0, s0 + c0 * h, u)
        _gauss_residual(d, gw, ws, 1, s0 + c1 * h, u)
        fs = _friction_stiffer(d, gw, h)
        if fs > 0:
            stiff = True
            if fs == 2 and nupd < 3:  # Newton on the friction: the matrix with the stages' slope
                if not _gauss_refactor(d, gw, h, False, v, True):
                    return 2
                nupd += 1
                it0 = it
        for i in range(n):
            rr[i] = -(u0r * rho[0, i] + u1r * rho[1, i])
            ri[i] = -(u0i * rho[0, i] + u1i * rho[1, i])
        _gauss_solve(gw.Sr, gw.Si, rr, ri, n)
        dn = 0.0
        for i in range(n):
            da0 = t0r * rr[i] - t0i * ri[i]
            da1 = t1r * rr[i] - t1i * ri[i]
            al[0, i] += da0
            al[1, i] += da1
            dq = h * h * (ba0 * da0 + ba1 * da1)
            dv = h * (b0 * da0 + b1 * da1) / om[i]
            vi = v[i] / om[i]
            e = math.sqrt(dq * dq + dv * dv) / (atol + rtol * math.sqrt(q[i] * q[i] + vi * vi))
            if not (e <= dn):
                dn = e
        gw.stats[2] += 1
        if it < 8:
            gw.dn[it] = dn
        if not (dn < 1e300):
            return 2
        if it == it0:
            dn0 = dn
            if dn <= 0.1 and not stiff:  # a tenth of the tolerance: converged for any κ < 0.9
                conv = True
                break
        else:
            kap = (dn / dn0) ** (1.0 / (it - it0))
            measured = True
            if stiff:  # only this step's own contraction counts
                kk = min(kap, 0.9)
                if kk / (1.0 - kk) * dn <= 1.0:
                    conv = True
                    break
            elif dn <= 1.0:  # below the tolerance (also where the iteration meets its floor)
                conv = True
                break
            sharp = True  # a contraction measured above the tolerance
            # the first corrections may grow (a complex pair of the iteration matrix turns
            # the error over); a contraction above 0.9 over three or more iterations fails
            if it - it0 >= 3 and kap >= 0.9:
                return 1
        if not stiff and not (it == 0 and dn > 1.0 and (ist[2] >= _KAPPA_EVERY or ist[0] < 3)):
            kk = min(kap, 0.9)
            if kk / (1.0 - kk) * dn <= 1.0:
                conv = True
                break
    if not conv:
        return 1
    if measured:
        fst[0] = max(kap, 1e-6)
        ist[2] = 0
        # the step control trusts a fresh matrix and corrections above the tolerance (below
        # it the iteration meets its floor, not its contraction)
        if fresh and sharp and kap > fst[1]:
            fst[1] = kap
    else:
        ist[2] += 1
    # ---- the step's end and its history point
    for i in range(n):
        a0 = al[0, i]
        a1 = al[1, i]
        qi = q[i]
        x[i] = qi + h * v[i] + h * h * (ba0 * a0 + ba1 * a1)
        x[n + i] = v[i] + h * (b0 * a0 + b1 * a1)
        w[i] = a0 + (a1 - a0) * (1.0 - c0) / (c1 - c0)
    th[0] = (c0 - 1.0) * h
    th[1] = (c1 - 1.0) * h
    switched = _gauss_endpoint(d, gw, ws, x, u, s0 + h, w)
    # error estimate of the linear dynamics: the defect of the collocation polynomial at
    # the step end (force units) mapped to a displacement by the step's Newton matrix,
    # h² S⁻¹ ρ_end, each mode weighted by μ²ω²/(1 + μ²ω²) (≈ (ωh)²/12 when resolved,
    # whose local error the plain defect overstates by ≈ 60/(ωh); 1 when not resolved,
    # where it measures the amplitude of the excited mode): h² S⁻¹ μ² K~ S⁻¹ ρ_end
    _lin_force(gw, x[:n], x[n:], w)
    pe = gw.w2
    _input_forcing(d, gw.lin, u, s0 + h, pe)
    for i in range(n):
        rr[i] = wh[2, i] + fh[2, i] + w[i] - pe[i]
        ri[i] = 0.0
    _gauss_solve(gw.Sr, gw.Si, rr, ri, n)
    # weight each mode by mu^2 w^2 / (1 + mu^2 w^2): second solve with mu^2 K~
    mu = h * ct[4]
    m2r = (mu * mu).real
    m2i = (mu * mu).imag
    kd_ = gw.kd
    for i in range(n):
        a_r = rr[i] * kd_[i]
        a_i = ri[i] * kd_[i]
        rr[i] = m2r * a_r - m2i * a_i
        ri[i] = m2r * a_i + m2i * a_r
    _gauss_solve(gw.Sr, gw.Si, rr, ri, n)
    de = 0.0
    ide = 0
    for i in range(n):
        e = h * h * math.sqrt(rr[i] * rr[i] + ri[i] * ri[i])
        if e > de:
            de = e
            ide = i
    de /= fst[10] * (h / fst[6] if h < fst[6] else 1.0)  # per unit time, as the Newton tol
    if de > fst[8]:
        fst[8] = de
        fst[9] = ide
    ist[0] = 1 if switched else 3  # a history from one linear model only
    gw.stats[1] += 1
    ist[5] += 1
    if ist[5] >= ist[6] or (measured and not fresh and kap > fst[7]):
        if not _gauss_refactor(d, gw, h, True, x[n:], False):
            return 2
    return 0


@njit(cache=True, inline="always")
def _gauss_r(z):
    """Stability function of 2-stage Gauss, the (2, 2) Padé approximant of e^z."""
    z2 = z * z / 12.0
    return (1.0 + 0.5 * z + z2) / (1.0 - 0.5 * z + z2)


@njit(cache=True, error_model="numpy", _nrt=False)
def _jump_grading(d, gw, u, H):
    """Number k of halvings of the first sub-step H after the velocity commands jumped
    by Δu: the velocity loop of joint a, a real pole λ_a ≈ Kv_a / Ms_aa, lags by
    |Δu_a| / λ_a, which a step of h misses by |R(-λ_a h) - e^{-λ_a h}| (R of Gauss: it
    damps such a pole only slowly when λ_a h >> 1). k is the least with that error below
    atol for every joint (0: no grading)."""
    if d.servo[0] != 1:
        return 0
    N = d.jidx.shape[0]
    tol = gw.fst[3]
    k = 0
    while k < 16:
        h = H / 2.0 ** k
        worst = 0.0
        for a in range(N):
            lam = d.Kv[a] / gw.Ms[d.jidx[a], d.jidx[a]]
            du = abs(u[a] - gw.up[a])
            if du > 0.0 and lam > 0.0:
                z = -lam * h
                e = du / lam * abs(_gauss_r(z) - math.exp(z))
                if e > worst:
                    worst = e
        if worst <= tol:
            return k
        k += 1
    return k


@njit(cache=True, error_model="numpy", _nrt=False)
def gauss_hold(d, x, u, dt, bound, gw, ws):
    """Advance x = (q, q̇) (kinematic order) in place over the held sample dt [s] with
    u (2N: input, servo integrators at the sample start) by m collocation steps; m adapts
    (doubled while the Newton contraction on a fresh matrix exceeds fst[5], halved when it
    is 4x below, and the sample retried from its start with 2m when a step fails). Returns
    0; 1 + i when coordinate i is beyond ``bound`` or not finite after converged steps (a
    divergence of the motion itself); -1 when the steps failed down to m = ist[4]
    (numerical failure, reason in ist[7])."""
    m2 = x.shape[0]
    ist = gw.ist
    fst = gw.fst
    for i in range(m2):  # a state that is already not finite or beyond the bound
        if not (abs(x[i]) <= bound):
            return 1 + i
    if ist[0] == 0:
        gauss_begin(d, x, u, gw, ws)
    for i in range(m2):
        gw.xs[i] = x[i]
    m = ist[1]
    fst[1] = 0.0
    fst[8] = 0.0
    N = gw.up.shape[0]
    while True:
        h = dt / m
        kg = _jump_grading(d, gw, u, h)
        st = 0
        s = 0.0
        for k in range(m + kg):
            # with grading the first sub-step is h/2^kg, h/2^kg, h/2^(kg-1), ..., h/2
            if k <= kg and kg > 0:
                hk = h / 2.0 ** (kg - max(k - 1, 0))
            else:
                hk = h
            st = _gauss_step(d, x, u, s, hk, gw, ws)
            s += hk
            if st != 0:
                break
            for i in range(m2):
                if not (abs(x[i]) <= bound):
                    return 1 + i
        if st == 0:
            if kg > 0:
                gw.stats[8] += 1
            break
        gw.stats[4] += 1
        ist[7] = st
        for i in range(m2):
            x[i] = gw.xs[i]
        gauss_begin(d, x, u, gw, ws)
        fst[1] = 0.0
        fst[8] = 0.0
        m *= 2
        if m > ist[4]:
            return -1
    for a in range(N):
        gw.up[a] = u[a]
    gw.stats[5] += 1
    gw.stats[7] += m
    if m > gw.stats[6]:
        gw.stats[6] = m
    # next sample: more sub-steps when the nonlinear motion (κ) or an excited mode the step
    # does not resolve (defect) asks for them, fewer when both are far below (κ ∝ h, the
    # defect estimate ∝ h^4 for resolved modes)
    if (fst[1] > fst[5] or fst[8] > 1.0) and 2 * m <= ist[4]:
        m *= 2
    elif 4.0 * fst[1] < fst[5] and 32.0 * fst[8] < 1.0 and m > ist[3]:
        m //= 2
    ist[1] = m
    return 0


@njit(cache=True, error_model="numpy", _nrt=False)
def gauss_run(d, x, U, psi, dt, bound, X, tips, gw, ws, ue):
    """Integrate over len(U) held samples of dt with U[k] in sample k (as :func:`rk4_run`,
    with :func:`gauss_hold`); ``ue`` (2N,) scratch. Returns (status, k) with status as
    :func:`gauss_hold` and k the failing sample."""
    K = U.shape[0]
    m = x.shape[0]
    N = psi.shape[0]
    for kk in range(K):
        for i in range(m):
            X[kk, i] = x[i]
        for i in range(N):
            ue[i] = U[kk, i]
            ue[N + i] = psi[i]
        if gw.ist[0] == 0:
            gauss_begin(d, x, ue, gw, ws)
        tips[kk, 0] = gw.tip[0]
        tips[kk, 1] = gw.tip[1]
        tips[kk, 2] = gw.tip[2]
        st = gauss_hold(d, x, ue, dt, bound, gw, ws)
        if st != 0:
            return st, kk
        servo_integrate(d, x, ue, psi, dt)
    for i in range(m):
        X[K, i] = x[i]
    tips[K, 0] = gw.tip[0]
    tips[K, 1] = gw.tip[1]
    tips[K, 2] = gw.tip[2]
    return 0, K


@njit(cache=True, error_model="numpy", _nrt=False)
def gauss_run_p(d, x, Qr, Uff, kp, kd, res, psi, dt, bound, X, tips, U, gw, ws, ue):
    """Joint P(D) control in the loop, compiled: at sample k,
    u = kp (Qr[k] - θ_meas) - kd θ̇ + Uff[k] with θ_meas the joint angles rounded to the
    encoder resolution ``res`` (per joint [rad], 0: exact), θ̇ the joint rates and Uff a
    feedforward (reference rates for velocity servos, gravity torques for torque
    actuators, or 0), held over dt and integrated by :func:`gauss_hold`. U[k] receives the
    command, X and tips as :func:`gauss_run`. Returns (status, k)."""
    K = Qr.shape[0]
    m = x.shape[0]
    N = psi.shape[0]
    jidx = d.jidx
    for kk in range(K):
        for i in range(m):
            X[kk, i] = x[i]
        for a in range(N):
            th = x[jidx[a]]
            if res[a] > 0.0:
                th = np.rint(th / res[a]) * res[a]
            ua = kp[a] * (Qr[kk, a] - th) - kd[a] * x[m // 2 + jidx[a]] + Uff[kk, a]
            U[kk, a] = ua
            ue[a] = ua
            ue[N + a] = psi[a]
        if gw.ist[0] == 0:
            gauss_begin(d, x, ue, gw, ws)
        tips[kk, 0] = gw.tip[0]
        tips[kk, 1] = gw.tip[1]
        tips[kk, 2] = gw.tip[2]
        st = gauss_hold(d, x, ue, dt, bound, gw, ws)
        if st != 0:
            return st, kk
        servo_integrate(d, x, ue, psi, dt)
    for i in range(m):
        X[K, i] = x[i]
    tips[K, 0] = gw.tip[0]
    tips[K, 1] = gw.tip[1]
    tips[K, 2] = gw.tip[2]
    return 0, K


@njit(cache=True, error_model="numpy", _nrt=False)
def gauss_reset(gw):
    """Forget the stepper's history and sub-step count (a new run from a new state)."""
    gw.ist[0] = 0
    gw.ist[1] = gw.ist[3]
    gw.ist[2] = 0
    gw.fst[0] = 0.5
    gw.fst[2] = -1.0


@njit(cache=True, error_model="numpy", _nrt=False)
def gauss_batch_p(d, X0, PSI0, Qr, Uff, KP, KD, RES, dt, bound, X, tips, U, status, failed,
                  gw, ws, ue, x, psi):
    """K joint-P-controlled runs of one arm in one compiled loop (:func:`gauss_run_p` for
    each k from X0[k], PSI0[k] with Qr[k], Uff[k], KP[k], KD[k], RES[k]); X (K, S+1, 2n), tips
    (K, S+1, 3), U (K, S, N) receive the results, status[k] / failed[k] the outcome and
    the failing sample. ``x``, ``psi``, ``ue`` are scratch."""
    K = X0.shape[0]
    m = X0.shape[1]
    N = PSI0.shape[1]
    for k in range(K):
        for i in range(m):
            x[i] = X0[k, i]
        for i in range(N):
            psi[i] = PSI0[k, i]
        gauss_reset(gw)
        st, kk = gauss_run_p(d, x, Qr[k], Uff[k], KP[k], KD[k], RES[k], psi, dt, bound, X[k],
                             tips[k], U[k], gw, ws, ue)
        status[k] = st
        failed[k] = kk
