"""Terminal output of experiment results (rich tables)."""

from __future__ import annotations

from rich.console import Console
from rich.table import Table

from flexarm.experiments.result import ExperimentResult


def print_findings(title: str, result: ExperimentResult, console: Console | None = None) -> None:
    """One table: what the seed reports, ours, and whether it matches."""
    c = console or Console()
    t = Table(title=title)
    t.add_column("seed reports")
    t.add_column("ours", justify="right")
    t.add_column("match", justify="center")
    for f in result.findings:
        t.add_row(f.claim, f.ours, "[green]yes[/]" if f.match else "[red]no[/]")
    c.print(t)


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
        t.add_column(head, justify="right")
    for label, m in rows:
        cells = []
        for key, _, scale, fmt in CONTROLLER_COLUMNS:
            v = m.get(key)
            cells.append("—" if v is None else fmt.format(v * scale))
        t.add_row(label, *cells)
    c.print(t)
