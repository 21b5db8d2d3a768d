"""The order scan's blocked cross-validation: folds, several experiments, a real record
where the single split misleads (steam generator, BENCHMARKS.md), the default."""

import warnings

import numpy as np
import pytest

from flexarm.errors import FlexarmError
from flexarm.ident import arx, identify, load_csv, make_iodata
from flexarm.ident.orders import SCAN_FOLDS, SCAN_HOLDOUT, fold_split
from flexarm.ident.validation import compare
from tests._daisy import RECORDS, daisy_file
from tests._ident_systems import random_discrete_system, simulate_record


def _rec(n, start=0):
    t = np.arange(start, start + n, dtype=float)
    return make_iodata(t[:, None], np.sin(t)[:, None], dt=1.0, time=t)


def _spans(recs):
    return [(int(r.time[0]), int(r.time[-1]) + 1) for r in recs]


def test_folds_cut_every_record_alike_and_never_across_a_boundary():
    a, b = _rec(1000), _rec(600, start=5000)
    splits = fold_split([a, b], 4, min_piece=200, min_block=100)
    assert len(splits) == 4
    # fold 2 (k = 1): held out a[250:500], b[150:300]; estimation a[0:250], a[500:1000],
    # b[300:600] -- b[0:150] is shorter than min_piece and left out
    est, val = splits[1]
    assert _spans(val) == [(250, 500), (5150, 5300)]
    assert _spans(est) == [(0, 250), (500, 1000), (5300, 5600)]
    for est, val in splits:
        held = set()
        for lo, hi in _spans(val):
            held |= set(range(lo, hi))
        for lo, hi in _spans(est):
            assert not held & set(range(lo, hi))
            assert (hi <= 1000) or (lo >= 5000)  # inside one record
    # the blocks of all folds tile each record
    tiles = sorted(s for _, val in splits for s in _spans(val))
    assert tiles == [(0, 250), (250, 500), (500, 750), (750, 1000), (5000, 5150),
                     (5150, 5300), (5300, 5450), (5450, 5600)]
    # a fold without an estimation piece of min_piece samples is dropped (blocks of 75:
    # only the first and last folds keep a piece of 225); a block below min_block is not
    # scored
    kept = fold_split([_rec(300)], 4, min_piece=200, min_block=50)
    assert [_spans(v) for _, v in kept] == [[(0, 75)], [(225, 300)]]
    assert fold_split([_rec(300)], 4, min_piece=200, min_block=100) == []


def test_one_fold_is_the_single_split():
    (est, val), = fold_split([_rec(1000)], 1, 1, 1)
    k = int(round(1000 * (1 - SCAN_HOLDOUT)))
    assert _spans(est) == [(0, k)] and _spans(val) == [(k, 1000)]
    with pytest.raises(FlexarmError, match="at least 1 fold"):
        fold_split([_rec(100)], 0, 1, 1)


def test_scan_over_several_experiments_reports_the_folds():
    sys = random_discrete_system(n=2, m=1, p=1, seed=2)
    recs = []
    for seed in (2, 3):
        _, u, y = simulate_record(sys, N=1500, snr_db=40.0, seed=seed)
        recs.append(make_iodata(u, y, dt=sys.dt))
    model = identify(recs, max_order=5)
    assert model.order == 2
    for s in model.order_scan:
        assert len(s["fit_folds"]) == SCAN_FOLDS
        assert s["fit_percent"] == pytest.approx(np.mean(s["fit_folds"]))
    one = identify(recs, max_order=5, order_folds=1)
    assert one.order == 2 and "fit_folds" not in one.order_scan[0]


def test_cross_validation_corrects_the_single_split_on_the_steam_generator():
    """The single split (last quarter of the estimation data) prefers order 5; the held-out
    VAF then misses the ARX baseline by more than the issue's 2 points. The 4-fold scan
    (the default) must stay within them."""
    ins, outs, _ = RECORDS["steam_generator"]
    est, val = load_csv(daisy_file("steam_generator"), ins, outs).detrend().split(0.3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        single = identify(est, order_folds=1)
        cv = identify(est)
    best_arx = max(float(np.mean(compare(arx(est, k), val).vaf_percent)) for k in range(1, 11))
    vaf_single = float(np.mean(compare(single, val).vaf_percent))
    vaf_cv = float(np.mean(compare(cv, val).vaf_percent))
    assert vaf_single < best_arx - 2.0, (vaf_single, best_arx)
    assert vaf_cv >= best_arx - 2.0, (vaf_cv, best_arx)
    assert cv.order > single.order
