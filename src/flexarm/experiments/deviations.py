"""Where the reproduction deviates from the paper's settings, and why: read and written.

Each setting of the simulated experiments that differs from what the paper states is one
:class:`flexarm.experiments.config.Deviation` (setting, the paper's value, ours, the measured
reason) in ``flexarm.experiments.config.PAPER_DEVIATIONS``, next to the settings it
explains; :func:`paper_deviations` reads that list, :func:`deviation_record` gives its JSON
form, and the report renders it as the table "where we deviate from the paper".
"""

from __future__ import annotations

from flexarm.experiments.config import Deviation as PaperDeviation

FIELDS = ("setting", "paper", "ours", "reason")
__all__ = ["FIELDS", "PaperDeviation", "deviation_record", "paper_deviations"]


def paper_deviations() -> tuple:
    """The deviations listed in ``flexarm.experiments.config.PAPER_DEVIATIONS``."""
    from flexarm.experiments import config

    return tuple(getattr(config, "PAPER_DEVIATIONS", ()))


def deviation_record(d) -> dict[str, str]:
    """The JSON form of one deviation: any object with the attributes of
    :class:`PaperDeviation` (``setting``, ``paper``, ``ours``, ``reason``) as text."""
    return {k: str(getattr(d, k)) for k in FIELDS}
