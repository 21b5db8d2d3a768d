"""Terminal output of experiment results (rich tables)."""

from __future__ import annotations

from rich.console import Console
from rich.markup import escape
from rich.table import Table

from flexarm.experiments.result import ExperimentResult


def print_findings(title: str, result: ExperimentResult, console: Console | None = None) -> None:
    """One table: what the seed reports, ours, and the verdict (with the fraction of runs
    in which it held, for Monte Carlo findings), then the verdict count."""
    c = console or Console()
    t = Table(title=escape(title))
    t.add_column("seed reports")
    t.add_column("ours", justify="right")
    t.add_column("verdict", justify="center")
    for f in result.findings:
        t.add_row(escape(f.claim), escape(f.ours), verdict_cell(f))
    c.print(t)
    if result.findings:
        c.print(f"{escape(title)}: {result.summary()}", highlight=False)


_COLOURS = {"reproduced": "green", "partly": "yellow", "not": "red"}


def verdict_cell(f) -> str:
    """Rich markup of a finding's verdict, e.g. ``reproduced (90 %)``."""
    held = "" if f.held_fraction is None else f" ({f.held_fraction * 100:.0f} %)"
    return f"[{_COLOURS[f.verdict]}]{f.verdict}{held}[/]"


def print_controllers(results, console: Console | None = None) -> None:
    """The side-by-side controller table of the report, in the terminal."""
    from flexarm.report.html import CONTROLLER_COLUMNS, controller_rows

    rows = controller_rows(results)
    if not rows:
        return
    c = console or Console()
    t = Table(title="All controllers on the same circle")
    t.add_column("controller")
    for _, head, _, _ in CONTROLLER_COLUMNS:
        t.add_column(escape(head), justify="right")  # "[mm]" is a unit, not rich markup
    for label, m in rows:
        cells = []
        for key, _, scale, fmt in CONTROLLER_COLUMNS:
            v = m.get(key)
            cells.append("—" if v is None else fmt.format(v * scale))
        t.add_row(escape(label), *cells)
    c.print(t)
