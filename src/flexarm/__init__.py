"""flexarm: modeling, simulation, identification and control of robots with flexible links.

Folders, in the order data flows through them::

    robot (description) -> link / dynamics (models, their actuators) -> sim (simulator,
    sensors, sampled-data loop, rig) -> control / inversion (feedback and feedforward)
    -> ident, analysis -> experiments -> report

shared by all: lti (linear systems), trajectory (references and the paper's kinematics).
"""

from flexarm.errors import FlexarmError

__version__ = "0.1.0"
__all__ = ["FlexarmError", "__version__"]
