"""Experiment 2, the rest of the paper's section 4: slow error, delay, gain vs speed, adaptive.

Added to the three runs of :mod:`flexarm.experiments.dsfb` (P, DSFB, DSFB with the steady
strain removed):

- **Below 2 Hz** ("the increase in the frequency component below 2 Hz was considered to
  be due to the effect of gravity on the feedback steady strain signal", Fig. 8b): the tip
  path error content below 2 Hz (:func:`flexarm.analysis.strain_feedback.low_frequency_error`,
  motion capture) of each run; ``below_2hz_ratio_dsfb`` and ``below_2hz_ratio_dsfb_comp``
  are the DSFB runs' over the P run's.
- **Root-to-tip delay** ("there was a delay before the vibration generated at the root was
  transmitted to the tip"): the lag of the tip behind the root strain of each link at the
  3 Hz mode in the P run (:func:`flexarm.analysis.strain_feedback.root_to_tip_delay`; the
  tip's error to the synchronised ideal point, projected on the direction a positive
  strain moves it, :func:`~flexarm.analysis.strain_feedback.strain_tip_direction`).
  ``root_to_tip_delay_s`` is link 1's (the root the paper's Fig. 8b discussion names).
- **Gain vs speed** ("if the tip speed changed, the gain value should be adjusted
  accordingly"): :func:`flexarm.experiments.gain_speed.gain_speed_sweep` on the sweep
  engine (an in-process Dask cluster: the points are short, so starting worker processes
  would cost more than it saves).
- **Adaptive DSFB** (introduction, refs. 6, 7): :class:`flexarm.control.AdaptiveDSFBController`
  on the same circle, steady strain removed, beside the fixed gain in the controllers
  table; its gains checked on the linearised sampled loop over the circle's poses
  (:func:`flexarm.control.dsfb_stability.gain_box_radius`).
- **Torsion** (the gauges measure "lateral and torsional elastic deformation"): the root
  torsion channels of the P run (shear strain, same amplifier model as bending).
"""

from __future__ import annotations

from contextlib import contextmanager

import numpy as np

from flexarm.analysis.circle_run import F1, STRAIN_CHANNELS
from flexarm.analysis.strain_feedback import (
    LOW_BAND_HZ,
    low_frequency_error,
    root_to_tip_delay,
    strain_tip_direction,
)
from flexarm.experiments.findings import Finding
from flexarm.experiments.gain_speed import REGRET_MARGIN
from flexarm.sim.rig import strain_gauge
from flexarm.sim.sensors import TORSION

SOURCE = "paper, section 4"
ADAPTIVE_LABEL = "IK + P + adaptive DSFB, steady strain removed"
FIXED_COMP_LABEL = "IK + P + DSFB, steady strain removed"

SLOW_INCREASE = 1.25
"""DSFB "increases" the content below 2 Hz when it is at least this many times the P run's."""
SLOW_RESTORED = 1.25
"""... and removing the steady strain brings it back when at most this many times."""
DELAY_SIGMAS = 2.0
"""A delay is a delay when it exceeds this many standard errors of its estimate ..."""
DELAY_MIN_COHERENCE = 0.5
"""... at a coherence of at least this."""
ADAPTIVE_KS_FACTOR = 2.0
"""Upper bound of the adaptive gain: this many times the fixed K_S (half-way, at the
reference amplitude, it equals the fixed gain) ..."""
ADAPTIVE_GAIN_MARGIN = 2.0
"""... capped at the stability limit of the linearised sampled loop divided by this (a
gain margin of 2 on the common gain)."""
ADAPTIVE_REF_NOISE = 10.0
"""The adaptive gain is half-way when the vibration amplitude is this many times the
gauge's noise standard deviation (noise alone: about a tenth of the way)."""
ADAPTIVE_RMS_MARGIN = 0.10
"""The adaptive DSFB "does better" when its 3 Hz tip peak is at most the fixed gain's and
its RMS path error at most this fraction above it."""


@contextmanager
def in_process_client():
    """A Dask client on one worker thread of this process (no worker start-up); inside a
    Dask task (a Monte Carlo draw run by the sweep engine) the task's own cluster, through
    ``distributed.worker_client`` (a cluster started inside a worker confuses the worker's
    client registry)."""
    from distributed import Client, LocalCluster, get_worker, worker_client

    try:
        get_worker()
    except ValueError:
        pass
    else:
        with worker_client() as client:
            yield client
        return
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        yield client


def below_2hz(runs) -> dict:
    """Tip path error content below 2 Hz [m] of each run and the DSFB runs' ratios to the
    P run's (``runs``: :class:`~flexarm.experiments.dsfb.DSFBRuns`)."""
    s = runs.setup
    low = {n: low_frequency_error(log.after(s.settle).measurements["mocap"], s.circle,
                                  log.fs, LOW_BAND_HZ) for n, log in runs.logs.items()}
    return {"below_2hz_m": low, "below_2hz_ratio_dsfb": low["dsfb"] / low["p"],
            "below_2hz_ratio_dsfb_comp": low["dsfb_comp"] / low["p"]}


def delays(runs, run: str = "p") -> dict:
    """Root-to-tip delay at the 3 Hz mode per link (:class:`DelayEstimate` dicts) in ``run``."""
    s = runs.setup
    log = runs.logs[run]
    tail = log.after(s.settle)
    gauge = strain_gauge(s.sensors(0))
    strain = gauge.to_microstrain(tail.measurements["strain"])
    err = tail.measurements["mocap"] - s.circle.sample(tail.t - s.settle)[0]
    th_c = s.ik(s.circle.centre)
    out = {}
    for i, (link, ch) in enumerate(STRAIN_CHANNELS.items()):
        d = strain_tip_direction(s.model, th_c, i, 0)
        out[link] = root_to_tip_delay(strain[:, ch], err @ d, log.fs, F1).to_dict()
    return out


def torsion(runs, run: str = "p") -> dict:
    """Root torsion channels of ``run``: mean and RMS about the mean of the shear strain
    [microstrain] (amplifier output converted back) per link."""
    s = runs.setup
    tail = runs.logs[run].after(s.settle)
    gauge = strain_gauge(s.sensors(0))
    ue = gauge.to_microstrain(tail.measurements["strain"])
    out = {}
    for link in range(2):
        c = gauge.channel_index(link, TORSION)
        out[f"link{link + 1}"] = {"channel": c, "mean_ue": float(np.mean(ue[:, c])),
                                  "rms_ue": float(np.std(ue[:, c]))}
    return out


def gain_vs_speed(setup, quick: bool):
    """The gain-vs-speed sweep of :mod:`flexarm.experiments.gain_speed` (quick: fewer
    speeds, gains and a shorter window)."""
    from flexarm.experiments import gain_speed as gs

    kw = (dict(speeds=gs.SPEEDS_QUICK_RAD_S, n_gains=gs.N_GAINS_QUICK,
               window=gs.WINDOW_QUICK_S) if quick else
          dict(speeds=gs.SPEEDS_RAD_S, n_gains=gs.N_GAINS, window=gs.WINDOW_S))
    with in_process_client() as client:
        return gs.gain_speed_sweep(setup, client=client, **kw)


def adaptive(setup, ks: float, ks_limit: float, seed_offset: int = 3):
    """The adaptive DSFB on the set-up's circle (steady strain removed) and its frozen-gain
    stability check: ``(log, metrics, info)``."""
    from flexarm.control import AdaptiveDSFBController
    from flexarm.control.dsfb_stability import (
        PAPER_CHANNELS,
        PAPER_JOINTS,
        dsfb_loop,
        gain_box_radius,
    )
    from flexarm.experiments.gain_speed import circle_poses, steady_strain_table

    sens = setup.sensors(seed_offset)
    gauge = strain_gauge(sens)
    ks_max = min(ADAPTIVE_KS_FACTOR * ks, ks_limit / ADAPTIVE_GAIN_MARGIN)
    a_ref = ADAPTIVE_REF_NOISE * gauge.noise_std
    ctrl = AdaptiveDSFBController(setup.reference, ks_max=ks_max, amplitude_ref=a_ref,
                                  kp=setup.config.kp, joints=PAPER_JOINTS,
                                  channels=tuple(STRAIN_CHANNELS.values()),
                                  period=setup.period, strain_model=steady_strain_table(setup))
    log = setup.run(ctrl, sens)
    metrics = setup.metrics(log, sens)
    pol = setup.gauge_polarity[list(STRAIN_CHANNELS.values())]
    scale = float(setup.strain_range["volts_per_microstrain"]) * 2e6
    loops = [dsfb_loop(setup.model, th, scale, kp=setup.config.kp, joints=PAPER_JOINTS,
                       channels=PAPER_CHANNELS, polarity=pol, period=setup.period)
             for th in circle_poses(setup, 8)]
    g = np.asarray(ctrl.gains)
    n0 = int(round(setup.settle / setup.period))
    info = {"ks_min": 0.0, "ks_max": ks_max, "amplitude_ref_v": a_ref,
            "highpass_hz": ctrl.highpass_hz, "tau_s": ctrl.tau,
            "box_spectral_radius": gain_box_radius(loops, 0.0, ks_max),
            "gain_margin": ks_limit / ks_max,
            "mean_gain": g[n0:].mean(axis=0).tolist(), "max_gain": g[n0:].max(axis=0).tolist(),
            "final_gain": g[-1].tolist()}
    return log, metrics, info


def metrics(runs, ks: float, quick: bool) -> tuple[dict, dict]:
    """The section-4 metrics (to add to experiment 2's) and the extra runs' objects for the
    figures: ``below_2hz_*``, ``root_to_tip_delay_s`` and ``root_to_tip_delay`` (per
    link), ``torsion_strain``, ``dsfb_stability`` (the fixed gain's limit on the circle),
    ``gain_vs_speed`` (per speed) and ``gain_vs_speed_sweep`` (every point), the adaptive
    run under ``controllers`` and ``adaptive_dsfb``."""
    from flexarm.experiments.gain_speed import dsfb_limit_on_circle

    s = runs.setup
    m = below_2hz(runs)
    d = delays(runs)
    m.update(root_to_tip_delay_s=d["link1"]["delay_s"], root_to_tip_delay=d,
             torsion_strain=torsion(runs))
    limit = dsfb_limit_on_circle(s)
    m["dsfb_stability"] = {**limit.to_dict(), "gain_margin": limit.ks_limit / ks}
    gv = gain_vs_speed(s, quick)
    m["gain_vs_speed"] = gv.best
    m["gain_vs_speed_sweep"] = gv.to_dict()
    log, am, info = adaptive(s, ks, limit.ks_limit)
    m["controllers"] = {ADAPTIVE_LABEL: am.summary()}
    m["adaptive_dsfb"] = {**info, "below_2hz_m": low_frequency_error(
        log.after(s.settle).measurements["mocap"], s.circle, log.fs, LOW_BAND_HZ)}
    return m, {"gain_vs_speed": gv, "adaptive_log": log}


def _slow_reason(r: float, rc: float) -> str:
    """Why the below-2 Hz claim fails, from its two ratios ("" when both parts hold)."""
    why = []
    if r < SLOW_INCREASE:
        why.append(f"DSFB's content below 2 Hz is {r:.2f} x the P run's, under "
                   f"{SLOW_INCREASE:g} x")
    if rc > SLOW_RESTORED:
        why.append(f"with the steady strain removed it is still {rc:.2f} x, above "
                   f"{SLOW_RESTORED:g} x")
    return "; ".join(why)


def _delay_reason(d: dict) -> str:
    """Why the delay claim fails for one link's :class:`DelayEstimate` dict ("" when it
    holds): too little coherence, a delay within its error, or the tip ahead."""
    why = []
    if d["coherence"] < DELAY_MIN_COHERENCE:
        why.append(f"coherence {d['coherence']:.2f} below {DELAY_MIN_COHERENCE:g}: too "
                   "little common 3 Hz motion of root and tip for a phase")
    bound = DELAY_SIGMAS * d["delay_std_s"]
    if d["delay_s"] < -bound:
        why.append(f"the tip leads the root strain ({d['delay_s'] * 1e3:.1f} ms, beyond "
                   f"{DELAY_SIGMAS:g} standard errors of {d['delay_std_s'] * 1e3:.1f} ms)")
    elif d["delay_s"] <= bound:
        why.append(f"the delay {d['delay_s'] * 1e3:.1f} ms is within {DELAY_SIGMAS:g} "
                   f"standard errors ({d['delay_std_s'] * 1e3:.1f} ms) of zero")
    return "; ".join(why)


def _gain_reason(gv: dict) -> str:
    """Why the best gain does not move, from the sweep's rows: the common gain's regret
    and how much the 3 Hz tip peak changes over the whole gain grid at any speed."""
    reg = gv["regret"]
    ok = [r for r in gv["rows"] if "error" not in r]
    spread = max(max(p) / min(p) - 1.0 for p in (
        [r["peak_3hz_m"] for r in ok if r["speed_rad_s"] == w]
        for w in {r["speed_rad_s"] for r in ok}))
    return (f"one gain ({reg['common_ks']:.2f}) is within {reg['regret'] * 100:.1f} % of "
            f"the smallest 3 Hz tip peak at every speed (under {REGRET_MARGIN * 100:.0f} %); "
            f"over the whole gain grid the peak changes by at most {spread * 100:.0f} % at "
            "any speed")


def _adaptive_reason(ad: dict, fx: dict, radius: float) -> str:
    """Why the adaptive claim fails: the parts that do not hold, with their numbers."""
    why = []
    if ad["peak_3hz"] > fx["peak_3hz"]:
        why.append(f"3 Hz tip peak {ad['peak_3hz'] * 1e6:.1f} um above the fixed gain's "
                   f"{fx['peak_3hz'] * 1e6:.1f} um")
    if ad["rms_error_m"] > (1 + ADAPTIVE_RMS_MARGIN) * fx["rms_error_m"]:
        why.append(f"RMS error {ad['rms_error_m'] * 1e3:.2f} mm above "
                   f"{1 + ADAPTIVE_RMS_MARGIN:g} x the fixed gain's "
                   f"{fx['rms_error_m'] * 1e3:.2f} mm")
    if radius >= 1.0:
        why.append(f"a frozen gain pair is unstable on the linearised loop (spectral radius "
                   f"{radius:.4f})")
    return "; ".join(why)


def findings(m: dict) -> list[Finding]:
    """The section-4 claims beside our numbers (metrics from :func:`metrics`); a claim
    that does not hold carries its reason, computed from the same numbers."""
    r, rc = m["below_2hz_ratio_dsfb"], m["below_2hz_ratio_dsfb_comp"]
    d = m["root_to_tip_delay"]["link1"]
    delayed = (d["delay_s"] > DELAY_SIGMAS * d["delay_std_s"]
               and d["coherence"] >= DELAY_MIN_COHERENCE)
    gv = m["gain_vs_speed_sweep"]
    reg = gv["regret"]
    best = ", ".join(f"{b['speed_rad_s']:g}: {b['best_ks_peak']:.2f}" for b in m["gain_vs_speed"])
    c = m["controllers"]
    ad, fx = c[ADAPTIVE_LABEL], c[FIXED_COMP_LABEL]
    better = [ad["peak_3hz"] <= fx["peak_3hz"],
              ad["rms_error_m"] <= (1 + ADAPTIVE_RMS_MARGIN) * fx["rms_error_m"]]
    info = m["adaptive_dsfb"]
    return [
        Finding.check(
            f"DSFB raises the tip's error content below 2 Hz (>= {SLOW_INCREASE:g} x the P "
            f"run's) and removing the steady strain brings it back (<= {SLOW_RESTORED:g} x)",
            f"DSFB {r:.2f} x, steady strain removed {rc:.2f} x the P run's "
            f"({m['below_2hz_m']['p'] * 1e3:.2f} mm)",
            [r >= SLOW_INCREASE, rc <= SLOW_RESTORED], SOURCE + ", Fig. 8b",
            key="below_2hz", value=r, reason=_slow_reason(r, rc)),
        Finding.check(
            f"the tip lags the root strain at the 3 Hz mode (delay > {DELAY_SIGMAS:g} "
            f"standard errors, coherence >= {DELAY_MIN_COHERENCE:g})",
            f"link 1: {d['delay_s'] * 1e3:.1f} +- {d['delay_std_s'] * 1e3:.1f} ms at "
            f"{d['frequency_hz']:.2f} Hz (coherence {d['coherence']:.2f}); link 2: "
            f"{m['root_to_tip_delay']['link2']['delay_s'] * 1e3:.1f} ms",
            delayed, SOURCE, key="root_to_tip_delay", value=d["delay_s"], unit="ms",
            reason=_delay_reason(d)),
        Finding.check(
            f"the best DSFB gain depends on the speed (no single K_S within "
            f"{REGRET_MARGIN * 100:.0f} % of the smallest 3 Hz tip peak at every speed)",
            f"best K_S per speed [rad/s: (rad/s)/V] {best}; one gain "
            f"({reg['common_ks']:.2f}) costs {reg['regret'] * 100:.0f} % at worst",
            reg["regret"] >= REGRET_MARGIN, SOURCE, key="gain_vs_speed", value=reg["regret"],
            unit="%", reason=_gain_reason(gv)),
        Finding.check(
            f"gain-adaptive DSFB does better than a fixed gain (3 Hz tip peak <= the fixed "
            f"gain's, RMS error <= {1 + ADAPTIVE_RMS_MARGIN:g} x), stable on the linearised "
            "loop for every frozen gain",
            f"peak {ad['peak_3hz'] * 1e6:.0f} vs {fx['peak_3hz'] * 1e6:.0f} um, rms "
            f"{ad['rms_error_m'] * 1e3:.2f} vs {fx['rms_error_m'] * 1e3:.2f} mm; spectral "
            f"radius {info['box_spectral_radius']:.4f}, gain margin {info['gain_margin']:.1f}",
            better + [info["box_spectral_radius"] < 1.0], "paper, section 1 (refs. 6, 7)",
            key="adaptive_dsfb",
            reason=_adaptive_reason(ad, fx, info["box_spectral_radius"])),
    ]
