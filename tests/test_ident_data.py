"""IOData checks, loaders and detrending: every bad-data error names its cause."""

import numpy as np
import pytest

from flexarm.errors import FlexarmError
from flexarm.ident import IOData, identify, load_csv, load_npz, make_iodata, save_npz


def _record(N=2000, seed=0):
    rng = np.random.default_rng(seed)
    u = rng.standard_normal((N, 2))
    y = np.cumsum(u, axis=0) * 0.01 + 0.01 * rng.standard_normal((N, 2))
    return np.arange(N) * 0.01, u, y


def test_nan_is_rejected():
    t, u, y = _record()
    y[17, 1] = np.nan
    with pytest.raises(FlexarmError, match=r"y contains NaN.*sample 18, column 2\)"):
        IOData(time=t, u=u, y=y)


def test_non_uniform_time_is_rejected():
    t, u, y = _record()
    t[100:] += 0.004
    with pytest.raises(FlexarmError, match="non-uniform time"):
        IOData(time=t, u=u, y=y)


def test_decreasing_time_is_rejected():
    t, u, y = _record()
    t[5] = t[3]
    with pytest.raises(FlexarmError, match="not increasing"):
        IOData(time=t, u=u, y=y)


def test_length_mismatch_is_rejected():
    t, u, y = _record()
    with pytest.raises(FlexarmError, match="length mismatch"):
        IOData(time=t, u=u, y=y[:-1])
    with pytest.raises(FlexarmError, match="length mismatch: time"):
        IOData(time=t[:-3], u=u, y=y)


def test_too_few_samples_for_the_horizon():
    t, u, y = _record(N=100)
    with pytest.raises(FlexarmError, match="too few samples for the horizon"):
        identify(IOData(time=t, u=u, y=y), order=2, horizon=10)


@pytest.mark.parametrize("how", ["constant", "duplicate"])
def test_no_excitation_is_rejected(how):
    t, u, y = _record()
    if how == "constant":
        u[:, 1] = 0.3
        match = "no excitation.*constant input.*u2"
    else:
        u[:, 1] = 2 * u[:, 0]
        match = "no excitation.*linearly dependent"
    with pytest.raises(FlexarmError, match=match):
        identify(IOData(time=t, u=u, y=y), order=2)


def test_not_persistently_exciting_input_is_rejected():
    # a single sinusoid per channel is full rank as columns but not PE of order 2i
    t, u, y = _record()
    u = np.column_stack([np.sin(3 * t), np.cos(5 * t)])
    with pytest.raises(FlexarmError, match="persistently exciting"):
        identify(IOData(time=t, u=u, y=y), order=2, horizon=10)


def test_detrend_mean_and_given():
    t, u, y = _record()
    d = IOData(time=t, u=u + 3.0, y=y - 1.0)
    m = d.detrend()
    assert np.allclose(m.u.mean(axis=0), 0) and np.allclose(m.y.mean(axis=0), 0)
    assert np.allclose(m.u_offset, d.u.mean(axis=0))
    g = d.detrend(u0=[3.0, 3.0], y0=0.5)
    assert np.allclose(g.u, u) and np.allclose(g.y_offset, 0.5)
    with pytest.raises(FlexarmError, match="u0"):
        d.detrend(u0=[1, 2, 3])


def test_split_holds_out_the_tail():
    t, u, y = _record(N=1000)
    est, val = IOData(time=t, u=u, y=y).split(0.25)
    assert est.n_samples == 750 and val.n_samples == 250
    assert val.time[0] == pytest.approx(t[750])
    with pytest.raises(FlexarmError, match="fraction"):
        IOData(time=t, u=u, y=y).split(1.5)


def test_csv_roundtrip_and_errors(tmp_path):
    t, u, y = _record(N=300)
    path = tmp_path / "log.csv"
    rows = ["t,a,b,ya,yb"] + [
        f"{t[k]:.6f}," + ",".join(f"{v:.17g}" for v in (*u[k], *y[k])) for k in range(300)
    ]
    path.write_text("\n".join(rows) + "\n")
    d = load_csv(path, inputs=["a", "b"], outputs=["ya", "yb"], time="t")
    assert d.input_names == ("a", "b") and d.output_names == ("ya", "yb")
    assert np.allclose(d.u, u) and d.dt == pytest.approx(0.01)
    with pytest.raises(FlexarmError, match="missing column.*yc"):
        load_csv(path, inputs=["a", "b"], outputs=["ya", "yc"])
    with pytest.raises(FlexarmError, match="not found"):
        load_csv(tmp_path / "nope.csv", inputs=["a"], outputs=["ya"])
    bad = tmp_path / "bad.csv"
    bad.write_text("t,a,ya\n0,1,2\n0.01,x,3\n")
    with pytest.raises(FlexarmError, match="row 3, column a: not a number"):
        load_csv(bad, inputs=["a"], outputs=["ya"])
    blank = tmp_path / "blank.csv"
    blank.write_text("t,a,ya\n0,1,2\n0.01,,3\n0.02,1,1\n")
    with pytest.raises(FlexarmError, match="u contains NaN"):
        load_csv(blank, inputs=["a"], outputs=["ya"])


def test_npz_roundtrip(tmp_path):
    t, u, y = _record(N=300)
    d = make_iodata(u, y, time=t, input_names=["a", "b"], output_names=["p", "q"])
    back = load_npz(save_npz(tmp_path / "rec.npz", d))
    assert np.array_equal(back.u, d.u) and back.output_names == ("p", "q")
    np.savez(tmp_path / "bad.npz", u=u)
    with pytest.raises(FlexarmError, match="missing array 'y'"):
        load_npz(tmp_path / "bad.npz")


def test_command_line_load_path_holds_one_copy_of_the_record(tmp_path):
    """load_record of an NPZ record and detrend(copy=False), as ``flexarm identify`` does:
    the traced peak stays below 1.5x the record (u, y, time) -- one copy plus the bounded
    chunks of the time checks, not a second copy of u and y."""
    import tracemalloc

    from flexarm.ident.loaders import load_record

    N, k = 200_000, 6  # six inputs and outputs: u and y dominate the time-length temporaries
    ins, outs = [f"u{j + 1}" for j in range(k)], [f"y{j + 1}" for j in range(k)]
    rng = np.random.default_rng(0)
    rec = make_iodata(rng.standard_normal((N, k)), rng.standard_normal((N, k)), dt=0.01,
                      input_names=ins, output_names=outs)
    path = save_npz(tmp_path / "big.npz", rec)
    size = rec.u.nbytes + rec.y.nbytes + rec.time.nbytes
    del rec
    tracemalloc.start()
    try:
        d = load_record(path, ins, outs)
        d = d.detrend(kind="linear", copy=False)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 1.5 * size, (peak / size)
    assert abs(float(d.u.mean())) < 1e-12 and d.u.shape == (N, k)
    shuffled = load_record(path, ["u2", "u1"], ["y1"])  # not the stored array: a new one
    assert np.array_equal(shuffled.u[:, 0], load_npz(path).u[:, 1])
