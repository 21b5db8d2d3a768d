"""Options shared by several sub-commands, spelled the same everywhere."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from flexarm.io import dumps


def add_json(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print the results as one JSON object")


def add_robot(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--robot",
        default="gifu-3dof",
        help="preset name (gifu-3dof, planar-2link, planar-2link-horizontal) or YAML file",
    )


def add_out(p: argparse.ArgumentParser, default: str = "out") -> None:
    p.add_argument("--out", default=default, help=f"output folder (default {default}/)")


def add_seed(p: argparse.ArgumentParser) -> None:
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")


def print_json(obj: Any) -> None:
    sys.stdout.write(dumps(obj) + "\n")
