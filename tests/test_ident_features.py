"""What MATLAB System Identification users reach for: ARX, residuals, PEM, uncertainty,
delays, several experiments, periodic averaging, linear detrending, export, d2c."""

import control
import numpy as np
import pytest

from flexarm.errors import FlexarmError
from flexarm.ident import (
    IdentifiedModel,
    arx,
    d2c,
    export_mat,
    identify,
    make_iodata,
    stabilise,
)
from flexarm.ident.validation import compare, simulate
from tests._ident_systems import pole_errors, random_discrete_system, simulate_record


def _arx_record(N=4000, seed=0, noise=0.05):
    """y_k = 1.5 y_{k-1} - 0.7 y_{k-2} + u_{k-1} + 0.5 u_{k-2} + e_k (an ARX system)."""
    rng = np.random.default_rng(seed)
    u, e = rng.standard_normal(N), noise * rng.standard_normal(N)
    y = np.zeros(N)
    for k in range(2, N):
        y[k] = 1.5 * y[k - 1] - 0.7 * y[k - 2] + u[k - 1] + 0.5 * u[k - 2] + e[k]
    return make_iodata(u, y, dt=0.1)


def test_arx_recovers_coefficients_and_realisation():
    data = _arx_record()
    model = arx(data, 2, 2, 1)
    assert np.allclose(np.sort_complex(model.poles), np.sort_complex(np.roots([1, -1.5, 0.7])),
                       atol=0.01)
    tf = control.ss2tf(model.to_statespace())
    num = np.trim_zeros(np.ravel(tf.num[0][0]), "f")
    assert np.allclose(num / tf.den[0][0][0], [1.0, 0.5], atol=0.02)
    # its predictor A - K C is the nilpotent shift: ARX is FIR in past u, y
    P = model.A - model.K @ model.C
    assert np.allclose(np.linalg.matrix_power(P, model.order), 0.0)
    assert float(model.noise_cov[0, 0]) == pytest.approx(0.05 ** 2, rel=0.1)
    with pytest.raises(FlexarmError, match="ARX orders"):
        arx(data, -1)


def test_residual_analysis_separates_right_and_wrong_models():
    from flexarm.ident.residuals import residual_analysis

    sys = random_discrete_system(n=4, m=2, p=2, seed=3)
    t, u, y = simulate_record(sys, N=6000, snr_db=30.0, seed=3)
    data = make_iodata(u, y, dt=sys.dt)
    good = residual_analysis(identify(data, order=4, focus="prediction"), data, max_lag=20)
    bad = residual_analysis(identify(data, order=1, horizon=10), data, max_lag=20)
    assert good.bound == pytest.approx(2.576 / np.sqrt(good.n_samples), rel=1e-3)
    assert good.auto_outside.sum() <= 4 and good.cross_outside.sum() <= 6
    assert bad.auto_outside.sum() > 10 and bad.cross_outside.sum() > 10
    assert np.allclose(good.auto[0], 1.0)


def test_pem_refinement_lowers_the_simulation_error():
    from flexarm.ident.pem import refine_pem

    sys = random_discrete_system(n=3, m=1, p=1, seed=4)
    t, u, y = simulate_record(sys, N=1500, snr_db=20.0, seed=4)
    est = make_iodata(u, y, dt=sys.dt)
    sub = identify(est, order=3, horizon=4, focus="prediction")
    ref = refine_pem(sub, est)
    e_sub = np.sum((est.y - simulate(sub, est)) ** 2)
    e_ref = np.sum((est.y - simulate(ref, est)) ** 2)
    assert e_ref < e_sub and ref.method.endswith("+pem")
    assert np.max(np.abs(ref.poles)) < 1.0


def test_pole_uncertainty_matches_monte_carlo():
    """Asymptotic std of the output-error estimate's pole frequency within a factor 2 of
    the spread of the refined estimates over seeds (white output noise: OE is the ML)."""
    from flexarm.ident.pem import pole_uncertainty, refine_pem

    sc = control.ss([[0, 1], [-(2 * np.pi * 2.0) ** 2, -2 * 0.1 * 2 * np.pi * 2.0]], [[0], [1]],
                    [[40, 0]], 0)
    sd = control.c2d(sc, 0.02)
    freqs, stds = [], []
    for seed in range(8):
        rng = np.random.default_rng(seed)
        u = rng.standard_normal(1500)
        y = control.forced_response(sd, U=u).outputs
        y = y + 0.2 * y.std() * rng.standard_normal(y.size)
        data = make_iodata(u, y, dt=0.02)
        model = refine_pem(identify(data, order=2, horizon=8), data)
        unc = pole_uncertainty(model, data)
        top = max(unc, key=lambda d: d["pole"][1])
        freqs.append(top["frequency_hz"])
        stds.append(top["std_frequency_hz"])
    emp = np.std(freqs, ddof=1)
    assert 0.5 * emp < np.median(stds) < 2.0 * emp, (emp, np.median(stds))


def test_pem_and_uncertainty_use_every_experiment():
    """Two experiments in refine_pem / pole_uncertainty: one criterion with an initial
    state per record; the asymptotic std with both is about 1/sqrt(2) of one's."""
    from flexarm.ident.pem import pole_uncertainty, refine_pem

    sys = random_discrete_system(n=2, m=1, p=1, seed=4)
    recs = []
    for seed in (1, 2):
        _, u, y = simulate_record(sys, N=1500, snr_db=20.0, seed=seed)
        recs.append(make_iodata(u, y, dt=sys.dt))
    sub = identify(recs, order=2, horizon=6)
    ref = refine_pem(sub, recs)
    err = [np.sum((r.y - simulate(m, r)) ** 2) for m in (sub, ref) for r in recs]
    assert err[2] + err[3] < err[0] + err[1] and ref.method.endswith("+pem")
    one = pole_uncertainty(ref, recs[0])[0]["std_frequency_hz"]
    both = pole_uncertainty(ref, recs)[0]["std_frequency_hz"]
    assert 0.5 < both / one < 0.9, (one, both)


def test_input_delay():
    sys = random_discrete_system(n=2, m=1, p=1, seed=5)
    rng = np.random.default_rng(5)
    u = rng.standard_normal(3000)
    y = control.forced_response(sys, U=np.concatenate([np.zeros(3), u[:-3]])).outputs
    data = make_iodata(u, y, dt=sys.dt)
    model = identify(data, order=2, input_delay=3)
    assert list(model.input_delay) == [3]
    assert pole_errors(np.linalg.eigvals(sys.A), model.poles).max() < 1e-4
    assert compare(model, data).fit_percent[0] > 99.9
    assert model.to_statespace().nstates == 5  # the delay as three shift-register states
    with pytest.raises(FlexarmError, match="input delays"):
        model.to_continuous()
    with pytest.raises(FlexarmError, match="input_delay"):
        identify(data, order=2, input_delay=-1)


def test_several_experiments_merge():
    sys = random_discrete_system(n=4, m=2, p=2, seed=6)
    recs = []
    for seed in (1, 2, 3):
        t, u, y = simulate_record(sys, N=2000, snr_db=30.0, seed=seed)
        recs.append(make_iodata(u, y, dt=sys.dt))
    merged = identify(recs, order=4, horizon=8)
    singles = [identify(r, order=4, horizon=8) for r in recs]
    true = np.linalg.eigvals(sys.A)
    e_merged = pole_errors(true, merged.poles).max()
    assert e_merged < np.mean([pole_errors(true, s.poles).max() for s in singles])
    with pytest.raises(FlexarmError, match="same dt"):
        identify([recs[0], make_iodata(recs[1].u, recs[1].y, dt=0.5)], order=4)


def test_periodic_average_and_linear_detrend():
    rng = np.random.default_rng(0)
    period, k = 200, 8
    base = np.sin(2 * np.pi * np.arange(period) / 50)[:, None]
    y = np.tile(base, (k, 1)) + 0.1 * rng.standard_normal((period * k, 1))
    d = make_iodata(np.tile(base, (k, 1)), y, dt=0.01)
    avg = d.periodic_average(period)
    assert avg.n_samples == period
    assert np.std(avg.y - base) == pytest.approx(0.1 / np.sqrt(k), rel=0.2)
    t = np.arange(1000) * 0.01
    drift = make_iodata(rng.standard_normal(1000), 3.0 + 0.5 * t + np.sin(t), dt=0.01)
    lin = drift.detrend(kind="linear")
    slope = np.polyfit(lin.time, lin.y[:, 0], 1)[0]
    assert abs(slope) < 1e-10 and abs(lin.y.mean()) < 1e-10
    with pytest.raises(FlexarmError, match="two whole periods"):
        d.periodic_average(5000)


def test_export_mat_and_control(tmp_path):
    import scipy.io

    sys = random_discrete_system(n=3, m=2, p=2, seed=8)
    _, u, y = simulate_record(sys, N=2000, seed=8)
    model = identify(make_iodata(u, y, dt=sys.dt), order=3)
    path = export_mat(tmp_path / "m.mat", model)
    z = scipy.io.loadmat(path)
    for k in ("A", "B", "C", "D", "K"):
        assert np.allclose(z[k], getattr(model, k))
    assert z["Ts"].item() == pytest.approx(model.dt)
    ss = model.to_control(noise=True)
    assert ss.ninputs == 4 and ss.dt == pytest.approx(model.dt)


def test_d2c_falls_back_to_tustin():
    A = np.array([[-0.5, 0.0], [0.0, 0.8]])
    sd = control.ss(A, [[1.0], [1.0]], [[1.0, 1.0]], [[0.0]], 0.1)
    c = d2c(sd)
    assert c.d2c_method == "tustin"
    s = np.sort(np.linalg.eigvals(c.A).real)
    assert np.allclose(s, np.sort((2 / 0.1) * (np.diag(A) - 1) / (np.diag(A) + 1)))
    # same frequency response at the bilinear-warped frequency
    w = 3.0
    z = np.exp(1j * w * 0.1)
    sw = (2 / 0.1) * (z - 1) / (z + 1)
    Gd = (sd.C @ np.linalg.solve(z * np.eye(2) - sd.A, sd.B) + sd.D)[0, 0]
    Gc = (c.C @ np.linalg.solve(sw * np.eye(2) - c.A, c.B) + c.D)[0, 0]
    assert abs(Gd - Gc) < 1e-10
    with pytest.raises(FlexarmError, match="negative real axis"):
        d2c(sd, fallback=False)
    ok = d2c(control.ss([[0.9]], [[1.0]], [[1.0]], [[0.0]], 0.1))
    assert ok.d2c_method == "zoh"


def test_stabilise_reflects_and_keeps_stable_poles():
    A = np.diag([1.2, 0.5])
    As, changed = stabilise(A)
    assert changed and np.allclose(np.sort(np.linalg.eigvals(As).real), [0.5, 1 / 1.2])
    same, changed = stabilise(np.diag([0.9, 0.1]))
    assert not changed and np.allclose(same, np.diag([0.9, 0.1]))


def test_stabilised_estimate_is_reported():
    """Step 7 of identify on a raw A with a pole at 1.05: the reflection puts it at 1/1.05
    and the refit B, D then simulate a plant with those poles exactly; a model built by
    hand says it was not stabilised and that its raw radius is unknown."""
    from dataclasses import replace

    from flexarm.ident import refit_input_matrix

    m = IdentifiedModel(A=np.diag([1.05, 0.5]), B=np.ones((2, 1)), C=np.ones((1, 2)),
                        D=np.zeros((1, 1)), K=np.zeros((2, 1)), dt=1.0,
                        singular_values=np.ones(2), method="n4sid", order=2)
    assert not m.stabilised and np.isnan(m.raw_spectral_radius)
    As, changed = stabilise(m.A)
    assert changed
    plant = control.ss(np.diag([1 / 1.05, 0.5]), [[0.3], [-2.0]], [[1.0, 1.0]], [[0.0]], 1.0)
    u = np.random.default_rng(0).standard_normal(2000)
    data = make_iodata(u, control.forced_response(plant, U=u).outputs, dt=1.0)
    fixed = refit_input_matrix(replace(m, A=As), data, with_d=True)
    assert compare(fixed, data).fit_percent[0] > 99.9
    assert compare(m, data, "prediction").fit_percent[0] < 50.0
