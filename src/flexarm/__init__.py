"""flexarm: modeling, simulation, identification and control of robots with flexible links.

Folders, in the order data flows through them::

    robot (description) -> link / dynamics (models) -> sim (loop, sensors, actuators)
    -> control / inversion (feedback and feedforward) -> ident, analysis -> experiments -> report
"""

from flexarm.errors import FlexarmError

__version__ = "0.1.0"
__all__ = ["FlexarmError", "__version__"]
