"""Gain against speed: which DSFB gain suits which circle speed (paper, end of section 4).

"The feedback gain was again set to 0.4. However, if the tip speed changed, the gain value
should be adjusted accordingly." This harness runs the paper's circle at several angular
rates and strain gains K_S from 0 up to the stability limit of the linearised sampled loop
(:func:`flexarm.control.dsfb_stability.dsfb_stability_limit` over poses of the circle),
each (speed, K_S) point a task of the sweep engine (:func:`flexarm.sweep.run_sweep` with a
:class:`~flexarm.sweep.CallableEvaluator`), and per speed returns the K_S that minimises
the 3 Hz tip peak and the one that minimises the RMS path error (:func:`best_gains`).

Per point: DSFB on joints 2 and 3 with the steady strain removed (the scheme the quote
follows; ``compensate=False``: the raw DSFB), the circle run for whole revolutions lasting
at least :data:`MIN_WINDOW_S` after the hold (so that the spectra of all speeds have a
resolution of 0.2 Hz or finer), the same sensor noise sequence at every point (common
random numbers), metrics from :meth:`flexarm.analysis.circle_run.CircleMetrics.summary`:
``peak_3hz`` (largest motion-capture tip amplitude-spectrum value within 3 +- 1 Hz over x,
y, z) and ``rms_error_m`` (RMS distance to the ideal circle).

References
----------
Paper (Maeno et al.), section 4 (K_S = 0.4 on joints 2 and 3; the quote above).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path

import numpy as np

from flexarm.errors import FlexarmError

SPEEDS_RAD_S = (0.6, 1.0, 1.25, 1.8, 2.5)
"""Circle angular rates of the full sweep [rad/s] (the paper's 1.25 among them)."""
SPEEDS_QUICK_RAD_S = (0.6, 1.25, 2.5)
"""... and of the quick sweep."""
N_GAINS, N_GAINS_QUICK = 8, 4
"""K_S values per speed: ``np.linspace(0, limit, n, endpoint=False)``."""
MIN_WINDOW_S = 5.0
"""Shortest analysed record after the hold [s] (whole revolutions of at least this)."""
MOVE_STEPS = 2
"""The best gain "moves with speed" when its range over the speeds spans at least this
many steps of the K_S grid (one step can be a flat minimum)."""
EVALUATOR_NAME = "flexarm.experiments.gain_speed.evaluate_point/v1"


def gain_grid(ks_limit: float, n: int) -> np.ndarray:
    """``n`` gains evenly spaced from 0 (included) to ``ks_limit`` (excluded)."""
    if not (math.isfinite(ks_limit) and ks_limit > 0):
        raise FlexarmError(f"the stability limit must be a positive number, got {ks_limit!r}")
    if n < 2:
        raise FlexarmError(f"the gain grid needs at least 2 values, got {n}")
    return np.linspace(0.0, ks_limit, int(n), endpoint=False)


def revolutions_for(omega: float, min_window: float = MIN_WINDOW_S) -> int:
    """Whole revolutions at ``omega`` [rad/s] lasting at least ``min_window`` [s]."""
    return max(1, math.ceil(min_window * abs(omega) / (2 * math.pi) - 1e-9))


def circle_at_speed(setup, omega: float, min_window: float = MIN_WINDOW_S):
    """The circle set-up (:class:`~flexarm.experiments.circle_setup.CircleSetup`) with the
    same circle traced at ``omega`` [rad/s], for :func:`revolutions_for` revolutions after
    the hold."""
    from flexarm.trajectory import CircleTrajectory, DelayedTrajectory

    c = setup.circle
    circle = CircleTrajectory(radius=c.radius, centre=c.centre, omega=float(omega),
                              plane=c.plane, phase0=c.phase0, ramp_time=c.ramp_time)
    ref = DelayedTrajectory(setup.ik_reference(circle), setup.settle)
    duration = setup.settle + revolutions_for(omega, min_window) * circle.period
    return replace(setup.with_reference(ref, duration), circle=circle)


def circle_poses(setup, n: int = 8) -> np.ndarray:
    """Joint angles (n, N) [rad] of the rigid IK at ``n`` evenly spaced points of the
    set-up's circle (where the stability limit is checked)."""
    c = setup.circle
    a = c.phase0 + np.linspace(0.0, 2 * np.pi, int(n), endpoint=False)
    pts = c.centre + c.radius * (np.cos(a)[:, None] * c.e1 + np.sin(a)[:, None] * c.e2)
    return np.asarray(setup.ik(pts), dtype=float)


def dsfb_limit_on_circle(setup, n_poses: int = 8):
    """:func:`~flexarm.control.dsfb_stability.dsfb_stability_limit` of the set-up's DSFB
    (joints 2, 3; in-plane root bending of links 1, 2; its gauge scale and polarity, its
    P gain and period) over :func:`circle_poses`."""
    from flexarm.analysis.circle_run import STRAIN_CHANNELS
    from flexarm.control.dsfb_stability import PAPER_CHANNELS, PAPER_JOINTS, dsfb_stability_limit

    vpu = float(setup.strain_range["volts_per_microstrain"])
    pol = setup.gauge_polarity[list(STRAIN_CHANNELS.values())]
    return dsfb_stability_limit(setup.model, circle_poses(setup, n_poses), vpu * 2e6,
                                kp=setup.config.kp, joints=PAPER_JOINTS,
                                channels=PAPER_CHANNELS, polarity=pol, period=setup.period)


# ----------------------------------------------------------------------------- one point
_CONFIG_FIELDS = ("kp", "settle", "period", "elbow", "strain_range", "encoder_gear_ratio",
                  "ramp_time")


@lru_cache(maxsize=8)
def _base_setup(robot_json: str, config_json: str):
    from flexarm.experiments import circle_setup
    from flexarm.experiments.config import CircleConfig
    from flexarm.robot.description import RobotDescription

    desc = RobotDescription.model_validate(json.loads(robot_json))
    cfg = json.loads(config_json)
    if isinstance(cfg.get("encoder_gear_ratio"), list):
        cfg["encoder_gear_ratio"] = tuple(cfg["encoder_gear_ratio"])
    return circle_setup.setup(CircleConfig(robot=desc, **cfg))


def run_point(setup, omega: float, ks: float, compensate: bool = True,
              min_window: float = MIN_WINDOW_S) -> dict:
    """One circle run of DSFB at ``omega`` [rad/s] with gain ``ks`` [(rad/s)/V] on the
    set-up's arm (seed offset 0: the same noise at every point); its
    :meth:`~flexarm.analysis.circle_run.CircleMetrics.summary` plus ``speed_rad_s``,
    ``ks``, ``revolutions`` and ``true_tip_peak_3hz_m`` (noise-free tip)."""
    from flexarm.analysis.circle_run import STRAIN_CHANNELS
    from flexarm.control import DSFBController
    from flexarm.experiments.dsfb import steady_strain_model
    from flexarm.sim.rig import strain_gauge

    s = circle_at_speed(setup, omega, min_window)
    sens = s.sensors(seed_offset=0)
    model_fn = steady_strain_model(s.model, strain_gauge(sens)) if compensate else None
    ctrl = DSFBController(s.reference, kp=s.config.kp, ks=float(ks), joints=(1, 2),
                          channels=tuple(STRAIN_CHANNELS.values()), strain_model=model_fn)
    m = s.metrics(s.run(ctrl, sens), sens)
    return {"speed_rad_s": float(omega), "ks": float(ks), "revolutions": s.revolutions,
            **m.summary(), "true_tip_peak_3hz_m": m.true_tip_peak_3hz}


def evaluate_point(point) -> dict:
    """The sweep task: ``point.options`` carries ``speed`` [rad/s], ``ks`` [(rad/s)/V],
    ``compensate``, ``min_window`` [s], ``config`` (JSON of the circle set-up's fields)
    and ``seed``; ``point.robot`` the description (with any swept values applied)."""
    o = point.options
    cfg = dict(json.loads(o["config"]))
    cfg["seed"] = int(point.seed if point.seed is not None else o.get("seed", 0))
    robot = point.robot.model_dump(mode="json")
    setup = _base_setup(json.dumps(robot, sort_keys=True), json.dumps(cfg, sort_keys=True))
    return run_point(setup, float(o["speed"]), float(o["ks"]), bool(o["compensate"]),
                     float(o["min_window"]))


# ----------------------------------------------------------------------------- the sweep
@dataclass(frozen=True)
class GainSpeedResult:
    """What :func:`gain_speed_sweep` measured.

    Attributes
    ----------
    rows : list of dict, one per run point (``speed_rad_s``, ``ks``, the summary metrics),
        failed points with ``error``.
    best : list of dict, per speed (:func:`best_gains`).
    ks_values : the K_S grid [(rad/s)/V]; ks_limit : the stability limit it spans.
    speeds : the speeds [rad/s]; compensate : steady strain removed.
    """

    rows: list
    best: list
    ks_values: list
    ks_limit: float
    speeds: list
    compensate: bool

    def to_dict(self) -> dict:
        return {"rows": self.rows, "best": self.best, "ks_values": self.ks_values,
                "ks_limit": self.ks_limit, "speeds": self.speeds,
                "compensate": self.compensate}


def best_gains(rows: Sequence[Mapping]) -> list[dict]:
    """Per speed (ascending), the gains that minimise the 3 Hz tip peak and the RMS path
    error: ``{"speed_rad_s", "best_ks_peak", "best_ks_rms", "peak_3hz_m", "rms_error_m"}``
    (the two minima). Failed points (``error`` in the row) are skipped; a speed without a
    finished point is a FlexarmError."""
    out = []
    for w in sorted({float(r["speed_rad_s"]) for r in rows}):
        ok = [r for r in rows if float(r["speed_rad_s"]) == w and "error" not in r]
        if not ok:
            raise FlexarmError(f"no finished run at {w} rad/s")
        bp = min(ok, key=lambda r: (r["peak_3hz"], r["ks"]))
        br = min(ok, key=lambda r: (r["rms_error_m"], r["ks"]))
        out.append({"speed_rad_s": w, "best_ks_peak": float(bp["ks"]),
                    "best_ks_rms": float(br["ks"]), "peak_3hz_m": float(bp["peak_3hz"]),
                    "rms_error_m": float(br["rms_error_m"])})
    return out


def best_gain_spread(best: Sequence[Mapping], ks_values: Sequence[float],
                     key: str = "best_ks_peak") -> int:
    """Range of the best gain over the speeds, in steps of the K_S grid."""
    ks = np.asarray(ks_values, dtype=float)
    idx = [int(np.argmin(np.abs(ks - float(b[key])))) for b in best]
    return int(max(idx) - min(idx))


def _robot_name(robot) -> str:
    from flexarm.robot import PRESETS

    if isinstance(robot, (str, Path)) and (str(robot) in PRESETS or Path(robot).exists()):
        return str(robot)
    raise FlexarmError("the gain-vs-speed sweep needs the robot as a preset name or a "
                       f"description file, got {type(robot).__name__}")


def gain_speed_sweep(setup, speeds: Sequence[float] = SPEEDS_RAD_S, ks_values=None,
                     n_gains: int = N_GAINS, *, compensate: bool = True,
                     min_window: float = MIN_WINDOW_S, parameters: Mapping | None = None,
                     samples: Mapping | None = None, out=None, client=None,
                     workers: int | None = None, ks_limit: float | None = None
                     ) -> GainSpeedResult:
    """Run the circle at every (speed, K_S) through :func:`flexarm.sweep.run_sweep`.

    Parameters
    ----------
    setup : :class:`~flexarm.experiments.circle_setup.CircleSetup` whose config names the
        robot by preset or file and fixes the amplifier range (``strain_range`` a number,
        e.g. the one ``"auto"`` chose: ``setup.strain_range["range_ue"]``).
    speeds : angular rates [rad/s].
    ks_values : gains [(rad/s)/V]; default :func:`gain_grid` of ``n_gains`` up to the
        stability limit ``ks_limit`` (default :func:`dsfb_limit_on_circle`).
    parameters, samples : extra sweep parameters (description paths, ``seed``) and their
        sampling, for a Monte Carlo over the grid (default: the grid alone).
    out, client, workers : as :func:`~flexarm.sweep.run_sweep` (default a temporary
        folder and a local cluster).
    """
    from flexarm.experiments.config import config_record
    from flexarm.sweep import CallableEvaluator, run_sweep

    c = setup.config
    if c.strain_range == "auto":
        c = replace(c, strain_range=float(setup.strain_range["range_ue"]))
        setup = replace(setup, config=c)
    if ks_limit is None:
        ks_limit = dsfb_limit_on_circle(setup).ks_limit
    ks = gain_grid(ks_limit, n_gains) if ks_values is None else np.asarray(ks_values, float)
    rec = config_record(c)
    cfg = {k: rec[k] for k in _CONFIG_FIELDS}
    params = {"options.speed": {"values": [float(w) for w in speeds]},
              "options.ks": {"values": [float(k) for k in ks]}}
    params.update(dict(parameters or {}))
    spec = {"robot": _robot_name(c.robot),
            "options": {"config": json.dumps(cfg, sort_keys=True), "compensate": compensate,
                        "min_window": float(min_window), "seed": int(c.seed)},
            "parameters": params, "samples": dict(samples or {"kind": "grid"})}
    res = run_sweep(spec, out, evaluate=CallableEvaluator(evaluate_point, EVALUATOR_NAME),
                    client=client, workers=workers, report=False)
    rows = []
    for r in res.records:
        if r["status"] == "ok":
            rows.append(dict(r["result"]))
        else:
            v = r["values"]
            rows.append({"speed_rad_s": float(v["options.speed"]), "ks": float(v["options.ks"]),
                         "error": r["error"]})
    return GainSpeedResult(rows, best_gains(rows), [float(k) for k in ks], float(ks_limit),
                           [float(w) for w in speeds], compensate)


def plot_gain_vs_speed(result: GainSpeedResult):
    """Figure: 3 Hz tip peak and RMS path error against K_S, one line per speed, the best
    gain of each marked; and the best gains against speed."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(13, 3.8))
    for b in result.best:
        w = b["speed_rad_s"]
        pts = sorted((r for r in result.rows if r["speed_rad_s"] == w and "error" not in r),
                     key=lambda r: r["ks"])
        k = [r["ks"] for r in pts]
        (line,) = ax[0].plot(k, [r["peak_3hz"] * 1e3 for r in pts], "o-", ms=3,
                             label=f"{w:g} rad/s")
        ax[0].plot(b["best_ks_peak"], b["peak_3hz_m"] * 1e3, "*", ms=11, color=line.get_color())
        ax[1].plot(k, [r["rms_error_m"] * 1e3 for r in pts], "o-", ms=3, color=line.get_color())
        ax[1].plot(b["best_ks_rms"], b["rms_error_m"] * 1e3, "*", ms=11,
                   color=line.get_color())
    w = [b["speed_rad_s"] for b in result.best]
    ax[2].plot(w, [b["best_ks_peak"] for b in result.best], "o-", label="min 3 Hz tip peak")
    ax[2].plot(w, [b["best_ks_rms"] for b in result.best], "s--", label="min RMS error")
    ax[0].set(xlabel="K_S [(rad/s)/V]", ylabel="3 Hz tip peak [mm]",
              title="tip vibration near 3 Hz")
    ax[1].set(xlabel="K_S [(rad/s)/V]", ylabel="RMS path error [mm]", title="path error")
    ax[2].set(xlabel="circle speed [rad/s]", ylabel="best K_S [(rad/s)/V]",
              title=f"best gain (stability limit {result.ks_limit:.2f})")
    ax[0].legend(fontsize=7)
    ax[2].legend(fontsize=7)
    for a in ax:
        a.grid(alpha=0.3)
    fig.tight_layout()
    return fig
