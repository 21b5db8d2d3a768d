"""Robot description files: schema (pydantic), safe YAML loading and presets.

A description is a YAML mapping; the schema is documented in ``docs/robot-description.md``.
Every bad file raises one :class:`flexarm.errors.FlexarmError` naming the field and the
reason (``joints[1].link.length: must be > 0 (got -0.5)``).

References: lecture seed, "Planar robots with multiple flexible links" (hubs, links,
payload, gravity); paper seed, section 2 and Table 2 (the 3-DOF arm and its DH table).
"""

from __future__ import annotations

import math
import os
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from flexarm.errors import FlexarmError, validation_message
from flexarm.robot.materials import MATERIALS, Material

# libyaml's safe loader when PyYAML was built with it (10x faster), else the pure-Python one
SAFE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)

PRESETS = ("gifu-3dof", "planar-2link", "planar-2link-horizontal")

PosFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegFloat = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Finite = Annotated[float, Field(allow_inf_nan=False)]
Vec3 = tuple[Finite, Finite, Finite]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class MaterialValues(_Strict):
    """A material given by value: E, G [Pa], rho [kg/m^3]."""

    E: PosFloat
    G: PosFloat
    rho: PosFloat


class Rectangle(_Strict):
    """Solid rectangle: ``height`` along the in-plane bending direction (local y),
    ``width`` along the out-of-plane direction (local z) [m]."""

    shape: Literal["rectangle"]
    height: PosFloat
    width: PosFloat


class Tube(_Strict):
    """Round tube (or rod with ``inner_diameter: 0``) [m]."""

    shape: Literal["tube"]
    outer_diameter: PosFloat
    inner_diameter: NonNegFloat = 0.0

    @model_validator(mode="after")
    def _inner(self) -> Tube:
        if self.inner_diameter >= self.outer_diameter:
            raise ValueError("inner_diameter must be smaller than outer_diameter")
        return self


class RawSection(_Strict):
    """Section given by its properties: mass per length rhoA [kg/m], bending stiffness in
    the in-plane and out-of-plane directions EI_in, EI_out [N m^2], torsional stiffness GJ
    [N m^2], polar mass moment per length rhoIp [kg m], and the section depths h_in, h_out
    [m] and outer radius r_tors [m] used for the gauge strains (0: no strain output)."""

    shape: Literal["raw"]
    rhoA: PosFloat
    EI_in: PosFloat
    EI_out: PosFloat
    GJ: PosFloat | None = None
    rhoIp: NonNegFloat = 0.0
    h_in: NonNegFloat = 0.0
    h_out: NonNegFloat = 0.0
    r_tors: NonNegFloat = 0.0


Section = Annotated[Rectangle | Tube | RawSection, Field(discriminator="shape")]


class Modes(_Strict):
    """Number of assumed modes per bending plane (0 = rigid in that plane) and of torsion
    modes about the link axis (0 = torsionally rigid; left out: one mode where the section
    has a finite torsional stiffness GJ and polar inertia ρI_p, i.e. every rectangle and
    tube and a raw section that gives both, else 0).

    The defaults (3, 3, one torsion mode) keep the first four locked-joint frequencies of
    every preset within 0.5 % of their converged values (tests/test_fem_reference.py)."""

    in_plane: Annotated[int, Field(ge=0, le=12)] = 3
    out_of_plane: Annotated[int, Field(ge=0, le=12)] = 3
    torsion: Annotated[int, Field(ge=0, le=12)] | None = None


class Inertia(_Strict):
    """A rigid body: mass [kg] and principal inertias [kg m^2] about its own axes."""

    mass: NonNegFloat = 0.0
    inertia: tuple[NonNegFloat, NonNegFloat, NonNegFloat] = (0.0, 0.0, 0.0)


class Counterweight(_Strict):
    """A mass behind the joint on the link axis, at x = -distance [m]."""

    mass: PosFloat
    distance: PosFloat
    inertia: tuple[NonNegFloat, NonNegFloat, NonNegFloat] = (0.0, 0.0, 0.0)


class Link(_Strict):
    """A uniform Euler-Bernoulli link clamped to its joint frame, along local x."""

    length: PosFloat
    material: str | MaterialValues | None = None
    section: Section
    modes: Modes = Modes()
    damping: NonNegFloat | list[NonNegFloat] = 0.0
    payload: Inertia = Inertia()

    @field_validator("material")
    @classmethod
    def _known_material(cls, v: Any) -> Any:
        if isinstance(v, str) and v.lower() not in MATERIALS:
            known = ", ".join(m.name for m in MATERIALS.values())
            raise ValueError(f"unknown material {v!r} (known: {known}, or give E, G, rho)")
        return v

    @field_validator("damping")
    @classmethod
    def _damping(cls, v: Any) -> Any:
        vals = v if isinstance(v, list) else [v]
        if not vals or any(x >= 1.0 for x in vals):
            raise ValueError("modal damping ratios must lie in [0, 1)")
        return v

    @model_validator(mode="after")
    def _material_needed(self) -> Link:
        if self.section.shape != "raw" and self.material is None:
            raise ValueError("material is required unless section.shape is 'raw'")
        if self.modes.torsion is None:
            s = self.section
            finite = not isinstance(s, RawSection) or (bool(s.GJ) and s.rhoIp > 0)
            object.__setattr__(self, "modes",
                               self.modes.model_copy(update={"torsion": int(finite)}))
        return self


class DH(_Strict):
    """Denavit-Hartenberg row T = Rz(theta + theta_offset) Tz(d) Tx(a) Rx(alpha).

    ``a`` is the link length when the joint carries a link (it may be omitted)."""

    a: NonNegFloat | None = None
    alpha: Finite = 0.0
    d: Finite = 0.0
    theta_offset: Finite = 0.0


class Frame(_Strict):
    """Explicit joint frame in the previous link's tip frame: position xyz [m], rotation
    rpy = (roll, pitch, yaw) [rad] (R = Rz(yaw) Ry(pitch) Rx(roll)), joint axis (local)."""

    xyz: Vec3 = (0.0, 0.0, 0.0)
    rpy: Vec3 = (0.0, 0.0, 0.0)
    axis: Vec3 = (0.0, 0.0, 1.0)

    @field_validator("axis")
    @classmethod
    def _axis(cls, v: Vec3) -> Vec3:
        n = math.sqrt(sum(c * c for c in v))
        if n < 1e-9:
            raise ValueError("axis must be a non-zero vector")
        return tuple(c / n for c in v)


class Motor(_Strict):
    """Joint actuator: rotor inertia [kg m^2] and gear ratio (reflected inertia
    J_rotor n^2 is added at the joint), joint-side friction, and the speed-control servo
    amplifier: velocity-loop proportional gain Kv [N m s/rad], integral gain Ki [N m/rad]
    (0: a P velocity loop) and torque limit [N m].

    Friction opposes the joint rate θ̇: τ_f = F_v θ̇ + F_c tanh(θ̇ / v_s) with the viscous
    coefficient ``viscous`` F_v [N m s/rad], the Coulomb torque ``coulomb`` F_c [N m]
    (0: none) and the smoothing velocity ``coulomb_velocity`` v_s [rad/s] of the
    regularised Coulomb law (|τ_f| within 1 % of F_c beyond |θ̇| = 2.65 v_s; at rest the law
    is a viscous F_c / v_s)."""

    rotor_inertia: NonNegFloat = 0.0
    gear_ratio: PosFloat = 1.0
    viscous: NonNegFloat = 0.0
    coulomb: NonNegFloat = 0.0
    coulomb_velocity: PosFloat = 1e-3
    velocity_gain: PosFloat = 10.0
    velocity_integral_gain: NonNegFloat = 0.0
    torque_limit: PosFloat = 1e6


class Joint(_Strict):
    """A revolute joint with its hub, optional counterweight, motor and link."""

    name: str | None = None
    type: Literal["revolute"] = "revolute"
    dh: DH | None = None
    frame: Frame | None = None
    hub: Inertia = Inertia()
    counterweight: Counterweight | None = None
    motor: Motor = Motor()
    link: Link | None = None

    @model_validator(mode="after")
    def _geometry(self) -> Joint:
        if (self.dh is None) == (self.frame is None):
            raise ValueError("give exactly one of dh or frame")
        if self.dh is not None and self.dh.a is not None and self.link is not None:
            if abs(self.dh.a - self.link.length) > 1e-9 * max(1.0, self.link.length):
                raise ValueError(
                    f"dh.a ({self.dh.a}) must equal link.length ({self.link.length})"
                )
        return self


class Planar(_Strict):
    """Switches for planar robots: ``gravity: false`` puts the plane horizontal."""

    gravity: bool = True


class RobotDescription(_Strict):
    """A whole robot: an open chain of revolute joints with flexible links."""

    name: str = "robot"
    description: str = ""
    gravity: Vec3 | bool = (0.0, 0.0, -9.81)
    planar: Planar | None = None
    actuator: Literal["torque", "servo"] = "torque"
    home: list[Finite] | None = None
    joints: Annotated[list[Joint], Field(min_length=1, max_length=12)]

    @model_validator(mode="after")
    def _home(self) -> RobotDescription:
        if self.home is not None and len(self.home) != len(self.joints):
            raise ValueError(
                f"home must list one angle per joint ({len(self.joints)}), got {len(self.home)}"
            )
        if self.home is None:
            object.__setattr__(self, "home", [0.0] * len(self.joints))
        return self

    @field_validator("gravity", mode="before")
    @classmethod
    def _gravity(cls, v: Any) -> Any:
        if isinstance(v, bool):
            return v
        if not isinstance(v, (list, tuple)) or len(v) != 3:
            raise ValueError("must be a vector [gx, gy, gz] in m/s^2, or true / false")
        return v

    @property
    def gravity_vector(self) -> np.ndarray:
        """Gravity acceleration in the base frame [m/s^2]."""
        if self.planar is not None and not self.planar.gravity:
            return np.zeros(3)
        if self.gravity is True:
            return np.array([0.0, 0.0, -9.81])
        if self.gravity is False:
            return np.zeros(3)
        return np.asarray(self.gravity, dtype=float)

    @property
    def n_joints(self) -> int:
        return len(self.joints)


def link_material(link: Link) -> Material | None:
    """The :class:`Material` of ``link`` (None for a raw section without material)."""
    if link.material is None:
        return None
    if isinstance(link.material, str):
        return MATERIALS[link.material.lower()]
    return Material("custom", link.material.E, link.material.G, link.material.rho)


def rectangle_shear_radius(a: float, c: float, terms: int = 50) -> float:
    """Largest surface shear strain per twist rate of a solid rectangle, gamma_max / theta'
    [m], with long side ``a`` and short side ``c`` [m].

    Saint-Venant torsion of a rectangle (Timoshenko & Goodier, Theory of Elasticity,
    section 109): the largest shear stress sits at the middle of the long faces,
    tau_max = k G c theta', k = 1 - (8/pi^2) sum_{n odd} 1 / (n^2 cosh(n pi a / (2 c))).
    k -> 1 for a thin strip (gamma = c theta'), k = 0.675 for a square. The torsion gauges
    (paper, section 2: the 2-gauge method reads the torsional deformation) are taken on a
    long face, where the strain is largest.
    """
    if c <= 0.0 or a < c:
        raise FlexarmError(f"rectangle sides must satisfy a >= c > 0, got a={a}, c={c}")
    n = np.arange(1, 2 * terms, 2, dtype=float)
    x = np.minimum(n * math.pi * a / (2.0 * c), 700.0)  # cosh overflows past ~710
    k = 1.0 - 8.0 / math.pi**2 * float(np.sum(1.0 / (n**2 * np.cosh(x))))
    return k * c


def section_properties(link: Link) -> dict[str, float]:
    """Section properties of ``link`` in SI units.

    Returns rhoA [kg/m], EI_in, EI_out, GJ [N m^2], rhoIp [kg m], h_in, h_out, r_tors [m].
    Rectangle (height h along y, width b along z): A = b h, I_in = b h^3/12,
    I_out = h b^3/12, J = beta b h^3 (Roark's thin-rectangle approximation), and the
    torsion gauge's strain radius r_tors = k c (:func:`rectangle_shear_radius`). Tube:
    I = pi (D^4 - d^4)/64, J = 2 I, r_tors = D/2.
    """
    s = link.section
    if isinstance(s, RawSection):
        return dict(rhoA=s.rhoA, EI_in=s.EI_in, EI_out=s.EI_out, GJ=s.GJ or 0.0, rhoIp=s.rhoIp,
                    h_in=s.h_in, h_out=s.h_out, r_tors=s.r_tors)
    mat = link_material(link)
    assert mat is not None
    if isinstance(s, Rectangle):
        h, b = s.height, s.width
        A = b * h
        Iy, Iz = b * h**3 / 12.0, h * b**3 / 12.0
        a_, c_ = max(h, b), min(h, b)
        Jt = a_ * c_**3 * (1.0 / 3.0 - 0.21 * c_ / a_ * (1 - c_**4 / (12 * a_**4)))
        return dict(rhoA=mat.rho * A, EI_in=mat.E * Iy, EI_out=mat.E * Iz, GJ=mat.G * Jt,
                    rhoIp=mat.rho * (Iy + Iz), h_in=h, h_out=b,
                    r_tors=rectangle_shear_radius(a_, c_))
    D, d = s.outer_diameter, s.inner_diameter
    A = math.pi * (D**2 - d**2) / 4.0
    Ib = math.pi * (D**4 - d**4) / 64.0
    return dict(rhoA=mat.rho * A, EI_in=mat.E * Ib, EI_out=mat.E * Ib, GJ=mat.G * 2 * Ib,
                rhoIp=mat.rho * 2 * Ib, h_in=D, h_out=D, r_tors=D / 2)


#: The discriminator values of the section union (they appear in pydantic's locations).
_SECTION_TAGS = ("rectangle", "tube", "raw")


def _first_error(exc: ValidationError) -> str:
    """One line: the first bad field by path, its reason and value, the others by path."""
    return validation_message(exc.errors(), tags=_SECTION_TAGS)


def parse_robot(data: Any, source: str = "robot description") -> RobotDescription:
    """Validate a mapping (e.g. from YAML) into a :class:`RobotDescription`.

    Raises :class:`FlexarmError` with one message naming the field and the reason.
    """
    if not isinstance(data, dict):
        raise FlexarmError(f"{source}: must be a YAML mapping with a 'joints' list")
    try:
        return RobotDescription.model_validate(data)
    except ValidationError as exc:
        raise FlexarmError(f"{source}: {_first_error(exc)}") from None


def load_robot(spec: str | os.PathLike[str] | RobotDescription) -> RobotDescription:
    """Load a robot by preset name (``gifu-3dof``, ``planar-2link``,
    ``planar-2link-horizontal``) or from a YAML file path (safe-loaded)."""
    if isinstance(spec, RobotDescription):
        return spec
    name = str(spec)
    if name in PRESETS:
        text = resources.files("flexarm.robot").joinpath(f"presets/{name}.yaml").read_text(
            encoding="utf-8"
        )
        source = f"preset {name}"
    else:
        path = Path(name)
        if not path.is_file():
            raise FlexarmError(
                f"robot {name!r} is neither a preset ({', '.join(PRESETS)}) nor a readable file"
            )
        source = str(path)
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            raise FlexarmError(f"{source}: not a text file (a robot description is YAML "
                               "text, UTF-8)") from None
        except OSError as exc:
            raise FlexarmError(f"{source}: cannot read ({exc.strerror})") from None
    try:
        data = yaml.load(text, Loader=SAFE_LOADER)
    except (yaml.YAMLError, RecursionError) as exc:
        raise FlexarmError(f"{source}: not valid YAML: {exc}".splitlines()[0]) from None
    return parse_robot(data, source)
