"""Run a ``flexarm`` command in-process and get its ``--json`` object back.

The sweep evaluates each point by calling the command's own code (the argparse parser of
:func:`flexarm.cli.build_parser` and the sub-command's ``func``) in the worker process, not a
subprocess per point: imports and the numba kernels are loaded once per worker. The
options a command takes are read from its parser, so a command that gains or renames an
option is swept without changes here.

>>> from flexarm.sweep.command import run_command
>>> run_command(["modes", "--robot", "planar-2link"])["frequencies_hz"][0]  # doctest: +SKIP
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import shlex
import warnings
from dataclasses import dataclass, field
from typing import Any

from flexarm.errors import FlexarmError

#: Options the sweep sets itself (the robot description, the output folder, --json).
RESERVED = ("json", "out", "robot", "help")
#: Commands that cannot run inside a sweep's worker.
NOT_SWEEPABLE = {
    "sweep": "a sweep cannot run sweeps",
    "reproduce": "it runs its own process pool; sweep its stages with 'experiment NAME'",
}

_PARSER: argparse.ArgumentParser | None = None


def parser() -> argparse.ArgumentParser:
    """The ``flexarm`` parser, built once per process."""
    global _PARSER
    if _PARSER is None:
        from flexarm.cli import build_parser

        _PARSER = build_parser()
    return _PARSER


def _subparsers(p: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for a in p._actions:
        if isinstance(a, argparse._SubParsersAction):
            return dict(a.choices)
    return {}


@dataclass(frozen=True)
class Option:
    """One option of a command as its parser declares it."""

    dest: str
    flag: str | None  # None for a positional argument
    kind: str  # "true" / "false" (switches), "value", "append"
    type: Any
    choices: tuple | None
    default: Any
    nargs: Any

    @property
    def numeric(self) -> bool:
        return self.type in (int, float) and self.kind in ("value", "append")

    @property
    def integer(self) -> bool:
        return self.type is int


@dataclass(frozen=True)
class Command:
    """A command line ``run: WORDS`` resolved against the parser: the words, the options
    it takes (by argparse dest) and its positional arguments in order."""

    words: tuple[str, ...]
    options: dict[str, Option]
    positionals: tuple[str, ...]
    fixed: dict[str, str] = field(default_factory=dict)  # positionals given in the words

    @property
    def name(self) -> str:
        return self.words[0]

    @property
    def label(self) -> str:
        return " ".join(self.words)

    def takes(self, dest: str) -> bool:
        return dest in self.options

    def option(self, name: str, where: str) -> Option:
        """The option called ``name`` (dest or flag spelling); FlexarmError otherwise."""
        dest = name.strip().lstrip("-").replace("-", "_")
        if dest in RESERVED:
            what = {"robot": "the spec's robot field (and the description parameters)",
                    "out": "the sweep (each point gets its own folder)",
                    "json": "the sweep", "help": "the sweep"}[dest]
            raise FlexarmError(f"{where}: --{dest} is set by {what}")
        if dest not in self.options or dest in self.fixed:
            known = ", ".join(d for d in self.options if d not in RESERVED
                              and d not in self.fixed)
            raise FlexarmError(f"{where}: '{self.label}' has no option {name!r} "
                               f"(options: {known or 'none'})")
        return self.options[dest]


def _kind(a: argparse.Action) -> str | None:
    if isinstance(a, argparse._StoreTrueAction):
        return "true"
    if isinstance(a, argparse._StoreFalseAction):
        return "false"
    if isinstance(a, argparse._AppendAction):
        return "append"
    if isinstance(a, argparse._StoreAction):
        return "value"
    return None  # help, version, count, const: not settable from a spec


def resolve_command(run: str) -> Command:
    """Resolve ``run`` (e.g. ``"experiment ik"``, ``"modes"``) against the parser.

    Raises :class:`FlexarmError` for an unknown command, a command without ``--json``, or
    words its positional arguments do not accept.
    """
    try:
        words = tuple(shlex.split(str(run)))
    except ValueError as exc:
        raise FlexarmError(f"run: {exc}") from None
    subs = _subparsers(parser())
    if not words:
        raise FlexarmError(f"run: name a command ({', '.join(subs)})")
    name = words[0]
    if name in NOT_SWEEPABLE:
        raise FlexarmError(f"run: {name!r} cannot be swept: {NOT_SWEEPABLE[name]}")
    if name not in subs:
        raise FlexarmError(f"run: unknown command {name!r} (commands: "
                           f"{', '.join(s for s in subs if s not in NOT_SWEEPABLE)})")
    sp = subs[name]
    options: dict[str, Option] = {}
    positionals: list[str] = []
    for a in sp._actions:
        kind = _kind(a)
        if kind is None:
            continue
        flag = next((s for s in a.option_strings if s.startswith("--")),
                    a.option_strings[0] if a.option_strings else None)
        options[a.dest] = Option(a.dest, flag, kind, a.type,
                                 tuple(a.choices) if a.choices is not None else None,
                                 a.default, a.nargs)
        if flag is None:
            positionals.append(a.dest)
    if "json" not in options:
        raise FlexarmError(f"run: {name!r} has no --json output to sweep")
    if len(words) - 1 > len(positionals):
        raise FlexarmError(f"run: {name!r} takes {len(positionals)} positional argument(s) "
                           f"({', '.join(positionals) or 'none'}), got {' '.join(words[1:])}")
    fixed = dict(zip(positionals, words[1:]))
    cmd = Command(words, options, tuple(positionals), fixed)
    for dest, value in fixed.items():
        check_value(cmd.options[dest], value, f"run: {name} {dest}")
    return cmd


def format_value(value: Any, opt: Option) -> str:
    """The command-line text of ``value`` for ``opt`` (floats round-trip exactly)."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        if opt.integer and value.is_integer():
            return str(int(value))
        return repr(value)
    return str(value)


def check_value(opt: Option, value: Any, where: str) -> None:
    """Raise :class:`FlexarmError` unless ``value`` is one the option accepts."""
    if opt.kind in ("true", "false"):
        if not isinstance(value, bool):
            raise FlexarmError(f"{where}: a switch takes true or false, got {value!r}")
        return
    items = value if opt.kind == "append" and isinstance(value, list) else [value]
    for v in items:
        if isinstance(v, (list, dict)) or isinstance(v, bool) and opt.type is not None:
            raise FlexarmError(f"{where}: expected one value, got {v!r}")
        text = format_value(v, opt)
        if callable(opt.type):
            try:
                v = opt.type(text)
            except (TypeError, ValueError, argparse.ArgumentTypeError):
                kind = getattr(opt.type, "__name__", "value")
                raise FlexarmError(f"{where}: {v!r} is not a valid {kind}") from None
        if opt.choices is not None and v not in opt.choices:
            raise FlexarmError(f"{where}: {v!r} is not one of "
                               f"{', '.join(map(str, opt.choices))}")


def build_argv(cmd: Command, options: dict[str, Any], robot: str | None = None,
               out: str | None = None) -> list[str]:
    """The argument list for ``cmd`` with ``options`` (by dest), ``--robot``, ``--out``."""
    pos = dict(cmd.fixed)
    flags: list[str] = []
    for dest, value in options.items():
        opt = cmd.options[dest]
        if opt.flag is None:
            pos[dest] = format_value(value, opt)
        elif opt.kind in ("true", "false"):
            if bool(value) == (opt.kind == "true"):
                flags.append(opt.flag)
        elif opt.kind == "append":
            for v in value if isinstance(value, list) else [value]:
                flags.append(f"{opt.flag}={format_value(v, opt)}")
        else:
            flags.append(f"{opt.flag}={format_value(value, opt)}")
    if robot is not None and "robot" in cmd.options:
        flags.append(f"--robot={robot}")
    if out is not None and "out" in cmd.options:
        flags.append(f"--out={out}")
    missing = [d for d in cmd.positionals if d not in pos]
    if missing:
        raise FlexarmError(f"run: '{cmd.label}' needs {', '.join(missing)} (in run: or "
                           f"options:)")
    return [cmd.name, *(pos[d] for d in cmd.positionals), *flags, "--json"]


def parse_argv(argv: list[str]) -> argparse.Namespace:
    """Parse ``argv`` with the flexarm parser; a usage error is a :class:`FlexarmError`
    carrying argparse's message (instead of exiting)."""
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err):
            return parser().parse_args(argv)
    except SystemExit:
        msg = err.getvalue().strip().splitlines()
        text = msg[-1] if msg else "invalid arguments"
        raise FlexarmError(text.removeprefix("flexarm: error: ")) from None


@dataclass
class CommandOutput:
    """What one in-process command run produced."""

    result: dict
    stderr: str
    warnings: list[str]


def run_command(argv: list[str]) -> dict:
    """Run ``flexarm ARGV --json`` in this process and return the printed JSON object.

    Raises :class:`FlexarmError` for a user error (the command's own message) and lets an
    internal failure's exception through, as the command line would turn into exit 2 and 1.
    """
    return run_command_captured(argv).result


def run_command_captured(argv: list[str]) -> CommandOutput:
    """:func:`run_command` also returning what the command wrote to stderr and the
    Python warnings it raised (a sweep keeps them with the point's result)."""
    argv = list(argv)
    if "--json" not in argv:
        argv.append("--json")
    args = parse_argv(argv)
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), \
            warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rc = int(args.func(args) or 0)
    text = out.getvalue()
    if rc != 0:
        last = (err.getvalue().strip().splitlines() or [f"exit code {rc}"])[-1]
        raise RuntimeError(f"flexarm {argv[0]} exited with {rc}: {last}")
    try:
        result = json.loads(text)
    except json.JSONDecodeError:
        raise RuntimeError(f"flexarm {argv[0]} --json printed no JSON object "
                           f"({text[:80]!r})") from None
    if not isinstance(result, dict):
        result = {"result": result}
    return CommandOutput(result, err.getvalue(),
                         [f"{w.category.__name__}: {w.message}" for w in caught])
