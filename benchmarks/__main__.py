"""Run every ``benchmarks/bench_*.py`` module's ``main()`` (discovered by glob, sorted)."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path


def main() -> int:
    here = Path(__file__).resolve().parent
    names = sorted(p.stem for p in here.glob("bench_*.py"))
    only = set(sys.argv[1:])
    status = 0
    for name in names:
        if only and name not in only and name.removeprefix("bench_") not in only:
            continue
        print(f"== {name}", flush=True)
        module = importlib.import_module(f"benchmarks.{name}")
        rc = module.main()  # an exit code, or the measured numbers (a dict): both fine
        if isinstance(rc, int):
            status = status or rc
    return status


if __name__ == "__main__":
    sys.exit(main())
