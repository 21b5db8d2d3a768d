"""Robot descriptions: YAML schema, materials and the shipped presets.

>>> from flexarm.robot import load_robot
>>> load_robot("gifu-3dof").n_joints
3
"""

from flexarm.robot.description import (
    PRESETS,
    RobotDescription,
    load_robot,
    parse_robot,
    section_properties,
)
from flexarm.robot.materials import MATERIALS, Material

__all__ = [
    "MATERIALS",
    "PRESETS",
    "Material",
    "RobotDescription",
    "load_robot",
    "parse_robot",
    "section_properties",
]
