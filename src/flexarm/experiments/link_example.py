"""The lecture's single-link numerical example as an experiment (lecture seed,
"A numerical example", "Mode shapes", "Pole-zero patterns", "Control-oriented remarks")."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flexarm.experiments.config import RunConfig, config_record
from flexarm.experiments.result import ExperimentResult, Finding, output_dir
from flexarm.link import (
    LinkParameters,
    interlacing,
    link_modes,
    transfer_zeros,
    zero_crossings,
)

#: The lecture's printed values for J0 = 0.002, ℓ = 1, ρ = 0.5, EI = 1, five modes.
LECTURE_OMEGA2 = (421.585, 3122.603, 10273.194, 31562.286, 82049.350)
LECTURE_DPHI0 = (7.8259, 14.6803, 12.1284, 6.4761, 3.7648)
LECTURE_PHIL = (-2.6954, 2.3268, -2.4970, 2.7380, -2.7982)
LECTURE_F_HZ = (3.2678, 8.8936, 16.1314, 28.2751)
SOURCE = "lecture, 'A numerical example'"


@dataclass(frozen=True)
class LinkConfig(RunConfig):
    """The single-link example: the lecture's link (J0 = 0.002, l = 1, rho = 0.5, EI = 1,
    five modes). Deterministic and fast: ``seed`` and ``quick`` are recorded, unused."""


def run(config: LinkConfig | None = None, out: str | Path | None = None) -> ExperimentResult:
    """Reproduce the single-link example; figures into ``out`` when given."""
    config = LinkConfig() if config is None else config
    p = LinkParameters(length=1.0, rho=0.5, EI=1.0, J0=0.002)
    m = link_modes(p, 5)
    om2_diff = m.omega**2 - np.array(LECTURE_OMEGA2)  # the lecture truncates Ω²
    om2_err = float(np.max(np.abs(om2_diff)))
    dphi_err = float(np.max(np.abs(m.dphi0 - LECTURE_DPHI0)))
    phil_err = float(np.max(np.abs(m.phiL - LECTURE_PHIL)))
    f_trunc = np.floor(m.freq_hz[:4] * 1e4) / 1e4
    zc = transfer_zeros(m, "clamped")
    zt = transfer_zeros(m, "tip")
    crossings = zero_crossings(m)
    interlaced, zc_mag, poles = interlacing(m)
    metrics = {
        "omega2": m.omega**2,
        "dphi0": m.dphi0,
        "phiL": m.phiL,
        "freq_hz": m.freq_hz,
        "omega2_max_abs_error": om2_err,
        "dphi0_max_abs_error": dphi_err,
        "phiL_max_abs_error": phil_err,
        "clamped_zeros_on_imaginary_axis": bool(np.all(np.abs(zc.real) < 1e-6 * np.abs(zc))),
        "clamped_zeros_interlace_poles": interlaced,
        "tip_zeros_in_rhp": int(np.sum(zt.real > 1e-6)),
        "zero_crossings_m": crossings,
        "config": config_record(config),
    }
    findings = [
        Finding.check(
            "Ω² = diag{421.585, 3122.603, 10273.194, 31562.286, 82049.350}",
            f"max |Δ| = {om2_err:.1e} (printed digits truncated)",
            bool(np.all((om2_diff >= 0) & (om2_diff < 1e-3))),
            SOURCE,
        ),
        Finding.check(
            "Φ' = [7.8259, 14.6803, 12.1284, 6.4761, 3.7648]",
            f"max |Δ| = {dphi_err:.1e}",
            dphi_err <= 5e-5,
            SOURCE,
        ),
        Finding.check(
            "Φ_ℓ = [−2.6954, 2.3268, −2.4970, 2.7380, −2.7982] (alternating signs)",
            f"max |Δ| = {phil_err:.1e}",
            phil_err <= 5e-5,
            SOURCE,
        ),
        Finding.check(
            "f = 3.2678, 8.8936, 16.1314, 28.2751 Hz",
            ", ".join(f"{f:.4f}" for f in m.freq_hz[:4]) + " Hz",
            bool(
                abs(f_trunc[0] - 3.2678) < 1e-9
                and np.all(np.abs(m.freq_hz[1:4] - LECTURE_F_HZ[1:]) <= 5e-5)
            ),
            "lecture, 'Mode shapes'",
        ),
        Finding.check(
            "P_c zeros interlace with poles on the imaginary axis",
            f"{zc.size // 2} zero pairs, "
            f"{'all' if metrics['clamped_zeros_on_imaginary_axis'] else 'not all'} imaginary, "
            f"|z| = {', '.join(f'{v:.1f}' for v in zc_mag)} before ω = "
            f"{', '.join(f'{v:.1f}' for v in poles)} rad/s: "
            f"{'interlaced' if interlaced else 'not interlaced'}",
            [metrics["clamped_zeros_on_imaginary_axis"], interlaced],
            "lecture, 'Control-oriented remarks'",
        ),
        Finding.check(
            "P_t has zeros in the right half-plane (non-minimum phase)",
            f"{metrics['tip_zeros_in_rhp']} RHP zeros",
            metrics["tip_zeros_in_rhp"] > 0,
            "lecture, 'Control-oriented remarks'",
        ),
    ]
    figures = {}
    d = output_dir(out)
    if d is not None:
        from flexarm.link.plots import plot_all

        figures = plot_all(m, d)
    return ExperimentResult("link", metrics, figures, findings)
