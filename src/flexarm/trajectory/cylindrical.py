"""Tip points in a cylindrical frame about joint 1's vertical axis: (arc, reach, height).

For an arm whose first joint turns about the vertical (the paper's, Table 2), the frame
turns with the arm: ``arc = arc_radius * phi`` along the azimuth phi = atan2(y, x) (= theta_1
of the rigid arm), ``rho = hypot(x, y)`` the reach, ``z`` the height, all in metres. A mode
that sways the arm about joint 1 is tangential in it wherever the arm points, which fixed
Cartesian axes mix with the reach as the arm turns.

The defaults fit the paper's circle (section 3: centre (0, 0.8, 0.5) m): ``arc_radius`` =
0.8 m, its distance from the axis (any constant gives the same linear model up to the
scaling of one coordinate), and the azimuth branch centred on the circle's 90 deg.
"""

from __future__ import annotations

import numpy as np

from flexarm.errors import FlexarmError

FRAMES = ("cylindrical", "cartesian")
ARC_RADIUS = 0.8
"""Scale of the azimuth [m/rad]: ``arc = ARC_RADIUS * phi`` keeps the three coordinates in
metres (0.8 m: the paper's circle centre's distance from joint 1's axis)."""
AZIMUTH_REF = np.pi / 2
"""Middle of the azimuth branch [rad]: phi in (AZIMUTH_REF - pi, AZIMUTH_REF + pi], the
same in every call (the paper's circle centre lies at 90 deg, +y)."""


def check_frame(frame: str) -> None:
    """A FlexarmError unless ``frame`` is one of :data:`FRAMES`."""
    if frame not in FRAMES:
        raise FlexarmError(f"frame must be one of {', '.join(FRAMES)}, got {frame!r}")


def to_frame(p, frame: str = "cylindrical", arc_radius: float = ARC_RADIUS,
             azimuth_ref: float = AZIMUTH_REF) -> np.ndarray:
    """Points p (3,) or (N, 3) [m] in ``frame``: ``"cartesian"`` (x, y, z) unchanged, or
    ``"cylindrical"``: (arc_radius * phi, rho, z) with phi = atan2(y, x) [rad] on the branch
    around ``azimuth_ref`` and rho = hypot(x, y) [m]."""
    check_frame(frame)
    p = np.asarray(p, dtype=float)
    if p.shape[-1:] != (3,) or p.ndim > 2:
        raise FlexarmError(f"points must have shape (3,) or (N, 3), got {p.shape}")
    if frame == "cartesian":
        return p
    phi = azimuth_ref + np.angle(np.exp(1j * (np.arctan2(p[..., 1], p[..., 0]) - azimuth_ref)))
    return np.stack([arc_radius * phi, np.hypot(p[..., 0], p[..., 1]), p[..., 2]], axis=-1)


def from_frame(c, frame: str = "cylindrical", arc_radius: float = ARC_RADIUS) -> np.ndarray:
    """Inverse of :func:`to_frame`: Cartesian points (3,) or (N, 3) [m]."""
    check_frame(frame)
    c = np.asarray(c, dtype=float)
    if frame == "cartesian":
        return c
    phi = c[..., 0] / arc_radius
    return np.stack([c[..., 1] * np.cos(phi), c[..., 1] * np.sin(phi), c[..., 2]], axis=-1)
