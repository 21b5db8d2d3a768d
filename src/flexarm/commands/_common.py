"""Options shared by several sub-commands, spelled the same everywhere, and the run's
warnings (one ``flexarm: warning:`` line each on stderr, the list under ``"warnings"`` in
the JSON)."""

from __future__ import annotations

import argparse
import os
import sys
from typing import Any

from flexarm.io import dumps

#: Seeds are 32-bit: every random generator of flexarm accepts them.
SEED_MAX = 2**32 - 1


def add_json(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true",
                   help="print the results as one JSON object (with a \"warnings\" list)")


def add_robot(p: argparse.ArgumentParser, default: str | None = "gifu-3dof") -> None:
    dflt = f" (default {default})" if default else ""
    p.add_argument(
        "--robot",
        default=default,
        help="preset name (gifu-3dof, planar-2link, planar-2link-horizontal) or YAML file"
        + dflt,
    )


def add_out(p: argparse.ArgumentParser, default: str = "out") -> None:
    p.add_argument("--out", default=default, help=f"output folder (default {default}/)")


def add_seed(p: argparse.ArgumentParser) -> None:
    p.add_argument("--seed", type=int, default=0,
                   help=f"random seed, 0..{SEED_MAX} (default 0)")


def check_seed(seed: int) -> int:
    """--seed in 0..SEED_MAX (a FlexarmError otherwise)."""
    from flexarm.errors import require_int

    return require_int("--seed", seed, 0, SEED_MAX)


# ------------------------------------------------------------------ memory
def memory_limit_bytes() -> int:
    """Half of this machine's physical memory: the most one command may plan to hold."""
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        total = 8 * 2**30
    return int(total // 2)


def _size(n: float) -> str:
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n / 1e3:.3g} kB"


def check_memory(nbytes: float, what: str, fix: str) -> None:
    """Raise :class:`FlexarmError` before allocating when ``nbytes`` (an estimate of what a
    run holds) exceeds :func:`memory_limit_bytes`; ``what`` says what is that large,
    ``fix`` what to change."""
    from flexarm.errors import FlexarmError

    limit = memory_limit_bytes()
    if not nbytes <= limit:
        raise FlexarmError(f"{what} needs about {_size(nbytes)} of memory, more than half of "
                           f"this machine's {_size(2 * limit)}: {fix}")


# ------------------------------------------------------------------ warnings
class Session:
    """The warnings of one command run: given with :func:`warn`, or raised as Python
    warnings of a flexarm category (:class:`flexarm.errors.FlexarmWarning`, the
    identification's ``IdentWarning``) and recorded by the command line in ``caught``."""

    def __init__(self, caught: list | None = None) -> None:
        self.messages: list[str] = []
        self.caught = caught if caught is not None else []

    def all(self) -> list[str]:
        out = list(self.messages)
        for w in self.caught:
            if is_user_warning(w.category):
                text = " ".join(str(w.message).split())
                if text not in out:
                    out.append(text)
        return out


def is_user_warning(category: type) -> bool:
    """A warning flexarm means for its user (a UserWarning class of flexarm's own)."""
    return issubclass(category, UserWarning) and category.__module__.startswith("flexarm")


_SESSION: Session | None = None  # set by flexarm.cli.main for the run
_LOOSE = Session()  # a command called directly (the sweep's workers): drained by print_json


def begin_session(caught: list | None = None) -> Session:
    """Start the warnings of a new run (called by :func:`flexarm.cli.main`)."""
    global _SESSION
    _SESSION = Session(caught)
    return _SESSION


def end_session() -> None:
    global _SESSION
    _SESSION = None


def warn(message: str) -> None:
    """A validity warning of this run: one stderr line at its end, and in its JSON."""
    s = _SESSION or _LOOSE
    text = " ".join(str(message).split())
    if text not in s.messages:
        s.messages.append(text)


def current_warnings() -> list[str]:
    """The warnings given so far in this run."""
    return (_SESSION or _LOOSE).all()


def print_json(obj: Any) -> None:
    """Print ``obj`` as strict JSON; a dict gets the run's ``"warnings"`` (a list, empty
    when there are none)."""
    if isinstance(obj, dict):
        obj = {**obj, "warnings": current_warnings()}
        if _SESSION is None:
            _LOOSE.messages.clear()
    sys.stdout.write(dumps(obj) + "\n")
