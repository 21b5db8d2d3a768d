"""The finite-element frame reference (flexarm.fem) on textbook cases, and flexarm's
assumed-modes arm held against it: first four locked frequencies and static sag within 1 %
on every preset and examples/my_arm.yaml at several poses, with gravity; convergence of
the assumed modes with their number."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from flexarm.dynamics import circle_centre_pose, load_model, static_tip_deflection
from flexarm.fem import buckling_factor, frame_model, reference_modes
from flexarm.robot import load_robot, parse_robot

MY_ARM = str(Path(__file__).resolve().parents[1] / "examples" / "my_arm.yaml")


def _one_link(rhoA=1.0, EI=2.0, L=0.8, mp=0.0, gravity=False, GJ=None, rhoIp=0.0, Jx=0.0,
              modes=None):
    sec = {"shape": "raw", "rhoA": rhoA, "EI_in": EI, "EI_out": EI}
    if GJ is not None:
        sec.update(GJ=GJ, rhoIp=rhoIp)
    link = {"length": L, "section": sec, "payload": {"mass": mp, "inertia": [Jx, 0, 0]},
            "modes": modes or {"in_plane": 4, "out_of_plane": 0, "torsion": 0}}
    return parse_robot({"name": "one", "gravity": gravity, "joints": [
        {"dh": {"alpha": 0.0}, "link": link}]})


# ------------------------------------------------------------------ textbook cases
def test_cantilever_with_tip_mass_matches_the_frequency_equation():
    """Clamped-free beam with tip mass m: 1 + cos z cosh z + (m z/ρAℓ)(cos z sinh z -
    sin z cosh z) = 0, z = βℓ, ω = β² sqrt(EI/ρA)."""
    rhoA, EI, L, m = 1.3, 2.0, 0.8, 0.4
    r = m / (rhoA * L)
    f = lambda z: 1 + math.cos(z) * math.cosh(z) + r * z * (
        math.cos(z) * math.sinh(z) - math.sin(z) * math.cosh(z))
    zs = [brentq(f, a, b) for a, b in ((0.5, 2.5), (2.5, 6.0), (6.0, 9.0))]
    exact = [(z / L) ** 2 * math.sqrt(EI / rhoA) / (2 * math.pi) for z in zs]
    fem = reference_modes(_one_link(rhoA, EI, L, m), [0.0], n_elements=32).frequencies_hz
    assert fem[:3] == pytest.approx(exact, rel=1e-5)


def _tension_stiffness(P, EI, L):
    """Lateral tip stiffness of a massless cantilever under the axial force P (tension > 0,
    tip free to rotate): P / (ℓ - tanh(kℓ)/k), k = sqrt(P/EI); in compression
    P / (tan(kℓ)/k - ℓ), k = sqrt(-P/EI)."""
    k = math.sqrt(abs(P) / EI)
    if P > 0:
        return P / (L - math.tanh(k * L) / k)
    return -P / (math.tan(k * L) / k - L)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_hanging_and_standing_tip_mass_gravity_stiffening(sign):
    """A (nearly massless) link with a tip mass m hanging below (sign +1) or standing
    above (sign -1) its clamp: ω² = k(P)/m with P = ±m g, from the beam-column stiffness.
    Both the frame and flexarm's assumed modes reproduce it."""
    EI, L, m, g = 2.0, 0.8, 0.4, 9.81  # standing: P = m g at half the Euler load
    desc = _one_link(rhoA=1e-5, EI=EI, L=L, mp=m, gravity=[sign * g, 0.0, 0.0])
    exact = math.sqrt(_tension_stiffness(sign * m * g, EI, L) / m) / (2 * math.pi)
    unloaded = math.sqrt(3 * EI / L**3 / m) / (2 * math.pi)
    assert abs(exact / unloaded - 1) > 0.05  # gravity moves it by more than 5 %
    fem = reference_modes(desc, [0.0], n_elements=32)
    assert fem.frequencies_hz[0] == pytest.approx(exact, rel=2e-4)
    model = load_model(desc)
    assert model.modal_analysis([0.0]).frequencies_hz[0] == pytest.approx(exact, rel=2e-4)


def test_greenhill_heavy_column_and_euler_buckling():
    """A column standing under its own weight buckles at q ℓ³/EI = 7.837 (Greenhill); a
    massless one with a tip weight at P = π² EI/(4ℓ²) (Euler)."""
    EI, L, rhoA, g = 2.0, 0.8, 1.3, 9.81
    lam = buckling_factor(frame_model(_one_link(rhoA, EI, L, gravity=[-g, 0, 0]), [0.0], 32))
    assert lam * rhoA * g * L**3 / EI == pytest.approx(7.837, rel=1e-3)
    m = 0.7
    lam = buckling_factor(frame_model(_one_link(1e-6, EI, L, m, gravity=[-g, 0, 0]), [0.0], 32))
    assert lam * m * g == pytest.approx(math.pi**2 * EI / (4 * L**2), rel=5e-4)


def test_torsion_of_a_shaft_with_a_disc():
    """Clamped shaft (GJ, ρI_p, ℓ) with a disc J at its end: z tan z = ρI_p ℓ / J, z = βℓ,
    ω = β sqrt(GJ/ρI_p). The frame and flexarm's torsion modes agree with it."""
    GJ, rhoIp, L, J = 3.0, 0.02, 0.8, 0.05
    z = brentq(lambda z: z * math.tan(z) - rhoIp * L / J, 1e-6, math.pi / 2 - 1e-9)
    exact = z / L * math.sqrt(GJ / rhoIp) / (2 * math.pi)
    desc = _one_link(EI=200.0, GJ=GJ, rhoIp=rhoIp, Jx=J,
                     modes={"in_plane": 0, "out_of_plane": 0, "torsion": 3})
    assert reference_modes(desc, [0.0], 32).frequencies_hz[0] == pytest.approx(exact, rel=1e-5)
    assert load_model(desc).modal_analysis([0.0]).frequencies_hz[0] == pytest.approx(
        exact, rel=1e-6)


def test_frame_converges_with_elements():
    desc = load_robot("gifu-3dof")
    th = circle_centre_pose(load_model(desc))
    f16 = reference_modes(desc, th, 16).frequencies_hz[:4]
    f32 = reference_modes(desc, th, 32).frequencies_hz[:4]
    assert np.allclose(f16, f32, rtol=1e-4)


# ------------------------------------------------------------------ flexarm vs the frame
CASES = [
    ("gifu-3dof", "centre"),
    ("gifu-3dof", (0.3, 0.4, 0.8)),
    ("gifu-3dof", (1.2, -0.6, 1.9)),
    ("planar-2link", (-math.pi / 2, 0.0)),
    ("planar-2link", (math.pi / 2, 0.0)),
    ("planar-2link", (-1.27, 0.36)),
    ("planar-2link-horizontal", (0.0, 0.0)),
    ("planar-2link-horizontal", (0.5, 1.0)),
    (MY_ARM, (0.3,)),
    (MY_ARM, (1.2,)),
    (MY_ARM, (-0.5,)),
]


@pytest.mark.parametrize("robot,pose", CASES, ids=[f"{Path(r).stem}-{p}" for r, p in CASES])
def test_locked_frequencies_and_sag_agree_with_the_frame(robot, pose):
    th = circle_centre_pose(load_model(robot)) if pose == "centre" else np.asarray(pose, float)
    model = load_model(robot)
    fem = reference_modes(robot, th, n_elements=24)
    f = model.modal_analysis(th).frequencies_hz[:4]
    assert f == pytest.approx(fem.frequencies_hz[:4], rel=0.01)
    # abs: the frame's 'rigid' directions (1e6 x EI, axially 1e6 EI/l²) still give a few
    # micrometres where flexarm's are exactly rigid (planar presets)
    sag = static_tip_deflection(model, th)
    assert sag == pytest.approx(fem.tip_sag_m, rel=0.01, abs=1e-5)


def test_the_poses_of_each_arm_are_distinct_loadings():
    """Each arm's poses above differ in first locked frequency or static sag by more than
    the 1 % tolerance: a pose list that repeats one loading (an arm turning about a
    vertical axis) would check one case only."""
    from itertools import combinations

    poses: dict[str, list] = {}
    for robot, pose in CASES:
        poses.setdefault(robot, []).append(pose)
    for robot, ps in poses.items():
        model = load_model(robot)
        vals = []
        for p in ps:
            th = circle_centre_pose(model) if p == "centre" else np.asarray(p, float)
            vals.append((model.modal_analysis(th).frequencies_hz[0],
                         static_tip_deflection(model, th)))
        for (fa, sa), (fb, sb) in combinations(vals, 2):
            assert abs(fa / fb - 1) > 0.01 or abs(sa - sb) > 0.01 * max(sa, sb), robot


@pytest.mark.xfail(strict=True, reason=(
    "does not hold at large deflection: standing tilted at (1.2, -0.4) rad, planar-2link "
    "sags 0.15 m (15 % of its reach); flexarm (2-6 modes per link give the same) is 1.7 % "
    "below the frame's second mode and 1.3 % below its sag (a quarter of gravity: 0.3 % "
    "and 0.1 %). The frame's P-delta statics (axial forces of the undeformed arm, modes "
    "about the undeformed geometry) is the one off in sag: 2.0 % above the exact elastica, "
    "flexarm 0.7 % (test_large_sag_agrees_with_the_exact_elastica); no exact reference "
    "for the frequencies here"))
def test_large_deflection_pose_of_the_planar_arm():
    th = np.array([1.2, -0.4])
    model = load_model("planar-2link")
    fem = reference_modes("planar-2link", th, n_elements=24)
    assert model.modal_analysis(th).frequencies_hz[:4] == pytest.approx(
        fem.frequencies_hz[:4], rel=0.01)
    assert static_tip_deflection(model, th) == pytest.approx(fem.tip_sag_m, rel=0.01)


def _elastica_tip(desc, theta, n: int = 400, gravity_scale: float = 1.0) -> np.ndarray:
    """Tip (x, y) [m] of a planar chain of inextensible Euler-Bernoulli links (joint axes
    along z, joints locked at θ) in its exact large-deflection static equilibrium under
    gravity: the elastica EI κ(s) = M_z(s), M_z(s) = Σ_j (r_j - r(s)) × F_j over the
    weights downstream of s (trapezoid-lumped line mass, hubs, payloads), solved by
    relaxed fixed-point iteration on the curvature (no small-deflection assumption)."""
    g = gravity_scale * np.asarray(desc.gravity, float)[:2]
    links = [j.link for j in desc.joints]
    assert all(j.counterweight is None for j in desc.joints)
    kappa = [np.zeros(n + 1) for _ in links]
    for _ in range(400):
        pts, wts, segs, base, angle = [], [], [], np.zeros(2), 0.0
        for i, (lk, th) in enumerate(zip(links, theta)):
            if i > 0:
                pts.append(base[None, :])
                wts.append(np.array([desc.joints[i].hub.mass]))
            s = np.linspace(0.0, lk.length, n + 1)
            a = angle + th + np.r_[0.0, np.cumsum(0.5 * (kappa[i][1:] + kappa[i][:-1])
                                                  * np.diff(s))]
            ds = np.diff(s)
            r = base + np.c_[np.r_[0.0, np.cumsum(0.5 * (np.cos(a[1:]) + np.cos(a[:-1])) * ds)],
                             np.r_[0.0, np.cumsum(0.5 * (np.sin(a[1:]) + np.sin(a[:-1])) * ds)]]
            w = np.full(n + 1, lk.section.rhoA * lk.length / n)
            w[[0, -1]] *= 0.5
            segs.append((sum(len(x) for x in pts), r, lk.section.EI_in))
            pts.append(r)
            wts.append(w)
            pts.append(r[-1:])
            wts.append(np.array([lk.payload.mass]))
            base, angle = r[-1], a[-1]
        P = np.vstack(pts)
        W = np.concatenate(wts)
        Fx, Fy = W * g[0], W * g[1]
        # suffix sums: M(r_i) = Σ_{j>=i} (x_j - x_i) Fy_j - (y_j - y_i) Fx_j
        sfx = lambda v: np.cumsum(v[::-1])[::-1]
        A, SFy, SFx = sfx(P[:, 0] * Fy - P[:, 1] * Fx), sfx(Fy), sfx(Fx)
        change = 0.0
        for i, (k0, r, EI) in enumerate(segs):
            idx = k0 + np.arange(n + 1)
            new = (A[idx] - r[:, 0] * SFy[idx] + r[:, 1] * SFx[idx]) / EI
            change = max(change, np.max(np.abs(new - kappa[i])))
            kappa[i] = 0.5 * (kappa[i] + new)
        if change < 1e-12:
            return base
    raise AssertionError("the elastica iteration did not converge")


def _rigid_tip(desc, theta) -> np.ndarray:
    a, tip = 0.0, np.zeros(2)
    for j, th in zip(desc.joints, theta):
        a += th
        tip = tip + j.link.length * np.array([math.cos(a), math.sin(a)])
    return tip


def test_elastica_matches_the_frame_at_small_deflection():
    """The exact elastica reduces to the frame's second-order statics when the sag is
    small (a tenth of gravity: 8 mm on the 1 m arm)."""
    desc = load_robot("planar-2link")
    th = np.array([-1.27, 0.36])
    d = desc.model_dump()
    d["gravity"] = [0.0, -0.981, 0.0]
    fem = reference_modes(parse_robot(d), th, n_elements=24)
    sag = np.linalg.norm(_elastica_tip(desc, th, gravity_scale=0.1) - _rigid_tip(desc, th))
    assert sag == pytest.approx(fem.tip_sag_m, rel=2e-3)
    assert sag > 5e-3


@pytest.mark.parametrize("pose", [(-1.27, 0.36), (1.2, -0.4), (1.9, 0.3)])
def test_large_sag_agrees_with_the_exact_elastica(pose):
    """planar-2link's sag (8-15 cm, up to 15 % of its reach) against the geometrically
    exact elastica within 1 %: measured +0.14 / +0.71 / +0.59 % (the frame: +0.29 / +2.0 /
    +1.6 %, its P-delta statics losing accuracy at large deflection)."""
    desc = load_robot("planar-2link")
    th = np.asarray(pose, float)
    exact = np.linalg.norm(_elastica_tip(desc, th) - _rigid_tip(desc, th))
    assert exact == pytest.approx(
        np.linalg.norm(_elastica_tip(desc, th, n=800) - _rigid_tip(desc, th)), rel=1e-5)
    assert static_tip_deflection(load_model(desc), th) == pytest.approx(exact, rel=0.01)


def test_gravity_changes_the_planar_arm_by_more_than_the_tolerance():
    """The agreement above is not trivial: gravity's geometric stiffness moves the hanging
    planar arm's first frequency by 12 % (1.178 → 1.323 Hz, the values of an independent
    geometrically exact reference) and the frame and flexarm both follow it."""
    d = load_robot("planar-2link").model_dump()
    d["gravity"] = False
    off = reference_modes(parse_robot(d), (-math.pi / 2, 0.0), 24).frequencies_hz[0]
    on = reference_modes("planar-2link", (-math.pi / 2, 0.0), 24).frequencies_hz[0]
    assert off == pytest.approx(1.178, abs=6e-4)
    assert on == pytest.approx(1.323, abs=6e-4)
    fl = load_model("planar-2link").modal_analysis((-math.pi / 2, 0.0)).frequencies_hz[0]
    assert fl == pytest.approx(1.323, abs=6e-4)


@pytest.mark.parametrize("robot", ["gifu-3dof", "planar-2link", "planar-2link-horizontal",
                                   MY_ARM])
def test_default_mode_counts_converge_the_first_four(robot):
    """With the description's mode counts the first four locked frequencies are within
    0.5 % of those with 6 modes per plane and 2 torsion modes; fewer modes never lie
    below more (Rayleigh-Ritz)."""
    desc = load_robot(robot)
    th = (circle_centre_pose(load_model(desc)) if desc.name == "gifu-3dof"
          else np.asarray(desc.home, float))
    d = desc.model_dump()
    for j in d["joints"]:
        if j["link"]:
            md = j["link"]["modes"]
            md.update(in_plane=6 if md["in_plane"] else 0, out_of_plane=6 if md["out_of_plane"]
                      else 0, torsion=2 if md["torsion"] else 0)
    f = load_model(desc).modal_analysis(th).frequencies_hz[:4]
    f6 = load_model(parse_robot(d)).modal_analysis(th).frequencies_hz[:4]
    assert f == pytest.approx(f6, rel=5e-3)
    assert np.all(f >= f6 * (1 - 1e-9))


def test_rigid_joint_offsets_agree_with_the_frame():
    """gifu-3dof in explicit frames with joint 3 set off link 1's tip by (5, 6, 4) cm: the
    frame carries it through a rigid end offset (with the load stiffness of the force it
    passes), flexarm through its fixed joint transform."""
    d = load_robot("gifu-3dof").model_dump()
    for j in d["joints"]:
        j["dh"] = None
    d["joints"][0]["frame"] = {"axis": [0, 0, 1]}
    d["joints"][1]["frame"] = {"rpy": [math.pi / 2, 0, 0]}
    d["joints"][2]["frame"] = {"xyz": [0.05, 0.06, 0.04]}
    desc = parse_robot(d)
    th = circle_centre_pose(load_model(desc))
    model = load_model(desc)
    fem = reference_modes(desc, th, n_elements=24)
    assert model.modal_analysis(th).frequencies_hz[:4] == pytest.approx(
        fem.frequencies_hz[:4], rel=0.01)
    assert static_tip_deflection(model, th) == pytest.approx(fem.tip_sag_m, rel=0.01)
    # the offset changes the arm by more than the tolerance
    plain = reference_modes("gifu-3dof", th, n_elements=24)
    assert abs(fem.frequencies_hz[0] / plain.frequencies_hz[0] - 1) > 0.05
