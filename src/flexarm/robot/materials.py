"""Engineering materials known by name in robot description files.

Values are typical handbook figures at room temperature (SI units):
Young's modulus E [Pa], shear modulus G [Pa] and density rho [kg/m^3].

- SUS304 (JIS austenitic stainless steel, link 1 of the paper's arm): E = 193 GPa,
  G = 74 GPa (E / (2 (1 + nu)), nu = 0.29), rho = 7930 kg/m^3.
- A2017 (JIS duralumin, link 2 of the paper's arm): E = 69 GPa, G = 26 GPa, rho = 2790 kg/m^3.
- cast-iron (grey cast iron, the paper's counterweights): E = 110 GPa, G = 44 GPa,
  rho = 7200 kg/m^3.

References: Maeno et al. (paper seed), section 2 (materials of links and counterweights).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Material:
    """An isotropic elastic material: E, G [Pa], rho [kg/m^3]."""

    name: str
    E: float
    G: float
    rho: float


MATERIALS: dict[str, Material] = {
    m.name.lower(): m
    for m in (
        Material("SUS304", 193e9, 74e9, 7930.0),
        Material("A2017", 69e9, 26e9, 2790.0),
        Material("steel", 210e9, 81e9, 7850.0),
        Material("A6061", 69e9, 26e9, 2700.0),
        Material("cast-iron", 110e9, 44e9, 7200.0),
    )
}


def material(name: str) -> Material:
    """The material called ``name`` (case-insensitive); KeyError if unknown."""
    return MATERIALS[name.lower()]
