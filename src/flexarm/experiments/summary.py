"""The standard per-controller summary the report's side-by-side table reads.

Every experiment that runs a controller on the paper's circle puts, under
``metrics["controllers"][label]``, the dict :func:`controller_summary` returns.
"""

from __future__ import annotations

#: Keys of one controller's summary (SI units: m, rad/s).
SUMMARY_KEYS = ("radius_error_m", "centre_deviation_m", "rms_error_m", "max_error_m",
                "peak_3hz", "peak_7hz", "peak_joint_velocity_rad_s")


def controller_summary(m: dict) -> dict:
    """Summary of one circle run from :func:`flexarm.experiments.circle_setup.analyse` metrics.

    ``peak_3hz`` / ``peak_7hz``: the largest, over x, y and z, of the tip-position
    amplitude-spectrum peak near 3 Hz / 7 Hz [m] (motion-capture data, after settling).
    """
    return {
        "radius_error_m": m["radius_error_m"],
        "centre_deviation_m": m["centre_deviation_m"],
        "rms_error_m": m["rms_error_m"],
        "max_error_m": m["max_error_m"],
        "peak_3hz": max(m["tip_peak_3hz_m"].values()),
        "peak_7hz": max(m["tip_peak_7hz_m"].values()),
        "peak_joint_velocity_rad_s": m["peak_joint_velocity_rad_s"],
    }
