"""A robot description at a pose as a 3D frame: nodes, Euler-Bernoulli elements, rigid bodies.

Built from the description (geometry, sections, masses) independently of the assumed-modes
model (:mod:`flexarm.dynamics`): only :func:`flexarm.robot.description.section_properties` is
shared. The joints are locked at the pose θ: each link is clamped to the node that carries
its joint (the previous link's tip node, or the ground), through a rigid offset where the
joint frame does not sit on that node. Hubs, counterweights and payloads are rigid bodies
on the nodes, with their offsets and inertias. Joint frames follow the description: DH
``Rz(θ + θ_offset) Tz(d) Tx(a) Rx(α)``, or explicit frames ``T(xyz) R(rpy) Rot(axis, θ)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from flexarm.errors import FlexarmError
from flexarm.robot.description import Link, RobotDescription, link_material, section_properties

RIGID = 1e6  # stiffness factor of a direction the description declares rigid


def element_properties(link: Link) -> dict:
    """Section properties of ``link`` for the frame elements: those of
    :func:`section_properties` plus EA [N]. A bending plane or the torsion the description
    declares rigid (0 modes) gets RIGID times the largest bending stiffness; a raw section
    has no EA, its links are then axially rigid the same way."""
    p = dict(section_properties(link))
    L = link.length
    EImax = max(p["EI_in"], p["EI_out"])
    mat = link_material(link)
    p["EA"] = mat.E * p["rhoA"] / mat.rho if mat is not None else RIGID * EImax / L**2
    if link.modes.in_plane == 0:
        p["EI_in"] = RIGID * EImax
    if link.modes.out_of_plane == 0:
        p["EI_out"] = RIGID * EImax
    if link.modes.torsion == 0 or p["GJ"] <= 0:
        p["GJ"] = RIGID * EImax
    return p


def _axis_rotation(e, s: float) -> np.ndarray:
    e = np.asarray(e, float) / np.linalg.norm(e)
    K = np.array([[0, -e[2], e[1]], [e[2], 0, -e[0]], [-e[1], e[0], 0]])
    return np.eye(3) + math.sin(s) * K + (1 - math.cos(s)) * (K @ K)


def _rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    return (_axis_rotation((0, 0, 1), yaw) @ _axis_rotation((0, 1, 0), pitch)
            @ _axis_rotation((1, 0, 0), roll))


@dataclass(frozen=True)
class Element:
    """A uniform Euler-Bernoulli element between nodes n1 and n2 whose ends sit at the rigid
    offsets o1, o2 [m] from them (global axes); E = (e_x, e_y, e_z) its local axes."""

    n1: int
    n2: int
    length: float
    E: np.ndarray
    props: dict
    o1: np.ndarray
    o2: np.ndarray
    link: int


@dataclass(frozen=True)
class RigidBody:
    """A rigid body on node ``node``: mass [kg], central inertia (3, 3) in global axes
    [kg m²], centre at the offset ``d`` [m] from the node."""

    node: int
    mass: float
    inertia: np.ndarray
    d: np.ndarray
    name: str


@dataclass
class FrameModel:
    """The frame of a locked arm (build with :func:`frame_model`).

    ``coords`` (n_nodes, 3) [m]; ``fixed`` the clamped nodes; ``tip`` (node, offset) of the
    final frame's origin (node -1: on the ground); ``gravity`` (3,) [m/s²]."""

    coords: np.ndarray
    elements: list[Element]
    bodies: list[RigidBody]
    fixed: set[int]
    tip: tuple[int, np.ndarray]
    gravity: np.ndarray
    link_nodes: list[list[int]] = field(default_factory=list)

    @property
    def n_nodes(self) -> int:
        return int(self.coords.shape[0])


def frame_model(desc: RobotDescription, theta, n_elements: int = 32) -> FrameModel:
    """The locked arm of ``desc`` at joint angles θ [rad] with ``n_elements`` per link."""
    theta = np.asarray(theta, dtype=float)
    if theta.shape != (desc.n_joints,):
        raise FlexarmError(f"theta must have {desc.n_joints} joint angles, got {theta.shape}")
    if n_elements < 1:
        raise FlexarmError(f"n_elements must be >= 1, got {n_elements}")
    coords: list[np.ndarray] = []
    elements: list[Element] = []
    bodies: list[RigidBody] = []
    fixed: set[int] = set()
    link_nodes: list[list[int]] = []
    R = np.eye(3)
    r = np.zeros(3)
    master = -1  # the node the current body is clamped to (-1: ground)

    def attach(point, m, J, name):
        if master >= 0 and (m > 0 or np.any(J)):
            bodies.append(RigidBody(master, m, J, point - coords[master], name))

    for i, jt in enumerate(desc.joints):
        if jt.dh is not None:
            R = R @ _axis_rotation((0, 0, 1), theta[i] + jt.dh.theta_offset)
            r = r + R @ np.array([0.0, 0.0, jt.dh.d])
        else:
            fr = jt.frame
            r = r + R @ np.asarray(fr.xyz, float)
            R = R @ _rpy(*fr.rpy) @ _axis_rotation(fr.axis, theta[i])
        attach(r.copy(), jt.hub.mass, R @ np.diag(jt.hub.inertia) @ R.T, f"hub{i + 1}")
        if jt.counterweight is not None:
            cw = jt.counterweight
            attach(r - cw.distance * R[:, 0], cw.mass, R @ np.diag(cw.inertia) @ R.T,
                   f"counterweight{i + 1}")
        if jt.link is not None:
            ln = jt.link
            props = element_properties(ln)
            L = ln.length
            nodes = []
            if master < 0:
                coords.append(r.copy())
                master = len(coords) - 1
                fixed.add(master)
            start_offset = r - coords[master]
            nodes.append(master)
            h = L / n_elements
            for k in range(1, n_elements + 1):
                coords.append(r + R[:, 0] * (k * h))
                nodes.append(len(coords) - 1)
            for k in range(n_elements):
                o1 = start_offset if k == 0 else np.zeros(3)
                elements.append(Element(nodes[k], nodes[k + 1], h, R.copy(), props, o1,
                                        np.zeros(3), len(link_nodes)))
            link_nodes.append(nodes)
            master = nodes[-1]
            r = r + R[:, 0] * L
            attach(r.copy(), ln.payload.mass, R @ np.diag(ln.payload.inertia) @ R.T,
                   f"payload{i + 1}")
            if jt.dh is not None:
                R = R @ _axis_rotation((1, 0, 0), jt.dh.alpha)
        elif jt.dh is not None:
            r = r + R @ np.array([jt.dh.a or 0.0, 0.0, 0.0])
            R = R @ _axis_rotation((1, 0, 0), jt.dh.alpha)
    if not elements:
        raise FlexarmError("the description has no link to model")
    tip = (master, r - coords[master]) if master >= 0 else (-1, r)
    return FrameModel(np.array(coords), elements, bodies, fixed, tip,
                      np.asarray(desc.gravity_vector, float), link_nodes)
