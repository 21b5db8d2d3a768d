"""``flexarm modes``: frequencies and damping of the arm linearised at a pose."""

from __future__ import annotations

import argparse

import numpy as np

from flexarm.commands._common import add_json, add_robot, print_json
from flexarm.errors import FlexarmError

#: Most --elements per link: the frame's dense eigenproblem grows as the cube of the
#: elements (gifu-3dof on one busy core: 256 about 8 s, 512 about 50 s, 2000 hours).
MAX_ELEMENTS = 256


def add_parser(sub) -> None:
    p = sub.add_parser(
        "modes",
        help="linearised frequencies, damping and static sag of the multi-link arm",
        description="Linearise the multi-link flexible arm about its static equilibrium under "
        "gravity at a pose and print its natural frequencies [Hz], damping ratios and the "
        "static tip deflection (lecture seed, multi-link dynamics; paper seed, section 3: "
        "resonances near 3 and 7 Hz). Default pose: the paper's circle centre for gifu-3dof, "
        "the description's home pose otherwise.",
    )
    add_robot(p)
    g = p.add_mutually_exclusive_group()
    g.add_argument("--pose", default=None, help="joint angles q1,q2,... [rad]")
    g.add_argument("--tip", default=None,
                   help="rigid tip target x,y,z [m] (paper's IK, eq. 3.13; 3-joint arms)")
    p.add_argument("--deg", action="store_true", help="--pose is in degrees")
    p.add_argument("--joints", choices=("held", "free"), default="held",
                   help="joints held by their servos (default) or torque-free")
    p.add_argument("--reference", choices=("fem",), default=None,
                   help="also solve the finite-element frame of the description (joints "
                   "locked, gravity pre-load) and print its frequencies and sag beside")
    p.add_argument("--elements", type=int, default=32,
                   help=f"elements per link of the --reference frame, 1..{MAX_ELEMENTS} "
                   "(default 32)")
    add_json(p)
    p.set_defaults(func=run)


def _floats(text: str, name: str, n: int | None) -> np.ndarray:
    try:
        vals = np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise FlexarmError(f"{name} must be comma-separated numbers, got {text!r}") from None
    if n is not None and vals.size != n:
        raise FlexarmError(f"{name} must have {n} values, got {vals.size}")
    if not np.all(np.isfinite(vals)):
        raise FlexarmError(f"{name} must be finite")
    return vals


def pose_of(model, pose: str | None, tip: str | None, deg: bool = False) -> np.ndarray:
    """Joint angles [rad] from --pose / --tip / the default pose of ``model``."""
    from flexarm.dynamics import circle_centre_pose, tip_pose

    if pose is not None:
        th = _floats(pose, "--pose", model.n_joints)
        return np.deg2rad(th) if deg else th
    if tip is not None:
        if model.n_joints != 3:
            raise FlexarmError("--tip needs a 3-joint arm like gifu-3dof; use --pose")
        return tip_pose(model, _floats(tip, "--tip", 3))
    if model.description.name == "gifu-3dof":
        return circle_centre_pose(model)
    return np.asarray(model.description.home, dtype=float)


def compute(args: argparse.Namespace) -> dict:
    """The result object of the ``--json`` contract."""
    from flexarm.commands._validity import check_deflection, load_arm
    from flexarm.dynamics import static_tip_deflection

    model = load_arm(args.robot)
    theta = pose_of(model, args.pose, args.tip, args.deg)
    check_deflection(model, model.equilibrium(theta)[None, :],
                     what="the static equilibrium under gravity")
    res = model.modal_analysis(theta, joints=args.joints)
    out = {
        "frequencies_hz": [float(f) for f in res.frequencies_hz],
        "damping": [float(z) for z in res.damping],
        "static_tip_deflection_m": static_tip_deflection(model, theta),
        "pose_rad": [float(t) for t in theta],
    }
    if getattr(args, "reference", None) == "fem":
        out["reference"] = _fem_reference(model, theta, args, out)
    return out


def _fem_reference(model, theta, args, out: dict) -> dict:
    """The finite-element frame's locked frequencies and sag, and flexarm's relative
    differences to them (first four frequencies, the sag)."""
    from flexarm.fem import reference_modes

    if not 1 <= args.elements <= MAX_ELEMENTS:
        raise FlexarmError(f"--elements must be in 1..{MAX_ELEMENTS}, got {args.elements}")
    if args.joints != "held":
        raise FlexarmError("--reference fem locks the joints: use it with --joints held")
    fem = reference_modes(model.description, theta, n_elements=args.elements)
    f = np.asarray(out["frequencies_hz"][:4])
    fr = fem.frequencies_hz[: f.size]
    sag = out["static_tip_deflection_m"]
    return {
        "method": "fem",
        "elements_per_link": args.elements,
        "frequencies_hz": [float(v) for v in fem.frequencies_hz],
        "static_tip_deflection_m": fem.tip_sag_m,
        "frequency_rel_diff": [float(v) for v in f / fr - 1.0],
        "sag_rel_diff": float(sag / fem.tip_sag_m - 1.0) if fem.tip_sag_m > 0 else None,
    }


def run(args: argparse.Namespace) -> int:
    result = compute(args)
    if args.json:
        print_json(result)
        return 0
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"{args.robot}: linearised modes (joints {args.joints})")
    table.add_column("#", justify="right")
    table.add_column("frequency [Hz]", justify="right")
    table.add_column("damping [-]", justify="right")
    for k, (f, z) in enumerate(zip(result["frequencies_hz"], result["damping"]), 1):
        table.add_row(str(k), f"{f:.4g}", f"{z:.4g}")
    con = Console()
    con.print(table)
    pose = ", ".join(f"{t:.4f}" for t in result["pose_rad"])
    con.print(f"pose (rad): {pose}")
    sag_mm = 1000 * result["static_tip_deflection_m"]
    con.print(f"static tip deflection under gravity: {sag_mm:.3f} mm")
    ref = result.get("reference")
    if ref:
        fs = ", ".join(f"{f:.4g}" for f in ref["frequencies_hz"][:6])
        diffs = ", ".join(f"{100 * d:+.2f}" for d in ref["frequency_rel_diff"])
        con.print(f"FE frame ({ref['elements_per_link']} elements/link, joints locked): "
                  f"{fs} Hz; sag {1000 * ref['static_tip_deflection_m']:.3f} mm")
        con.print(f"flexarm - FE, first four: {diffs} %")
    return 0
