"""Deformed centre lines of the links: the tip, the rigid chain, the shape functions."""

import numpy as np
import pytest

from flexarm.dynamics import load_model
from flexarm.dynamics.centreline import centrelines, link_centreline
from flexarm.errors import FlexarmError
from flexarm.trajectory import A1, A2, forward_kinematics


@pytest.fixture(scope="module")
def gifu():
    return load_model("gifu-3dof")


def _deflected(model, seed):
    rng = np.random.default_rng(seed)
    theta = rng.uniform(-1.2, 1.2, model.n_joints)
    return model.join(theta, rng.normal(scale=0.02, size=model.n_modes))


@pytest.mark.parametrize("robot", ["gifu-3dof", "planar-2link"])
def test_end_of_last_link_is_the_tip(robot):
    m = load_model(robot)
    for seed in range(5):
        q = _deflected(m, seed)
        L = m.built.links[-1].length
        p = link_centreline(m, q, m.n_links - 1, [L])[0]
        assert np.linalg.norm(p - m.tip_position(q)) < 1e-12
        pts, frames = centrelines(m, q, 9)
        assert np.linalg.norm(pts[-1, -1] - m.tip_position(q)) < 1e-12
        assert np.linalg.norm(frames[-1][1] - m.tip_position(q)) < 1e-12
        # the deflection is really there: the tip is not the rigid one
        assert np.linalg.norm(m.tip_position(q) - m.tip_position(m.join(q[: m.n_joints]))) > 1e-4


def test_zero_deflection_is_the_rigid_dh_chain(gifu):
    """With delta = 0 link 1 runs straight from the shoulder to the elbow and link 2 from
    the elbow to the tip of the paper's FK (eq. 3.12, DH table)."""
    rng = np.random.default_rng(3)
    for _ in range(5):
        th = rng.uniform(-2, 2, 3)
        q = gifu.join(th)
        elbow = A1 * np.array([np.cos(th[0]) * np.cos(th[1]), np.sin(th[0]) * np.cos(th[1]),
                               np.sin(th[1])])
        tip = forward_kinematics(th)
        s = np.linspace(0, 1, 7)
        p1 = link_centreline(gifu, q, 0, s * A1)
        p2 = link_centreline(gifu, q, 1, s * A2)
        assert np.allclose(p1, s[:, None] * elbow[None, :], atol=1e-12)
        assert np.allclose(p2, elbow + s[:, None] * (tip - elbow)[None, :], atol=1e-12)


def test_displacement_of_a_link_is_its_shape_function(gifu):
    """One modal coordinate of link 1 moves link 1's points by phi_a(x) delta_a along the
    body's y (in-plane) or z (out-of-plane) axis, and back along its x axis by the
    shortening -1/2 delta_a^2 int_0^x phi_a'^2 ds of the inextensible centre line."""
    from scipy.integrate import quad

    th = np.array([0.4, 0.3, 1.0])
    info = gifu.built.links[0]
    x = np.linspace(0, info.length, 11)
    R, _ = gifu.link_frames(gifu.join(th))[info.joint]
    for plane, idx, modes in ((1, info.public_in, info.modes_in),
                              (2, info.public_out, info.modes_out)):
        for a, qi in enumerate(idx):
            d = np.zeros(gifu.n_modes)
            d[qi - gifu.n_joints] = 0.013
            moved = link_centreline(gifu, gifu.join(th, d), 0, x)
            rigid = link_centreline(gifu, gifu.join(th), 0, x)
            short = np.array([-0.5 * 0.013**2 * quad(
                lambda s, a=a, modes=modes: modes.phi(np.array([s]), 1)[a, 0] ** 2, 0, xi,
                epsabs=1e-14)[0] for xi in x])
            expect = (0.013 * modes.phi(x, 0)[a][:, None] * R[:, plane][None, :]
                      + short[:, None] * R[:, 0][None, :])
            assert np.allclose(moved - rigid, expect, atol=1e-14)
            assert np.max(np.abs(short)) > 1e-5     # the shortening is really there


def test_agrees_with_point_pose_inside_the_links(gifu):
    q = _deflected(gifu, 7)
    for link in range(gifu.n_links):
        L = gifu.built.links[link].length
        xs = np.linspace(0, L, 5)
        pts = link_centreline(gifu, q, link, xs)
        for x, p in zip(xs, pts):
            assert np.linalg.norm(p - gifu.point_pose(q, link, x)[0]) < 1e-12


def test_bad_arguments(gifu):
    q = gifu.join(np.zeros(3))
    with pytest.raises(FlexarmError, match="link must be in 0..1"):
        link_centreline(gifu, q, 2, [0.1])
    with pytest.raises(FlexarmError, match=r"x must lie in \[0, 0.569\]"):
        link_centreline(gifu, q, 0, [0.6])
    with pytest.raises(FlexarmError, match=f"{gifu.nq} entries"):
        link_centreline(gifu, q[:5], 0, [0.1])
    with pytest.raises(FlexarmError, match="n_points"):
        centrelines(gifu, q, 1)


@pytest.mark.parametrize("robot", ["gifu-3dof", "planar-2link", "planar-2link-horizontal"])
def test_batch_walk_is_the_models_frames(robot):
    """Many configurations at once give, row by row, the frames of ArmModel.link_frames
    (torsion, tip slopes and shortening included) and the single-configuration lines."""
    from flexarm.dynamics.centreline import Centrelines

    m = load_model(robot)
    Q = np.array([_deflected(m, seed) for seed in range(6)])
    pts, R, r = Centrelines(m, 7)(Q)
    assert pts.shape == (6, m.n_links, 7, 3) and R.shape == (6, m.n_joints + 1, 3, 3)
    for f, q in enumerate(Q):
        frames = m.link_frames(q)
        assert len(frames) == R.shape[1]
        for i, (Ri, ri) in enumerate(frames):
            assert np.abs(R[f, i] - Ri).max() < 1e-12 and np.abs(r[f, i] - ri).max() < 1e-12
        for link in range(m.n_links):
            xs = np.linspace(0, m.built.links[link].length, 7)
            assert np.abs(pts[f, link] - link_centreline(m, q, link, xs)).max() < 1e-12
            # and the point poses of the per-configuration walk (flexarm.dynamics.frames)
            for j, x in enumerate(xs):
                assert np.linalg.norm(pts[f, link, j] - m.point_pose(q, link, x)[0]) < 1e-12
