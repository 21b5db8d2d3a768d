"""The defaults on measured records (DaISy): held-out simulation VAF against an ARX
baseline and a floor from the measured table (BENCHMARKS.md), stability, the CLI's numbers.

Protocol (README of the records): the first 70 % estimates, the last 30 % validates (the
CLI default); every record at its customary order, no option but the channels.
"""

import json

import numpy as np
import pytest

from flexarm.cli import main
from flexarm.ident import arx, identify, load_csv
from flexarm.ident.validation import compare
from tests._daisy import RECORDS, daisy_file

#: measured default VAF (mean over outputs, BENCHMARKS.md) minus 1.5 points of tolerance
FLOOR = {"cd_player_arm": 93.5, "steam_generator": 88.4, "evaporator": 82.0, "cstr": 96.8}


def _split(name):
    ins, outs, n = RECORDS[name]
    d = load_csv(daisy_file(name), ins, outs).detrend()
    est, val = d.split(0.3)
    return est, val, n


@pytest.mark.parametrize("name", sorted(RECORDS))
def test_default_meets_arx_baseline_and_is_stable(name):
    est, val, n = _split(name)
    model = identify(est, order=n)
    assert np.max(np.abs(model.poles)) < 1.0
    vaf = float(np.mean(compare(model, val).vaf_percent))
    best_arx = max(float(np.mean(compare(arx(est, k), val).vaf_percent)) for k in range(1, 11))
    assert vaf >= best_arx - 2.0, (vaf, best_arx)
    assert vaf >= FLOOR[name], vaf


@pytest.mark.parametrize("name", sorted(RECORDS))
def test_default_is_within_two_points_of_hand_picked_options(name):
    """The other half of the rule: the default no more than 2 points below flexarm's own
    methods with hand-picked options (here the four methods x horizons 10, 30 x both
    focuses; the benchmark's grid adds horizon 20 and PEM)."""
    import warnings

    est, val, n = _split(name)
    vaf = float(np.mean(compare(identify(est, order=n), val).vaf_percent))
    best = -np.inf
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for method in ("moesp", "n4sid", "cva", "pbsid"):
            for horizon in (10, 30):
                for focus in ("simulation", "prediction"):
                    m = identify(est, order=n, method=method, horizon=horizon, focus=focus)
                    best = max(best, float(np.mean(compare(m, val).vaf_percent)))
    assert vaf >= best - 2.0, (vaf, best)


def test_cli_default_reports_held_out_fit(capsys):
    path = daisy_file("cd_player_arm")
    code = main(["identify", str(path), "--inputs", "u1,u2", "--outputs", "y1,y2", "--order",
                 "8", "--json"])
    out = capsys.readouterr()
    assert code == 0, out.err
    obj = json.loads(out.out)
    assert obj["fit_on"] == "validation" and obj["validation_fraction"] == 0.3
    assert obj["n_validation"] == 614  # the last 30 % of 2048 samples
    assert np.mean(obj["vaf_percent"]) >= FLOOR["cd_player_arm"]
    assert obj["stabilised"] is False and obj["raw_spectral_radius"] < 1.0
    assert obj["dt"] == 1.0  # no time column: the sample index


def test_prediction_focus_is_what_failed():
    """The subspace B, D (focus prediction) simulate far worse on the CD arm: the default's
    simulation focus is what makes the held-out number good."""
    est, val, n = _split("cd_player_arm")
    pred = identify(est, order=n, method="n4sid", horizon=10, focus="prediction",
                    stabilise=False)
    sim = identify(est, order=n, method="n4sid", horizon=10)
    v_sim = np.mean(compare(sim, val).vaf_percent)
    assert v_sim > 90.0
    assert pred.raw_spectral_radius > 1.0 and sim.stabilised
    assert np.max(np.abs(sim.poles)) < 1.0
