"""Gain against speed: which DSFB gain suits which circle speed (paper, end of section 4).

"The feedback gain was again set to 0.4. However, if the tip speed changed, the gain value
should be adjusted accordingly." This harness runs the paper's circle at several angular
rates and strain gains K_S from 0 up to the stability limit of the linearised sampled loop
(:func:`flexarm.control.dsfb_stability.dsfb_stability_limit` over poses of the circle),
each (speed, K_S) point a task of the sweep engine (:func:`flexarm.sweep.run_sweep` with a
:class:`~flexarm.sweep.CallableEvaluator`), and per speed returns the K_S that minimises
the 3 Hz tip peak and the one that minimises the RMS path error (:func:`best_gains`).

Per point: DSFB on joints 2 and 3 with the steady strain removed (the scheme the quote
follows; the steady strain from :func:`steady_strain_table`, the statics tabulated once;
``compensate=False``: the raw DSFB), the circle run for :data:`WINDOW_S` seconds after
the hold (the same window at every speed: 0.25 Hz resolution), the same sensor noise
sequence at every point (common random numbers). Metrics per point (:func:`tip_metrics`):
``peak_3hz_m``, the largest amplitude-spectrum value within 3 +- 1 Hz over x, y, z of the
noise-free tip's error to the time-synchronised ideal point (the error, not the position:
the circle itself then leaves no leakage in a window of a fraction of a revolution; the
noise-free tip: the marker's noise floor, about 20 um, would hide the differences between
well-damped gains), ``mocap_peak_3hz_m`` the same from the motion capture, and
``rms_error_m``, the motion-capture tip's RMS distance to the ideal circle.

References
----------
Paper (Maeno et al.), section 4 (K_S = 0.4 on joints 2 and 3; the quote above).
"""

from __future__ import annotations

import json
import math
import tempfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path

import numpy as np

from flexarm.errors import FlexarmError, require_positive

SPEEDS_RAD_S = (0.6, 1.25, 1.8, 2.5)
"""Circle angular rates of the full sweep [rad/s] (the paper's 1.25 among them)."""
SPEEDS_QUICK_RAD_S = (0.6, 1.25, 2.5)
"""... and of the quick sweep."""
N_GAINS, N_GAINS_QUICK = 5, 4
"""K_S values per speed (:func:`gain_grid`)."""
WINDOW_S, WINDOW_QUICK_S = 4.0, 3.0
"""Analysed record after the hold [s] (spectral resolution 0.25 Hz, quick 0.33 Hz)."""
LOW_FRACTION, HIGH_FRACTION = 1.0 / 40.0, 0.8
"""The non-zero gains run geometrically from this fraction of the stability limit to
that one (the damping DSFB adds grows with the gain, so a geometric grid resolves small
gains such as the paper's 0.4 as well as large ones)."""
REGRET_MARGIN = 0.10
"""The best gain "moves with speed" when no single gain of the grid is within this
fraction of the smallest 3 Hz tip peak at every speed (:func:`common_gain_regret`)."""
EVALUATOR_NAME = "flexarm.experiments.gain_speed.evaluate_point/v2"


def gain_grid(ks_limit: float, n: int) -> np.ndarray:
    """``n`` gains [(rad/s)/V]: 0, then ``n - 1`` geometrically spaced from
    :data:`LOW_FRACTION` to :data:`HIGH_FRACTION` of ``ks_limit``."""
    if not (math.isfinite(ks_limit) and ks_limit > 0):
        raise FlexarmError(f"the stability limit must be a positive number, got {ks_limit!r}")
    if n < 2:
        raise FlexarmError(f"the gain grid needs at least 2 values, got {n}")
    return np.r_[0.0, np.geomspace(LOW_FRACTION * ks_limit, HIGH_FRACTION * ks_limit,
                                   int(n) - 1)]


def circle_at_speed(setup, omega: float, window: float = WINDOW_S):
    """The circle set-up (:class:`~flexarm.experiments.circle_setup.CircleSetup`) with the
    same circle traced at ``omega`` [rad/s], for ``window`` seconds after the hold."""
    from flexarm.trajectory import CircleTrajectory, DelayedTrajectory

    c = setup.circle
    circle = CircleTrajectory(radius=c.radius, centre=c.centre, omega=float(omega),
                              plane=c.plane, phase0=c.phase0, ramp_time=c.ramp_time)
    ref = DelayedTrajectory(setup.ik_reference(circle), setup.settle)
    duration = setup.settle + require_positive("window", window)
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


_TABLES: dict = {}


def steady_strain_table(setup):
    """The set-up's steady-strain signal model [V] as a bicubic table over the circle's
    poses (:func:`~flexarm.experiments.steady_strain.tabulated_steady_strain_model` of
    :func:`~flexarm.experiments.dsfb.steady_strain_model`), built once per arm and gauge
    scale in a process."""
    from flexarm.experiments.dsfb import steady_strain_model
    from flexarm.experiments.steady_strain import tabulated_steady_strain_model
    from flexarm.sim.rig import strain_gauge

    key = (id(setup.model), float(setup.strain_range["volts_per_microstrain"]),
           tuple(setup.gauge_polarity.tolist()), tuple(np.round(circle_poses(setup, 4), 9)
                                                       .ravel().tolist()))
    if key not in _TABLES:
        exact = steady_strain_model(setup.model, strain_gauge(setup.sensors(0)))
        _TABLES[key] = (setup.model, tabulated_steady_strain_model(exact,
                                                                   circle_poses(setup, 16)))
    return _TABLES[key][1]


def tip_metrics(log, circle, settle: float) -> dict:
    """3 Hz tip peaks and RMS path error of one run after ``settle`` [s] (see the module
    docstring): ``peak_3hz_m``, ``mocap_peak_3hz_m`` [m] (amplitude spectrum,
    :func:`~flexarm.analysis.spectra.amplitude_spectrum`, of the error to
    ``circle.sample(t)``, peak within :data:`~flexarm.analysis.circle_run.F1` +-
    :data:`~flexarm.analysis.circle_run.BAND1`, largest over x, y, z) and ``rms_error_m``
    (:func:`~flexarm.analysis.circle_metrics`)."""
    from flexarm.analysis.circle_fit import circle_metrics
    from flexarm.analysis.circle_run import BAND1, F1
    from flexarm.analysis.spectra import amplitude_spectrum, peak_amplitude

    tail = log.after(settle)
    t = tail.t - settle
    ideal = circle.sample(t)[0]
    out = {}
    for key, pts in (("peak_3hz_m", tail.tip), ("mocap_peak_3hz_m",
                                                tail.measurements["mocap"])):
        f, A = amplitude_spectrum(np.asarray(pts) - ideal, log.fs)
        out[key] = float(max(peak_amplitude(f, A[:, k], F1, BAND1) for k in range(3)))
    out["rms_error_m"] = circle_metrics(tail.measurements["mocap"], circle)["rms_error_m"]
    return out


def run_point(setup, omega: float, ks: float, compensate: bool = True,
              window: float = WINDOW_S) -> dict:
    """One circle run of DSFB at ``omega`` [rad/s] with gain ``ks`` [(rad/s)/V] on the
    set-up's arm (seed offset 0: the same noise at every point): ``speed_rad_s``, ``ks``
    and :func:`tip_metrics`."""
    from flexarm.analysis.circle_run import STRAIN_CHANNELS
    from flexarm.control import DSFBController

    s = circle_at_speed(setup, omega, window)
    sens = s.sensors(seed_offset=0)
    model_fn = steady_strain_table(setup) if compensate else None
    ctrl = DSFBController(s.reference, kp=s.config.kp, ks=float(ks), joints=(1, 2),
                          channels=tuple(STRAIN_CHANNELS.values()), strain_model=model_fn)
    log = s.run(ctrl, sens)
    return {"speed_rad_s": float(omega), "ks": float(ks),
            **tip_metrics(log, s.circle, s.settle)}


def evaluate_point(point) -> dict:
    """The sweep task: ``point.options`` carries ``speed`` [rad/s], ``ks`` [(rad/s)/V],
    ``compensate``, ``window`` [s], ``config`` (JSON of the circle set-up's fields)
    and ``seed``; ``point.robot`` the description (with any swept values applied)."""
    o = point.options
    cfg = dict(json.loads(o["config"]))
    cfg["seed"] = int(point.seed if point.seed is not None else o.get("seed", 0))
    robot = point.robot.model_dump(mode="json")
    setup = _base_setup(json.dumps(robot, sort_keys=True), json.dumps(cfg, sort_keys=True))
    return run_point(setup, float(o["speed"]), float(o["ks"]), bool(o["compensate"]),
                     float(o["window"]))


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
    regret : :func:`common_gain_regret` of the 3 Hz tip peak (``common_ks``, ``regret``).
    """

    rows: list
    best: list
    ks_values: list
    ks_limit: float
    speeds: list
    compensate: bool
    regret: dict

    def to_dict(self) -> dict:
        return {"rows": self.rows, "best": self.best, "ks_values": self.ks_values,
                "ks_limit": self.ks_limit, "speeds": self.speeds,
                "compensate": self.compensate, "regret": self.regret}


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
        bp = min(ok, key=lambda r: (r["peak_3hz_m"], r["ks"]))
        br = min(ok, key=lambda r: (r["rms_error_m"], r["ks"]))
        out.append({"speed_rad_s": w, "best_ks_peak": float(bp["ks"]),
                    "best_ks_rms": float(br["ks"]), "peak_3hz_m": float(bp["peak_3hz_m"]),
                    "rms_error_m": float(br["rms_error_m"])})
    return out


def common_gain_regret(rows: Sequence[Mapping], key: str = "peak_3hz_m") -> dict:
    """How much one gain for all speeds costs: for each gain k of the grid,
    ``regret(k) = max_w metric(w, k) / min_k' metric(w, k') - 1`` over the speeds w; returns
    ``{"common_ks": argmin_k regret, "regret": its regret}`` (0: one gain is the best at
    every speed). Only gains run at every speed count."""
    ok = [r for r in rows if "error" not in r]
    speeds = sorted({float(r["speed_rad_s"]) for r in ok})
    table = {(float(r["speed_rad_s"]), float(r["ks"])): float(r[key]) for r in ok}
    gains = sorted({k for _, k in table if all((w, k) in table for w in speeds)})
    if not speeds or not gains:
        raise FlexarmError("no gain was run at every speed")
    best = {w: min(v for (w2, _), v in table.items() if w2 == w) for w in speeds}
    reg = {k: max(table[(w, k)] / best[w] - 1.0 for w in speeds) for k in gains}
    k = min(reg, key=lambda g: (reg[g], g))
    return {"common_ks": k, "regret": reg[k]}


def _robot_name(robot, folder: Path) -> str:
    """The sweep's ``robot``: a preset name or file as given; a description object (e.g. a
    Monte Carlo draw) is written to ``folder`` as YAML and named by that file."""
    from flexarm.robot import PRESETS, RobotDescription
    from flexarm.robot.paths import save_robot

    if isinstance(robot, (str, Path)) and (str(robot) in PRESETS or Path(robot).exists()):
        return str(robot)
    if isinstance(robot, RobotDescription):
        return str(save_robot(robot, Path(folder) / "gain_speed_robot.yaml"))
    raise FlexarmError("the gain-vs-speed sweep needs the robot as a preset name, a "
                       f"description file or a RobotDescription, got {type(robot).__name__}")


def gain_speed_sweep(setup, speeds: Sequence[float] = SPEEDS_RAD_S, ks_values=None,
                     n_gains: int = N_GAINS, *, compensate: bool = True,
                     window: float = WINDOW_S, parameters: Mapping | None = None,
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
    with tempfile.TemporaryDirectory(prefix="flexarm-gain-speed-") as tmp:
        spec = {"robot": _robot_name(c.robot, Path(tmp)),
                "options": {"config": json.dumps(cfg, sort_keys=True),
                            "compensate": compensate, "window": float(window),
                            "seed": int(c.seed)},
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
                           [float(w) for w in speeds], compensate, common_gain_regret(rows))


def plot_gain_vs_speed(result: GainSpeedResult):
    """Figure: 3 Hz tip peak and RMS path error against K_S, one line per speed, the best
    gain of each marked; and the best gains against speed."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(13, 3.8), layout="constrained")
    ax = fig.subplots(1, 3)
    for b in result.best:
        w = b["speed_rad_s"]
        pts = sorted((r for r in result.rows if r["speed_rad_s"] == w and "error" not in r),
                     key=lambda r: r["ks"])
        k = [r["ks"] for r in pts]
        (line,) = ax[0].plot(k, [r["peak_3hz_m"] * 1e3 for r in pts], "o-", ms=3,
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
    return fig
