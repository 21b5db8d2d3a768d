"""The common result of every experiment: metrics, figures and the paper's findings."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class Finding:
    """One reported result of a seed set beside ours.

    Attributes
    ----------
    claim : str
        What the seed reports, in words (e.g. "radius error < 1 cm").
    ours : str
        Our number, formatted with its unit.
    match : bool
        Whether our number satisfies the claim.
    source : str
        Where the seed says it (e.g. "paper, section 3, Fig. 4a").
    """

    claim: str
    ours: str
    match: bool
    source: str = ""


@dataclass
class ExperimentResult:
    """What every experiment returns.

    ``metrics`` is a JSON-able dict under stable keys (written to ``metrics.json``);
    ``figures`` maps a short name to a PNG path; ``findings`` lists the seed's claims
    with ours beside them.
    """

    name: str
    metrics: dict[str, Any] = field(default_factory=dict)
    figures: dict[str, Path] = field(default_factory=dict)
    findings: list[Finding] = field(default_factory=list)

    @property
    def all_match(self) -> bool:
        """True when every finding is reproduced."""
        return all(f.match for f in self.findings)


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
    p = Path(out)
    p.mkdir(parents=True, exist_ok=True)
    return p
