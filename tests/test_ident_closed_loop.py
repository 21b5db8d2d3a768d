"""Closed loop: a P-controlled plant with coloured output noise. The open-loop weightings
stay biased as N grows; PBSID-opt's error falls (consistent under feedback)."""

import numpy as np
import pytest

from flexarm.ident import identify, make_iodata

A1, A2, KP = -1.6, 0.73, 0.3  # plant poles 0.8 +- 0.3j; closed loop |z| = 0.94


def _record(N, seed):
    """y = (q^-1 + 0.5 q^-2) / (1 + a1 q^-1 + a2 q^-2) u + v, v = e / (1 - 0.9 q^-1),
    u = r - kp y (P control of the measured output), r and e white."""
    rng = np.random.default_rng(seed)
    r, e = rng.standard_normal(N), 0.5 * rng.standard_normal(N)
    y, u, v = np.zeros(N), np.zeros(N), np.zeros(N)
    for k in range(N):
        v[k] = (0.9 * v[k - 1] if k else 0.0) + e[k]
        if k >= 2:
            y[k] = -A1 * y[k - 1] - A2 * y[k - 2] + u[k - 1] + 0.5 * u[k - 2]
        u[k] = r[k] - KP * (y[k] + v[k])
    return make_iodata(u, y + v, dt=1.0)


def _pole_error(model):
    true = np.roots([1.0, A1, A2])
    return max(np.min(np.abs(model.poles - t)) for t in true)


@pytest.fixture(scope="module")
def errors():
    out = {}
    for N in (5000, 40000):
        for method in ("moesp", "n4sid", "cva", "pbsid"):
            out[N, method] = np.mean([
                _pole_error(identify(_record(N, s), order=3, method=method, horizon=15,
                                     focus="prediction")) for s in (0, 1)])
    return out


def test_pbsid_error_falls_with_n(errors):
    assert errors[40000, "pbsid"] < 0.6 * errors[5000, "pbsid"], errors


@pytest.mark.parametrize("method", ["moesp", "n4sid", "cva"])
def test_open_loop_methods_stay_biased(errors, method):
    assert errors[40000, method] > 0.6 * errors[5000, method], errors
    assert errors[40000, "pbsid"] < 0.4 * errors[40000, method], errors


def _frf_error(model):
    """Largest error of the plant's frequency response over 0-Nyquist, relative to its
    peak (the closed-loop bias of B, D shows here, not in the poles)."""
    from flexarm.ident.spectral import model_frf

    f = np.linspace(0.005, 0.495, 100)
    z = np.exp(2j * np.pi * f)
    true = (z ** -1 + 0.5 * z ** -2) / (1 + A1 * z ** -1 + A2 * z ** -2)
    return np.max(np.abs(model_frf(model, f)[:, 0, 0] - true)) / np.max(np.abs(true))


@pytest.fixture(scope="module")
def frf_errors():
    """Default focus (pbsid: its own B, D; moesp: the simulation-error refit), D = 0: the
    P controller acts on the same sample's output, so D is not identifiable."""
    return {(N, method): np.mean([
        _frf_error(identify(_record(N, s), order=3, method=method, horizon=15,
                            include_d=False)) for s in (0, 1)])
        for N in (5000, 40000) for method in ("pbsid", "moesp")}


def test_pbsid_default_frequency_response_error_falls_with_n(frf_errors):
    e = frf_errors
    assert e[40000, "pbsid"] < 0.6 * e[5000, "pbsid"], e
    assert e[40000, "moesp"] > 0.6 * e[5000, "moesp"], e
    assert e[40000, "pbsid"] < 0.1 * e[40000, "moesp"], e


def test_simulation_refit_brings_the_closed_loop_bias_back():
    """The output-error refit of B, D on closed-loop data with coloured noise is biased:
    why pbsid's default focus is prediction."""
    from flexarm.ident.estimate import default_focus

    assert default_focus("pbsid") == "prediction" and default_focus("moesp") == "simulation"
    rec = _record(40000, 0)
    own = identify(rec, order=3, method="pbsid", horizon=15, include_d=False)
    refit = identify(rec, order=3, method="pbsid", horizon=15, include_d=False,
                     focus="simulation")
    assert _frf_error(refit) > 5 * _frf_error(own), (_frf_error(refit), _frf_error(own))
