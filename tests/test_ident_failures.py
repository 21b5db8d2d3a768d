"""Synthetic cases of the failures the defaults must survive: a lightly damped structure,
noise-free periodic excitation, a band-limited input."""

import control
import numpy as np
import pytest
import scipy.signal

from flexarm.ident import identify, make_iodata
from flexarm.ident.spectral import model_frf, welch_frf
from flexarm.ident.validation import compare

FREQS = (1.0, 3.0, 7.0, 12.0, 20.0)  # Hz
ZETAS = (0.005, 0.01, 0.02, 0.01, 0.005)
DT = 0.01


def _structure(seed=0, m=2, p=2):
    """Modal model: five modes 1-20 Hz, damping 0.5-2 %, random modal participation."""
    rng = np.random.default_rng(seed)
    n = 2 * len(FREQS)
    A = np.zeros((n, n))
    for k, (f, z) in enumerate(zip(FREQS, ZETAS)):
        w = 2 * np.pi * f
        A[2 * k:2 * k + 2, 2 * k:2 * k + 2] = [[0, 1], [-w * w, -2 * z * w]]
    B = np.zeros((n, m))
    B[1::2] = rng.standard_normal((len(FREQS), m)) * 10
    C = np.zeros((p, n))
    C[:, 0::2] = rng.standard_normal((p, len(FREQS))) * 10
    return control.c2d(control.ss(A, B, C, np.zeros((p, m))), DT)


def _simulate(sys, u):
    return control.forced_response(sys, U=u.T).outputs.T


@pytest.mark.parametrize("seed", range(5))
def test_lightly_damped_structure_is_stable_and_accurate(seed):
    sys = _structure(seed)
    rng = np.random.default_rng(100 + seed)
    u = rng.standard_normal((6000, 2))
    y = _simulate(sys, u)
    y = y + 0.01 * y.std(axis=0) * rng.standard_normal(y.shape)
    est, val = make_iodata(u, y, dt=DT).split(0.3)
    model = identify(est, order=10)
    assert np.max(np.abs(model.poles)) < 1.0
    f = np.sort(np.abs(np.angle(model.poles[model.poles.imag > 0])) / (2 * np.pi * DT))
    assert np.allclose(f, FREQS, rtol=0.01), f
    assert np.all(compare(model, val).vaf_percent > 99.0)


def test_noise_free_periodic_excitation_cva_and_n4sid():
    """Noise-free data of a periodic multisine: the regularised CVA weighting is defined
    and every method returns the true poles, stable."""
    from flexarm.ident.excitation import multisine

    sys = _structure(1)
    _, u = multisine(40.0, DT, 2, amplitude=1.0, f_min=0.1, period=10.0, seed=3)
    y = _simulate(sys, u)
    data = make_iodata(u, y, dt=DT).detrend()
    true = np.sort_complex(np.linalg.eigvals(sys.A))
    for method in ("cva", "n4sid", "moesp"):
        model = identify(data, order=10, method=method)
        assert np.max(np.abs(model.poles)) < 1.0
        err = max(np.min(np.abs(model.poles - z)) for z in true)
        assert err < 1e-4, (method, err)


def test_band_limited_input_in_band_response():
    """Input low-passed at 5 Hz (sampling 100 Hz): the default model (order 6: the modes at
    1, 3 and 7 Hz) matches the plant's frequency response in the excited band within a few
    per cent; the subspace B, D (focus prediction) are off by orders of magnitude."""
    sys = _structure(2)
    rng = np.random.default_rng(7)
    b, a = scipy.signal.butter(6, 5.0, fs=1.0 / DT)
    u = scipy.signal.lfilter(b, a, rng.standard_normal((20000, 2)), axis=0)
    y = _simulate(sys, u)
    y = y + 0.01 * y.std(axis=0) * rng.standard_normal(y.shape)
    data = make_iodata(u, y, dt=DT)
    with pytest.warns(UserWarning, match="weak excitation"):
        model = identify(data, order=6, horizon=10)
        pred = identify(data, order=6, horizon=10, focus="prediction")
    f = np.linspace(0.5, 4.0, 30)
    z = np.exp(2j * np.pi * f * DT)
    T = np.stack([sys.C @ np.linalg.solve(zk * np.eye(10) - sys.A, sys.B) for zk in z])

    def rel(m):
        G = model_frf(m, f)
        return np.linalg.norm(G - T, axis=(1, 2)) / np.linalg.norm(T, axis=(1, 2))

    assert np.median(rel(model)) < 0.05, rel(model)
    assert np.median(rel(pred)) > 10 * np.median(rel(model))
    # the Welch estimate agrees with the plant in the band as well (non-parametric check)
    fw, Gw = welch_frf(data, nperseg=1024)
    band = (fw > 0.5) & (fw < 4.0)
    zw = np.exp(2j * np.pi * fw[band] * DT)
    Tw = np.stack([sys.C @ np.linalg.solve(zk * np.eye(10) - sys.A, sys.B) for zk in zw])
    relw = np.linalg.norm(Gw[band] - Tw, axis=(1, 2)) / np.linalg.norm(Tw, axis=(1, 2))
    assert np.median(relw) < 0.1, relw
