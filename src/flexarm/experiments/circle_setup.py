"""Shared machinery of experiments 1 and 2: the paper's circle on the simulated arm.

Set-up (paper, sections 2-4): the rigid-arm IK (eq. 3.13, theta_3 = +acos branch, i.e.
``elbow="down"`` in :func:`flexarm.trajectory.inverse_kinematics`) turns the circle
(r = 0.15 m, centre (0, 0.8, 0.5) m, xz-plane, 1.25 rad/s) into joint references; the
arm rests at the circle's first point (static equilibrium under gravity) and the loop
first holds that point for ``settle`` seconds, then traces the circle starting from rest
(the angular rate steps to 1.25 rad/s, as the paper). Loop at T = 0.01 s with 1000 pulse/rev
encoders (x4), root strain gauges (2-gauge method, amplifier output in V) and a 100 Hz
motion-capture marker; the tip metrics and spectra use the motion-capture data, the
strain spectra the amplifier outputs.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flexarm.analysis import (
    amplitude_spectrum,
    circle_metrics,
    dominant_resonance,
    peak_amplitude,
    peak_frequency,
)
from flexarm.errors import FlexarmError
from flexarm.sim.loop import DEFAULT_PERIOD, LoopLog, run_loop
from flexarm.sim.sensors import Encoder, MotionCapture, StrainGauge, gear_ratios
from flexarm.trajectory import CircleTrajectory, DelayedTrajectory, IKJointTrajectory

ELBOW = "down"
"""IK branch of the paper: eq. (3.13) gives theta_3 = acos(...) >= 0."""
RESONANCE_BAND = (1.5, 15.0)
"""Band searched for resonance peaks [Hz] (above the circle's 0.2 Hz and its harmonics)."""
F1, BAND1 = 3.0, 1.0
"""The paper's first resonance [Hz] and the half-band used for its peak amplitude."""
F2, BAND2 = 7.0, 1.5
"""The paper's second peak [Hz] and half-band."""
STRAIN_CHANNELS = {"link1": 0, "link2": 3}
"""Channels (in-plane bending at the root of links 1 and 2) of the default gauge wiring."""


@dataclass
class CircleSetup:
    """Everything a circle run needs; built by :func:`setup`."""

    model: object
    circle: CircleTrajectory
    reference: DelayedTrajectory
    settle: float
    duration: float
    period: float
    seed: int
    gauge_polarity: np.ndarray
    strain_range: dict = field(default_factory=dict)
    plant_factory: object = None
    opts: dict = field(default_factory=dict)
    encoder_gear_ratio: float | np.ndarray = 1.0


def load(robot):
    """An arm model from a preset name / YAML path, or the model itself."""
    if hasattr(robot, "mass_matrix"):
        return robot
    from flexarm.dynamics import load_model

    return load_model(robot)


def make_plant(model, factory=None):
    """The simulator (``flexarm.sim.simulator``) for ``model``, or ``factory(model)``."""
    if factory is not None:
        return factory(model)
    try:
        from flexarm.sim import simulator
    except ModuleNotFoundError as exc:  # pragma: no cover - while the simulator is absent
        raise FlexarmError("the arm simulator (flexarm.sim.simulator) is not installed") from exc
    for name in ("ArmPlant", "ArmSimulator", "Simulator", "FlexArmPlant"):
        cls = getattr(simulator, name, None)
        if cls is not None:
            return cls(model)
    raise FlexarmError("flexarm.sim.simulator offers no plant class")  # pragma: no cover


def setup(robot="gifu-3dof", seed: int = 0, quick: bool = False, periods: float | None = None,
          settle: float = 1.0, ramp_time: float = 0.0, period: float = DEFAULT_PERIOD,
          plant_factory=None, elbow: str = ELBOW, strain_range="auto",
          encoder_gear_ratio=1.0, **opts) -> CircleSetup:
    """Build model, circle and joint reference. ``periods``: circle revolutions (full: 3,
    quick: 1.5).

    ``encoder_gear_ratio``: motor turns per joint turn seen by the 1000 pulse/rev encoders
    (:class:`flexarm.sim.sensors.Encoder`; one number or one per joint). Default 1: the
    paper's resolution referred to the joint, 2 pi / 4000 = 1.57 mrad, whose count steps
    through the P loop keep the lightly damped 3 Hz modes ringing during the circle (the
    resonance of Fig. 4b). The
    preset's gear ratio (50) puts the encoder on the motor shaft: 31 urad, quantisation
    then negligible.

    ``strain_range``: full-scale range of the strain amplifiers [indicated microstrain at
    5 V]. ``"auto"`` (default): the standard range with which the paper's K_S = 0.4 about
    triples the damping of the closed-loop mode nearest 3 Hz (paper: the 3 Hz peak
    "significantly suppressed"; :func:`flexarm.control.joint.strain_amplifier_range`);
    when DSFB cannot reach that mode, the lowest mode it acts on is used instead (recorded
    in the metrics). A number: that range.
    """
    from flexarm.control import dsfb_polarity
    from flexarm.control.joint import strain_amplifier_range

    model = load(robot)
    if int(model.n_joints) != 3:
        raise FlexarmError(f"the circle experiments need the 3-joint spatial arm; robot has "
                           f"{model.n_joints} joints")
    circle = CircleTrajectory(ramp_time=ramp_time)
    ref = DelayedTrajectory(IKJointTrajectory(circle, elbow=elbow), settle)
    n_per = (1.5 if quick else 3.0) if periods is None else float(periods)
    duration = settle + n_per * circle.period
    # gauge polarity wired so that DSFB damps (Luo), found from the model at the centre pose
    from flexarm.trajectory import inverse_kinematics

    th_c = inverse_kinematics(circle.centre, elbow=elbow)
    pol = np.ones(6)
    for link, joint in ((0, 1), (1, 2)):
        pol[3 * link] = dsfb_polarity(model, th_c, joint=joint, link=link, component=0)
    info = {"requested": strain_range}
    if strain_range == "auto":
        from flexarm.control.joint import dsfb_controllable_mode

        try:
            R, vpu, fac = strain_amplifier_range(model, th_c, F1)
            info.update(target_mode_hz=F1, note="K_S = 0.4 about triples the damping of the "
                        "closed-loop mode nearest 3 Hz")
        except FlexarmError as exc:
            f_t = dsfb_controllable_mode(model, th_c)
            R, vpu, fac = strain_amplifier_range(model, th_c, f_t)
            info.update(target_mode_hz=f_t, note=f"{exc}; K_S = 0.4 scaled instead on the "
                        f"lowest mode DSFB acts on ({f_t:.2f} Hz)")
        info.update(range_ue=R, volts_per_microstrain=vpu, predicted_damping_factor=fac)
    else:
        R = float(strain_range)
        if not R > 0:
            raise FlexarmError(f"strain_range must be 'auto' or a positive number, got "
                               f"{strain_range!r}")
        info.update(range_ue=R, volts_per_microstrain=5.0 / R)
    return CircleSetup(model, circle, ref, settle, duration, period, seed, pol, info,
                       plant_factory, opts,
                       gear_ratios(encoder_gear_ratio, "encoder_gear_ratio"))


def sensors(s: CircleSetup, seed_offset: int = 0):
    """Encoder, strain gauges and motion capture of the paper's rig (seeded)."""
    base = np.random.SeedSequence([s.seed, seed_offset]).spawn(2)
    return [Encoder(gear_ratio=s.encoder_gear_ratio),
            StrainGauge(polarity=s.gauge_polarity,
                        volts_per_microstrain=s.strain_range["volts_per_microstrain"],
                        seed=int(base[0].generate_state(1)[0])),
            MotionCapture(seed=int(base[1].generate_state(1)[0]))]


def gauge_of(sensor_list) -> StrainGauge:
    return next(x for x in sensor_list if isinstance(x, StrainGauge))


def simulate(s: CircleSetup, controller, sensor_list) -> LoopLog:
    """Run ``controller`` on the arm from rest at the circle's first point."""
    model = s.model
    th0 = s.reference.sample(0.0)[0]
    x0 = np.r_[model.equilibrium(th0), np.zeros(int(model.nq))]
    plant = make_plant(model, s.plant_factory)
    return run_loop(plant, controller, s.duration, sensors=sensor_list, period=s.period, x0=x0)


def analyse(s: CircleSetup, log: LoopLog, gauge: StrainGauge) -> dict:
    """Trajectory metrics, tip and strain spectra of one run (after the settling phase)."""
    tail = log.after(s.settle)
    t = tail.t - s.settle
    tip = tail.measurements["mocap"]
    m = circle_metrics(tip, s.circle, t)
    m["true_tip"] = {k: v for k, v in circle_metrics(tail.tip, s.circle, t).items()
                     if k.endswith("_m")}
    f, A = amplitude_spectrum(tip, log.fs)
    m["resonance_hz"] = {ax: dominant_resonance(f, A[:, k], *RESONANCE_BAND)
                         for k, ax in enumerate("xyz")}
    ft, At = amplitude_spectrum(tail.tip, log.fs)
    m["resonance_true_tip_hz"] = {ax: dominant_resonance(ft, At[:, k], *RESONANCE_BAND)
                                  for k, ax in enumerate("xyz")}
    m["true_tip_peak_3hz_axes_m"] = {ax: peak_amplitude(ft, At[:, k], F1, BAND1)
                                     for k, ax in enumerate("xyz")}
    m["true_tip_peak_7hz_axes_m"] = {ax: peak_amplitude(ft, At[:, k], F2, BAND2)
                                     for k, ax in enumerate("xyz")}
    m["tip_peak_3hz_m"] = {ax: peak_amplitude(f, A[:, k], F1, BAND1) for k, ax in enumerate("xyz")}
    m["tip_peak_7hz_m"] = {ax: peak_amplitude(f, A[:, k], F2, BAND2) for k, ax in enumerate("xyz")}
    band = (f >= RESONANCE_BAND[0]) & (f <= RESONANCE_BAND[1])
    m["tip_noise_floor_m"] = {ax: float(np.median(A[band, k])) for k, ax in enumerate("xyz")}
    strain = tail.measurements["strain"]
    fs_, As = amplitude_spectrum(strain, log.fs)
    m["strain_peak_3hz_v"] = {}
    m["strain_peak_7hz_v"] = {}
    m["strain_resonance_hz"] = {}
    for name, ch in STRAIN_CHANNELS.items():
        m["strain_peak_3hz_v"][name] = peak_amplitude(fs_, As[:, ch], F1, BAND1)
        m["strain_peak_7hz_v"][name] = peak_amplitude(fs_, As[:, ch], F2, BAND2)
        m["strain_resonance_hz"][name] = [peak_frequency(fs_, As[:, ch], F1, BAND1),
                                          peak_frequency(fs_, As[:, ch], F2, BAND2)]
    bs = (fs_ >= RESONANCE_BAND[0]) & (fs_ <= RESONANCE_BAND[1])
    m["strain_noise_floor_v"] = {name: float(np.median(As[bs, ch]))
                                 for name, ch in STRAIN_CHANNELS.items()}
    m["strain_mean_ue"] = {name: float(np.mean(gauge.to_microstrain(strain)[:, ch]))
                           for name, ch in STRAIN_CHANNELS.items()}
    qd = log.qd if log.qd is not None else np.diff(log.q, axis=0) / log.period
    m["peak_joint_velocity_rad_s"] = float(np.max(np.abs(qd)))
    m["peak_joint_velocity_per_joint_rad_s"] = np.max(np.abs(qd), axis=0).tolist()
    m["peak_command"] = float(np.max(np.abs(log.commands)))
    m["duration_s"] = float(t[-1] + log.period)
    return m


def trajectory_keys(m: dict) -> dict:
    """The headline trajectory metrics of one run."""
    keys = ("radius_error_m", "radius_error_signed_m", "centre_deviation_m", "plane_offset_m",
            "rms_error_m", "max_error_m", "sync_rms_error_m", "sync_max_error_m",
            "peak_joint_velocity_rad_s")
    return {k: m[k] for k in keys}


def out_dir(out) -> Path | None:
    if out is None:
        return None
    p = Path(out)
    p.mkdir(parents=True, exist_ok=True)
    return p
