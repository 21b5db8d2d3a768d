"""Verdicts computed from data: parts, held fractions over runs, peaks above the floor."""

from __future__ import annotations

import math

import pytest

from flexarm.experiments.findings import (
    Finding,
    aggregate,
    count,
    peak_detected,
    summary_line,
    verdict_from_fraction,
    verdict_from_parts,
)


def test_verdict_from_parts():
    assert verdict_from_parts([True, True]) == "reproduced"
    assert verdict_from_parts([True, False, True]) == "partly"
    assert verdict_from_parts([False]) == "not"
    with pytest.raises(ValueError):
        verdict_from_parts([])


@pytest.mark.parametrize("frac, verdict", [(1.0, "reproduced"), (0.8, "reproduced"),
                                           (0.79, "partly"), (0.5, "partly"), (0.49, "not"),
                                           (0.0, "not")])
def test_verdict_from_fraction_thresholds(frac, verdict):
    assert verdict_from_fraction(frac) == verdict


def test_fraction_outside_unit_interval_is_refused():
    with pytest.raises(ValueError):
        verdict_from_fraction(1.2)


def test_peak_counts_only_five_times_above_floor():
    assert peak_detected(5.0, 1.0) and not peak_detected(4.99, 1.0)
    assert not peak_detected(math.nan, 1.0) and not peak_detected(1.0, 0.0)


def test_check_keeps_reason_only_when_not_reproduced():
    ok = Finding.check("a < 1", "0.5", 0.5 < 1, "paper", reason="x")
    bad = Finding.check("a < 1", "1.5", 1.5 < 1, "paper", reason="too large")
    assert ok.verdict == "reproduced" and ok.reason == "" and ok.match
    assert bad.verdict == "not" and bad.reason == "too large" and not bad.match
    assert Finding.check("two parts", "", [True, False]).verdict == "partly"
    with pytest.raises(ValueError):
        Finding("c", "w", "o", "maybe")


def test_aggregate_gives_fractions_and_value_ranges():
    runs = [[Finding.check("err < 1 cm", f"{v * 1e3:.1f} mm", v < 0.01, "paper", key="err",
                           value=v, unit="mm"),
             Finding.check("peak", "p", v < 0.006, "paper", key="peak")]
            for v in (0.004, 0.005, 0.006, 0.007, 0.012)]
    err, peak = aggregate(runs)
    assert err.held_fraction == pytest.approx(0.8) and err.verdict == "reproduced"
    assert err.runs == 5 and err.value == pytest.approx(0.006)
    assert "6 mm (median; 4 to 12 over 5 runs)" in err.ours
    assert peak.held_fraction == pytest.approx(0.4) and peak.verdict == "not"
    assert "held in 2 of 5" in peak.ours
    assert count([err, peak]) == {"reproduced": 1, "partly": 0, "not": 1, "total": 2}
    assert summary_line([err, peak]) == "1 reproduced, 0 partly, 1 not, of 2"


def test_to_dict_has_the_documented_keys():
    d = Finding.check("c", "o", True, "w").to_dict()
    assert {"claim", "where", "ours", "verdict", "held_fraction"} <= set(d)
    assert d["held_fraction"] is None
