"""The ``flexarm`` command line.

Each sub-command lives in ``flexarm/commands/<name>.py`` and exposes
``add_parser(subparsers)`` (which registers the parser and sets ``func``) . Exit codes:
0 success, 2 user error (bad option, bad file, bad value: one line on stderr), 1 internal
failure.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from flexarm.errors import FlexarmError

COMMANDS = ("link", "modes", "calibrate", "simulate", "identify", "model", "experiment",
            "reproduce", "bench", "view", "sweep")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # argparse's own errors also exit 2, with one line
        self.exit(2, f"flexarm: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every sub-command registered. The command line chooses
    matplotlib's backend once, here (non-interactive Agg, unless MPLBACKEND says
    otherwise; the worker processes of ``reproduce`` inherit it): the library's figures
    are plain ``matplotlib.figure.Figure`` objects and choose none."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    parser = _Parser(
        prog="flexarm",
        description="Robots with flexible links: model, simulate, identify, control.",
    )
    from flexarm import __version__

    parser.add_argument("--version", action="version", version=f"flexarm {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMANDS:
        importlib.import_module(f"flexarm.commands.{name}").add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; returns the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version and usage errors
        return int(exc.code or 0)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except FlexarmError as exc:
        print(f"flexarm: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("flexarm: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
