"""Compiled (numba) kernels of the spatial assumed-modes arm: M(q), c(q, q̇), g(q), q̈ and RK4.

All kernels work in the *kinematic* coordinate order
``[θ_1, δ(link 1), θ_2, δ(link 2), ...]`` so that body i only touches the first
``ncol[i]`` columns (its own joint, its own modes and everything upstream). The model
object (:mod:`flexarm.dynamics.model`) permutes to the public order ``[θ, δ]``.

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
Jacobians ``J̃ = (J_r, A_1, A_y, A_z)`` before the products, which keeps one evaluation of
the 3-joint, 8-mode arm at about a microsecond.

The next link's base frame is the tip frame rotated by ``Rz(w_y'(ℓ)) Ry(-w_z'(ℓ))``; each
rotation is about a fixed local axis by an angle linear in q, so its angular-velocity map
is exact and the whole model conserves energy exactly (up to the integrator).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit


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


@njit(cache=True, inline="always")
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True, inline="always")
def _rot(e, s, out):
    """Rodrigues rotation about unit axis e by angle s into out (3,3)."""
    c = math.cos(s)
    sn = math.sin(s)
    v = 1.0 - c
    x, y, z = e[0], e[1], e[2]
    out[0, 0] = c + x * x * v
    out[0, 1] = x * y * v - z * sn
    out[0, 2] = x * z * v + y * sn
    out[1, 0] = y * x * v + z * sn
    out[1, 1] = c + y * y * v
    out[1, 2] = y * z * v - x * sn
    out[2, 0] = z * x * v - y * sn
    out[2, 1] = z * y * v + x * sn
    out[2, 2] = c + z * z * v


@njit(cache=True, inline="always")
def _matmul3(A, B, out):
    for i in range(3):
        for j in range(3):
            out[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]


@njit(cache=True, inline="always")
def _copy3(src, dst):
    for i in range(3):
        dst[i, 0] = src[i, 0]
        dst[i, 1] = src[i, 1]
        dst[i, 2] = src[i, 2]


@njit(cache=True, inline="always")
def _fixed(R, r, Jw, Jr, w, alb, ab, n, Rf, pf, tmp):
    """Frame ← frame · (Rf, pf): translation then rotation, Jacobians and bias accelerations."""
    d0 = R[0, 0] * pf[0] + R[0, 1] * pf[1] + R[0, 2] * pf[2]
    d1 = R[1, 0] * pf[0] + R[1, 1] * pf[1] + R[1, 2] * pf[2]
    d2 = R[2, 0] * pf[0] + R[2, 1] * pf[1] + R[2, 2] * pf[2]
    if d0 != 0.0 or d1 != 0.0 or d2 != 0.0:
        r[0] += d0
        r[1] += d1
        r[2] += d2
        for j in range(n):
            c0, c1, c2 = _cross(Jw[j, 0], Jw[j, 1], Jw[j, 2], d0, d1, d2)
            Jr[j, 0] += c0
            Jr[j, 1] += c1
            Jr[j, 2] += c2
        e0, e1, e2 = _cross(alb[0], alb[1], alb[2], d0, d1, d2)
        f0, f1, f2 = _cross(w[0], w[1], w[2], d0, d1, d2)
        g0, g1, g2 = _cross(w[0], w[1], w[2], f0, f1, f2)
        ab[0] += e0 + g0
        ab[1] += e1 + g1
        ab[2] += e2 + g2
    _matmul3(R, Rf, tmp)
    _copy3(tmp, R)


@njit(cache=True, inline="always")
def _rotate(R, Jw, w, alb, e, s, sdot, cols, weights, ncols, tmp, tmp2):
    """Frame ← frame · Rot(e, s) with s = Σ weights_k q[cols_k] (exact angular velocity map)."""
    n0 = R[0, 0] * e[0] + R[0, 1] * e[1] + R[0, 2] * e[2]
    n1 = R[1, 0] * e[0] + R[1, 1] * e[1] + R[1, 2] * e[2]
    n2 = R[2, 0] * e[0] + R[2, 1] * e[1] + R[2, 2] * e[2]
    for k in range(ncols):
        j = cols[k]
        wk = weights[k]
        Jw[j, 0] += n0 * wk
        Jw[j, 1] += n1 * wk
        Jw[j, 2] += n2 * wk
    c0, c1, c2 = _cross(w[0], w[1], w[2], n0, n1, n2)
    alb[0] += c0 * sdot
    alb[1] += c1 * sdot
    alb[2] += c2 * sdot
    w[0] += n0 * sdot
    w[1] += n1 * sdot
    w[2] += n2 * sdot
    _rot(e, s, tmp)
    _matmul3(R, tmp, tmp2)
    _copy3(tmp2, R)


@njit(cache=True, inline="always")
def _rotary(R, Jw, w, alb, Iloc, n, M, c, tmp, tmp2):
    """Add a rigid rotary inertia Iloc (in frame R) to M and c."""
    # Iw = R Iloc R^T
    for i in range(3):
        for j in range(3):
            tmp[i, j] = R[i, 0] * Iloc[0, j] + R[i, 1] * Iloc[1, j] + R[i, 2] * Iloc[2, j]
    for i in range(3):
        for j in range(3):
            tmp2[i, j] = tmp[i, 0] * R[j, 0] + tmp[i, 1] * R[j, 1] + tmp[i, 2] * R[j, 2]
    Iw0 = tmp2[0, 0] * w[0] + tmp2[0, 1] * w[1] + tmp2[0, 2] * w[2]
    Iw1 = tmp2[1, 0] * w[0] + tmp2[1, 1] * w[1] + tmp2[1, 2] * w[2]
    Iw2 = tmp2[2, 0] * w[0] + tmp2[2, 1] * w[1] + tmp2[2, 2] * w[2]
    g0, g1, g2 = _cross(w[0], w[1], w[2], Iw0, Iw1, Iw2)
    f0 = tmp2[0, 0] * alb[0] + tmp2[0, 1] * alb[1] + tmp2[0, 2] * alb[2] + g0
    f1 = tmp2[1, 0] * alb[0] + tmp2[1, 1] * alb[1] + tmp2[1, 2] * alb[2] + g1
    f2 = tmp2[2, 0] * alb[0] + tmp2[2, 1] * alb[1] + tmp2[2, 2] * alb[2] + g2
    for j in range(n):
        c[j] += Jw[j, 0] * f0 + Jw[j, 1] * f1 + Jw[j, 2] * f2
        a0 = tmp2[0, 0] * Jw[j, 0] + tmp2[0, 1] * Jw[j, 1] + tmp2[0, 2] * Jw[j, 2]
        a1 = tmp2[1, 0] * Jw[j, 0] + tmp2[1, 1] * Jw[j, 1] + tmp2[1, 2] * Jw[j, 2]
        a2 = tmp2[2, 0] * Jw[j, 0] + tmp2[2, 1] * Jw[j, 1] + tmp2[2, 2] * Jw[j, 2]
        for i in range(j + 1):
            M[i, j] += Jw[i, 0] * a0 + Jw[i, 1] * a1 + Jw[i, 2] * a2


class Workspace(NamedTuple):
    """Preallocated buffers of one evaluation."""

    R: np.ndarray
    r: np.ndarray
    Jw: np.ndarray
    Jr: np.ndarray
    w: np.ndarray
    alb: np.ndarray
    ab: np.ndarray
    Jt: np.ndarray  # (4,3,n) contracted Jacobians
    Z: np.ndarray  # (4,3,n)
    at: np.ndarray  # (4,3)
    Gh: np.ndarray  # (K,4)
    Gt: np.ndarray  # (4,4)
    s: np.ndarray  # (K,3)
    un: np.ndarray  # (4,2,n)
    tmp: np.ndarray
    tmp2: np.ndarray
    cols: np.ndarray  # int (A+1,)
    wts: np.ndarray  # (A+1,)
    ev: np.ndarray  # (3,)
    out: np.ndarray  # (4,) tip position + gravity potential


def make_workspace(data: KernelData) -> Workspace:
    """Allocate the buffers for ``data``."""
    n = data.K.shape[0]
    A = data.mdir.shape[1]
    Kb = A + 2
    return Workspace(
        np.eye(3), np.zeros(3), np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(3), np.zeros(3),
        np.zeros(3), np.zeros((n, 12)), np.zeros((n, 12)), np.zeros((4, 3)),
        np.zeros((Kb, 4)), np.zeros((4, 4)), np.zeros((Kb, 3)), np.zeros((n, 8)),
        np.zeros((3, 3)), np.zeros((3, 3)), np.zeros(A + 1, dtype=np.int64), np.zeros(A + 1),
        np.zeros(3), np.zeros(4),
    )


@njit(cache=True)
def evaluate(d, q, qd, M, c, g, ws):
    """Fill M (upper and lower), c (bias: Coriolis/centrifugal) and g (gravity) at (q, q̇).

    Kinematic coordinate order. M excludes the reflected motor inertia (added by
    :func:`accel`). Also leaves the tip position in ``ws.out[:3]`` and the gravitational
    potential energy U_g [J] in ``ws.out[3]``.
    """
    n = q.shape[0]
    R, r, Jw, Jr, w, alb, ab = ws.R, ws.r, ws.Jw, ws.Jr, ws.w, ws.alb, ws.ab
    Jt, Z, at, Gh, Gt, s, un = ws.Jt, ws.Z, ws.at, ws.Gh, ws.Gt, ws.s, ws.un
    tmp, tmp2, cols, wts = ws.tmp, ws.tmp2, ws.cols, ws.wts
    gv = d.gvec
    M[:, :] = 0.0
    c[:] = 0.0
    g[:] = 0.0
    R[:, :] = 0.0
    R[0, 0] = 1.0
    R[1, 1] = 1.0
    R[2, 2] = 1.0
    r[:] = 0.0
    Jw[:, :] = 0.0
    Jr[:, :] = 0.0
    w[:] = 0.0
    alb[:] = 0.0
    ab[:] = 0.0
    Ug = 0.0
    N = d.length.shape[0]
    for i in range(N):
        nc = d.ncol[i]
        fl = d.flags[i]
        if fl[0]:
            _fixed(R, r, Jw, Jr, w, alb, ab, nc, d.pre_R[i], d.pre_p[i], tmp)
        ji = d.jidx[i]
        cols[0] = ji
        wts[0] = 1.0
        _rotate(R, Jw, w, alb, d.axis[i], q[ji] + d.offset[i], qd[ji], cols, wts, 1, tmp, tmp2)
        if fl[1]:
            _fixed(R, r, Jw, Jr, w, alb, ab, nc, d.post_R[i], d.post_p[i], tmp)
        # ---- distributed + point masses of body i (link, hub, counterweight, payload)
        nm = d.nm[i]
        G = d.G[i]
        Kb = nm + 2
        # contracted Jacobians J~ = (Jr, A1, Ay, Az), A = Jw x n (column-wise)
        for j in range(nc):
            Jt[j, 0] = Jr[j, 0]
            Jt[j, 1] = Jr[j, 1]
            Jt[j, 2] = Jr[j, 2]
            for m in range(3):
                c0, c1, c2 = _cross(Jw[j, 0], Jw[j, 1], Jw[j, 2], R[0, m], R[1, m], R[2, m])
                Jt[j, 3 * m + 3 + 0] = c0
                Jt[j, 3 * m + 3 + 1] = c1
                Jt[j, 3 * m + 3 + 2] = c2
        # bias accelerations a~ = (ab, alb x n + w x (w x n))
        at[0, 0] = ab[0]
        at[0, 1] = ab[1]
        at[0, 2] = ab[2]
        for m in range(3):
            e0, e1, e2 = _cross(alb[0], alb[1], alb[2], R[0, m], R[1, m], R[2, m])
            f0, f1, f2 = _cross(w[0], w[1], w[2], R[0, m], R[1, m], R[2, m])
            h0, h1, h2 = _cross(w[0], w[1], w[2], f0, f1, f2)
            at[m + 1, 0] = e0 + h0
            at[m + 1, 1] = e1 + h1
            at[m + 1, 2] = e2 + h2
        # Gh = G T, Gt = T^T G T
        for k in range(Kb):
            Gh[k, 0] = G[k, 0]
            Gh[k, 1] = G[k, 1]
            Gh[k, 2] = 0.0
            Gh[k, 3] = 0.0
            for a in range(nm):
                Gh[k, 2 + d.mdir[i, a]] += G[k, 2 + a] * q[d.midx[i, a]]
        for m in range(4):
            Gt[0, m] = Gh[0, m]
            Gt[1, m] = Gh[1, m]
            Gt[2, m] = 0.0
            Gt[3, m] = 0.0
        for a in range(nm):
            eta = q[d.midx[i, a]]
            dd = 2 + d.mdir[i, a]
            for m in range(4):
                Gt[dd, m] += eta * Gh[2 + a, m]
        # M += sum_mn Gt_mn Jt_m^T Jt_n   (upper triangle)
        for m in range(4):
            for cc in range(3):
                for j in range(nc):
                    Z[j, 3 * m + cc] = (Gt[m, 0] * Jt[j, cc] + Gt[m, 1] * Jt[j, 3 + cc]
                                        + Gt[m, 2] * Jt[j, 6 + cc] + Gt[m, 3] * Jt[j, 9 + cc])
        for j in range(nc):
            for ii in range(j + 1):
                acc = 0.0
                for r12 in range(12):
                    acc += Jt[ii, r12] * Z[j, r12]
                M[ii, j] += acc
        # cross terms with the mode columns
        if nm > 0:
            for m in range(4):
                for dd in range(2):
                    for j in range(nc):
                        un[j, 2 * m + dd] = (Jt[j, 3 * m] * R[0, 1 + dd]
                                             + Jt[j, 3 * m + 1] * R[1, 1 + dd]
                                             + Jt[j, 3 * m + 2] * R[2, 1 + dd])
            for a in range(nm):
                ca = d.midx[i, a]
                dd = d.mdir[i, a]
                for j in range(nc):
                    v = (Gh[2 + a, 0] * un[j, dd] + Gh[2 + a, 1] * un[j, 2 + dd]
                         + Gh[2 + a, 2] * un[j, 4 + dd] + Gh[2 + a, 3] * un[j, 6 + dd])
                    if j < ca:
                        M[j, ca] += v
                    elif j > ca:
                        M[ca, j] += v
                    else:
                        M[ca, ca] += 2.0 * v
                for b in range(nm):
                    if d.mdir[i, b] == dd:
                        cb = d.midx[i, b]
                        if ca <= cb:
                            M[ca, cb] += G[2 + a, 2 + b]
        # bias: s_k = sum_m Gh_km a~_m + sum_b G_k,2+b 2 etadot_b (w x n_d(b))
        for k in range(Kb):
            for cc in range(3):
                s[k, cc] = (Gh[k, 0] * at[0, cc] + Gh[k, 1] * at[1, cc] + Gh[k, 2] * at[2, cc]
                            + Gh[k, 3] * at[3, cc])
        for b in range(nm):
            dd = d.mdir[i, b]
            ed = 2.0 * qd[d.midx[i, b]]
            f0, f1, f2 = _cross(w[0], w[1], w[2], R[0, 1 + dd], R[1, 1 + dd], R[2, 1 + dd])
            for k in range(Kb):
                gk = G[k, 2 + b] * ed
                s[k, 0] += gk * f0
                s[k, 1] += gk * f1
                s[k, 2] += gk * f2
        # sigma_m = sum_k T_km s_k ; gamma_m = sum_k T_km mu_k (mu_k = G_0k)
        for cc in range(3):
            at[0, cc] = s[0, cc]
            at[1, cc] = s[1, cc]
            at[2, cc] = 0.0
            at[3, cc] = 0.0
        gam0 = G[0, 0]
        gam1 = G[0, 1]
        gam2 = 0.0
        gam3 = 0.0
        for a in range(nm):
            eta = q[d.midx[i, a]]
            dd = d.mdir[i, a]
            for cc in range(3):
                at[2 + dd, cc] += eta * s[2 + a, cc]
            if dd == 0:
                gam2 += eta * G[0, 2 + a]
            else:
                gam3 += eta * G[0, 2 + a]
        for j in range(nc):
            acc = 0.0
            accg = 0.0
            for cc in range(3):
                acc += (Jt[j, cc] * at[0, cc] + Jt[j, 3 + cc] * at[1, cc]
                        + Jt[j, 6 + cc] * at[2, cc] + Jt[j, 9 + cc] * at[3, cc])
                accg += (gam0 * Jt[j, cc] + gam1 * Jt[j, 3 + cc] + gam2 * Jt[j, 6 + cc]
                         + gam3 * Jt[j, 9 + cc]) * gv[cc]
            c[j] += acc
            g[j] -= accg
        for a in range(nm):
            ca = d.midx[i, a]
            dd = d.mdir[i, a]
            e = 1 + dd
            c[ca] += R[0, e] * s[2 + a, 0] + R[1, e] * s[2 + a, 1] + R[2, e] * s[2 + a, 2]
            g[ca] -= G[0, 2 + a] * (R[0, e] * gv[0] + R[1, e] * gv[1] + R[2, e] * gv[2])
        # gravity potential
        for cc in range(3):
            Ug -= gv[cc] * (gam0 * r[cc] + gam1 * R[cc, 0] + gam2 * R[cc, 1] + gam3 * R[cc, 2])
        # rigid rotary inertia fixed to the base frame
        if fl[3]:
            _rotary(R, Jw, w, alb, d.hubI[i], nc, M, c, tmp, tmp2)
        # ---- tip of the link: position, then slope rotations
        L = d.length[i]
        u0 = L
        u1 = 0.0
        u2 = 0.0
        ud1 = 0.0
        ud2 = 0.0
        for a in range(nm):
            pa = d.psiL[i, a]
            if d.mdir[i, a] == 0:
                u1 += pa * q[d.midx[i, a]]
                ud1 += pa * qd[d.midx[i, a]]
            else:
                u2 += pa * q[d.midx[i, a]]
                ud2 += pa * qd[d.midx[i, a]]
        if L != 0.0 or nm > 0:
            Ru0 = R[0, 0] * u0 + R[0, 1] * u1 + R[0, 2] * u2
            Ru1 = R[1, 0] * u0 + R[1, 1] * u1 + R[1, 2] * u2
            Ru2 = R[2, 0] * u0 + R[2, 1] * u1 + R[2, 2] * u2
            Rd0 = R[0, 1] * ud1 + R[0, 2] * ud2
            Rd1 = R[1, 1] * ud1 + R[1, 2] * ud2
            Rd2 = R[2, 1] * ud1 + R[2, 2] * ud2
            r[0] += Ru0
            r[1] += Ru1
            r[2] += Ru2
            for j in range(nc):
                c0, c1, c2 = _cross(Jw[j, 0], Jw[j, 1], Jw[j, 2], Ru0, Ru1, Ru2)
                Jr[j, 0] += c0
                Jr[j, 1] += c1
                Jr[j, 2] += c2
            for a in range(nm):
                ca = d.midx[i, a]
                dd = 1 + d.mdir[i, a]
                pa = d.psiL[i, a]
                Jr[ca, 0] += pa * R[0, dd]
                Jr[ca, 1] += pa * R[1, dd]
                Jr[ca, 2] += pa * R[2, dd]
            e0, e1, e2 = _cross(alb[0], alb[1], alb[2], Ru0, Ru1, Ru2)
            f0, f1, f2 = _cross(w[0], w[1], w[2], Ru0, Ru1, Ru2)
            h0, h1, h2 = _cross(w[0], w[1], w[2], f0, f1, f2)
            k0, k1, k2 = _cross(w[0], w[1], w[2], Rd0, Rd1, Rd2)
            ab[0] += e0 + h0 + 2.0 * k0
            ab[1] += e1 + h1 + 2.0 * k1
            ab[2] += e2 + h2 + 2.0 * k2
        for dd in range(2):
            ncols = 0
            sang = 0.0
            sdot = 0.0
            sign = 1.0 if dd == 0 else -1.0
            for a in range(nm):
                if d.mdir[i, a] == dd:
                    cols[ncols] = d.midx[i, a]
                    wts[ncols] = sign * d.dpsiL[i, a]
                    sang += wts[ncols] * q[cols[ncols]]
                    sdot += wts[ncols] * qd[cols[ncols]]
                    ncols += 1
            if ncols > 0:
                ws.ev[0] = 0.0
                ws.ev[1] = 0.0
                ws.ev[2] = 0.0
                ws.ev[2 - dd] = 1.0  # in-plane slope about local z, out-of-plane about local y
                _rotate(R, Jw, w, alb, ws.ev, sang, sdot, cols, wts, ncols, tmp, tmp2)
        if fl[4]:
            _rotary(R, Jw, w, alb, d.tipI[i], nc, M, c, tmp, tmp2)
        if fl[2]:
            _fixed(R, r, Jw, Jr, w, alb, ab, nc, d.tip_R[i], d.tip_p[i], tmp)
    for j in range(n):
        for ii in range(j):
            M[j, ii] = M[ii, j]
    ws.out[0] = r[0]
    ws.out[1] = r[1]
    ws.out[2] = r[2]
    ws.out[3] = Ug


@njit(cache=True)
def _cholesky_solve(M, b, n):
    """Solve M x = b in place (b ← x) by Cholesky; M is overwritten. Returns False if not SPD."""
    for j in range(n):
        s = M[j, j]
        for k in range(j):
            s -= M[j, k] * M[j, k]
        if not s > 0.0:
            return False
        s = math.sqrt(s)
        M[j, j] = s
        for i in range(j + 1, n):
            t = M[i, j]
            for k in range(j):
                t -= M[i, k] * M[j, k]
            M[i, j] = t / s
    for i in range(n):
        t = b[i]
        for k in range(i):
            t -= M[i, k] * b[k]
        b[i] = t / M[i, i]
    for i in range(n - 1, -1, -1):
        t = b[i]
        for k in range(i + 1, n):
            t -= M[k, i] * b[k]
        b[i] = t / M[i, i]
    return True


@njit(cache=True)
def joint_torque(d, qd, u, tau):
    """Actuator torques τ [N m] at the joints (kinematic order positions of θ).

    Torque input: τ = u. Velocity servo (paper, section 2: speed-control servo
    amplifiers): τ = sat(Kv (u - θ̇), ±τ_max), u in rad/s. Viscous friction is added in
    :func:`accel`.
    """
    N = d.jidx.shape[0]
    for i in range(N):
        ji = d.jidx[i]
        if d.servo[0] == 1:
            t = d.Kv[i] * (u[i] - qd[ji])
            if t > d.tau_max[i]:
                t = d.tau_max[i]
            elif t < -d.tau_max[i]:
                t = -d.tau_max[i]
            tau[i] = t
        else:
            tau[i] = u[i]


@njit(cache=True)
def accel(d, q, qd, u, qdd, M, c, g, tau, ws):
    """q̈ of M q̈ + c + g + K q + D q̇ + F_v θ̇ = B τ(u) (kinematic order). False if M not SPD."""
    n = q.shape[0]
    evaluate(d, q, qd, M, c, g, ws)
    joint_torque(d, qd, u, tau)
    for i in range(n):
        acc = -c[i] - g[i] - d.visc[i] * qd[i]
        for j in range(n):
            acc -= d.K[i, j] * q[j] + d.D[i, j] * qd[j]
        qdd[i] = acc
        M[i, i] += d.Jm[i]
    N = d.jidx.shape[0]
    for i in range(N):
        qdd[d.jidx[i]] += tau[i]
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


def make_rk4work(data: KernelData) -> RK4Work:
    """Allocate the RK4 buffers for ``data``."""
    n = data.K.shape[0]
    N = data.jidx.shape[0]
    return RK4Work(np.zeros((n, n)), np.zeros(n), np.zeros(n), np.zeros(N), np.zeros((4, 2 * n)),
                   np.zeros(2 * n), np.zeros(n))


@njit(cache=True)
def _deriv(d, x, u, out, rw, ws):
    n = x.shape[0] // 2
    ok = accel(d, x[:n], x[n:], u, rw.qdd, rw.M, rw.c, rw.g, rw.tau, ws)
    for i in range(n):
        out[i] = x[n + i]
        out[n + i] = rw.qdd[i]
    return ok


@njit(cache=True)
def rk4_hold(d, x, u, dt, nsub, bound, rw, ws):
    """Advance state x = (q, q̇) (kinematic order) in place over dt with u held, by nsub
    classical RK4 steps. Returns 0 on success, or 1 + the index of the first state
    coordinate that became NaN/inf or exceeded ``bound`` in magnitude (x left at the last
    good sub-step), with the sub-step number in ``rw.xs[0]`` on failure."""
    m = x.shape[0]
    h = dt / nsub
    k = rw.k
    xs = rw.xs
    for step in range(nsub):
        ok = _deriv(d, x, u, k[0], rw, ws)
        for i in range(m):
            xs[i] = x[i] + 0.5 * h * k[0, i]
        ok = ok and _deriv(d, xs, u, k[1], rw, ws)
        for i in range(m):
            xs[i] = x[i] + 0.5 * h * k[1, i]
        ok = ok and _deriv(d, xs, u, k[2], rw, ws)
        for i in range(m):
            xs[i] = x[i] + h * k[2, i]
        ok = ok and _deriv(d, xs, u, k[3], rw, ws)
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


@njit(cache=True)
def rk4_run(d, x, U, dt, nsub, bound, X, tips, rw, ws):
    """Integrate over len(U) samples of length dt with U[k] held in sample k.

    X[k] receives the state at the start of sample k and X[len(U)] the final one; tips
    the tip positions there. Returns (status, k) with status as :func:`rk4_hold` and k the
    failing sample (X rows after k untouched).
    """
    n = x.shape[0] // 2
    K = U.shape[0]
    for kk in range(K):
        X[kk, :] = x
        evaluate(d, x[:n], x[n:], rw.M, rw.c, rw.g, ws)
        tips[kk, 0] = ws.out[0]
        tips[kk, 1] = ws.out[1]
        tips[kk, 2] = ws.out[2]
        st = rk4_hold(d, x, U[kk], dt, nsub, bound, rw, ws)
        if st != 0:
            return st, kk
    X[K, :] = x
    evaluate(d, x[:n], x[n:], rw.M, rw.c, rw.g, ws)
    tips[K, 0] = ws.out[0]
    tips[K, 1] = ws.out[1]
    tips[K, 2] = ws.out[2]
    return 0, K
