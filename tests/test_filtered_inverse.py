"""Filtered inverse: G H = F in frequency response, stable poles, time-domain use."""

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flexarm.errors import FlexarmError
from flexarm.inversion import filtered_inverse, lowpass_filter, silverman_inverse
from tests._inversion_systems import freqresp, set_distance, system_with_zeros

FAST = settings(max_examples=15, derandomize=True, deadline=None, database=None)
W = np.geomspace(0.01, 100.0, 50)
ZEROS = [-1.0, -2 + 3j, -2 - 3j, -0.5]


def _gh_minus_f(g, fi, pts):
    worst = 0.0
    for s in pts:
        F = freqresp(fi.filter, s)
        worst = max(worst, np.abs(freqresp(g, s) @ freqresp(fi.system, s) - F).max())
    return worst


@FAST
@given(seed=st.integers(0, 10_000), rel=st.lists(st.integers(1, 3), min_size=2, max_size=3),
       extra=st.integers(0, 1), kind=st.sampled_from(["butterworth", "binomial", "bessel"]))
def test_model_times_filtered_inverse_is_the_filter(seed, rel, extra, kind):
    g = system_with_zeros(rel, ZEROS, seed=seed, spread=0.3, stable=True)
    order = max(rel) + extra
    fi = filtered_inverse(g, cutoff_hz=50.0, order=order, kind=kind)
    assert fi.order == (order,) * len(rel)
    assert _gh_minus_f(g, fi, 1j * W) < 1e-6
    # proper, and stable: filter poles, chain poles at -2 pi 50 and the zeros of G
    poles = fi.poles
    assert np.all(poles.real < 0)
    for z in ZEROS:
        assert np.min(np.abs(poles - z)) < 1e-6
    # the filter itself: unit DC gain, -3 dB at the cutoff for Butterworth
    F = freqresp(fi.filter, 0.0)
    assert np.allclose(F, np.eye(len(rel)))
    if kind == "butterworth":
        mag = abs(freqresp(fi.filter, 2j * np.pi * 50.0)[0, 0])
        assert mag == pytest.approx(1 / np.sqrt(2), rel=1e-9)


def test_high_frequency_gain_is_attenuated():
    g = system_with_zeros([1, 2, 3], ZEROS, seed=1, spread=0.2, stable=True)
    fi = filtered_inverse(g, cutoff_hz=50.0)
    inv = silverman_inverse(g).to_statespace()
    w_hi = 2 * np.pi * 2000.0
    s = 1j * w_hi
    raw = freqresp(inv, s) @ np.diag([s ** r for r in (1, 2, 3)])  # pure inverse G^-1(s)
    assert np.linalg.norm(freqresp(fi.system, s), 2) < 1e-2 * np.linalg.norm(raw, 2)


def test_discrete_model():
    g = system_with_zeros([1, 2, 3], [0.5, 0.2 + 0.3j, 0.2 - 0.3j, -0.4], seed=1, dt=0.001,
                          spread=0.05, stable=True)
    fi = filtered_inverse(g, cutoff_hz=50.0, order=3)
    assert fi.dt == 0.001
    pts = np.exp(1j * W * 0.001)
    assert _gh_minus_f(g, fi, pts) < 1e-9
    assert np.all(np.abs(fi.poles) < 1)
    t = np.arange(3000) * 0.001
    r = np.column_stack([np.sin(2 * t), np.cos(3 * t) - 1, t ** 2])
    u = fi.simulate(t, r)
    y = control.forced_response(g, T=t, U=u.T).outputs.T
    yf = control.forced_response(fi.filter, T=t, U=r.T).outputs.T
    assert np.abs(y - yf).max() < 1e-9 * np.abs(yf).max()


def test_time_domain_tracking_and_loop_stepper():
    g = system_with_zeros([1, 2, 3], ZEROS, seed=2, spread=0.2, stable=True)
    fi = filtered_inverse(g, cutoff_hz=5.0)
    t = np.arange(4001) * 0.001
    r = np.column_stack([np.sin(2 * t), 1 - np.cos(3 * t), np.sin(t) ** 2])
    u = fi.simulate(t, r)
    y = control.forced_response(g, T=t, U=u.T).outputs.T
    yf = control.forced_response(fi.filter, T=t, U=r.T).outputs.T
    assert np.abs(y - yf).max() < 1e-4 * np.abs(yf).max()
    # at a 5 Hz cutoff the filter lags r by its group delay ~ 2/wc = 0.064 s (3 rad/s: 0.19)
    assert np.abs(yf - r)[2000:].max() < 0.25
    # 0.01 s loop: the exact FOH discretisation reproduces lsim of the same samples
    # (both interpolate r linearly between the 0.01 s samples)
    stepper = fi.stepper(0.01)
    stepper.reset()
    uk = np.array([stepper.step(rk) for rk in r[::10]])
    uc = fi.simulate(t[::10], r[::10])
    assert np.abs(uk - uc).max() < 1e-8 * np.abs(uc).max()
    assert np.abs(uk - u[::10]).max() < 0.01 * np.abs(u).max()
    assert fi.discretize(0.01).dt == 0.01


def test_fifty_hz_filter_at_a_hundred_hz_loop_is_stable():
    g = system_with_zeros([1, 1, 2], ZEROS, seed=5, spread=0.2, stable=True)
    fi = filtered_inverse(g, cutoff_hz=50.0)
    d = fi.discretize(0.01)
    assert np.all(np.abs(np.linalg.eigvals(d.A)) < 1)


def test_errors():
    g = system_with_zeros([1, 2], [-1.0, -2.0], seed=1, stable=True, spread=0.2)
    with pytest.raises(FlexarmError, match="below its relative degree"):
        filtered_inverse(g, order=1)
    with pytest.raises(FlexarmError, match="cutoff_hz"):
        filtered_inverse(g, cutoff_hz=-1)
    with pytest.raises(FlexarmError, match="kind"):
        filtered_inverse(g, kind="chebyshev")
    nmp = system_with_zeros([1, 2], [1.0, -2.0], seed=1, spread=0.2)
    with pytest.raises(FlexarmError, match="non-minimum-phase"):
        filtered_inverse(nmp)
    fi = filtered_inverse(nmp, allow_unstable=True)
    assert np.any(fi.poles.real > 0)
    gd = system_with_zeros([1, 1], [0.5, 0.2], seed=1, dt=0.01, stable=True, spread=0.05)
    with pytest.raises(FlexarmError, match="Nyquist"):
        filtered_inverse(gd, cutoff_hz=60.0)
    with pytest.raises(FlexarmError, match="reference must be"):
        filtered_inverse(g).simulate(np.arange(10) * 0.01, np.zeros((10, 3)))


def test_lowpass_filter_states_are_derivatives():
    f = lowpass_filter(3, 10.0)
    A = np.asarray(f.A)
    wc = 2 * np.pi * 10.0
    assert np.allclose(A[0], [0, wc, 0]) and np.allclose(A[1], [0, 0, wc])
    assert control.dcgain(f) == pytest.approx(1.0)
    assert set_distance(np.linalg.eigvals(A),
                        2 * np.pi * 10 * np.exp(1j * np.pi * np.array([2 / 3, 1, 4 / 3]))) < 1e-8


def test_simulate_from_the_steady_state_has_no_start_transient():
    """``x0="steady"``: a reference resting at r0 gives u = H(0) r0 from the first sample;
    from rest (x0=None) the same reference starts with the filter's transient."""
    g = system_with_zeros([1, 2], ZEROS, seed=2, spread=0.2, stable=True)
    fi = filtered_inverse(g, cutoff_hz=20.0)
    t = np.arange(200) * 1e-3
    r = np.tile([0.3, -0.2], (t.size, 1))
    u = fi.simulate(t, r, x0="steady")
    dc = np.real(freqresp(fi.system, 0.0)) @ r[0]
    assert u == pytest.approx(np.tile(dc, (t.size, 1)), abs=1e-9)
    assert np.abs(fi.simulate(t, r)[0] - dc).max() > 1e-3
    with pytest.raises(FlexarmError, match="x0"):
        fi.simulate(t, r, x0="warm")
