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
