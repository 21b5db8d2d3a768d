"""Identification data of experiment 3: excitation references and the recorded P loop.

The arm under the paper's P loop (gain 3, speed servos, T = 0.01 s) follows joint
references about the circle-centre pose while the motion capture records the tip
(paper, section 5: identification of joint angles -> tip, eq. 1, Fig. 5).
``excitation="multisine"``: a periodic multisine with most power below ``f_band`` = 1 Hz
(the P loops' bandwidth is 0.48 Hz, the circle is at 0.2 Hz) plus a full-band floor
(persistently exciting for a 30-row horizon), peak ``amplitude`` = 0.3 times the circle's
joint half-ranges; ``"prbs"``: the same shape from binary sequences; ``"circle"``: the IK
circle as the paper, plus a full-band dither of ``dither`` rad (the bare circle is a
0.2 Hz periodic signal, not persistently exciting: ``identify`` refuses it, which
``dither=0`` lets you see).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexarm.control import PAPER_KP, JointPController
from flexarm.errors import FlexarmError
from flexarm.ident.excitation import multisine, prbs, shaped_multisine
from flexarm.trajectory import SampledTrajectory

EXCITATIONS = ("multisine", "prbs", "circle")


def excitation_references(s, excitation: str = "multisine", quick: bool = False,
                          amplitude: float = 0.3, f_band: float = 1.0, floor: float = 0.2,
                          dither: float = 0.01, period: float | None = None,
                          n_periods: int | None = None, seed: int = 0):
    """Joint references for the identification run: ``(t, q_ref, n_periods)``.

    ``s``: the :class:`~flexarm.experiments.circle_setup.CircleSetup`. t (N,) [s] from 0
    (the trace starts after the settling phase), q_ref (N, 3) [rad]. Multisine / PRBS:
    about the IK pose of the circle centre, peak ``amplitude`` times the circle's joint
    half-ranges, ``period`` s (full 40, quick 20) repeated ``n_periods`` times (full 4,
    quick 3). Circle: the IK circle (full 8, quick 4 revolutions) plus a full-band
    multisine dither of peak ``dither`` rad.
    """
    if excitation not in EXCITATIONS:
        raise FlexarmError(f"excitation must be one of {', '.join(EXCITATIONS)}, "
                           f"got {excitation!r}")
    dt = s.period
    ikt = s.ik_reference(s.circle)
    qc = ikt.sample(np.linspace(0, s.circle.period, 721))[0]
    half = 0.5 * (qc.max(axis=0) - qc.min(axis=0))
    q0 = s.ik(s.circle.centre)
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


@dataclass(frozen=True)
class LoopRecord:
    """What the identification run recorded, sampled at the loop period after the hold.

    t (K,) [s] from the trace start; ``commanded`` (the references the loop saw) and
    ``measured`` (encoder) joint angles (K, 3) [rad]; the motion-capture ``tip`` (K, 3) [m].
    """

    t: np.ndarray
    commanded: np.ndarray
    measured: np.ndarray
    tip: np.ndarray

    def joints(self, kind: str) -> np.ndarray:
        """``"commanded"`` or ``"measured"`` joint angles."""
        if kind not in ("commanded", "measured"):
            raise FlexarmError(f"input_kind must be one of commanded, measured, got {kind!r}")
        return self.commanded if kind == "commanded" else self.measured


def collect(s, t, q_ref, kp: float = PAPER_KP, seed_offset: int = 10) -> LoopRecord:
    """Run the P loop on the arm with the joint references ``q_ref`` (after ``s.settle``
    seconds at rest at ``q_ref[0]``) and record it (:class:`LoopRecord`)."""
    tt = np.r_[0.0, s.settle + t]
    ref = SampledTrajectory(tt, np.vstack([q_ref[0], q_ref]))
    sd = s.with_reference(ref, duration=s.settle + t[-1] + s.period)
    sens = sd.sensors(seed_offset=seed_offset)
    log = sd.run(JointPController(ref, kp=kp), sens)
    tail = log.after(s.settle)
    return LoopRecord(t=tail.t - s.settle, commanded=ref.sample(tail.t)[0],
                      measured=tail.measurements["encoder"], tip=tail.measurements["mocap"])
