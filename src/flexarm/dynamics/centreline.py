"""The deformed centre line of every link, as points in the base frame.

Same kinematic map as :mod:`flexarm.dynamics.frames` (lecture seed, "Kinematics:
planar robots with multiple flexible links", here in space): a point of link i at abscissa
x lies at

    p_i(x) = r_i + R_i ((x + f(x)) e1 + w_y(x) e2 + w_z(x) e3),
    w_y(x) = Σ_a φ_a^in(x) δ_a^in,   w_z(x) = Σ_b φ_b^out(x) δ_b^out,
    f(x) = -½ ∫_0^x (w_y'² + w_z'²) ds   (axial shortening of the inextensible line),

with (R_i, r_i) the base frame of the link's body (after the upstream links' tip
deflections and slopes) and φ the clamped-mass shape functions of the model. Torsion
turns the section about the centre line and does not move it. Vectorised over x, so a
view can draw each link with many points for the cost of one chain walk.
"""

from __future__ import annotations

import numpy as np

from flexarm.errors import FlexarmError


def _abscissae(length: float, x) -> np.ndarray:
    x = np.atleast_1d(np.asarray(x, dtype=float))
    if x.ndim != 1 or not np.all(np.isfinite(x)):
        raise FlexarmError("x must be a finite 1-D array of abscissae [m]")
    if np.any(x < -1e-12 * length) or np.any(x > length * (1 + 1e-12)):
        raise FlexarmError(f"x must lie in [0, {length}] m, got [{x.min()}, {x.max()}]")
    return np.clip(x, 0.0, length)


_GL_T, _GL_W = np.polynomial.legendre.leggauss(8)


def _shortening(info, q: np.ndarray, x: np.ndarray) -> np.ndarray:
    """f(x) = -½ ∫_0^x (w_y'² + w_z'²) ds at each x [m]: 8-point Gauss-Legendre on each
    interval between the abscissae and 16 equal divisions of the link (exact to rounding
    for the smooth mode shapes)."""
    grid = np.linspace(0.0, info.length, 17)
    edges, inverse = np.unique(np.concatenate([grid, x]), return_inverse=True)
    a, b = edges[:-1], edges[1:]
    s = 0.5 * (b - a)[:, None] * (_GL_T[None, :] + 1.0) + a[:, None]
    w = 0.5 * (b - a)[:, None] * _GL_W[None, :]
    sq = np.zeros(s.shape)
    for modes, idx in ((info.modes_in, info.public_in), (info.modes_out, info.public_out)):
        if modes is not None and len(idx):
            slope = q[np.asarray(idx)] @ modes.phi(s.ravel(), 1)
            sq += slope.reshape(s.shape) ** 2
    f = np.concatenate([[0.0], -0.5 * np.cumsum(np.sum(w * sq, axis=1))])
    return f[inverse[grid.size:]]


def _points(info, R: np.ndarray, r: np.ndarray, q: np.ndarray, x: np.ndarray) -> np.ndarray:
    local = np.zeros((x.size, 3))
    local[:, 0] = x + _shortening(info, q, x)
    for col, modes, idx in ((1, info.modes_in, info.public_in),
                            (2, info.modes_out, info.public_out)):
        if modes is not None and len(idx):
            local[:, col] = q[np.asarray(idx)] @ modes.phi(x, 0)
    return r[None, :] + local @ R.T


def link_centreline(model, q, link: int, x) -> np.ndarray:
    """Points (len(x), 3) [m] of the deformed centre line of link ``link`` (0-based among
    the links) at abscissae ``x`` [m] in [0, ℓ], in the base frame, for public q =
    [θ, δ]: p(x) = r_i + R_i ((x + f(x)) e1 + w_y e2 + w_z e3) (module notes). At x = ℓ of
    the last link this is the tip (when the chain ends there); with δ = 0, the rigid arm."""
    if not 0 <= int(link) < model.n_links:
        raise FlexarmError(f"link must be in 0..{model.n_links - 1}, got {link}")
    info = model.built.links[int(link)]
    xs = _abscissae(info.length, x)
    frames = model.link_frames(q)
    R, r = frames[info.joint]
    return _points(info, R, r, np.asarray(q, dtype=float), xs)


def centrelines(model, q, n_points: int = 21):
    """Every link's deformed centre line at ``n_points`` equally spaced abscissae, with
    one walk of the chain.

    Returns
    -------
    points : (n_links, n_points, 3) [m], base frame (see :func:`link_centreline`).
    frames : list of (R, r) base frames of every body, then the tip frame
        (:meth:`ArmModel.link_frames`).
    """
    n_points = int(n_points)
    if n_points < 2:
        raise FlexarmError(f"n_points must be at least 2, got {n_points}")
    frames = model.link_frames(q)
    q = np.asarray(q, dtype=float)
    s = np.linspace(0.0, 1.0, n_points)
    out = np.empty((model.n_links, n_points, 3))
    for k, info in enumerate(model.built.links):
        R, r = frames[info.joint]
        out[k] = _points(info, R, r, q, s * info.length)
    return out, frames
