"""Analysis of logged runs: tip-circle metrics, spectra and resonance peaks, paper-style figures."""

from flexarm.analysis.circle_fit import circle_metrics, distance_to_circle, fit_circle
from flexarm.analysis.spectra import (
    amplitude_spectrum,
    dominant_resonance,
    find_resonances,
    peak_amplitude,
    peak_frequency,
    psd,
)

__all__ = [
    "amplitude_spectrum", "circle_metrics", "distance_to_circle", "dominant_resonance",
    "find_resonances", "fit_circle", "peak_amplitude", "peak_frequency", "psd",
]
