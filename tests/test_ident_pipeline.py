"""Seed 000, section 5 on a linear surrogate of the arm: identify -> invert -> track.

Continuous 3x3 plant with five modes (0.8, 1.5, 3, 7, 12 Hz; relative degree 2 per output),
sampled at 0.01 s, excited by a seeded multisine (4 periods of 50 s; 3 to identify, 1 held
out), 40 dB output noise. CVA identification
of a 10-state model with D = 0, ZOH conversion to continuous time, closest minimum-phase
model, Silverman inverse, filtered inverse with a 50 Hz low-pass run at the 0.01 s loop.
The arm simulator will replace the surrogate in the end-to-end experiment.
"""

import control
import numpy as np
import pytest

from flexarm.ident import identify, make_iodata
from flexarm.ident.excitation import multisine
from flexarm.ident.validation import compare
from flexarm.inversion import closest_minimum_phase, filtered_inverse, silverman_inverse
from tests._inversion_systems import set_distance


def _plant(seed=0):
    rng = np.random.default_rng(seed)
    n = 10
    A = np.zeros((n, n))
    for k, (f, z) in enumerate(zip([0.8, 1.5, 3.0, 7.0, 12.0], [0.5, 0.3, 0.05, 0.05, 0.1])):
        w = 2 * np.pi * f
        A[2 * k, 2 * k + 1] = 1.0
        A[2 * k + 1, 2 * k] = -w * w
        A[2 * k + 1, 2 * k + 1] = -2 * z * w
    B = np.zeros((n, 3))
    B[1::2] = rng.standard_normal((5, 3)) * np.array([[1], [4], [30], [100], [200]])
    C = np.zeros((3, n))
    C[:, 0::2] = rng.standard_normal((3, 5))
    return control.ss(A, B, C, np.zeros((3, 3)))


@pytest.fixture(scope="module")
def identified():
    sc = _plant()
    dt = 0.01
    sd = control.c2d(sc, dt)
    t, u = multisine(200.0, dt, 3, amplitude=0.1, f_min=0.02, seed=1, period=50.0)
    y = control.forced_response(sd, T=t, U=u.T).outputs.T
    rng = np.random.default_rng(2)
    y = y + rng.standard_normal(y.shape) * y.std(axis=0) * 0.01
    est, val = make_iodata(u, y, dt=dt).detrend().split(0.25)
    model = identify(est, order=10, method="cva", include_d=False, horizon=30)
    return sc, sd, model, val


def test_identified_model_reproduces_the_plant(identified):
    sc, sd, model, val = identified
    assert model.order == 10 and np.all(model.D == 0)
    assert set_distance(model.poles, np.linalg.eigvals(sd.A)) < 0.01
    assert np.all(compare(model, val).fit_percent > 97.0)
    gc = model.to_continuous()
    ev_true = np.linalg.eigvals(sc.A)
    for lam in np.linalg.eigvals(gc.A):
        assert np.min(np.abs(ev_true - lam)) / abs(lam) < 0.02


def test_filtered_inverse_of_the_identified_model_tracks(identified):
    sc, sd, model, _ = identified
    gc = model.to_continuous()
    inv = silverman_inverse(gc)
    # the true transmission zeros (-4.32 +- 49.05j, -2.50 +- 5.11j) are recovered
    for z in (-4.32 + 49.05j, -2.50 + 5.11j):
        assert np.min(np.abs(inv.zeros - z)) < 0.5
    mp = closest_minimum_phase(gc)
    assert silverman_inverse(mp).minimum_phase
    fi = filtered_inverse(mp, cutoff_hz=50.0)
    stepper = fi.stepper(0.01)
    t = np.arange(0, 10, 0.01)
    r = np.column_stack([0.1 * np.sin(1.25 * t), 0.1 * (1 - np.cos(1.25 * t)),
                         0.05 * np.sin(2.5 * t)])
    u = np.array([stepper.step(rk) for rk in r])
    y = control.forced_response(sd, T=t, U=u.T).outputs.T
    err = np.abs(y - r)[200:].max(axis=0)
    assert np.all(err < 0.006), err  # ~2 mm measured (filter lag), amplitude 100 mm
