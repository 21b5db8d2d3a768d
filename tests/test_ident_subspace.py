"""Subspace identification: poles of random 3x3 order-10 systems, order choice, options."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flexarm.errors import FlexarmError
from flexarm.ident import (
    IdentifiedModel,
    identify,
    load_identified_model,
    make_iodata,
    select_order,
)
from tests._ident_systems import pole_errors, random_discrete_system, simulate_record


@pytest.fixture(scope="module")
def records():
    out = []
    for seed in (0, 1, 2):
        sys = random_discrete_system(n=10, m=3, p=3, seed=seed)
        t, u, y = simulate_record(sys, N=10_000, snr_db=40.0, seed=seed)
        out.append((sys, make_iodata(u, y, dt=sys.dt)))
    return out


@pytest.mark.parametrize("method", ["n4sid", "moesp", "cva"])
def test_poles_within_one_percent(records, method):
    for sys, data in records:
        model = identify(data, order=10, method=method)
        assert isinstance(model, IdentifiedModel)
        assert model.A.shape == (10, 10) and model.B.shape == (10, 3)
        assert model.C.shape == (3, 10) and model.K.shape == (10, 3)
        err = pole_errors(np.linalg.eigvals(sys.A), model.poles)
        assert err.max() < 0.01, (method, err)


@pytest.mark.parametrize("method", ["n4sid", "moesp", "cva"])
def test_automatic_order_finds_the_gap(records, method):
    _, data = records[0]
    model = identify(data, method=method)
    assert model.order == 10
    s = model.singular_values
    assert s.size == model.horizon * 3
    assert np.all(np.diff(s) <= 1e-12)


def test_weak_order_evidence_warns():
    """An output unrelated to the input: no order fits held-out data, and the scan says so
    (IdentWarning); a clear order (2-state plant, 40 dB) raises no such warning."""
    import warnings

    from flexarm.ident import IdentWarning

    rng = np.random.default_rng(11)
    noise = make_iodata(rng.standard_normal((3000, 1)), rng.standard_normal((3000, 1)),
                        dt=0.01)
    with pytest.warns(IdentWarning, match="weak evidence for order .*held-out fit is only"):
        identify(noise, max_order=6)
    sys = random_discrete_system(n=2, m=1, p=1, seed=2)
    _, u, y = simulate_record(sys, N=3000, snr_db=40.0, seed=2)
    with warnings.catch_warnings():
        warnings.simplefilter("error", IdentWarning)
        model = identify(make_iodata(u, y, dt=sys.dt), max_order=6)
    assert model.order == 2


def test_gain_and_markov_parameters(records):
    sys, data = records[0]
    model = identify(data, order=10, method="moesp", include_d=True)
    # D is estimated (true D = 0) and small; Markov parameters C A^k B match
    assert np.abs(model.D).max() < 0.05 * np.abs(sys.C @ sys.B).max()
    for k in range(4):
        true = sys.C @ np.linalg.matrix_power(sys.A, k) @ sys.B
        est = model.C @ np.linalg.matrix_power(model.A, k) @ model.B
        assert np.abs(est - true).max() < 0.02 * np.abs(true).max()


def test_no_d_option_gives_zero_feedthrough(records):
    _, data = records[1]
    model = identify(data, order=10, method="cva", include_d=False)
    assert np.all(model.D == 0.0)
    ss = model.to_statespace()
    assert ss.dt == pytest.approx(data.dt)
    assert ss.nstates == 10 and ss.ninputs == 3 and ss.noutputs == 3


def test_kalman_gain_recovers_process_noise():
    # innovations model with a known K: the identified one-step predictor must beat simulation
    rng = np.random.default_rng(5)
    sys = random_discrete_system(n=4, m=2, p=2, seed=5)
    K = 0.1 * rng.standard_normal((4, 2))
    assert np.abs(np.linalg.eigvals(sys.A - K @ sys.C)).max() < 1  # true innovations form
    N = 20_000
    u, e = rng.standard_normal((N, 2)), 0.3 * rng.standard_normal((N, 2))
    x = np.zeros(4)
    y = np.empty((N, 2))
    for k in range(N):
        y[k] = sys.C @ x + e[k]
        x = sys.A @ x + sys.B @ u[k] + K @ e[k]
    data = make_iodata(u, y, dt=0.01)
    model = identify(data, order=4, method="n4sid", horizon=20)
    err = pole_errors(np.linalg.eigvals(sys.A), model.poles)
    assert err.max() < 0.02
    # the Kalman predictor's residual variance approaches the innovation variance 0.09
    from flexarm.ident.validation import predict, simulate

    pred_var = (y - predict(model, data))[100:].var(axis=0)
    sim_var = (y - simulate(model, data))[100:].var(axis=0)
    assert np.all(pred_var < 1.02 * 0.09), pred_var
    assert np.all(pred_var < 0.98 * sim_var), (pred_var, sim_var)
    assert np.all(np.diag(model.noise_cov) > 0.5 * 0.09)
    assert np.all(np.diag(model.noise_cov) < 2.0 * 0.09)


def test_chunked_lq_equals_single_block(records):
    _, data = records[2]
    a = identify(data, order=10, chunk_rows=100_000)
    b = identify(data, order=10, chunk_rows=500)
    assert np.allclose(a.singular_values, b.singular_values, rtol=1e-8)
    assert np.allclose(np.sort_complex(a.poles), np.sort_complex(b.poles), atol=1e-8)


def test_save_and_load_roundtrip(tmp_path, records):
    _, data = records[0]
    model = identify(data.detrend(), order=10, method="cva")
    path = model.save(tmp_path / "model.npz")
    back = load_identified_model(path)
    for name in ("A", "B", "C", "D", "K", "singular_values", "noise_cov", "u_offset"):
        assert np.array_equal(getattr(back, name), getattr(model, name))
    assert back.method == "cva" and back.order == 10 and back.dt == model.dt
    assert back.input_names == model.input_names


def test_continuous_conversion_matches_zoh():
    import control

    sc = control.ss([[0, 1], [-4, -0.4]], [[0], [1]], [[1, 0]], [[0]])
    sd = control.c2d(sc, 0.01)
    m = IdentifiedModel(A=sd.A, B=sd.B, C=sd.C, D=sd.D, K=np.zeros((2, 1)), dt=0.01,
                        singular_values=np.ones(2), method="n4sid", order=2)
    back = m.to_continuous()
    assert np.allclose(np.sort_complex(np.linalg.eigvals(back.A)),
                       np.sort_complex(np.linalg.eigvals(sc.A)), atol=1e-8)
    assert np.allclose(control.dcgain(back), control.dcgain(sc), rtol=1e-8)


@pytest.mark.parametrize("A, cause", [([[-0.5]], "negative real axis"), ([[0.0]], "singular")])
def test_continuous_conversion_errors(A, cause):
    m = IdentifiedModel(A=np.array(A), B=np.ones((1, 1)), C=np.ones((1, 1)),
                        D=np.zeros((1, 1)), K=np.zeros((1, 1)), dt=0.1,
                        singular_values=np.ones(1), method="n4sid", order=1)
    with pytest.raises(FlexarmError, match=cause):
        m.to_continuous()


def test_select_order_largest_gap():
    assert select_order(np.array([10, 9, 8, 1e-3, 9e-4, 8e-4]), 5) == 3
    assert select_order(np.array([1.0, 1e-9]), 1) == 1


def test_bad_options(records):
    _, data = records[0]
    with pytest.raises(FlexarmError, match="method"):
        identify(data, method="arx")
    with pytest.raises(FlexarmError, match="order"):
        identify(data, order=0)
    with pytest.raises(FlexarmError, match="too large for horizon"):
        identify(data, order=30, horizon=5)
    with pytest.raises(FlexarmError, match="horizon"):
        identify(data, horizon=1)


def test_noise_free_data_is_exact_via_householder_fallback():
    sys = random_discrete_system(n=6, m=3, p=3, seed=11)
    t, u, y = simulate_record(sys, N=3000, snr_db=None, seed=11)
    data = make_iodata(u, y, dt=sys.dt)
    model = identify(data, method="n4sid")  # cholqr2 declines: H is rank deficient
    assert model.order == 6
    assert pole_errors(np.linalg.eigvals(sys.A), model.poles).max() < 1e-7
    # the regularised canonical weighting stays defined without noise
    cva = identify(data, order=6, method="cva")
    assert pole_errors(np.linalg.eigvals(sys.A), cva.poles).max() < 1e-6


def test_lq_algorithms_agree(records):
    from flexarm.ident import hankel_lq

    _, data = records[0]
    L1 = hankel_lq(data.u, data.y, 8, chunk_rows=1000, algorithm="householder")
    L2 = hankel_lq(data.u, data.y, 8, chunk_rows=3000, algorithm="cholqr2")
    assert np.allclose(L1 @ L1.T, L2 @ L2.T, rtol=0, atol=1e-10 * np.abs(L1 @ L1.T).max())
    assert np.allclose(np.abs(L1), np.abs(L2), atol=1e-9 * np.abs(L1).max())
    with pytest.raises(FlexarmError, match="algorithm"):
        hankel_lq(data.u, data.y, 8, algorithm="svd")


def test_memory_is_bounded_by_the_chunk():
    import tracemalloc

    rng = np.random.default_rng(0)
    N = 200_000
    sys = random_discrete_system(n=4, m=3, p=3, seed=0)
    u = rng.standard_normal((N, 3))
    y = u @ rng.standard_normal((3, 3)) + 0.1 * rng.standard_normal((N, 3))
    data = make_iodata(u, y, dt=sys.dt)
    tracemalloc.start()
    identify(data, order=4, chunk_rows=4096)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    # a Q factor would take N * k * 8 = 192 MB (k = 120), the data 9.6 MB; chunks ~ 4 MB
    assert peak < 20e6, peak


@settings(max_examples=8, derandomize=True, deadline=None, database=None)
@given(seed=st.integers(100, 100_000), method=st.sampled_from(["n4sid", "moesp", "cva"]))
def test_poles_within_one_percent_over_many_systems(seed, method):
    sys = random_discrete_system(n=10, m=3, p=3, seed=seed)
    _, u, y = simulate_record(sys, N=10_000, snr_db=40.0, seed=seed)
    model = identify(make_iodata(u, y, dt=sys.dt), order=10, method=method)
    assert pole_errors(np.linalg.eigvals(sys.A), model.poles).max() < 0.01
