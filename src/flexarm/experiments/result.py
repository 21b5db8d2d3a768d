"""The common result of every experiment: metrics, figures and the paper's findings."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from flexarm.experiments.findings import Finding, count, summary_line

__all__ = ["ExperimentPart", "ExperimentResult", "Finding", "output_dir"]


@dataclass
class ExperimentResult:
    """What every experiment returns.

    ``metrics`` is a JSON-able dict under stable keys (written to ``metrics.json``);
    ``figures`` maps each figure's caption (what it shows, as the report prints it under
    the figure) to its PNG path (:meth:`figure` finds one by file name); ``findings``
    lists the seed's claims with ours beside them.
    """

    name: str
    metrics: dict[str, Any] = field(default_factory=dict)
    figures: dict[str, Path] = field(default_factory=dict)
    findings: list[Finding] = field(default_factory=list)

    @property
    def all_match(self) -> bool:
        """True when every finding is reproduced."""
        return all(f.match for f in self.findings)

    def figure(self, stem: str) -> Path:
        """The path of the figure whose file is ``stem.png`` (KeyError if none)."""
        for path in self.figures.values():
            if Path(path).stem == stem:
                return Path(path)
        raise KeyError(f"{self.name} has no figure {stem}.png")

    def findings_json(self) -> list[dict[str, Any]]:
        """The findings as JSON objects (:meth:`Finding.to_dict`)."""
        return [f.to_dict() for f in self.findings]

    def verdict_counts(self) -> dict[str, int]:
        """How many findings are reproduced, partly, not (and the total)."""
        return count(self.findings)

    def summary(self) -> str:
        """``"k reproduced, m partly, j not, of n"``."""
        return summary_line(self.findings)


@dataclass(frozen=True)
class ExperimentPart:
    """One part of an experiment that computes several results (e.g. one item of the
    lecture): its metrics (stored under ``key``), its findings and what its figure needs."""

    key: str
    metrics: dict[str, Any]
    findings: list[Finding]
    data: dict[str, Any] = field(default_factory=dict)


def output_dir(out) -> Path | None:
    """The folder ``out`` (created), or None for no output."""
    if out is None:
        return None
    from flexarm.io import ensure_dir

    return ensure_dir(out)
