"""Build the constant model data of a multi-link arm from its description.

For each link the assumed-mode shape functions are the clamped-mass eigenfunctions of
:func:`flexarm.link.link_modes` (lecture seed, "Eigenvalues (frequencies) and eigenvectors
(modes)" with J0 → ∞), one set per bending plane, carrying at the tip the mass of
everything downstream and its rotary inertia about the tip (downstream joints locked,
arm straight). The modal integrals ``G_kl = ∫ρ b_k b_l dx`` with the point masses of the
hub (x = 0), counterweight (x = -d) and payload (x = ℓ), the stiffness
``K = EI ∫ψ_a''ψ_b'' dx`` and modal damping ``D_aa = 2 ζ_a ω_a`` (ω_a the clamped-mass
frequency, unit modal mass with the carried load) are computed
once here by Gauss-Legendre quadrature; nothing is integrated at run time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flexarm.dynamics.kernels import KernelData
from flexarm.errors import FlexarmError
from flexarm.link import LinkParameters, link_modes
from flexarm.robot.description import RobotDescription, section_properties


def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def _rpy(r: float, p: float, y: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = (math.cos(r), math.sin(r), math.cos(p), math.sin(p),
                              math.cos(y), math.sin(y))
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1.0]])
    Ry = np.array([[cp, 0, sp], [0, 1.0, 0], [-sp, 0, cp]])
    Rx = np.array([[1.0, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return Rz @ Ry @ Rx


@dataclass(frozen=True)
class LinkInfo:
    """Per-link data kept beside the kernel arrays (for kinematics and strains).

    ``modes_in`` / ``modes_out`` are the :class:`flexarm.link.LinkModes` used as shape
    functions in each plane (None when that plane is rigid); ``public`` the public-order
    indices of its modal coordinates (in-plane first).
    """

    joint: int
    length: float
    props: dict
    modes_in: object | None
    modes_out: object | None
    public_in: tuple[int, ...]
    public_out: tuple[int, ...]
    public_tors: tuple[int, ...] = ()
    modes_tors: object | None = None


@dataclass(frozen=True)
class BuiltArm:
    """Everything :class:`flexarm.dynamics.arm.ArmModel` needs."""

    data: KernelData
    perm: np.ndarray  # perm[public index] = kinematic index
    links: tuple[LinkInfo, ...]
    n_joints: int
    n_modes: int
    K_pub: np.ndarray
    D_pub: np.ndarray
    mode_labels: tuple[str, ...]


def _downstream(desc: RobotDescription, i: int) -> tuple[float, float, float]:
    """Mass [kg] beyond the tip of joint i's link and its inertia about that tip about
    the in-plane and out-of-plane axes [kg m²] (arm straight, joints locked)."""
    m_tot = 0.0
    J_in = 0.0
    J_out = 0.0
    s = 0.0
    for j in range(i + 1, len(desc.joints)):
        jt = desc.joints[j]
        hm = jt.hub.mass
        m_tot += hm
        J_in += hm * s * s + jt.hub.inertia[2]
        J_out += hm * s * s + jt.hub.inertia[1]
        if jt.counterweight is not None:
            cw = jt.counterweight
            x = s - cw.distance
            m_tot += cw.mass
            J_in += cw.mass * x * x + cw.inertia[2]
            J_out += cw.mass * x * x + cw.inertia[1]
        if jt.link is not None:
            ln = jt.link
            rhoA = section_properties(ln)["rhoA"]
            L = ln.length
            m_tot += rhoA * L
            Jl = rhoA * ((s + L) ** 3 - s**3) / 3.0
            J_in += Jl
            J_out += Jl
            s += L
            pm = ln.payload.mass
            m_tot += pm
            J_in += pm * s * s + ln.payload.inertia[2]
            J_out += pm * s * s + ln.payload.inertia[1]
        elif jt.dh is not None and jt.dh.a:
            s += jt.dh.a
    return m_tot, J_in, J_out


@dataclass(frozen=True)
class TorsionModes:
    """Clamped torsion modes of a uniform shaft with a tip rotary inertia J_t about its axis.

    φ_k(x) = A_k sin(β_k x) with cot(β_k ℓ) = (J_t / ρI_p) β_k, ω_k = β_k sqrt(GJ / ρI_p),
    normalised to ρI_p ∫φ² dx + J_t φ(ℓ)² = 1.
    """

    length: float
    rhoIp: float
    GJ: float
    Jt: float
    beta: np.ndarray
    amp: np.ndarray

    @property
    def n(self) -> int:
        return int(self.beta.size)

    @property
    def omega(self) -> np.ndarray:
        """Torsional eigenfrequencies [rad/s]."""
        return self.beta * math.sqrt(self.GJ / self.rhoIp)

    @property
    def freq_hz(self) -> np.ndarray:
        return self.omega / (2 * math.pi)

    def phi(self, x, deriv: int = 0) -> np.ndarray:
        """(n, len(x)) mode values (deriv 0, 1 or 2) at abscissae x [m]."""
        x = np.atleast_1d(np.asarray(x, dtype=float))
        bx = self.beta[:, None] * x[None, :]
        b = self.beta[:, None] ** deriv
        f = (np.sin, np.cos, lambda t: -np.sin(t))[deriv](bx)
        return self.amp[:, None] * b * f

    @property
    def phiL(self) -> np.ndarray:
        return self.phi(self.length)[:, 0]


def torsion_modes(length: float, rhoIp: float, GJ: float, Jt: float, n: int) -> TorsionModes:
    """The first ``n`` clamped torsion modes (see :class:`TorsionModes`)."""
    from scipy.optimize import brentq

    r = Jt / (rhoIp * length)  # cot(z) = r z with z = beta l
    zs = []
    for k in range(n):
        lo, hi = k * math.pi + 1e-12, k * math.pi + 0.5 * math.pi
        if r == 0.0:
            zs.append(hi)
            continue
        zs.append(brentq(lambda z: math.cos(z) - r * z * math.sin(z), lo, hi, xtol=1e-15))
    beta = np.array(zs) / length
    z = np.array(zs)
    integral = rhoIp * (length / 2 - np.sin(2 * z) / (4 * beta))
    amp = 1.0 / np.sqrt(integral + Jt * np.sin(z) ** 2)
    return TorsionModes(length, rhoIp, GJ, Jt, beta, amp)


def _downstream_axial(desc: RobotDescription, i: int) -> float:
    """Rotary inertia beyond link i's tip about its axis [kg m²] (arm straight)."""
    J = 0.0
    for j in range(i + 1, len(desc.joints)):
        jt = desc.joints[j]
        J += jt.hub.inertia[0]
        if jt.counterweight is not None:
            J += jt.counterweight.inertia[0]
        if jt.link is not None:
            J += section_properties(jt.link)["rhoIp"] * jt.link.length
            J += jt.link.payload.inertia[0]
    return J


def foreshortening_moments(modes, x, wq, L: float, rhoA: float, mp: float,
                            A: int) -> np.ndarray:
    """The three (A, A) moments of the axial shortening of one link, stacked (3, A, A).

    A section at abscissa x of a link bent by w(x) = Σ ψ_a(x) η_a moves back along the
    axis by f(x) = -½ ηᵀ H(x) η, H_ab(x) = ∫_0^x ψ_a' ψ_b' ds (inextensible centre line,
    modes of different planes orthogonal here). Returned: H(ℓ) (the tip's shortening,
    carried by everything downstream), Hm = ∫ρA H dx + m_p H(ℓ) (F0 = -½ ηᵀHmη is the
    shift of the link's first moment along its axis) and Hx = ∫ρA x H dx + m_p ℓ H(ℓ)
    (2 F1 = -ηᵀHxη the change of its second moment). By parts,
    ∫_0^ℓ ρ H dx = ρ ∫_0^ℓ (ℓ - s) ψ_a'ψ_b' ds and ∫_0^ℓ ρ x H dx = ρ ∫_0^ℓ ½(ℓ² - s²) ψ_a'ψ_b' ds.
    ``modes``: (LinkModes, EI) per bending plane in the link's mode order; (x, wq) a
    quadrature rule on [0, ℓ]; m_p the tip payload mass [kg].
    """
    out = np.zeros((3, A, A))
    off = 0
    weights = (np.ones_like(x), rhoA * (L - x), 0.5 * rhoA * (L * L - x * x))
    tipw = (0.0, mp, mp * L)
    for m, _ in modes:
        d1 = m.phi(x, 1)
        HL = (d1 * wq) @ d1.T
        sl = slice(off, off + m.n)
        for k in range(3):
            out[k, sl, sl] = (d1 * (weights[k] * wq)) @ d1.T + tipw[k] * HL
        off += m.n
    return out


def build(desc: RobotDescription, actuator: str | None = None, n_quad: int = 96) -> BuiltArm:
    """Precompute the kernel data of ``desc`` (see the module docstring).

    ``actuator`` overrides ``desc.actuator`` (``"torque"`` or ``"servo"``).
    """
    act = actuator or desc.actuator
    if act not in ("torque", "servo"):
        raise FlexarmError(f"actuator must be 'torque' or 'servo', got {act!r}")
    N = len(desc.joints)
    counts = []
    tcounts = []
    for jt in desc.joints:
        if jt.link is None:
            counts.append((0, 0))
            tcounts.append(0)
        else:
            counts.append((jt.link.modes.in_plane, jt.link.modes.out_of_plane))
            tcounts.append(jt.link.modes.torsion)
    A = max(1, max(a + b for a, b in counts))
    T = max(1, max(tcounts))
    tidx = np.zeros((N, T), dtype=np.int64)
    nt = np.array(tcounts, dtype=np.int64)
    Pt = np.zeros((N, T + 1, T + 1))
    tL = np.zeros((N, T))
    Kb = A + 2
    n_modes = sum(a + b for a, b in counts) + sum(tcounts)
    nq = N + n_modes
    # kinematic order: theta_i then its modes; public: thetas then modes link by link
    perm = np.zeros(nq, dtype=np.int64)
    jidx = np.zeros(N, dtype=np.int64)
    ncol = np.zeros(N, dtype=np.int64)
    midx = np.zeros((N, A), dtype=np.int64)
    mdir = np.zeros((N, A), dtype=np.int64)
    nm = np.zeros(N, dtype=np.int64)
    kin = 0
    pub = N
    labels = []
    links: list[LinkInfo] = []
    for i, (a_in, a_out) in enumerate(counts):
        jidx[i] = kin
        perm[i] = kin
        kin += 1
        for a in range(a_in + a_out):
            midx[i, a] = kin
            mdir[i, a] = 0 if a < a_in else 1
            perm[pub] = kin
            plane = f"in{a + 1}" if a < a_in else f"out{a - a_in + 1}"
            labels.append(f"link{len(links) + 1}.{plane}")
            kin += 1
            pub += 1
        for b in range(tcounts[i]):
            tidx[i, b] = kin
            perm[pub] = kin
            labels.append(f"link{len(links) + 1}.tors{b + 1}")
            kin += 1
            pub += 1
        nm[i] = a_in + a_out
        ncol[i] = kin
        if desc.joints[i].link is not None:
            start = pub - (a_in + a_out + tcounts[i])
            links.append(LinkInfo(i, 0.0, {}, None, None, tuple(range(start, start + a_in)),
                                  tuple(range(start + a_in, start + a_in + a_out)),
                                  tuple(range(start + a_in + a_out, pub))))
    pre_R = np.tile(np.eye(3), (N, 1, 1))
    post_R = pre_R.copy()
    tip_R = pre_R.copy()
    pre_p = np.zeros((N, 3))
    post_p = np.zeros((N, 3))
    tip_p = np.zeros((N, 3))
    axis = np.zeros((N, 3))
    offset = np.zeros(N)
    length = np.zeros(N)
    psiL = np.zeros((N, A))
    dpsiL = np.zeros((N, A))
    G = np.zeros((N, Kb, Kb))
    hubI = np.zeros((N, 3, 3))
    tipI = np.zeros((N, 3, 3))
    Hf = np.zeros((N, 3, A, A))
    Kk = np.zeros((nq, nq))
    Dk = np.zeros((nq, nq))
    Jm = np.zeros(nq)
    visc = np.zeros(nq)
    coul = np.zeros(nq)
    vstr = np.ones(nq)
    Kv = np.zeros(N)
    Ki = np.zeros(N)
    tau_max = np.zeros(N)
    li = 0
    for i, jt in enumerate(desc.joints):
        if jt.dh is not None:
            axis[i] = (0.0, 0.0, 1.0)
            offset[i] = jt.dh.theta_offset
            post_p[i] = (0.0, 0.0, jt.dh.d)
            tip_R[i] = _rx(jt.dh.alpha)
            if jt.link is None and jt.dh.a:
                tip_p[i] = (jt.dh.a, 0.0, 0.0)
        else:
            fr = jt.frame
            pre_R[i] = _rpy(*fr.rpy)
            pre_p[i] = fr.xyz
            axis[i] = fr.axis
        Jm[jidx[i]] = jt.motor.rotor_inertia * jt.motor.gear_ratio**2
        visc[jidx[i]] = jt.motor.viscous
        coul[jidx[i]] = jt.motor.coulomb
        vstr[jidx[i]] = jt.motor.coulomb_velocity
        Kv[i] = jt.motor.velocity_gain
        Ki[i] = jt.motor.velocity_integral_gain
        tau_max[i] = jt.motor.torque_limit
        # rigid point masses / inertias fixed to the base frame
        Gi = G[i]
        Gi[0, 0] += jt.hub.mass
        hubI[i] += np.diag(jt.hub.inertia)
        if jt.counterweight is not None:
            cw = jt.counterweight
            Gi[0, 0] += cw.mass
            Gi[0, 1] += -cw.mass * cw.distance
            Gi[1, 0] += -cw.mass * cw.distance
            Gi[1, 1] += cw.mass * cw.distance**2
            hubI[i] += np.diag(cw.inertia)
        if jt.link is None:
            continue
        ln = jt.link
        props = section_properties(ln)
        L = ln.length
        length[i] = L
        a_in, a_out = counts[i]
        m_down, J_in, J_out = _downstream(desc, i)
        mp = m_down + ln.payload.mass
        rhoA = props["rhoA"]
        modes = []
        mi = mo = None
        if a_in:
            mi = link_modes(LinkParameters(length=L, rho=rhoA, EI=props["EI_in"], mp=mp,
                                           Jp=J_in + ln.payload.inertia[2], clamped=True), a_in)
            modes.append((mi, props["EI_in"]))
        if a_out:
            mo = link_modes(LinkParameters(length=L, rho=rhoA, EI=props["EI_out"], mp=mp,
                                           Jp=J_out + ln.payload.inertia[1], clamped=True), a_out)
            modes.append((mo, props["EI_out"]))
        beta_max = max(m.beta[-1] for m, _ in modes) if modes else 1.0
        nqd = max(n_quad, int(8 * beta_max * L))
        t, wq = np.polynomial.legendre.leggauss(nqd)
        x = 0.5 * L * (t + 1.0)
        wq = 0.5 * L * wq
        basis = [np.ones_like(x), x]
        basisL = [1.0, L]
        d2 = []
        for m, EI in modes:
            ph = m.phi(x)
            basis.extend(ph)
            basisL.extend(m.phiL)
            d2.append((m.phi(x, 2), EI))
        B = np.array(basis)
        Gi[: len(basis), : len(basis)] += rhoA * (B * wq) @ B.T
        bL = np.array(basisL)
        pm = ln.payload.mass
        Gi[: len(basis), : len(basis)] += pm * np.outer(bL, bL)
        tipI[i] = np.diag(ln.payload.inertia)
        slopes = np.concatenate([m.dphiL for m, _ in modes]) if modes else np.zeros(0)
        Hf[i] = foreshortening_moments(modes, x, wq, L, rhoA, pm, A)
        psiL[i, : a_in + a_out] = bL[2:]
        dpsiL[i, : a_in + a_out] = slopes
        # stiffness and modal damping per plane
        zeta = np.atleast_1d(np.asarray(ln.damping, dtype=float))
        off = 0
        for m, EI in modes:
            ph2 = m.phi(x, 2)
            Kp = EI * (ph2 * wq) @ ph2.T
            na = m.n
            idx = midx[i, off : off + na]
            Kk[np.ix_(idx, idx)] = Kp
            off += na
        # modal damping on the clamped-mass modes (unit modal mass including the carried
        # tip load): D_aa = 2 zeta_a omega_a
        omegas = np.concatenate([m.omega for m, _ in modes]) if modes else np.zeros(0)
        for a in range(a_in + a_out):
            za = zeta[min(a if a < a_in else a - a_in, zeta.size - 1)]
            k = midx[i, a]
            Dk[k, k] = 2.0 * za * omegas[a]
        mt = None
        if tcounts[i]:
            if props["GJ"] <= 0 or props["rhoIp"] <= 0:
                raise FlexarmError(f"joints[{i}].link: torsion modes need GJ and rhoIp > 0 "
                                   "(give them in a raw section)")
            J_t = _downstream_axial(desc, i) + ln.payload.inertia[0]
            mt = torsion_modes(L, props["rhoIp"], props["GJ"], J_t, tcounts[i])
            ph = mt.phi(x)
            Bt = np.vstack([np.ones_like(x), ph])
            Pt[i, : tcounts[i] + 1, : tcounts[i] + 1] = props["rhoIp"] * (Bt * wq) @ Bt.T
            tL[i, : tcounts[i]] = mt.phiL
            d1 = mt.phi(x, 1)
            Kt = props["GJ"] * (d1 * wq) @ d1.T
            idx = tidx[i, : tcounts[i]]
            Kk[np.ix_(idx, idx)] = Kt
            zt = zeta[-1] if zeta.size else 0.0
            for b in range(tcounts[i]):
                Dk[idx[b], idx[b]] = 2.0 * zt * mt.omega[b]
        links[li] = LinkInfo(i, L, props, mi, mo, links[li].public_in, links[li].public_out,
                             links[li].public_tors, mt)
        li += 1
    eye = np.eye(3)
    flags = np.zeros((N, 5), dtype=np.int64)
    for i in range(N):
        for k, (Rf, pf) in enumerate(((pre_R[i], pre_p[i]), (post_R[i], post_p[i]),
                                      (tip_R[i], tip_p[i]))):
            flags[i, k] = int(not (np.array_equal(Rf, eye) and not np.any(pf)))
        flags[i, 3] = int(np.any(hubI[i]))
        flags[i, 4] = int(np.any(tipI[i]))
    # constant part of M: the inertia between a link's modes of one plane (the planes are
    # orthogonal) and between its torsion modes
    M0 = np.zeros((nq, nq))
    for i in range(N):
        for a in range(nm[i]):
            for b in range(nm[i]):
                if mdir[i, a] == mdir[i, b]:
                    M0[midx[i, a], midx[i, b]] = G[i, 2 + a, 2 + b]
        for a in range(nt[i]):
            for b in range(nt[i]):
                M0[tidx[i, a], tidx[i, b]] = Pt[i, 1 + a, 1 + b]
    data = KernelData(
        pre_R, pre_p, axis, offset, post_R, post_p, tip_R, tip_p, length, nm, mdir, midx, jidx,
        ncol, psiL, dpsiL, G, hubI, tipI, Kk, Dk, Jm, visc,
        np.asarray(desc.gravity_vector, dtype=float),
        np.array([1 if act == "servo" else 0], dtype=np.int64), Kv, tau_max, flags,
        nt, tidx, Pt, tL, Ki, M0, Hf, coul, vstr,
    )
    K_pub = Kk[np.ix_(perm, perm)][N:, N:].copy()
    D_pub = Dk[np.ix_(perm, perm)][N:, N:].copy()
    return BuiltArm(data, perm, tuple(links), N, n_modes, K_pub, D_pub, tuple(labels))
