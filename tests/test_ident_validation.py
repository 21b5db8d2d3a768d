"""Validation (fit, VAF, simulation, prediction, plots) and excitation signals."""

import numpy as np
import pytest

from flexarm.errors import FlexarmError
from flexarm.ident import identify, make_iodata
from flexarm.ident.excitation import chirp, multisine, prbs
from flexarm.ident.validation import compare, fit_percent, plot_comparison, vaf_percent
from tests._ident_systems import random_discrete_system, simulate_record


def test_fit_and_vaf_definitions():
    y = np.column_stack([np.sin(np.arange(100)), np.cos(np.arange(100))])
    assert np.allclose(fit_percent(y, y), 100.0)
    assert np.allclose(fit_percent(y, np.zeros_like(y) + y.mean(axis=0)), 0.0)
    assert np.allclose(vaf_percent(y, 0.9 * y), 99.0)
    assert np.allclose(fit_percent(y, 0.9 * y), 90.0)


def test_held_out_fit_and_plot(tmp_path):
    sys = random_discrete_system(n=6, m=3, p=3, seed=3)
    t, u, y = simulate_record(sys, N=8000, snr_db=40.0, seed=3)
    est, val = make_iodata(u, y, dt=sys.dt).detrend().split(0.3)
    model = identify(est, order=6, method="cva")
    sim = compare(model, val, "simulation")
    pred = compare(model, val, "prediction")
    # 40 dB SNR: about 1 % noise -> fit ~ 99 %
    assert np.all(sim.fit_percent > 97.0) and np.all(sim.vaf_percent > 99.5)
    assert np.all(pred.fit_percent > 97.0)
    png = plot_comparison([sim, pred], tmp_path / "cmp.png", title="held out")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # a wrong model fits badly
    bad = identify(est, order=1, method="n4sid")
    assert np.all(compare(bad, val).fit_percent < 80.0)
    with pytest.raises(FlexarmError, match="kind"):
        compare(model, val, "nonsense")


@pytest.mark.parametrize("gen", [multisine, prbs, chirp])
def test_excitation_is_seeded_and_about_the_pose(gen):
    pose = np.array([0.1, -0.4, 0.8])
    t, u = gen(20.0, 0.01, 3, amplitude=0.05, operating_point=pose, seed=4)
    t2, u2 = gen(20.0, 0.01, 3, amplitude=0.05, operating_point=pose, seed=4)
    _, u3 = gen(20.0, 0.01, 3, amplitude=0.05, operating_point=pose, seed=5)
    assert u.shape == (2000, 3) and np.array_equal(u, u2) and not np.array_equal(u, u3)
    assert np.all(np.abs(u - pose) <= 0.05 + 1e-12)
    d = u - u.mean(axis=0)
    corr = np.corrcoef(d.T)
    assert np.abs(corr[np.triu_indices(3, 1)]).max() < 0.3
    assert np.linalg.matrix_rank(d) == 3


def test_multisine_schroeder_crest_factor_and_band():
    t, u = multisine(50.0, 0.01, 1, amplitude=1.0, f_min=0.5, f_max=5.0)
    spec = np.abs(np.fft.rfft(u[:, 0] - u[:, 0].mean()))
    f = np.fft.rfftfreq(u.shape[0], 0.01)
    inband = (f >= 0.5) & (f <= 5.0)
    assert spec[~inband].max() < 1e-6 * spec[inband].max()
    crest = np.abs(u).max() / np.sqrt(np.mean(u ** 2))
    assert crest < 2.0  # Schroeder phases: crest factor well below random phases' ~3-4


def test_multisine_periods_and_excitation():
    from flexarm.ident.lq import hankel_lq

    t, u = multisine(40.0, 0.01, 3, amplitude=0.1, f_min=0.05, period=10.0, seed=2)
    assert np.allclose(u[:1000], u[1000:2000])
    # whole periods: the input block Hankel matrix is well conditioned at horizon 20
    L = hankel_lq(u[:3000] - u[:3000].mean(0), u[:3000, :1], 20, algorithm="householder")
    s = np.linalg.svd(L[:120], compute_uv=False)
    assert s[0] / s[-1] < 10
    # a band ending far below Nyquist is weakly exciting: identify warns
    from flexarm.ident import identify, make_iodata

    _, ub = multisine(60.0, 0.01, 3, amplitude=0.1, f_min=0.05, f_max=25.0, seed=2)
    yb = np.cumsum(ub, axis=0) * 0.01
    with pytest.warns(UserWarning, match="weak excitation"):
        m = identify(make_iodata(ub, yb, dt=0.01), order=3, horizon=10)
    assert m.input_condition > 1e6


def test_excitation_errors():
    with pytest.raises(FlexarmError, match="Nyquist"):
        multisine(10.0, 0.01, 3, f_max=80.0)
    with pytest.raises(FlexarmError, match="amplitude"):
        prbs(10.0, 0.01, 3, amplitude=-1)
    with pytest.raises(FlexarmError, match="operating_point"):
        chirp(10.0, 0.01, 3, operating_point=[0, 0])


def test_simulation_focus_recovers_b_of_a_truncated_model():
    """focus='simulation' keeps A, C and refits B for the least simulation error: on an
    exact-order noise-free record it returns the true input matrix (in the model's
    coordinates), and on a record of a higher-order plant it lowers the simulation error."""
    import control

    rng = np.random.default_rng(3)
    A = np.array([[0, 1, 0, 0], [-40, -4, 2, 0], [0, 0, 0, 1], [3, 0, -90, -6.0]])
    B = np.array([[0, 0], [40, 0], [0, 0], [0, 90.0]])
    C = np.array([[1, 0, 0, 0], [0, 0, 1, 0.0]])
    plant = control.c2d(control.ss(A, B, C, 0), 0.01)
    u = rng.standard_normal((3000, 2))
    y = control.forced_response(plant, U=u.T).outputs.T
    data = make_iodata(u, y, dt=0.01)
    sub = identify(data, order=4, method="n4sid", include_d=False, horizon=20,
                   focus="prediction")
    sim = identify(data, order=4, method="n4sid", include_d=False, horizon=20,
                   focus="simulation")
    np.testing.assert_allclose(sim.A, sub.A)
    assert compare(sim, data).fit_percent.min() >= compare(sub, data).fit_percent.min() - 1e-9
    assert compare(sim, data).fit_percent.min() > 99.9
    low_sub = identify(data, order=2, method="n4sid", include_d=False, horizon=20,
                       focus="prediction")
    low_sim = identify(data, order=2, method="n4sid", include_d=False, horizon=20,
                       focus="simulation")
    assert compare(low_sim, data).fit_percent.mean() > compare(low_sub, data).fit_percent.mean()
    with pytest.raises(FlexarmError, match="focus"):
        identify(data, order=2, focus="best")
