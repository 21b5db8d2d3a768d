"""Where the reproduction deviates from the paper's settings, and why.

Each setting of the simulated experiments that differs from what the paper states is one
:class:`PaperDeviation`: the setting, the paper's value, ours, and the measured reason.
The list itself is ``flexarm.experiments.config.PAPER_DEVIATIONS`` (next to the settings
it explains); :func:`paper_deviations` reads it, and the report renders it as the table
"where we deviate from the paper".
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PaperDeviation:
    """One setting that differs from the paper.

    Attributes
    ----------
    setting : what it is, e.g. ``"experiment 3: start of the circle"``.
    paper : the paper's value (text, with its unit and where the paper says it).
    ours : our value.
    reason : why, from our measurements (not "because a finding failed").
    """

    setting: str
    paper: str
    ours: str
    reason: str

    def to_dict(self) -> dict[str, str]:
        """The JSON form (``metrics.json``)."""
        return deviation_record(self)


def paper_deviations() -> tuple[PaperDeviation, ...]:
    """The deviations listed in ``flexarm.experiments.config.PAPER_DEVIATIONS`` (an
    empty tuple while the configuration lists none)."""
    from flexarm.experiments import config

    return tuple(getattr(config, "PAPER_DEVIATIONS", ()))


FIELDS = ("setting", "paper", "ours", "reason")


def deviation_record(d) -> dict[str, str]:
    """The JSON form of one deviation: any object with the attributes of
    :class:`PaperDeviation` (``setting``, ``paper``, ``ours``, ``reason``) as text."""
    return {k: str(getattr(d, k)) for k in FIELDS}
