"""Fig. 13 with both treatments of the unstable zeros, side by side.

The paper (section 5) settled on a minimum-phase model ("a minimum phase model that does
not have unstable zeros was settled upon to evade the complexity that comes with
inverting a non-minimum phase model") and neglected the one inverse pole near the origin
with a positive real part. Our identified models have unstable zeros (the inverse's
unstable poles) of several Hz and more (the finding lists them), not near the origin, so
they cannot be neglected; the paper's treatment is the closest
minimum-phase model (``nmp="mirror"``: unstable zeros mirrored, same poles, DC gain and
gain on the imaginary axis), ours the exact inverse run non-causally (``nmp="stable"``).
Experiment 3 computes both (:class:`~flexarm.experiments.inverse.ModelInverse`:
``sim_error_max_m`` of its ``nmp`` and ``other_sim_error_max_m`` of the other); this
module reports them as one metric and one finding each, checked by the same 5 mm of
Fig. 13.
"""

from __future__ import annotations

import numpy as np

from flexarm.experiments.findings import Finding

TREATMENTS = {
    "mirror": "the paper's treatment of the unstable zeros (closest minimum-phase model)",
    "stable": "the exact inverse run non-causally (our treatment)",
}
"""What each ``nmp`` treatment is, in a finding's words."""
MODEL_NAMES = {"paper": "paper's model", "deviation": "deviation model"}


def _unstable_zero_hz(zeros) -> list[float]:
    z = np.array([complex(a, b) for a, b in zeros])
    return sorted(float(v) for v in np.abs(z[z.real > 0]) / (2 * np.pi))


def treatments(m: dict) -> dict:
    """``{model: {nmp: max |error| of identified model + filtered inverse on the circle
    [m]}, ..., "unstable_zeros_hz": [...]}`` from experiment 3's metrics ``m`` (both
    treatments; Fig. 13), plus ``"paper_treatment": "mirror"``."""
    out: dict = {"paper_treatment": "mirror", "main": m["nmp"]}
    for kind in MODEL_NAMES:
        mm = m["models"][kind]
        other = mm["sim_error_other_nmp"]
        out[kind] = {m["nmp"]: mm["sim_error_max_m"], other["nmp"]: other["sim_error_max_m"],
                     "unstable_zeros_hz": _unstable_zero_hz(mm["zeros"])}
    return out


def findings_fig13(m: dict, limit: float) -> list[Finding]:
    """Fig. 13's claim (identified model + filtered inverse within ``limit`` [m] of the
    circle) for the treatment that experiment 3's main run does not use (``m["nmp"]``
    is the other), one finding per model; needs ``m["fig13_treatments"]``
    (:func:`treatments`)."""
    t = m["fig13_treatments"]
    other = "mirror" if m["nmp"] == "stable" else "stable"
    out = []
    for kind, name in MODEL_NAMES.items():
        e = float(t[kind][other])
        zs = t[kind]["unstable_zeros_hz"]
        ok = bool(np.isfinite(e) and e <= limit)
        zs_text = f"{len(zs)} unstable zeros (" + ", ".join(f"{v:.1f}" for v in zs) + " Hz)"
        reason = "" if ok else (
            f"the model has {zs_text}; mirrored, they keep the gain but add the all-pass "
            "lag that moves the tip off the circle" if other == "mirror" else
            f"the model has {zs_text}; their exact inverse, run non-causally, misses the "
            "circle")
        out.append(Finding.check(
            f"Fig. 13 with {TREATMENTS[other]}: filtered inverse + identified model ({name}) "
            f"within {limit * 1e3:.0f} mm of the circle",
            f"max {e * 1e3:.2f} mm ({TREATMENTS[m['nmp']].split(' (')[0]}: "
            f"{t[kind][m['nmp']] * 1e3:.2f} mm)", ok, "paper, section 5, Figs. 9 and 13",
            key=f"fig13 {other} {kind}", value=e, unit="mm", reason=reason))
    return out
