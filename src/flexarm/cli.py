"""The ``flexarm`` command line.

Each sub-command lives in ``flexarm/commands/<name>.py`` and exposes
``add_parser(subparsers)`` (which registers the parser and sets ``func``). The contract,
for every command and every input:

- exit 0: success; each validity warning is one ``flexarm: warning:`` line on stderr and
  is listed under ``"warnings"`` in the ``--json`` object;
- exit 2: a user error (bad option, file, value, path, size): one ``flexarm: error:`` line
  on stderr naming the field or the cause, checked before the work starts where it can be
  known; the files the run created are removed again, except those the message names;
- exit 1: an internal failure: one ``flexarm: internal error:`` line; ``--debug`` (before
  or after the command name) prints the traceback and the numerical warnings too.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import traceback
import warnings

from flexarm.errors import FlexarmError

COMMANDS = ("link", "modes", "calibrate", "simulate", "identify", "model", "experiment",
            "reproduce", "bench", "view", "sweep")

_DEBUG_HELP = "on an error, print the traceback and the numerical warnings too"


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # argparse's own errors also exit 2, with one line
        self.exit(2, f"flexarm: error: {' '.join(message.split())}\n")


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every sub-command registered. The command line chooses
    matplotlib's backend once, here (non-interactive Agg, unless MPLBACKEND says
    otherwise; the worker processes of ``reproduce`` inherit it): the library's figures
    are plain ``matplotlib.figure.Figure`` objects and choose none."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    parser = _Parser(
        prog="flexarm",
        description="Robots with flexible links: model, simulate, identify, control. "
        "Exit codes: 0 success, 2 user error (one line on stderr), 1 internal failure.",
    )
    from flexarm import __version__

    parser.add_argument("--version", action="version", version=f"flexarm {__version__}")
    parser.add_argument("--debug", action="store_true", help=_DEBUG_HELP)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMANDS:
        importlib.import_module(f"flexarm.commands.{name}").add_parser(sub)
    for p in sub.choices.values():
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                       help=_DEBUG_HELP)
    return parser


_PARSER: argparse.ArgumentParser | None = None


def _parser() -> argparse.ArgumentParser:
    """The parser, built once per process (argparse parsers are not changed by parsing)."""
    global _PARSER
    if _PARSER is None:
        _PARSER = build_parser()
    return _PARSER


def _say(text: str) -> None:
    """One line on stderr, whatever the terminal's encoding."""
    line = " ".join(str(text).split()) + "\n"
    stream = sys.stderr
    try:
        stream.write(line)
    except UnicodeEncodeError:
        enc = getattr(stream, "encoding", None) or "ascii"
        stream.write(line.encode(enc, "backslashreplace").decode(enc))
    stream.flush()


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; returns the exit code (see the module doc)."""
    from flexarm import io
    from flexarm.commands import _common

    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version and usage errors
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    debug = bool(getattr(args, "debug", False))
    with io.journal() as journal, warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        session = _common.begin_session(caught)
        try:
            rc = int(args.func(args) or 0)
        except FlexarmError as exc:
            hint = f" (after the warning: {session.messages[0]})" if session.messages else ""
            return _fail(journal, caught, debug, 2, f"flexarm: error: {exc}{hint}")
        except MemoryError:
            return _fail(journal, caught, debug, 2, "flexarm: error: not enough memory for "
                         "this run (shorten it or use fewer samples)")
        except KeyboardInterrupt:
            return _fail(journal, caught, debug, 130, "flexarm: interrupted")
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
            return code
        except Exception as exc:  # an internal failure: one line, the traceback on --debug
            first = (str(exc).strip().splitlines() or [""])[0]
            return _fail(journal, caught, debug, 1,
                         f"flexarm: internal error: {type(exc).__name__}: {first}"
                         + ("" if debug else " (run with --debug for the traceback)"))
        finally:
            _common.end_session()
        for text in session.all():
            _say(f"flexarm: warning: {text}")
        if debug:
            _debug_warnings(caught)
        return rc


def _fail(journal, caught, debug: bool, code: int, line: str) -> int:
    journal.rollback()
    if debug:
        traceback.print_exc()
        _debug_warnings(caught)
    _say(line)
    return code


def _debug_warnings(caught) -> None:
    for w in caught:
        sys.stderr.write(warnings.formatwarning(w.message, w.category, w.filename, w.lineno))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
