"""Findings: a seed's reported result beside ours, with a verdict computed from data.

A finding is one claim of a seed ("the radius error is below 1 cm", paper section 3,
Fig. 4a), our number, and a verdict:

- ``reproduced``: the claim holds (a deterministic finding), or holds in at least
  :data:`REPRODUCED_FRACTION` of the runs of a Monte Carlo (seeds and parameter spread);
- ``partly``: a claim with several parts of which some hold, or a Monte Carlo finding that
  holds in at least :data:`PARTLY_FRACTION` of the runs;
- ``not``: otherwise, with the reason.

The verdict is never a literal: :meth:`Finding.check` takes the boolean outcome of the
comparison the experiment made (with the margin stated in the claim) and
:func:`aggregate` turns the findings of many runs into held fractions. A spectral peak
counts only at :data:`PEAK_FLOOR_FACTOR` times the noise floor of its band
(:func:`peak_detected`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any, Literal

Verdict = Literal["reproduced", "partly", "not"]
VERDICTS: tuple[Verdict, ...] = ("reproduced", "partly", "not")

REPRODUCED_FRACTION = 0.8
"""A Monte Carlo finding is reproduced when it holds in at least this fraction of runs."""
PARTLY_FRACTION = 0.5
"""... and partly reproduced from this fraction on."""
PEAK_FLOOR_FACTOR = 5.0
"""A spectral peak is a peak when it stands at least this many times above the noise
floor of its band (pure noise reaches 2-3 times its floor)."""


def verdict_from_parts(parts: Sequence[bool]) -> Verdict:
    """``reproduced`` when every part holds, ``partly`` when some do, ``not`` otherwise."""
    parts = [bool(p) for p in parts]
    if not parts:
        raise ValueError("a finding needs at least one part to check")
    if all(parts):
        return "reproduced"
    return "partly" if any(parts) else "not"


def verdict_from_fraction(fraction: float) -> Verdict:
    """Verdict of a finding that held in ``fraction`` (0..1) of the runs."""
    if not 0.0 <= fraction <= 1.0:
        raise ValueError(f"a held fraction lies in [0, 1], got {fraction!r}")
    if fraction >= REPRODUCED_FRACTION:
        return "reproduced"
    return "partly" if fraction >= PARTLY_FRACTION else "not"


def peak_detected(peak: float, floor: float, factor: float = PEAK_FLOOR_FACTOR) -> bool:
    """True when a spectral ``peak`` stands at least ``factor`` times above ``floor``
    (NaN or a non-positive floor: no peak)."""
    if not (math.isfinite(peak) and math.isfinite(floor)) or floor <= 0.0:
        return False
    return peak >= factor * floor


@dataclass(frozen=True)
class Finding:
    """One reported result of a seed beside ours.

    Attributes
    ----------
    claim : str
        What the seed reports, with the margin we check it by ("radius error < 1 cm").
    where : str
        Where the seed says it ("paper, section 3, Fig. 4a").
    ours : str
        Our number, formatted with its unit.
    verdict : {"reproduced", "partly", "not"}
        Computed from data (see the module docstring).
    held_fraction : float or None
        Fraction of the Monte Carlo runs in which the claim held; None for a
        deterministic finding.
    key : str
        Stable identifier, used to gather the same finding over runs (default: the
        claim).
    value : float or None
        The number behind ``ours`` in SI units, for aggregation (optional).
    unit : str
        Display unit of ``value`` with its scale, e.g. ``"mm"`` (see :func:`aggregate`).
    reason : str
        Why a finding is not (or only partly) reproduced, from our data.
    runs : int or None
        Number of runs behind ``held_fraction``.
    """

    claim: str
    where: str
    ours: str
    verdict: Verdict
    held_fraction: float | None = None
    key: str = ""
    value: float | None = None
    unit: str = ""
    reason: str = ""
    runs: int | None = None

    def __post_init__(self) -> None:
        if self.verdict not in VERDICTS:
            raise ValueError(f"verdict must be one of {VERDICTS}, got {self.verdict!r}")

    @classmethod
    def check(cls, claim: str, ours: str, holds: bool | Sequence[bool], where: str = "", *,
              key: str = "", value: float | None = None, unit: str = "",
              reason: str = "") -> Finding:
        """A deterministic finding whose verdict follows from ``holds`` (one boolean, or
        one per part of the claim: see :func:`verdict_from_parts`). ``reason`` is kept
        only when the claim does not fully hold."""
        parts = [holds] if isinstance(holds, (bool, int)) or not isinstance(
            holds, Sequence) else list(holds)
        verdict = verdict_from_parts([bool(p) for p in parts])
        return cls(claim=claim, where=where, ours=ours, verdict=verdict, key=key or claim,
                   value=None if value is None else float(value), unit=unit,
                   reason=reason if verdict != "reproduced" else "")

    @property
    def match(self) -> bool:
        """True when the finding is reproduced."""
        return self.verdict == "reproduced"

    @property
    def holds(self) -> bool:
        """True when the claim held in this run (a ``partly`` claim does not hold)."""
        return self.verdict == "reproduced"

    def to_dict(self) -> dict[str, Any]:
        """The JSON form: ``claim, where, ours, verdict, held_fraction`` (+ key, reason,
        runs)."""
        return {"claim": self.claim, "where": self.where, "ours": self.ours,
                "verdict": self.verdict, "held_fraction": self.held_fraction,
                "key": self.key or self.claim, "reason": self.reason, "runs": self.runs}


_SCALES = {"m": 1.0, "mm": 1e3, "um": 1e6, "µm": 1e6, "Hz": 1.0, "s": 1.0, "ms": 1e3,
           "%": 100.0, "": 1.0}


def aggregate(runs: Sequence[Sequence[Finding]]) -> list[Finding]:
    """Gather the findings of several runs of one experiment (same keys) into one
    finding each, with ``held_fraction`` the fraction of runs in which it held and the
    verdict from :func:`verdict_from_fraction`.

    ``ours`` becomes the median and range of ``value`` over the runs when every run
    gives a value (``unit`` names its display unit: m, mm, um, Hz, s, ms, %), else the
    first run's text with the count of runs that held.
    """
    if not runs:
        return []
    order: list[str] = []
    by_key: dict[str, list[Finding]] = {}
    for run in runs:
        for f in run:
            k = f.key or f.claim
            if k not in by_key:
                order.append(k)
                by_key[k] = []
            by_key[k].append(f)
    out = []
    for k in order:
        fs = by_key[k]
        n = len(fs)
        held = sum(f.holds for f in fs)
        frac = held / n
        verdict = verdict_from_fraction(frac)
        first = fs[0]
        values = [f.value for f in fs if f.value is not None and math.isfinite(f.value)]
        med = None
        if len(values) == n and first.unit in _SCALES:
            s = _SCALES[first.unit]
            v = sorted(values)
            med = v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2])
            ours = (f"{med * s:.3g} {first.unit} (median; {v[0] * s:.3g} to {v[-1] * s:.3g} "
                    f"over {n} runs)").replace("  ", " ")
        else:
            ours = f"{first.ours} (first run; held in {held} of {n})"
        reasons = [f.reason for f in fs if f.reason]
        reason = reasons[0] if reasons and verdict != "reproduced" else ""
        out.append(replace(first, ours=ours, verdict=verdict, held_fraction=frac, runs=n,
                           value=med, reason=reason))
    return out


def count(findings: Sequence[Finding]) -> dict[str, int]:
    """How many findings have each verdict (keys ``reproduced``, ``partly``, ``not``,
    ``total``)."""
    c = {v: 0 for v in VERDICTS}
    for f in findings:
        c[f.verdict] += 1
    c["total"] = len(findings)
    return c


def summary_line(findings: Sequence[Finding]) -> str:
    """``"k reproduced, m partly, j not, of n"``."""
    c = count(findings)
    return (f"{c['reproduced']} reproduced, {c['partly']} partly, {c['not']} not, "
            f"of {c['total']}")
