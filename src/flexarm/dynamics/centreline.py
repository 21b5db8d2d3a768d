"""The deformed centre line of every link, as points in the base frame.

Same kinematic map as :mod:`flexarm.dynamics.frames` (lecture seed, "Kinematics:
planar robots with multiple flexible links", here in space): a point of link i at abscissa
x lies at

    p_i(x) = r_i + R_i ((x + f(x)) e1 + w_y(x) e2 + w_z(x) e3),
    w_y(x) = Σ_a φ_a^in(x) δ_a^in,   w_z(x) = Σ_b φ_b^out(x) δ_b^out,
    f(x) = -½ ∫_0^x (w_y'² + w_z'²) ds = -½ δᵀ H(x) δ,   H_ab(x) = ∫_0^x φ_a' φ_b' ds

(axial shortening of the inextensible line; modes of different planes do not mix), with
(R_i, r_i) the base frame of the link's body (after the upstream links' tip deflections,
slopes and twists) and φ the clamped-mass shape functions of the model. Torsion turns the
section about the centre line and does not move it.

:class:`Centrelines` tabulates φ(x) and H(x) at the drawing abscissae once per link and
walks the chain for many configurations at once (numpy over the samples), with the
kernels' tip values φ(ℓ), φ'(ℓ), H(ℓ) and torsion φ_t(ℓ) (:class:`KernelData`), so a view
of F frames costs a few array operations per body instead of F chain walks.
"""

from __future__ import annotations

import numpy as np

from flexarm.errors import FlexarmError

_GL_T, _GL_W = np.polynomial.legendre.leggauss(8)
_E = np.eye(3)


def _abscissae(length: float, x) -> np.ndarray:
    x = np.atleast_1d(np.asarray(x, dtype=float))
    if x.ndim != 1 or not np.all(np.isfinite(x)):
        raise FlexarmError("x must be a finite 1-D array of abscissae [m]")
    if np.any(x < -1e-12 * length) or np.any(x > length * (1 + 1e-12)):
        raise FlexarmError(f"x must lie in [0, {length}] m, got [{x.min()}, {x.max()}]")
    return np.clip(x, 0.0, length)


def _slope_grams(info, x: np.ndarray) -> np.ndarray:
    """H(x_j) (len(x), n, n) over the link's modes (in-plane then out-of-plane): 8-point
    Gauss-Legendre on each interval between the abscissae and 16 equal divisions of the
    link (exact to rounding for the smooth mode shapes), block-diagonal in the planes."""
    grid = np.linspace(0.0, info.length, 17)
    edges, inverse = np.unique(np.concatenate([grid, x]), return_inverse=True)
    a, b = edges[:-1], edges[1:]
    s = 0.5 * (b - a)[:, None] * (_GL_T[None, :] + 1.0) + a[:, None]
    w = 0.5 * (b - a)[:, None] * _GL_W[None, :]
    n_in, n_out = len(info.public_in), len(info.public_out)
    H = np.zeros((edges.size, n_in + n_out, n_in + n_out))
    for modes, sl in ((info.modes_in, slice(0, n_in)),
                      (info.modes_out, slice(n_in, n_in + n_out))):
        if modes is None or sl.stop == sl.start:
            continue
        d1 = modes.phi(s.ravel(), 1).reshape(-1, *s.shape)  # (n, intervals, 8)
        per = np.einsum("aig,big,ig->iab", d1, d1, w)
        H[1:, sl, sl] = np.cumsum(per, axis=0)
    return H[inverse[grid.size:]]


def _rotations(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rot(axis, angle) (F, 3, 3) by Rodrigues' formula, one unit axis, F angles [rad]."""
    K = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]],
                  [-axis[1], axis[0], 0.0]])
    s, c = np.sin(angle)[:, None, None], np.cos(angle)[:, None, None]
    return _E + s * K + (1.0 - c) * (K @ K)


class Centrelines:
    """Centre lines and body frames of ``model`` for many configurations (module notes).

    Built once per model and abscissa set (``n_points`` equally spaced on every link, or
    ``x``: one array of abscissae [m] per link); calling it on public configurations Q
    (F, nq) returns ``(points, R, r)``: points (F, n_links, P, 3) [m], and the base frames
    (F, n_bodies + 1, 3, 3), (F, n_bodies + 1, 3) of every body and, last, the tip frame
    (those of :meth:`ArmModel.link_frames` for each row).
    """

    def __init__(self, model, n_points: int = 21, x=None):
        self.model = model
        links = model.built.links
        if x is None:
            n_points = int(n_points)
            if n_points < 2:
                raise FlexarmError(f"n_points must be at least 2, got {n_points}")
            x = [np.linspace(0.0, ln.length, n_points) for ln in links]
        elif len(x) != len(links):
            raise FlexarmError(f"x: one array of abscissae per link ({len(links)}), got {len(x)}")
        self.x = [_abscissae(ln.length, xi) for ln, xi in zip(links, x)]
        self._tables = []
        for ln, xi in zip(links, self.x):
            rows = []
            for modes, idx in ((ln.modes_in, ln.public_in), (ln.modes_out, ln.public_out)):
                ok = modes is not None and len(idx) > 0
                rows.append((np.asarray(idx, dtype=int) if ok else np.zeros(0, dtype=int),
                             modes.phi(xi, 0) if ok else np.zeros((0, xi.size))))
            idx = np.concatenate([rows[0][0], rows[1][0]])
            self._tables.append((ln.joint, rows, idx, _slope_grams(ln, xi)))

    def __call__(self, Q) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        model = self.model
        Q = np.asarray(Q, dtype=float)
        if Q.ndim != 2 or Q.shape[1] != model.nq:
            raise FlexarmError(f"Q must be (F, {model.nq}) public configurations, got {Q.shape}")
        R, r = self.frames(Q)
        F = Q.shape[0]
        P = max((xi.size for xi in self.x), default=0)
        pts = np.empty((F, len(self.x), P, 3))
        for k, ((body, rows, idx, H), xi) in enumerate(zip(self._tables, self.x)):
            local = np.zeros((F, xi.size, 3))
            eta = Q[:, idx]
            local[:, :, 0] = xi[None, :] - 0.5 * np.einsum("fa,pab,fb->fp", eta, H, eta)
            for col, (ix, phi) in ((1, rows[0]), (2, rows[1])):
                if ix.size:
                    local[:, :, col] = Q[:, ix] @ phi
            pts[:, k, : xi.size] = r[:, body, None, :] + np.einsum("fij,fpj->fpi",
                                                                   R[:, body], local)
        return pts, R, r

    def frames(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Base frames (F, n_bodies + 1, 3, 3) and origins (F, n_bodies + 1, 3) [m] of
        every body, then the tip frame: the walk of :func:`flexarm.dynamics.frames.frames`
        with the kernels' tip tables, for each public configuration of Q (F, nq)."""
        model = self.model
        d = model.data
        F = Q.shape[0]
        qk = np.empty_like(Q)
        qk[:, model.perm] = Q
        N = d.length.shape[0]
        Rs = np.empty((F, N + 1, 3, 3))
        rs = np.empty((F, N + 1, 3))
        R = np.broadcast_to(_E, (F, 3, 3)).copy()
        r = np.zeros((F, 3))
        for i in range(N):
            r = r + R @ d.pre_p[i]
            R = R @ d.pre_R[i] @ _rotations(d.axis[i], qk[:, d.jidx[i]] + d.offset[i])
            r = r + R @ d.post_p[i]
            R = R @ d.post_R[i]
            Rs[:, i], rs[:, i] = R, r
            nm, nt = int(d.nm[i]), int(d.nt[i])
            eta = qk[:, d.midx[i, :nm]]
            plane = d.mdir[i, :nm]
            u = np.zeros((F, 3))
            u[:, 0] = d.length[i] - 0.5 * np.einsum("fa,ab,fb->f", eta, d.Hf[i, 0, :nm, :nm],
                                                    eta)
            u[:, 1] = eta[:, plane == 0] @ d.psiL[i, :nm][plane == 0]
            u[:, 2] = eta[:, plane == 1] @ d.psiL[i, :nm][plane == 1]
            sy = eta[:, plane == 0] @ d.dpsiL[i, :nm][plane == 0]
            sz = eta[:, plane == 1] @ d.dpsiL[i, :nm][plane == 1]
            tw = qk[:, d.tidx[i, :nt]] @ d.tL[i, :nt]
            r = r + np.einsum("fij,fj->fi", R, u)
            R = R @ _rotations(_E[2], sy) @ _rotations(_E[1], -sz) @ _rotations(_E[0], tw)
            r = r + R @ d.tip_p[i]
            R = R @ d.tip_R[i]
        Rs[:, N], rs[:, N] = R, r
        return Rs, rs


def link_centreline(model, q, link: int, x) -> np.ndarray:
    """Points (len(x), 3) [m] of the deformed centre line of link ``link`` (0-based among
    the links) at abscissae ``x`` [m] in [0, ℓ], in the base frame, for public q =
    [θ, δ]: p(x) = r_i + R_i ((x + f(x)) e1 + w_y e2 + w_z e3) (module notes). At x = ℓ of
    the last link this is the tip (when the chain ends there); with δ = 0, the rigid arm."""
    if not 0 <= int(link) < model.n_links:
        raise FlexarmError(f"link must be in 0..{model.n_links - 1}, got {link}")
    q = model._q(q)
    info = model.built.links[int(link)]
    xs = [np.zeros(1) for _ in model.built.links]
    xs[int(link)] = _abscissae(info.length, x)
    return Centrelines(model, x=xs)(q[None, :])[0][0, int(link), : xs[int(link)].size]


def centrelines(model, q, n_points: int = 21):
    """Every link's deformed centre line at ``n_points`` equally spaced abscissae, with
    one walk of the chain (:class:`Centrelines` for one configuration).

    Returns
    -------
    points : (n_links, n_points, 3) [m], base frame (see :func:`link_centreline`).
    frames : list of (R, r) base frames of every body, then the tip frame
        (as :meth:`ArmModel.link_frames`).
    """
    q = model._q(q)
    pts, R, r = Centrelines(model, n_points)(q[None, :])
    return pts[0], [(R[0, i], r[0, i]) for i in range(R.shape[1])]
