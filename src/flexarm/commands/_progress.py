"""Progress bars of the command line, on stderr and only on a terminal.

A bar advances with what the command does: simulated time (``simulate``), stages
(``reproduce``), the simulated seconds an experiment has integrated (``experiment``,
through :func:`track_simulated_time`). In a pipe, a CI log or a test they print nothing,
so that stdout stays the result and stderr the errors and warnings.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager


def stderr_console():
    """The rich console of the progress bars (stderr)."""
    from rich.console import Console

    return Console(stderr=True)


@contextmanager
def bar(description: str, total: float | None, unit: str = "s",
        console=None) -> Iterator[Callable[[float], None]]:
    """Yield ``update(done)``: the bar shows ``done`` of ``total`` ``unit`` (no total: a
    running count), elapsed time, and the remaining time when the total is known."""
    console = console or stderr_console()
    if not console.is_terminal:
        yield lambda done: None
        return
    from rich.progress import (
        BarColumn,
        Progress,
        TaskProgressColumn,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    amount = (f"{{task.completed:.4g}}/{{task.total:.4g}} {unit}" if total
              else f"{{task.completed:.4g}} {unit}")
    cols = [TextColumn("{task.description}"), BarColumn(), TextColumn(amount),
            TimeElapsedColumn()]
    if total:
        cols[2:2] = [TaskProgressColumn()]
        cols.append(TimeRemainingColumn())
    with Progress(*cols, console=console, transient=True) as p:
        task = p.add_task(description, total=total)
        yield lambda done: p.update(task, completed=done)


@contextmanager
def track_simulated_time(report: Callable[[float], None], every_s: float = 0.1):
    """Call ``report(seconds)`` with the time the arm simulators of this process have
    integrated so far (``ArmSimulator.advance`` and ``ArmSimulator.run``), at most every
    ``every_s`` of wall time and once at the end. The command line's instrumentation of
    a long experiment: the simulators are restored when the block ends."""
    from flexarm.sim.simulator import ArmSimulator

    advance, run = ArmSimulator.advance, ArmSimulator.run
    state = {"t": 0.0, "wall": time.monotonic(), "inside_run": 0}

    def tick(dt: float) -> None:
        state["t"] += dt
        now = time.monotonic()
        if now - state["wall"] >= every_s:
            state["wall"] = now
            report(state["t"])

    def counted_advance(self, u, dt):
        advance(self, u, dt)
        if not state["inside_run"]:
            tick(float(dt))

    def counted_run(self, U, dt):
        state["inside_run"] += 1
        try:
            log = run(self, U, dt)
        finally:
            state["inside_run"] -= 1
        tick(len(U) * float(dt))
        return log

    ArmSimulator.advance, ArmSimulator.run = counted_advance, counted_run
    try:
        yield state
    finally:
        ArmSimulator.advance, ArmSimulator.run = advance, run
        report(state["t"])
