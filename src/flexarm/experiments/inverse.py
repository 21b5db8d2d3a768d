"""Experiment 3 of the paper: subspace identification and the filtered inverse, end to end.

Pipeline (paper, section 5) on the simulated gifu-3dof arm, same P loop (gain 3, speed
servos, T = 0.01 s) and sensors (1000 pulse/rev encoders, root strain gauges, 100 Hz motion
capture) as experiment 1:

1. **IK + P** (experiment 1): the rigid-arm IK references of the paper's circle.
2. **Data**: joint references u(t) about the circle-centre pose and the motion-capture tip
   y(t). ``excitation="multisine"`` (default): a periodic multisine with most power below
   ``f_band`` = 1 Hz (the P loops' bandwidth is 0.48 Hz, the circle is at 0.2 Hz) plus a
   full-band floor (persistently exciting for a 30-row horizon), peak ``amplitude`` = 0.3
   times the circle's joint half-ranges (larger excursions cost fit to the kinematics'
   curvature); ``"prbs"``: the same shape from
   binary sequences; ``"circle"``: the IK circle as the paper, plus a full-band dither of
   ``dither`` rad (the bare circle is a 0.2 Hz periodic signal, not persistently exciting:
   ``identify`` refuses it, which ``dither=0`` lets you see). The last period is held out.
3. **Identification** (CVA, ``order`` = 10 states, D = 0, horizon 30, data detrended about
   their means) of two models; with ``refit`` (default) B is then re-estimated for the least
   simulation error on the estimation data, A and C kept (MATLAB's ``Focus =
   "simulation"``). The arm with its PI servos and P loops has ~15 closed-loop states below
   17 Hz; CVA's projection estimate of B puts the truncation error of a 10-state model
   anywhere in frequency (5-15 % gain error at 0.2 Hz, erratic with the seed and the band),
   the simulation-error fit puts it where the record has its power (fits 91-95 -> 96-98 %).
   The models:

   * ``paper``: joint angles -> tip, ``y - y0 = G (u - u0)`` (the paper's model, eq. 1);
   * ``deviation``: the rigid-kinematics target ``p = FK(u)`` -> tip. The exact rigid
     kinematics is taken out of the model, which keeps only the servo, flexibility and
     gravity effects about it (nearly linear); a linear joint -> tip model must otherwise
     also absorb the curvature of FK over the 0.15 m circle (a tangent linearisation at the
     centre is off by up to 19 mm in y). Target and tip are taken in a cylindrical frame
     about joint 1's axis (``frame="cylindrical"``, default, :func:`to_frame`: arc, reach,
     height), the frame the arm's modes turn with: link 1's sway is a tangential mode. In
     fixed Cartesian axes (``frame="cartesian"``) the model reads the reach changes at the
     circle's sides (theta_1 = 90 +- 11 deg) as x, i.e. as tangential: fed the paper
     model's references it predicts 0.24 mm of 2-4 Hz sway where the arm shows 0.07 mm (a
     tangent-linear input: 0.08 mm), and its inverse adds a joint-1 correction that rings
     the sway (0.07-0.20 mm 3 Hz peaks with motor-side encoders, 2-6x IK's).

   ``input_kind="commanded"`` (default): u is the joint *reference* the P loop receives, the
   quantity the inverse's output replaces, so the model (and its inverse) include the P
   loop's lag (Kp/(s + Kp): at the circle's 1.25 rad/s gain 0.92, phase -23 deg) and the
   links' gravity sag; ``"measured"``: the encoder angles, as the paper -- the inverse then
   gives joint angles that the P loop only follows with its lag.

   **Operating point** (``operating_point="circle"``, default): the inverted models work
   about the means of the IK + P run over its whole revolutions (the paper identified from
   the IK circle run), not about the excitation's means. Over whole revolutions the two
   means are related by the DC gain only, so this is an operating point of the same linear
   model, and it carries the circle's mean sag and kinematic curvature: a joint-angle model
   linearised about the centre pose puts the circle ~17 mm off in y (moving along x at
   constant y needs more reach, which the tangent model reads as y), 16 mm RMS on the
   nonlinear arm; about the circle's means 2.4 mm for the rigid kinematics alone.
4. **Inverse**: ZOH equivalent in continuous time, Silverman inverse (eqs. 2-6) and the
   filtered inverse ``H = G^-1 F`` with a ``cutoff_hz`` = 50 Hz Butterworth low-pass
   (Fig. 11). The identified models have unstable zeros (4 here, at 15-30 Hz: the
   continuous images of the sampling zeros of a plant of relative degree > 1). The paper
   inverts the closest minimum-phase model instead (``nmp="mirror"``); its all-pass factors
   lag the 0.2 Hz circle by ~0.05 rad, 7 mm on the 0.15 m radius. Since the circle is known
   in advance we run the exact inverse non-causally instead (``nmp="stable"``, default:
   stable part forward, antistable part backward in time, a few ms of pre-actuation).
5. **References off line**: H is run in continuous time on a 1 ms grid for the known circle
   (started in its steady state at the first point), ``u = u0 + H (r - y0)``; the deviation
   model's output is a corrected Cartesian target turned into joint angles by the exact IK.
   With ``hold_advance`` the model input is averaged over one loop period and the loop
   samples it half a period ahead: the sample held over ``[t_k, t_k + T)`` is then the mean
   of the continuous input over that interval, which is what the ZOH model needs (the
   plain sample at ``t_k`` would lag by T/2, ~1 mm on the circle).
6. **Checks**: identified model + inverse reproduce the circle (Fig. 13); the references run
   on the nonlinear arm (Fig. 14), tip path and spectra against IK + P. The three circle
   runs see the same sensor noise sequence (common random numbers), so their spectra
   differ by the motion only.

Circle start (``ramp_time``, default :data:`RAMP_TIME` = 0.1 s): the three circle runs of
this experiment (IK + P and both inverses, the same reference circle) ramp the angular rate
in with a quintic blend instead of the paper's step. The calibrated arm has two lightly
damped modes near 3 Hz under the P loop (link 1's horizontal sway 2.83 Hz, zeta 0.013; the
in-plane servo + arm mode 2.97 Hz, zeta 0.044, see docs/robot-description.md); the inverse
cancels them, so the rate step's kink in the tip target becomes, through the 50 Hz
low-pass, a correction the arm cannot follow: with ``ramp_time=0`` the deviation model's
inverse asks for tip targets outside the workspace (1.14-1.19 m from the shoulder, reach
1.139 m) on 5 of the 6 runs of seeds 0-2, quick and full. The ramp is as short as keeps
the start step-like for the modes: its acceleration pulse keeps 94 % of the step's
excitation at 2.83-2.97 Hz (0.2 s: 77-79 %, 0.4 s: 32-36 %;
:meth:`~flexarm.trajectory.CircleTrajectory.start_excitation`).
A longer ramp shapes the start like an input shaper (1.2 periods of the modes at 0.4 s):
IK + P's 3 Hz peak then falls to the level the encoders' quantisation keeps up in every
run (:data:`QUANTISATION_NOTE`), and Fig. 14b's comparison measures the sensor, not the
references (with 0.4 s the inverses' peaks were below IK's on 2 and 3 of 6 runs).

Results on gifu-3dof (PI servos Kv = 60, 7, 30, Ki = 4000, 600, 300; simulator of 12 Dec
2026; 0.1 s ramp), seeds 0/1/2: model + inverse within 0.6-1.0 mm of the circle; on the arm
RMS distance to the circle, full runs, 12.0 mm (IK + P: the P loop's lag shrinks the
circle by 9.5 mm, the sag moves it 4.1 mm), 3.3/3.2/4.3 mm (paper model) and 1.4/1.5/1.4
mm (deviation model); quick runs 12.4 mm (IK), 3.3/3.2/4.5 mm and 1.25/1.4/1.3 mm. Before
the simulation-error refit and the circle's operating point (and with the former 2 Hz
band, amplitude 0.5) the quick runs gave 21.3 and 14.0 mm (seed 0): the models' 0.2 Hz gain
was 5-15 % off and the paper model carried the tangent linearisation's 17 mm offset. 3 Hz
tip peaks (motion capture, largest axis), full runs: IK + P 0.108/0.120/0.097 mm, paper
model 0.084/0.066/0.088, deviation model 0.086/0.086/0.190; quick runs 0.208/0.199/0.183,
0.133/0.228/0.141 and 0.159/0.167/0.171 mm: each inverse below IK on 5 of 6 runs (Fig.
14b). Part of every peak is the encoders' quantisation (:data:`QUANTISATION_NOTE`); with
the encoders on the 50:1 motor shafts (``quantisation_check``, 31 urad) the full runs' IK
peaks drop to 0.036-0.044 mm, the inverses' to 0.033-0.056 mm. The identification of the
deviation model is the fragile step: neighbouring servo tunings
(joint-1 Ki = 6000) give, on single seeds, a model whose inverse misses the circle by
~20 mm (seed 0 full) although its validation fit is 96 %.

Data from the IK circle itself (``excitation="circle"``) are not persistently exciting
(``dither=0``: ``identify`` refuses, condition 4e16); with a 0.01-0.05 rad dither the
models fit the held-out revolution badly (y, normal to the circle's plane, is hardly
excited) and their inverses miss the circle by 7-10 cm RMS. Encoder angles as input
(``input_kind="measured"``) give negative validation fits with CVA, N4SID and MOESP,
horizon 10 or 30, with or without D, although ``FK(q_measured)`` alone explains 84-97 % of
the tip: the measured angle is not an exogenous input but another output of the servo
loop (the links' reaction torques move it), so the open-loop assumption of subspace
identification fails; the deviation model's inverse then asks for unreachable targets
(a :class:`~flexarm.errors.FlexarmError` says so).

References
----------
Paper (Maeno et al.), section 5: CVA identification, 10 states, D = 0 (eq. 1, Fig. 5);
Silverman inverse (eqs. 2-6, Fig. 9: poles and zeros interchanged); filtered inverse with a
50 Hz LPF (Figs. 10-12); "the error from the ideal trajectory is within 5 mm in all the
directions" (Fig. 13); the inverse "tracks the trajectory with higher accuracy than ...
inverse kinematics" and "suppressed the resonance frequency component near 3 Hz" (Fig. 14).
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from flexarm.control import PAPER_KP, JointPController
from flexarm.errors import FlexarmError, require_positive
from flexarm.experiments import circle_setup
from flexarm.experiments.result import ExperimentResult, Finding
from flexarm.experiments.summary import controller_summary
from flexarm.ident.excitation import multisine
from flexarm.inversion.filtered import interval_mean
from flexarm.io import write_json
from flexarm.lti import bounded_response, discrete_response
from flexarm.trajectory.sampled import SampledTrajectory

SOURCE = "paper, section 5"
MODELS = ("paper", "deviation")
RUNS = ("ik", "paper", "deviation")
LABELS = {"ik": "IK + P", "paper": "filtered inverse (paper model)",
          "deviation": "filtered inverse (deviation model)"}
EXCITATIONS = ("multisine", "prbs", "circle")
INPUT_KINDS = ("commanded", "measured")
NMP = ("stable", "mirror")
OPERATING_POINTS = ("circle", "data")
FIT_MIN = 90.0
"""Validation fit the finding asks of the identified model [%]."""
SIM_ERROR_MAX = 5e-3
"""Paper, Fig. 13: error of identified model + inverse within 5 mm in x, y and z [m]."""
RAMP_TIME = 0.1
"""Quintic ramp-in of the circle's angular rate in experiment 3 [s], the same for all three
compared runs (IK + P and both inverses; recorded as ``ramp_time`` in the metrics). The
paper's rate step (0 -> 1.25 rad/s at the circle's start) is a kink in the tip target; the
filtered inverse of a model with lightly damped modes near 3 Hz (link 1's sway, zeta 0.013,
and the in-plane servo + arm mode, zeta 0.044) turns it, through the 50 Hz low-pass, into a
correction that leaves the workspace (seeds 0-2: unreachable tip targets on 5 of 6 runs).
0.1 s is 5 periods of the 50 Hz low-pass's cut-off and 0.3 periods of the 3 Hz modes: the
start keeps 94 % of the step's excitation of the modes
(:meth:`~flexarm.trajectory.CircleTrajectory.start_excitation`), so IK + P rings as
after the paper's step, while the inverses' references stay within the workspace.
Experiments 1 and 2 keep the paper's step (its transient is part of their findings)."""



# ---------------------------------------------------------------------------- data
def shaped_multisine(duration: float, dt: float, amplitude, operating_point, period: float,
                     f_band: float = 2.0, floor: float = 0.2, seed: int = 0):
    """Joint references ``q0 + a * (w_low + floor * w_full) / max|.|`` [rad].

    ``w_low`` is a Schroeder multisine over ``[1/period, f_band]`` Hz, ``w_full`` one over
    ``[1/period, Nyquist)`` (independent phases, :func:`flexarm.ident.excitation.multisine`),
    so most of the power lies where the P-controlled arm responds (its joint loops have a
    ~0.5 Hz bandwidth) while the full-band floor keeps the input block Hankel matrix well
    conditioned for a horizon of 30 block rows (a band-limited input alone is not
    persistently exciting: ``identify`` refuses it). Peak per channel: ``amplitude``.

    Returns ``(t, u)`` with t (N,) [s] and u (N, m) [rad]; periodic with ``period``.
    """
    amp = np.asarray(amplitude, dtype=float)
    q0 = np.asarray(operating_point, dtype=float)
    m = q0.size
    f_band = require_positive("f_band", f_band)
    t, w1 = multisine(duration, dt, m, amplitude=1.0, f_min=1.0 / period, f_max=f_band,
                      seed=seed, period=period)
    w = w1
    if floor > 0:
        _, w2 = multisine(duration, dt, m, amplitude=1.0, f_min=1.0 / period,
                          seed=seed + 1, period=period)
        w = w1 + float(floor) * w2
    return t, q0 + amp * w / np.max(np.abs(w), axis=0)


def excitation_references(s, excitation: str = "multisine", quick: bool = False,
                          amplitude: float = 0.3, f_band: float = 1.0, floor: float = 0.2,
                          dither: float = 0.01, period: float | None = None,
                          n_periods: int | None = None, seed: int = 0):
    """Joint references for the identification run: ``(t, q_ref, n_periods)``.

    t (N,) [s] from 0 (the trace starts after the settling phase), q_ref (N, 3) [rad].
    Multisine / PRBS: about the IK pose of the circle centre, peak ``amplitude`` times the
    circle's joint half-ranges, ``period`` s (full 40, quick 20) repeated ``n_periods``
    times (full 4, quick 3). Circle: the IK circle (full 8, quick 4 revolutions) plus a
    full-band multisine dither of peak ``dither`` rad.
    """
    from flexarm.ident.excitation import multisine, prbs
    from flexarm.trajectory import IKJointTrajectory, inverse_kinematics

    if excitation not in EXCITATIONS:
        raise FlexarmError(f"excitation must be one of {', '.join(EXCITATIONS)}, "
                           f"got {excitation!r}")
    dt = s.period
    ikt = IKJointTrajectory(s.circle, elbow=circle_setup.ELBOW)
    qc = ikt.sample(np.linspace(0, s.circle.period, 721))[0]
    half = 0.5 * (qc.max(axis=0) - qc.min(axis=0))
    q0 = inverse_kinematics(s.circle.centre, elbow=circle_setup.ELBOW)
    if excitation == "circle":
        P = s.circle.period
        n = n_periods or (4 if quick else 8)
        t = np.arange(int(round(n * P / dt))) * dt
        q = ikt.sample(t)[0]
        if dither > 0:
            _, w = multisine(t[-1] + dt, dt, 3, amplitude=dither, f_min=1.0 / P, seed=seed,
                             period=P)
            q = q + w
        return t, q, n
    P = period or (20.0 if quick else 40.0)
    n = n_periods or (3 if quick else 4)
    amp = float(amplitude) * half
    if excitation == "multisine":
        t, q = shaped_multisine(n * P, dt, amp, q0, P, f_band=f_band, floor=floor, seed=seed)
        return t, q, n
    hold = max(1, int(round(0.5 / (f_band * dt))))
    N = int(round(P / dt))
    _, w1 = prbs(P, dt, 3, amplitude=1.0, hold=hold, seed=seed)
    _, w2 = prbs(P, dt, 3, amplitude=1.0, hold=1, seed=seed + 1)
    w = w1[:N] + floor * w2[:N]
    w = np.tile(w / np.abs(w).max(axis=0), (n, 1))
    return np.arange(n * N) * dt, q0 + amp * w, n


def collect(s, t, q_ref, kp: float = PAPER_KP, seed_offset: int = 10) -> dict:
    """Run the P loop on the arm with the joint references ``q_ref`` (after ``s.settle``
    seconds at rest at ``q_ref[0]``); returns the sampled ``t`` [s] (from the trace start),
    ``commanded`` (references seen by the loop) and ``measured`` (encoder) joint angles
    [rad] and the motion-capture ``tip`` [m]."""
    tt = np.r_[0.0, s.settle + t]
    ref = SampledTrajectory(tt, np.vstack([q_ref[0], q_ref]))
    sd = replace(s, reference=ref, duration=s.settle + t[-1] + s.period)
    sens = circle_setup.sensors(sd, seed_offset=seed_offset)
    log = circle_setup.simulate(sd, JointPController(ref, kp=kp), sens)
    tail = log.after(s.settle)
    return {"t": tail.t - s.settle, "commanded": ref.sample(tail.t)[0],
            "measured": tail.measurements["encoder"], "tip": tail.measurements["mocap"]}


# ---------------------------------------------------------------------------- models
FRAMES = ("cylindrical", "cartesian")
ARC_RADIUS = 0.8
"""Scale of the cylindrical frame's azimuth [m/rad]: ``arc = ARC_RADIUS * phi`` keeps the
three coordinates in metres (0.8 m: the circle centre's distance from joint 1's axis). Any
constant gives the same linear model up to the scaling of one input and one output."""


AZIMUTH_REF = np.pi / 2
"""Middle of the azimuth branch of the cylindrical frame [rad]: phi in (AZIMUTH_REF - pi,
AZIMUTH_REF + pi], the same in every call (the circle's centre lies at 90 deg, +y)."""


def _check_frame(frame: str) -> None:
    if frame not in FRAMES:
        raise FlexarmError(f"frame must be one of {', '.join(FRAMES)}, got {frame!r}")


def to_frame(p, frame: str = "cylindrical") -> np.ndarray:
    """Points p (3,) or (N, 3) [m] in the deviation model's frame: ``"cartesian"``
    (x, y, z) or ``"cylindrical"`` about joint 1's (vertical) axis: (ARC_RADIUS * phi, rho,
    z) with phi = atan2(y, x) [rad] on the branch around :data:`AZIMUTH_REF` (= theta_1 of
    the rigid arm) and rho = hypot(x, y) [m]."""
    _check_frame(frame)
    p = np.asarray(p, dtype=float)
    if p.shape[-1:] != (3,) or p.ndim > 2:
        raise FlexarmError(f"points must have shape (3,) or (N, 3), got {p.shape}")
    if frame == "cartesian":
        return p
    phi = AZIMUTH_REF + np.angle(np.exp(1j * (np.arctan2(p[..., 1], p[..., 0]) - AZIMUTH_REF)))
    return np.stack([ARC_RADIUS * phi, np.hypot(p[..., 0], p[..., 1]), p[..., 2]], axis=-1)


def from_frame(c, frame: str = "cylindrical") -> np.ndarray:
    """Inverse of :func:`to_frame`: Cartesian points (3,) or (N, 3) [m]."""
    _check_frame(frame)
    c = np.asarray(c, dtype=float)
    if frame == "cartesian":
        return c
    phi = c[..., 0] / ARC_RADIUS
    return np.stack([c[..., 1] * np.cos(phi), c[..., 1] * np.sin(phi), c[..., 2]], axis=-1)


def model_input(kind: str, q, frame: str = "cylindrical") -> np.ndarray:
    """Input of model ``kind`` for joint angles q (N, 3): q itself (``paper``) or the
    rigid-kinematics tip point FK(q) [m] in ``frame`` (``deviation``, :func:`to_frame`)."""
    if kind == "paper":
        return np.asarray(q, dtype=float)
    from flexarm.trajectory import forward_kinematics

    return to_frame(forward_kinematics(q), frame)


def model_output(kind: str, tip, frame: str = "cylindrical") -> np.ndarray:
    """Output of model ``kind`` for tip positions (N, 3) [m]: the tip itself (``paper``) or
    the tip in ``frame`` (``deviation``)."""
    return np.asarray(tip, dtype=float) if kind == "paper" else to_frame(tip, frame)


def signal_names(kind: str, frame: str = "cylindrical") -> tuple[tuple, tuple]:
    """(input names, output names) of model ``kind``."""
    if kind == "paper":
        return ("q1", "q2", "q3"), ("x", "y", "z")
    if frame == "cartesian":
        return ("px", "py", "pz"), ("x", "y", "z")
    return ("p_arc", "p_rho", "p_z"), ("arc", "rho", "z")


def identify_model(data: dict, kind: str, input_kind: str = "commanded", order: int = 10,
                   method: str = "cva", horizon: int = 30, n_periods: int = 4,
                   refit: bool = True, frame: str = "cylindrical"):
    """Identify model ``kind`` from the record; returns ``(model, estimation, validation)``
    (:class:`flexarm.ident.IOData`, validation = the last of ``n_periods`` periods).

    ``refit``: keep the subspace A and C and re-estimate B for the least simulation error
    on the estimation data (``identify(..., focus="simulation")``). ``frame``: coordinates
    of the deviation model (:func:`to_frame`).
    """
    from flexarm.ident import identify, make_iodata

    inames, onames = signal_names(kind, frame)
    rec = make_iodata(model_input(kind, data[input_kind], frame),
                      model_output(kind, data["tip"], frame),
                      dt=float(data["t"][1] - data["t"][0]), input_names=inames,
                      output_names=onames)
    est, val = rec.detrend().split(1.0 / n_periods)
    model = identify(est, order=order, method=method, include_d=False, horizon=horizon,
                     focus="simulation" if refit else "prediction")
    return model, est, val


def circle_operating_point(s, log, kind: str, frame: str = "cylindrical"):
    """Operating point ``(u0, y0)`` of model ``kind`` on the circle, from the IK + P run.

    Means over the last whole revolutions of the IK run: ``u0`` of the model input (the IK
    joint references [rad], or their rigid kinematics = the circle's centre [m]) and ``y0``
    of the motion-capture tip [m]. None if the run has no whole revolution. Over whole
    revolutions of a periodic motion the means are related by the model's DC gain only, so
    ``(u0, y0)`` is a valid operating point of the linear model; unlike the excitation's
    means it holds the circle's own mean tip sag and kinematic curvature (a joint-space
    linearisation about the centre pose puts the circle 17 mm off in y: moving along x at
    constant y asks for more reach, which the tangent model reads as y).
    """
    n_rev = int(np.floor((s.duration - s.settle) / s.circle.period + 1e-9))
    if n_rev < 1:
        return None
    t0 = s.duration - n_rev * s.circle.period
    tail = log.after(t0)
    keep = tail.t < t0 + n_rev * s.circle.period - 1e-9
    u = model_input(kind, s.reference.sample(tail.t[keep])[0], frame)
    return u.mean(axis=0), model_output(kind, tail.measurements["mocap"][keep], frame).mean(axis=0)


def build_inverse(model, cutoff_hz: float = 50.0, nmp: str = "stable",
                  filter_order: int | None = None):
    """``(Gc, Gmp, silverman, filtered, n_unstable)``: continuous ZOH equivalent, closest
    minimum-phase model, the Silverman inverse and filtered inverse (of Gmp for
    ``nmp="mirror"``, of Gc itself for ``"stable"``: its unstable poles -- the unstable
    zeros of Gc -- are then handled by running it non-causally, see
    :func:`~flexarm.lti.bounded_response`), and the number of
    unstable zeros of Gc."""
    from flexarm.inversion import closest_minimum_phase, filtered_inverse, silverman_inverse

    if nmp not in NMP:
        raise FlexarmError(f"nmp must be one of {', '.join(NMP)}, got {nmp!r}")
    gc = model.to_continuous()
    inv_c = silverman_inverse(gc)
    n_bad = int(inv_c.unstable_zeros.size)
    gmp = closest_minimum_phase(gc)
    inv = silverman_inverse(gmp) if nmp == "mirror" else inv_c
    fi = filtered_inverse(inv, cutoff_hz=cutoff_hz, order=filter_order,
                          allow_unstable=nmp == "stable")
    return gc, gmp, inv, fi, n_bad


def references(s, kind: str, model, fi, fine_dt: float = 1e-3,
               hold_advance: bool = True, tail: float = 0.5,
               frame: str = "cylindrical") -> SampledTrajectory:
    """Joint references [rad] for the circle (after ``s.settle`` s at its first point) from
    the filtered inverse of model ``kind``, on a ``fine_dt`` grid (see the module notes)."""
    from flexarm.trajectory import DelayedTrajectory, inverse_kinematics

    # the antistable part is integrated backward from a rest state at the grid's end, which
    # the moving circle is not in: extend the grid by ``tail`` (>= 10 time constants of the
    # slowest unstable pole of H) and cut it off before use
    ev = np.linalg.eigvals(np.asarray(fi.system.A))
    slow = np.min(np.real(ev[np.real(ev) > 0]), initial=np.inf)
    tail = max(float(tail), 10.0 / slow if np.isfinite(slow) else 0.0)
    tf = np.arange(int(round((s.duration + tail) / fine_dt)) + 1) * fine_dt
    r = model_output(kind, DelayedTrajectory(s.circle, s.settle).sample(tf)[0], frame)
    u = model.u_offset + bounded_response(fi.system, tf, r - model.y_offset)
    if hold_advance:
        u = interval_mean(u, int(round(s.period / fine_dt)))
    keep = tf <= s.duration + 2 * s.period + 1e-9
    tf, u = tf[keep], u[keep]
    if kind == "paper":
        q = u
    else:
        try:
            q = inverse_kinematics(from_frame(u, frame), elbow=circle_setup.ELBOW)
        except FlexarmError as exc:
            raise FlexarmError(f"the inverse of the {kind} model asks for a tip target the "
                               f"arm cannot reach ({exc}); the identified model is not "
                               "usable for inversion (see its validation fit)") from None
    return SampledTrajectory(tf, q, shift=0.5 * s.period if hold_advance else 0.0)


def model_tracking(s, kind: str, model, ref: SampledTrajectory,
                   frame: str = "cylindrical") -> dict:
    """Identified (discrete) model driven by the inverse's references at the loop samples:
    ``t`` (from the circle start) [s], tip ``y`` and error ``e = y - circle`` (K, 3) [m]
    (Cartesian)."""
    tk = np.arange(int(round(s.duration / s.period))) * s.period
    u = model_input(kind, ref.sample(tk)[0], frame) - model.u_offset
    y = discrete_response((model.A, model.B, model.C, model.D), u) + model.y_offset
    if kind != "paper":
        y = from_frame(y, frame)
    keep = tk >= s.settle - 1e-9
    ideal = s.circle.sample(tk[keep] - s.settle)[0]
    return {"t": tk[keep] - s.settle, "y": y[keep], "e": y[keep] - ideal}


def _c(z) -> list:
    return [[float(np.real(v)), float(np.imag(v))] for v in np.atleast_1d(z)]


def _set_distance(a, b) -> float:
    """Largest relative distance from a point of ``a`` to the nearest of ``b``."""
    a, b = np.atleast_1d(a), np.atleast_1d(b)
    if a.size == 0:
        return 0.0
    return float(max(np.min(np.abs(b - z)) / max(abs(z), 1.0) for z in a))


def pole_zero_check(gmp, inv) -> dict:
    """Fig. 9: the inverse's poles are the model's zeros and its zeros the model's poles.

    Returns the model's poles and zeros, the inverse's poles (the ``sum r`` integrator-chain
    poles at the origin removed) and zeros, and the largest relative mismatches."""
    from flexarm.inversion import invariant_zeros

    A = np.asarray(gmp.A)
    poles = np.linalg.eigvals(A)
    zeros = invariant_zeros(gmp, n_zeros=inv.zeros.size) if inv.zeros.size else inv.zeros
    ip = np.linalg.eigvals(inv.A)
    nr = sum(inv.relative_degree)
    ip = ip[np.argsort(np.abs(ip))][nr:]  # drop the chain poles at the origin
    iz = invariant_zeros((inv.A, inv.B, inv.C, inv.D), n_zeros=A.shape[0])
    return {"model_poles": poles, "model_zeros": zeros, "inverse_poles": ip,
            "inverse_zeros": iz,
            "poles_vs_zeros": max(_set_distance(ip, zeros), _set_distance(zeros, ip)),
            "zeros_vs_poles": max(_set_distance(iz, poles), _set_distance(poles, iz))}


def motor_encoder_gear_ratio(model) -> np.ndarray:
    """Gear ratio between each motor and its joint of ``model`` (N,): the paper's encoders
    sit on the motor shafts (section 2: "the motor shaft encoder"), so each count is 1/n of
    a pulse at the joint."""
    return np.array([float(j.motor.gear_ratio) for j in model.description.joints])


def _ratio_text(g) -> str:
    g = np.atleast_1d(g)
    return f"{g[0]:g}:1" if np.all(g == g[0]) else "(" + ", ".join(f"{v:g}" for v in g) + "):1"


QUANTISATION_NOTE = (
    "encoder quantisation: with the paper's 1000 pulse/rev (x4) read at the joint, each "
    "1.57 mrad count steps the P loop's velocity command by Kp r = 4.7 mrad/s and keeps "
    "link 1's sway (2.83 Hz, zeta 0.013) ringing at about 0.1 mm during the whole circle, "
    "in every run alike; a feedforward cannot remove it, only the part the references "
    "excite (the circle's start), which the filtered inverse cancels")
"""The share of the 3 Hz tip peaks that no reference changes (joint-side encoders)."""


def quantisation_free_peaks(s, refs: dict, kp: float = PAPER_KP) -> dict:
    """The three circle runs (IK + P, both inverses' ``refs``) once more with the encoders
    on the motor shafts (:func:`motor_encoder_gear_ratio`), same sensor noise sequence.

    Returns ``{run: {"encoder_gear_ratio", "encoder_resolution_rad", "tip_peak_3hz_m",
    "true_tip_peak_3hz_m", "rms_error_m"}}`` (peaks: largest over x, y, z of the motion
    capture / noise-free tip spectra, as the main runs), or {} when the setup's encoders
    already are on the motor shafts.
    """
    g = motor_encoder_gear_ratio(s.model)
    if np.array_equal(np.broadcast_to(s.encoder_gear_ratio, g.shape), g):
        return {}
    sq = replace(s, encoder_gear_ratio=g)
    out = {}
    for kind in RUNS:
        ref = s.reference if kind == "ik" else refs[kind]
        si = replace(sq, reference=ref)
        sens = circle_setup.sensors(si, seed_offset=0)
        log = circle_setup.simulate(si, JointPController(ref, kp=kp), sens)
        r = circle_setup.analyse(si, log, circle_setup.gauge_of(sens))
        out[kind] = {"encoder_gear_ratio": g.tolist(),
                     "encoder_resolution_rad": np.broadcast_to(sens[0].resolution,
                                                               g.shape).tolist(),
                     "tip_peak_3hz_m": max(r["tip_peak_3hz_m"].values()),
                     "true_tip_peak_3hz_m": max(r["true_tip_peak_3hz_axes_m"].values()),
                     "rms_error_m": r["rms_error_m"]}
    return out


# ---------------------------------------------------------------------------- run
def run(robot="gifu-3dof", out: str | Path | None = None, seed: int = 0, quick: bool = False,
        order: int = 10, method: str = "cva", horizon: int = 30,
        input_kind: str = "commanded", excitation: str = "multisine", amplitude: float = 0.3,
        f_band: float = 1.0, floor: float = 0.2, dither: float = 0.01,
        cutoff_hz: float = 50.0, filter_order: int | None = None, nmp: str = "stable",
        kp: float = PAPER_KP, fine_dt: float = 1e-3,
        hold_advance: bool = True, refit: bool = True, operating_point: str = "circle",
        ramp_time: float = RAMP_TIME, quantisation_check: bool = True,
        frame: str = "cylindrical",
        **opts) -> ExperimentResult:
    """Run experiment 3 (identification, filtered inverse, three circle runs).

    Parameters
    ----------
    robot, out, seed, quick : as :func:`flexarm.experiments.ik.run` (quick: 1.5 circle
        periods and a shorter excitation, 3 periods of 20 s instead of 4 of 40 s).
    order, method, horizon : identification (paper: 10 states, CVA; horizon 30 block rows).
    input_kind : ``"commanded"`` (joint references, default) or ``"measured"`` (encoder).
    excitation : ``"multisine"`` (default), ``"prbs"`` or ``"circle"`` (see module notes);
        amplitude (fraction of the circle's joint half-ranges), f_band [Hz], floor (relative
        full-band part) and dither [rad] shape it.
    cutoff_hz : low-pass cutoff of the filtered inverse [Hz] (paper: 50).
    filter_order : order of the Butterworth low-pass (default: the relative degree, 1).
    nmp : how the model's unstable zeros are treated: ``"stable"`` (default) runs the
        filtered inverse of the identified model non-causally (stable inversion; the
        circle is known in advance), ``"mirror"`` inverts the closest minimum-phase model
        as the paper (whose all-pass factors lag the circle by ~0.05 rad here).
    kp : joint P gain [(rad/s)/rad] (paper: 3).
    fine_dt : grid of the off-line filtered inverse [s]; hold_advance: sample the
        reference half a period ahead.
    refit : re-estimate B of the subspace model for the least simulation error (default;
        False: B from the subspace projection, 5-15 % gain errors at the circle's 0.2 Hz).
    operating_point : ``"circle"`` (default): the inverted models work about the means of
        the IK run over its whole revolutions (:func:`circle_operating_point`);
        ``"data"``: about the identification data's means (the centre pose).
    frame : coordinates of the deviation model's target and tip, ``"cylindrical"`` about
        joint 1's axis (default) or ``"cartesian"`` (see the module notes, :func:`to_frame`).
    ramp_time : smooth ramp-in of the circle's rate [s] for all three circle runs
        (default :data:`RAMP_TIME`; 0: the paper's rate step, see :data:`RAMP_TIME`).
    quantisation_check : run the three circles once more with the encoders on the motor
        shafts (:func:`motor_encoder_gear_ratio`; joint resolution 2 pi / (4000 n), 31 urad
        for gifu-3dof's 50:1 gears) and report their 3 Hz tip peaks beside the main ones
        (``runs[...]["quantisation_free"]``): the share of the 3 Hz component set by the
        encoder quantisation, which no feedforward removes (see :data:`QUANTISATION_NOTE`).
        Skipped when ``encoder_gear_ratio`` already is that ratio.
    opts : passed to :func:`flexarm.experiments.circle_setup.setup` (e.g. ``encoder_gear_ratio``).

    Outputs in ``out``: ``fig5_validation.png``, ``fig9_pole_zero.png``,
    ``fig10_bode.png``, ``fig12_filtered_bode.png``, ``fig13_sim_error.png``,
    ``fig14_inverse_tip.png`` and ``metrics.json``.
    """
    if input_kind not in INPUT_KINDS:
        raise FlexarmError(f"input_kind must be one of {', '.join(INPUT_KINDS)}, "
                           f"got {input_kind!r}")
    _check_frame(frame)
    if operating_point not in OPERATING_POINTS:
        raise FlexarmError(f"operating_point must be one of {', '.join(OPERATING_POINTS)}, "
                           f"got {operating_point!r}")
    t_start = time.perf_counter()
    s = circle_setup.setup(robot, seed=seed, quick=quick, ramp_time=ramp_time, **opts)

    # 1. IK + P (experiment 1)
    logs, res = {}, {}
    sens = circle_setup.sensors(s, seed_offset=0)
    logs["ik"] = circle_setup.simulate(s, JointPController(s.reference, kp=kp), sens)
    res["ik"] = circle_setup.analyse(s, logs["ik"], circle_setup.gauge_of(sens))

    # 2. identification data
    t, q, n_per = excitation_references(s, excitation, quick, amplitude, f_band, floor,
                                        dither, seed=seed)
    data = collect(s, t, q, kp=kp)

    # 3.-5. models, inverses, references
    ident, inv_info, refs, track = {}, {}, {}, {}
    for kind in MODELS:
        model, est, val = identify_model(data, kind, input_kind, order, method, horizon, n_per,
                                         refit, frame)
        ident[kind] = {"model": model, "est": est, "val": val}
        op = (circle_operating_point(s, logs["ik"], kind, frame) if operating_point == "circle"
              else None)
        if op is not None:  # the same dynamics about the circle's operating point
            model = replace(model, u_offset=op[0], y_offset=op[1])
        ident[kind]["circle_model"] = model
        gc, gmp, inv, fi, n_bad = build_inverse(model, cutoff_hz, nmp, filter_order)
        inv_info[kind] = {"gc": gc, "gmp": gmp, "inv": inv, "fi": fi, "n_unstable": n_bad,
                          "pz": pole_zero_check(gc if nmp == "stable" else gmp, inv)}
        refs[kind] = references(s, kind, model, fi, fine_dt, hold_advance, frame=frame)
        track[kind] = model_tracking(s, kind, model, refs[kind], frame)
        other = "mirror" if nmp == "stable" else "stable"  # the other treatment, for metrics
        fi_o = build_inverse(model, cutoff_hz, other, filter_order)[3]
        e_o = model_tracking(s, kind, model, references(s, kind, model, fi_o, fine_dt,
                                                        hold_advance, frame=frame), frame)["e"]
        inv_info[kind]["sim_error_other"] = {"nmp": other,
                                             "sim_error_max_m": float(np.max(np.abs(e_o)))}

    # 6. the references on the nonlinear arm
    for kind in MODELS:
        si = replace(s, reference=refs[kind])
        sens = circle_setup.sensors(si, seed_offset=0)  # common random numbers, see _metrics
        logs[kind] = circle_setup.simulate(si, JointPController(refs[kind], kp=kp), sens)
        res[kind] = circle_setup.analyse(si, logs[kind], circle_setup.gauge_of(sens))

    fine = quantisation_free_peaks(s, refs, kp) if quantisation_check else {}
    metrics = _metrics(s, data, ident, inv_info, track, res, dict(
        order=order, method=method, horizon=horizon, input_kind=input_kind,
        excitation=excitation, amplitude=amplitude, cutoff_hz=cutoff_hz,
        filter_order=filter_order, nmp=nmp, kp=kp,
        n_periods=n_per, hold_advance=hold_advance, refit=refit,
        operating_point=operating_point, ramp_time=ramp_time,
        ramp_step_excitation_3hz=float(s.circle.start_excitation(circle_setup.F1)),
        frame=frame,
        encoder_gear_ratio=np.asarray(s.encoder_gear_ratio).tolist()), fine)
    figures = {}
    d = circle_setup.out_dir(out)
    if d is not None:
        from flexarm.experiments import inverse_plots as plots

        figures = plots.all_figures(d, s, ident, inv_info, track, logs, LABELS)
    metrics["runtime_s"] = time.perf_counter() - t_start
    findings = findings_inverse(metrics)
    if d is not None:
        write_json(d / "metrics.json", metrics)
    return ExperimentResult("inverse", metrics, figures, findings)


def _metrics(s, data, ident, inv_info, track, res, settings, fine) -> dict:
    from flexarm.ident.validation import compare

    m = {"experiment": "inverse", **settings,
         "periods": (s.duration - s.settle) / s.circle.period,
         "identification_samples": int(data["t"].size),
         "input_reason": ("commanded joint references: the inverse's output replaces them as "
                          "the P loop's reference, so the model must include the loop's lag "
                          "and the links' gravity sag" if settings["input_kind"] ==
                          "commanded" else "measured encoder angles, as the paper")}
    models = {}
    for kind in MODELS:
        mod = ident[kind]["model"]
        cv = compare(mod, ident[kind]["val"])
        ce = compare(mod, ident[kind]["est"])
        info = inv_info[kind]
        e = track[kind]["e"]
        pz = info["pz"]
        fi = info["fi"]
        models[kind] = {
            "fit_percent": cv.fit_percent.tolist(),
            "input_names": list(ident[kind]["val"].input_names),
            "output_names": list(ident[kind]["val"].output_names),
            "fit_percent_estimation": ce.fit_percent.tolist(),
            "vaf_percent": cv.vaf_percent.tolist(),
            "poles_discrete": _c(mod.poles),
            "poles": _c(np.linalg.eigvals(np.asarray(info["gc"].A))),
            "pole_frequencies_hz": sorted(float(v) for v in
                                          np.abs(np.linalg.eigvals(np.asarray(info["gc"].A)))
                                          / (2 * np.pi)),
            "zeros": _c(info["inv"].zeros),
            "unstable_zeros": info["n_unstable"],
            "relative_degree": list(info["inv"].relative_degree),
            "inverse_poles": _c(pz["inverse_poles"]),
            "inverse_poles_vs_model_zeros": pz["poles_vs_zeros"],
            "inverse_zeros_vs_model_poles": pz["zeros_vs_poles"],
            "filtered_inverse_poles_max_real": float(np.max(np.real(fi.poles))),
            "sim_error_max_m": float(np.max(np.abs(e))),
            "sim_error_axis_max_m": dict(zip("xyz", np.max(np.abs(e), axis=0).tolist())),
            "sim_error_norm_max_m": float(np.max(np.linalg.norm(e, axis=1))),
            "sim_error_rms_m": float(np.sqrt(np.mean(np.sum(e**2, axis=1)))),
            "sim_error_other_nmp": info["sim_error_other"],
            "u_offset": mod.u_offset.tolist(), "y_offset": mod.y_offset.tolist(),
            "circle_u_offset": ident[kind]["circle_model"].u_offset.tolist(),
            "circle_y_offset": ident[kind]["circle_model"].y_offset.tolist(),
            "singular_values": mod.singular_values[:20].tolist(),
        }
    p = models["paper"]
    m.update({"fit_percent": p["fit_percent"], "sim_error_max_m": p["sim_error_max_m"],
              "poles": p["poles"], "zeros": p["zeros"],
              "unstable_zeros": p["unstable_zeros"], "models": models})
    runs = {}
    for kind in RUNS:
        r = res[kind]
        runs[kind] = {**circle_setup.trajectory_keys(r), "tip_peak_3hz_m": r["tip_peak_3hz_m"],
                      "tip_peak_7hz_m": r["tip_peak_7hz_m"], "resonance_hz": r["resonance_hz"],
                      "true_tip": r["true_tip"],
                      "true_tip_peak_3hz_m": max(r["true_tip_peak_3hz_axes_m"].values()),
                      "true_tip_peak_7hz_m": max(r["true_tip_peak_7hz_axes_m"].values())}
        if "tip_noise_floor_m" in r:
            runs[kind]["tip_noise_floor_max_m"] = max(r["tip_noise_floor_m"].values())
        if kind in fine:
            runs[kind]["quantisation_free"] = fine[kind]
    if fine:
        m["quantisation_note"] = QUANTISATION_NOTE
    m["runs"] = runs
    m["sensor_noise"] = ("the three circle runs see the same sensor noise sequence (common "
                         "random numbers): their spectra differ by the motion only")
    m["controllers"] = {LABELS[k]: controller_summary(res[k]) for k in RUNS}
    return m


# ---------------------------------------------------------------------------- findings
def findings_inverse(m: dict) -> list[Finding]:
    """The paper's claims of section 5 beside our numbers."""
    c = m["controllers"]
    ik = c[LABELS["ik"]]
    out = []
    for kind, name in (("paper", "paper's model"), ("deviation", "deviation model")):
        fit = m["models"][kind]["fit_percent"]
        out.append(Finding(f"identified model ({name}) fits the validation data (>= 90 %)",
                           ", ".join(f"{a}: {v:.1f} %" for a, v in
                                     zip(m["models"][kind]["output_names"], fit)),
                           min(fit) >= FIT_MIN, SOURCE + ", Fig. 5"))
    for kind, name in (("paper", "paper's model"), ("deviation", "deviation model")):
        ax = m["models"][kind]["sim_error_axis_max_m"]
        out.append(Finding(f"filtered inverse + identified model ({name}) reproduce the "
                           "circle within 5 mm in x, y and z",
                           ", ".join(f"{a}: {v * 1e3:.2f} mm" for a, v in ax.items()),
                           max(ax.values()) <= SIM_ERROR_MAX, SOURCE + ", Fig. 13"))
    for kind in ("paper", "deviation"):
        r = c[LABELS[kind]]
        out.append(Finding(f"{LABELS[kind]} on the arm: RMS error at most half of IK's",
                           f"{r['rms_error_m'] * 1e3:.2f} mm vs {ik['rms_error_m'] * 1e3:.2f} mm",
                           r["rms_error_m"] <= 0.5 * ik["rms_error_m"], SOURCE + ", Fig. 14a"))
        run = m["runs"][kind]
        floor = run.get("tip_noise_floor_max_m", float("nan"))
        ours = (f"{r['peak_3hz'] * 1e3:.3f} mm vs {ik['peak_3hz'] * 1e3:.3f} mm "
                f"(spectrum noise floor {floor * 1e3:.3f} mm; noise-free tip "
                f"{run['true_tip_peak_3hz_m'] * 1e3:.3f} vs "
                f"{m['runs']['ik']['true_tip_peak_3hz_m'] * 1e3:.3f} mm)")
        if "quantisation_free" in run:
            qf, qi = run["quantisation_free"], m["runs"]["ik"]["quantisation_free"]
            ours += (f"; encoders on the {_ratio_text(qf['encoder_gear_ratio'])} motor "
                     f"shafts ({max(qf['encoder_resolution_rad']) * 1e6:.0f} urad or finer, "
                     f"quantisation negligible): {qf['tip_peak_3hz_m'] * 1e3:.3f} vs "
                     f"{qi['tip_peak_3hz_m'] * 1e3:.3f} mm")
        out.append(Finding(f"{LABELS[kind]} on the arm: 3 Hz tip peak below IK's", ours,
                           r["peak_3hz"] < ik["peak_3hz"], SOURCE + ", Fig. 14b"))
    mp = m["models"]["paper"]
    ok = mp["inverse_poles_vs_model_zeros"] < 1e-3 and mp["inverse_zeros_vs_model_poles"] < 1e-3
    out.append(Finding("the inverse's poles are the model's zeros (and its zeros the poles)",
                       f"relative mismatch {mp['inverse_poles_vs_model_zeros']:.1e} / "
                       f"{mp['inverse_zeros_vs_model_poles']:.1e}", ok, SOURCE + ", Fig. 9"))
    return out
