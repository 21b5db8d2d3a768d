"""``flexarm view``: an interactive 3D page that plays a simulation log."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from flexarm.commands._common import add_json, add_robot, print_json
from flexarm.errors import FlexarmError


def add_parser(sub) -> None:
    p = sub.add_parser(
        "view",
        help="interactive 3D view of a simulation log (self-contained HTML, works offline)",
        description="Write a self-contained HTML page (three.js, no network) that plays a "
        "simulation log (flexarm simulate's CSV or NPZ) in 3D: each link drawn bent from "
        "its modal coordinates with the robot's shape functions, joints, hubs, "
        "counterweights and payload, the tip's trace and an optional reference path; "
        "play/pause, time scrubber, playback speed, deflection magnification, mouse "
        "orbit/zoom/pan. Open the page in any browser with WebGL.",
    )
    p.add_argument("log", metavar="LOG", help="simulation log (.csv or .npz)")
    add_robot(p)
    p.add_argument("--out", default="view.html",
                   help="output HTML file; an existing folder gets view.html inside (default "
                   "view.html)")
    p.add_argument("--scale", type=float, default=None, metavar="K",
                   help="deflection magnification K >= 1 (default: chosen from the log so the "
                   "largest deflection shows at 10 %% of the reach)")
    p.add_argument("--compare", action="append", default=None, metavar="LOG2",
                   help="a second log of the same robot, drawn ghosted in the same scene "
                   "(repeatable)")
    p.add_argument("--reference", default=None, metavar="CSV",
                   help="reference tip path: CSV with columns t,x,y,z [s, m] (header optional), "
                   "interpolated at the log's times")
    p.add_argument("--max-frames", type=int, default=None,
                   help="frame intervals kept per log; longer logs are decimated (default "
                   "2000 per page, shared by the logs: 10 s at 100 Hz of two logs in full)")
    p.add_argument("--title", default=None, help="title shown in the page")
    add_json(p)
    p.set_defaults(func=run)


def _reference(path: str):
    """A callable t -> (3,) interpolating a t,x,y,z CSV."""
    f = Path(path)
    if not f.is_file():
        raise FlexarmError(f"--reference {path!r}: file not found")
    try:
        data = np.atleast_2d(np.genfromtxt(f, delimiter=",", comments="#"))
    except ValueError as exc:
        raise FlexarmError(f"--reference {path!r}: not a numeric CSV: {exc}") from None
    if data.size and np.isnan(data[0]).all():
        data = data[1:]
    if data.ndim != 2 or data.shape[0] < 1 or data.shape[1] != 4 or not np.all(np.isfinite(data)):
        raise FlexarmError(f"--reference {path!r}: need rows of 4 numbers t,x,y,z")
    if np.any(np.diff(data[:, 0]) <= 0):
        raise FlexarmError(f"--reference {path!r}: times must increase")
    t, P = data[:, 0], data[:, 1:]

    class _Path:
        n = 3

        def sample(self, tt):
            tt = np.atleast_1d(np.asarray(tt, dtype=float))
            p = np.column_stack([np.interp(tt, t, P[:, k]) for k in range(3)])
            return p, np.zeros_like(p), np.zeros_like(p)

    return _Path()


def output_path(out: str) -> Path:
    """--out as a file path (an existing folder gets view.html inside)."""
    path = Path(out)
    if path.is_dir():
        path = path / "view.html"
    return path


def run(args: argparse.Namespace) -> int:
    from flexarm.dynamics import load_model
    from flexarm.report.view import build_scene, write_scene
    from flexarm.sim.log import SimulationLog

    if args.max_frames is not None and args.max_frames < 1:
        raise FlexarmError(f"--max-frames must be at least 1, got {args.max_frames}")
    if args.scale is not None and not 1.0 <= args.scale < 1e6:
        raise FlexarmError(f"--scale must be in [1, 1e6), got {args.scale:g}")
    from flexarm.io import check_output_file

    check_output_file(output_path(args.out), "--out", (".html", ".htm"))
    model = load_model(args.robot)
    names = [args.log, *(args.compare or [])]
    labels = [Path(n).name for n in names]
    if len(set(labels)) < len(labels):
        labels = names
    logs = [SimulationLog.load(n) for n in names]
    ref = _reference(args.reference) if args.reference else None
    data = build_scene(model, logs if len(logs) > 1 else logs[0], reference=ref,
                       scale=args.scale, max_frames=args.max_frames, title=args.title,
                       labels=labels)
    path = write_scene(data, output_path(args.out))
    summary = {
        "view": str(path), "bytes": path.stat().st_size, "robot": model.description.name,
        "scale": data["scale"],
        "logs": [{k: a[k] for k in ("label", "samples", "frames", "stride", "truncated_at")}
                 for a in data["arms"]],
    }
    if args.json:
        print_json(summary)
    else:
        print(f"wrote {path} ({summary['bytes'] / 1e6:.2f} MB, deflection x{data['scale']:g})")
    return 0
