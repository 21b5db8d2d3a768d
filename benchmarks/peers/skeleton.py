"""A robot description at a pose θ₀ as world-frame data for the peer engines (fixture).

Walks the description's joints as its schema defines them (DH
``Rz(θ + θ_offset) Tz(d) Tx(a) Rx(α)`` or explicit frames ``T(xyz) R(rpy) Rot(axis, θ)``;
a link lies along the local x axis of its joint frame, local y the in-plane bending
direction, z the out-of-plane one) and returns, all in base coordinates at θ₀: each
joint's origin and axis, the rigid bodies the joint's body carries (hub, counterweight),
its link (origin, axes, section properties) and the link's payload. Only
:func:`flexarm.robot.description.section_properties` and the material table are shared
with flexarm; nothing of its assumed-modes model or of its finite-element reference is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flexarm.robot.description import link_material, load_robot, section_properties

SHEAR_FACTOR = 5.0 / 6.0
"""Timoshenko shear coefficient of a solid rectangle (Cowper's value for ν = 0.3 is 0.85)."""
STIFF = 1e4
"""Factor on EI_max / L² (axial, shear) or on EI_max (bending, torsion) for a direction
the description declares rigid (0 modes) or leaves without a value (raw sections)."""


def rot(axis, s: float) -> np.ndarray:
    """Rotation matrix by angle s [rad] about the unit vector ``axis`` (Rodrigues)."""
    e = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -e[2], e[1]], [e[2], 0, -e[0]], [-e[1], e[0], 0]])
    return np.eye(3) + math.sin(s) * K + (1 - math.cos(s)) * (K @ K)


@dataclass(frozen=True)
class Body:
    """A rigid body: mass [kg], centre (3,) [m] and central inertia (3, 3) [kg m²] (base
    axes)."""

    name: str
    mass: float
    centre: np.ndarray
    inertia: np.ndarray


@dataclass(frozen=True)
class Beam:
    """A uniform link: ``origin`` (3,) [m], ``R`` (3, 3) its axes (x along the link, y
    in-plane, z out-of-plane), ``length`` [m], section properties (rhoA [kg/m], EA, GA [N],
    EI_in, EI_out, GJ [N m²], rhoIp, rhoI_in, rhoI_out [kg m] the section's rotary inertias
    about x, z (in-plane bending) and y), the damping ratio ``zeta`` and which deformations
    the description lets the link have (``flexible`` = (in-plane, out-of-plane, torsion))."""

    origin: np.ndarray
    R: np.ndarray
    length: float
    rhoA: float
    EA: float
    GA: float
    EI_in: float
    EI_out: float
    GJ: float
    rhoIp: float
    rhoI_in: float
    rhoI_out: float
    zeta: float
    flexible: tuple[bool, bool, bool]

    @property
    def tip(self) -> np.ndarray:
        return self.origin + self.length * self.R[:, 0]


@dataclass(frozen=True)
class JointSpec:
    """One revolute joint at θ₀: ``origin`` (3,), unit ``axis`` (3,) and joint frame ``R``
    (after the rotation by θ₀), the ``bodies`` its own body carries (hub, counterweight),
    its ``link`` (or None) and the ``payload`` at the link's tip (or None); motor data:
    reflected rotor inertia ``Jm`` = J_rotor n² [kg m²], servo gains ``Kv`` [N m s/rad],
    ``Ki`` [N m/rad], torque limit ``tau_max`` [N m], viscous friction [N m s/rad]."""

    index: int
    name: str
    origin: np.ndarray
    axis: np.ndarray
    R: np.ndarray
    bodies: tuple[Body, ...]
    link: Beam | None
    payload: Body | None
    Jm: float
    Kv: float
    Ki: float
    tau_max: float
    viscous: float


@dataclass(frozen=True)
class Skeleton:
    """The arm at θ₀: ``joints``; ``gravity`` (3,) [m/s²]; ``tip`` (3,) the final frame's
    origin [m]; ``servo`` True if the joints are velocity servos."""

    name: str
    theta: np.ndarray
    joints: tuple[JointSpec, ...]
    gravity: np.ndarray
    tip: np.ndarray
    servo: bool


def _beam(link, origin, R) -> Beam:
    p = section_properties(link)
    L = link.length
    mat = link_material(link)
    EImax = max(p["EI_in"], p["EI_out"])
    s = link.section
    if mat is not None and s.shape != "raw":
        A = p["rhoA"] / mat.rho
        EA, GA = mat.E * A, SHEAR_FACTOR * mat.G * A
    else:
        EA = GA = STIFF * EImax / L**2
    rho = mat.rho if mat is not None else None
    if s.shape == "rectangle" and rho is not None:
        h, b = s.height, s.width
        rhoI_in, rhoI_out = rho * b * h**3 / 12, rho * h * b**3 / 12
    else:
        rhoI_in = rhoI_out = 0.5 * p["rhoIp"]
    m = link.modes
    flex = (m.in_plane > 0, m.out_of_plane > 0, bool(m.torsion) and p["GJ"] > 0)
    EI_in = p["EI_in"] if flex[0] else STIFF * EImax
    EI_out = p["EI_out"] if flex[1] else STIFF * EImax
    GJ = p["GJ"] if flex[2] else STIFF * EImax
    rhoIp = p["rhoIp"] if p["rhoIp"] > 0 else 0.0
    zeta = link.damping if not isinstance(link.damping, list) else link.damping[0]
    return Beam(origin.copy(), R.copy(), L, p["rhoA"], EA, GA, EI_in, EI_out, GJ, rhoIp,
                rhoI_in, rhoI_out, float(zeta), flex)


def skeleton(robot, theta) -> Skeleton:
    """The description ``robot`` (preset name, file or :class:`RobotDescription`) at joint
    angles θ₀ [rad] as base-frame data (see the module notes)."""
    desc = load_robot(robot)
    theta = np.asarray(theta, float)
    R = np.eye(3)
    r = np.zeros(3)
    joints = []
    for i, jt in enumerate(desc.joints):
        if jt.dh is not None:
            axis = R[:, 2].copy()
            R = R @ rot((0, 0, 1), theta[i] + jt.dh.theta_offset)
            r = r + R @ np.array([0.0, 0.0, jt.dh.d])
        else:
            fr = jt.frame
            r = r + R @ np.asarray(fr.xyz, float)
            roll, pitch, yaw = fr.rpy
            R = R @ rot((0, 0, 1), yaw) @ rot((0, 1, 0), pitch) @ rot((1, 0, 0), roll)
            axis = R @ np.asarray(fr.axis, float)
            R = R @ rot(fr.axis, theta[i])
        bodies = [Body(f"hub{i + 1}", jt.hub.mass, r.copy(), R @ np.diag(jt.hub.inertia) @ R.T)]
        if jt.counterweight is not None:
            cw = jt.counterweight
            bodies.append(Body(f"counterweight{i + 1}", cw.mass, r - cw.distance * R[:, 0],
                               R @ np.diag(cw.inertia) @ R.T))
        origin, Rj = r.copy(), R.copy()
        link = payload = None
        if jt.link is not None:
            link = _beam(jt.link, r, R)
            r = link.tip
            pl = jt.link.payload
            if pl.mass > 0 or any(pl.inertia):
                payload = Body(f"payload{i + 1}", pl.mass, r.copy(), R @ np.diag(pl.inertia) @ R.T)
            if jt.dh is not None:
                R = R @ rot((1, 0, 0), jt.dh.alpha)
        elif jt.dh is not None:
            r = r + R @ np.array([jt.dh.a or 0.0, 0.0, 0.0])
            R = R @ rot((1, 0, 0), jt.dh.alpha)
        m = jt.motor
        joints.append(JointSpec(i, jt.name or f"joint{i + 1}", origin, axis / np.linalg.norm(axis),
                                Rj, tuple(b for b in bodies if b.mass > 0 or np.any(b.inertia)),
                                link, payload, m.rotor_inertia * m.gear_ratio**2,
                                m.velocity_gain, m.velocity_integral_gain, m.torque_limit,
                                m.viscous))
    return Skeleton(desc.name, theta, tuple(joints), np.asarray(desc.gravity_vector, float),
                    r.copy(), desc.actuator == "servo")


def lump(bodies, ref: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass [kg], centre (3,) [m] and central inertia (3, 3) [kg m²] of ``bodies`` together
    (``ref``: the centre when the mass is zero)."""
    m = sum(b.mass for b in bodies)
    c = sum((b.mass * b.centre for b in bodies), np.zeros(3)) / m if m > 0 else ref.copy()
    J = np.zeros((3, 3))
    for b in bodies:
        d = b.centre - c
        J += b.inertia + b.mass * (d @ d * np.eye(3) - np.outer(d, d))
    return m, c, J


def bar_segment(beam: Beam, x0: float, x1: float) -> Body:
    """The piece [x0, x1] of ``beam`` as a rigid body (its mass, the bar's rotary inertia
    ρA ℓ³/12 about the bending axes plus the section's ρI ℓ, and ρI_p ℓ about its axis)."""
    ell = x1 - x0
    m = beam.rhoA * ell
    Jl = np.diag([beam.rhoIp * ell, m * ell**2 / 12 + beam.rhoI_out * ell,
                  m * ell**2 / 12 + beam.rhoI_in * ell])
    c = beam.origin + 0.5 * (x0 + x1) * beam.R[:, 0]
    return Body("segment", m, c, beam.R @ Jl @ beam.R.T)
