"""Tip-circle metrics, spectra and resonance detection, paper-style figures."""

import numpy as np
import pytest

from flexarm.analysis import (
    amplitude_spectrum,
    circle_metrics,
    dominant_resonance,
    find_resonances,
    fit_circle,
    peak_amplitude,
    peak_frequency,
    psd,
)
from flexarm.analysis.plots import figure_dsfb_tip, figure_ik, figure_strain_spectra
from flexarm.errors import FlexarmError
from flexarm.trajectory import CircleTrajectory


def test_fit_circle_recovers_shifted_shrunk_circle():
    c = CircleTrajectory()
    t = np.linspace(0, 2 * c.period, 1500)
    ideal = c.sample(t)[0]
    shift = np.array([0.004, 0.002, -0.006])
    P = c.centre + shift + 0.97 * (ideal - c.centre)
    P = P + np.random.default_rng(0).normal(scale=2e-4, size=P.shape)
    fit = fit_circle(P, centre_guess=c.centre, e1=c.e1, e2=c.e2)
    assert fit["radius"] == pytest.approx(0.97 * 0.15, abs=2e-5)
    assert np.allclose(fit["centre"][[0, 2]], (c.centre + shift)[[0, 2]], atol=2e-5)
    assert fit["offset"] == pytest.approx(shift @ c.normal, abs=2e-5)  # normal e1 x e2 = -e_y
    m = circle_metrics(P, c, t)
    assert m["radius_error_m"] == pytest.approx(0.0045, abs=3e-5)
    assert m["radius_error_signed_m"] < 0
    assert m["centre_deviation_m"] == pytest.approx(np.hypot(0.004, 0.006), abs=3e-5)
    assert m["max_error_m"] >= m["rms_error_m"] > 0
    assert m["sync_rms_error_m"] >= m["rms_error_m"]


def test_metrics_zero_for_ideal_and_errors_on_bad_input():
    c = CircleTrajectory()
    t = np.linspace(0, c.period, 500)
    m = circle_metrics(c.sample(t)[0], c, t)
    assert m["radius_error_m"] < 1e-9 and m["centre_deviation_m"] < 1e-9
    assert m["max_error_m"] < 1e-9 and m["sync_max_error_m"] < 1e-12
    with pytest.raises(FlexarmError, match="shape"):
        fit_circle(np.zeros((2, 3)))
    with pytest.raises(FlexarmError, match="NaN"):
        fit_circle(np.full((5, 3), np.nan))


def test_amplitude_spectrum_and_peaks():
    fs = 100.0
    t = np.arange(0, 20, 1 / fs)
    x = 2e-3 * np.sin(2 * np.pi * 3.1 * t) + 5e-4 * np.sin(2 * np.pi * 7.0 * t) + 0.1 * t
    x = x + np.random.default_rng(1).normal(scale=1e-5, size=t.size)
    f, A = amplitude_spectrum(x, fs)
    assert peak_amplitude(f, A, 3.0, 0.5) == pytest.approx(2e-3, rel=0.2)
    assert peak_amplitude(f, A, 7.0, 0.5) == pytest.approx(5e-4, rel=0.2)
    assert peak_frequency(f, A, 3.0, 0.5) == pytest.approx(3.1, abs=0.03)
    r = find_resonances(f, A, fmin=1.0)
    assert r[0] == pytest.approx(3.1, abs=0.06) and np.any(np.abs(r - 7.0) < 0.1)
    assert dominant_resonance(f, A, 5.0) == pytest.approx(7.0, abs=0.06)
    noise = np.random.default_rng(2).normal(scale=1e-4, size=t.size)
    fn, An = amplitude_spectrum(noise, fs)
    assert np.isnan(dominant_resonance(fn, An, 1.0))  # white noise: no resonance
    assert np.isfinite(dominant_resonance(fn, An, 1.0, min_snr=1.0))
    f2, P2 = psd(np.c_[x, x], fs)
    assert P2.shape == (f2.size, 2) and abs(f2[np.argmax(P2[:, 0] * (f2 > 1))] - 3.1) < 0.15
    with pytest.raises(FlexarmError, match="spectral line"):
        peak_amplitude(f, A, 80.0, 0.5)
    with pytest.raises(FlexarmError, match="short"):
        amplitude_spectrum(np.zeros(4), fs)


def test_figures_written(tmp_path):
    c = CircleTrajectory()
    t = np.arange(0, 10, 0.01)
    tip = c.sample(t)[0] + 1e-3 * np.sin(2 * np.pi * 3 * t)[:, None]
    figure_ik(tip, c, 100.0, path=tmp_path / "fig4.png")
    figure_strain_spectra({"P": np.c_[np.sin(t), np.cos(t)], "DSFB": np.c_[t, t]}, 100.0,
                          path=tmp_path / "fig7.png")
    figure_dsfb_tip({"P": tip, "DSFB": tip}, c, 100.0, path=tmp_path / "fig8.png")
    for n in ("fig4", "fig7", "fig8"):
        p = tmp_path / f"{n}.png"
        assert p.exists() and p.read_bytes()[:4] == b"\x89PNG"
