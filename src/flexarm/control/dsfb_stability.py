"""Stability of direct strain feedback on the linearised, sampled arm: limit gain and margins.

The loop of the paper (section 4, Fig. 6) runs at T = 0.01 s: every sample the joint
commands are ``u = K_p (q_ref - q) + K_S s`` with ``s`` the fed-back strain signals [V],
held over the period (zero-order hold) by the speed servos. About the static equilibrium
of a pose the arm is linear (:func:`flexarm.dynamics.linearize`, velocity inputs); its ZOH
discretisation ``x+ = A_d x + B_d u`` (``control.c2d``) with both feedbacks closed gives

    x+ = (A_d - K_p B_d C_q + B_d E diag(k) G C_s) x,

``C_q`` the joint angles, ``C_s`` the fed-back root strains, ``G`` the gauge scale times
polarity [V per unit strain], ``E`` puts each fed-back signal on its joint, ``k`` the strain
gains [(rad/s)/V]. The loop is stable when every eigenvalue lies inside the unit circle.
:class:`DSFBLoop` holds these matrices for one pose; :func:`dsfb_stability_limit` finds
the smallest common gain at which some pose loses stability, :func:`dsfb_margins` the
per-channel gain and phase margins (``control.stability_margins``), and
:func:`gain_box_radius` checks a range of independently varying gains (the adaptive
controller's) frozen at every corner and grid point of the box.

References
----------
Paper (Maeno et al.), section 4 (DSFB on joints 2 and 3, K_S = 0.4, P gain 3, T = 0.01 s).
Luo, "Direct strain feedback control of flexible robot arms", IEEE TAC 38 (1993) (ref. 3:
DSFB adds damping without changing stiffness; stable for every positive gain on the ideal
velocity-driven Euler-Bernoulli arm — the sampled, servo-driven arm has a finite limit,
which this module computes).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import control
import numpy as np

from flexarm.control.joint import PAPER_KP, dsfb_polarity
from flexarm.errors import FlexarmError, require_positive
from flexarm.lti import abcd
from flexarm.sim.loop import DEFAULT_PERIOD

PAPER_CHANNELS = ((0, 0), (1, 0))
"""(link, component) fed back in the paper: in-plane bending at the roots of links 1, 2."""
PAPER_JOINTS = (1, 2)
"""0-based joints that receive the strain feedback (the paper's joints 2 and 3)."""


@dataclass(frozen=True)
class DSFBLoop:
    """The sampled DSFB loop of the arm linearised at one pose (P loops closed).

    Attributes
    ----------
    A0 : (n, n) discrete state matrix with the P loops closed, ``A_d - K_p B_d C_q``.
    Bk : (n, J) input of the DSFB rate commands of the fed-back joints, ``B_d E``.
    Cs : (J, n) fed-back signals [V]: ``G C_s`` (scale and polarity applied).
    period : sample period [s]; pose : (N,) joint angles [rad].
    """

    A0: np.ndarray
    Bk: np.ndarray
    Cs: np.ndarray
    period: float
    pose: np.ndarray

    def closed_loop(self, ks) -> np.ndarray:
        """State matrix with strain gains ``ks`` [(rad/s)/V] (scalar or one per joint)."""
        k = np.broadcast_to(np.asarray(ks, dtype=float), (self.Bk.shape[1],))
        return self.A0 + self.Bk @ (k[:, None] * self.Cs)

    def radius(self, ks) -> float:
        """Spectral radius of :meth:`closed_loop` (< 1: stable)."""
        return float(np.max(np.abs(np.linalg.eigvals(self.closed_loop(ks)))))

    def poles(self, ks) -> np.ndarray:
        """Closed-loop eigenvalues as continuous-time equivalents ``log(z) / T`` [1/s]."""
        return np.log(np.linalg.eigvals(self.closed_loop(ks)).astype(complex)) / self.period

    def transfer(self) -> control.StateSpace:
        """``G(z)``: DSFB rate commands [rad/s] -> fed-back signals [V], P loops closed;
        the DSFB closes ``u = diag(k) y`` (positive feedback)."""
        J = self.Bk.shape[1]
        return control.ss(self.A0, self.Bk, self.Cs, np.zeros((J, J)), self.period)


def dsfb_loop(model, theta, gain_v_per_strain: float, *, kp=PAPER_KP,
              joints: Sequence[int] = PAPER_JOINTS,
              channels: Sequence[tuple[int, int]] = PAPER_CHANNELS, polarity=None,
              period: float = DEFAULT_PERIOD) -> DSFBLoop:
    """The sampled DSFB loop at the equilibrium of pose ``theta`` [rad].

    Parameters
    ----------
    model : arm model with ``linearize`` (velocity-driven servos).
    gain_v_per_strain : gauge scale [V per unit surface strain] (e.g.
        ``volts_per_microstrain * 1e6 * 2`` for a 2-gauge bending bridge).
    kp : joint P gain [(rad/s)/rad], scalar or per joint (paper: 3).
    joints, channels : fed-back joints (0-based) and their (link, component) strains.
    polarity : gauge polarity per fed-back channel (None: :func:`dsfb_polarity`, so that
        the feedback damps).
    period : sample period [s] (ZOH discretisation, ``control.c2d``).
    """
    T = require_positive("period", period)
    theta = np.asarray(theta, dtype=float)
    N = int(model.n_joints)
    joints, channels = tuple(int(j) for j in joints), tuple(tuple(c) for c in channels)
    if len(joints) != len(channels) or not joints:
        raise FlexarmError("DSFB needs one strain channel per fed-back joint")
    if polarity is None:
        polarity = [dsfb_polarity(model, theta, j, link, comp, kp=float(np.max(kp)))
                    for j, (link, comp) in zip(joints, channels)]
    pol = np.asarray(polarity, dtype=float).reshape(-1)
    if pol.shape != (len(joints),):
        raise FlexarmError("polarity must hold one +-1 per fed-back channel")
    lin = model.linearize(theta, inputs="velocity", outputs=("joints", "strain"))
    sysd = control.c2d(lin, T, "zoh")
    A, B, C, _, _ = abcd(sysd)
    kpv = np.broadcast_to(np.asarray(kp, dtype=float), (N,))
    A0 = A - B @ (kpv[:, None] * C[:N])
    rows = [N + 3 * link + comp for link, comp in channels]
    Cs = (pol * require_positive("gain_v_per_strain", gain_v_per_strain))[:, None] * C[rows]
    return DSFBLoop(A0, B[:, list(joints)], Cs, T, theta)


@dataclass(frozen=True)
class StabilityLimit:
    """The smallest common strain gain that destabilises the sampled loop at some pose.

    Attributes
    ----------
    ks_limit : float
        Gain [(rad/s)/V] at which the spectral radius reaches 1 (inf if none up to the
        searched bound).
    pose_index : int
        Pose where the limit is reached first.
    per_pose : list of float
        The limit at each pose.
    frequency_hz : float
        Frequency of the eigenvalue that leaves the unit circle, ``|angle z| / (2 pi T)``
        [Hz] (0: a real pole at z = 1; the Nyquist rate: z = -1).
    """

    ks_limit: float
    pose_index: int
    per_pose: list
    frequency_hz: float

    def to_dict(self) -> dict:
        """The fields by name (for ``metrics.json``)."""
        return asdict(self)


def _first_unstable(radius_of, lo: float, hi_max: float, n_scan: int = 80,
                    tol: float = 1e-4) -> float:
    """Smallest x in (lo, hi_max] with ``radius_of(x) >= 1`` (inf if none): a geometric
    scan of ``n_scan`` points up to ``hi_max`` (from ``hi_max / 1e4`` when ``lo`` is 0),
    then bisection of the first unstable interval to relative width ``tol``."""
    start = hi_max * 1e-4 if lo == 0.0 else lo
    for x in np.geomspace(start, hi_max, n_scan):
        if x <= lo:
            continue
        if radius_of(x) >= 1.0:
            hi = x
            break
        lo = x
    else:
        return float("inf")
    while hi - lo > tol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if radius_of(mid) < 1.0 else (lo, mid)
    return float(hi)


def dsfb_stability_limit(model, poses, gain_v_per_strain: float, *, ks_max: float = 1e3,
                         n_scan: int = 80, rtol: float = 1e-4, **loop_kw) -> StabilityLimit:
    """Smallest common strain gain K_S [(rad/s)/V] at which the sampled DSFB loop is
    unstable at one of ``poses`` (sequence of (N,) joint angles [rad]).

    Each pose: the spectral radius of :meth:`DSFBLoop.closed_loop` over a geometric grid
    of ``n_scan`` gains up to ``ks_max``, the first unstable interval bisected to
    relative width ``rtol``. ``loop_kw`` go to :func:`dsfb_loop` (kp, joints, channels,
    polarity, period). The frozen-pose limit is a linear result: the arm moving along
    the circle is covered only as far as the poses sample it.
    """
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    limits, loops = [], []
    for th in poses:
        loop = dsfb_loop(model, th, gain_v_per_strain, **loop_kw)
        loops.append(loop)
        if loop.radius(0.0) >= 1.0:
            raise FlexarmError(f"the P loop alone is unstable at pose {th.tolist()}; no "
                               "DSFB limit")
        limits.append(_first_unstable(loop.radius, 0.0, ks_max, n_scan, rtol))
    i = int(np.argmin(limits))
    f = float("nan")
    if np.isfinite(limits[i]):
        z = np.linalg.eigvals(loops[i].closed_loop(limits[i]))
        zi = z[np.argmax(np.abs(z))]
        f = float(abs(np.angle(zi)) / (2 * np.pi * loops[i].period))
    return StabilityLimit(float(limits[i]), i, [float(v) for v in limits], f)


def dsfb_margins(loop: DSFBLoop, ks, n_freq: int = 4000, ks_max: float = 1e3) -> list[dict]:
    """Margins of each fed-back channel at gains ``ks`` [(rad/s)/V].

    Channel i's loop is broken at its joint with the other strain loops closed at their
    gains: ``L_i(z) = -k_i G_ii(z)`` in the negative-feedback convention (the DSFB is
    ``u_i = +k_i y_i``). Returned per channel:

    - ``gain_margin``: the factor on k_i (others fixed) at which the closed loop's
      spectral radius reaches 1, from the eigenvalues (bisection as
      :func:`dsfb_stability_limit`; inf if none up to ``ks_max``);
    - ``phase_margin_deg``: ``min (180 - |arg L_i|)`` over the gain crossovers
      ``|L_i| = 1`` (inf if |L_i| never reaches 1), and ``gain_crossover_hz`` where it
      is reached;
    - ``modulus_margin``: ``min |1 + L_i|``, the distance of the Nyquist curve to -1.

    The frequency response is python-control's (``control.frequency_response``) on
    ``n_freq`` log-spaced frequencies from 0.01 Hz to the Nyquist rate (the crossovers
    are as fine as that grid). ``control.stability_margins`` is not used: on these
    lightly damped 30-to-40-state sampled loops it reports spurious crossovers.
    """
    J = loop.Bk.shape[1]
    k = np.broadcast_to(np.asarray(ks, dtype=float), (J,)).copy()
    f_nyq = 0.5 / loop.period
    w = 2 * np.pi * np.geomspace(0.01, f_nyq * (1 - 1e-6), n_freq)
    out = []
    for i in range(J):
        if k[i] == 0.0:
            out.append({"gain_margin": float("inf"), "phase_margin_deg": float("inf"),
                        "gain_crossover_hz": float("nan"), "modulus_margin": 1.0})
            continue
        others = k.copy()
        others[i] = 0.0
        e_i = np.eye(J)[i] * k[i]
        gm = 1.0 if loop.radius(k) >= 1.0 else _first_unstable(
            lambda a, o=others, e=e_i: loop.radius(o + a * e), 1.0, max(ks_max / k[i], 1.0 + 1e-9))
        Li = control.ss(loop.closed_loop(others), loop.Bk[:, [i]], -k[i] * loop.Cs[[i]],
                        np.zeros((1, 1)), loop.period)
        resp = control.frequency_response(Li, w)
        L = np.asarray(resp.complex).reshape(-1)
        mag = np.abs(L)
        cross = np.flatnonzero(np.diff(np.sign(mag - 1.0)) != 0)
        if cross.size:
            pms = 180.0 - np.abs(np.degrees(np.angle(L[cross])))
            j = int(np.argmin(pms))
            pm, f_gc = float(pms[j]), float(w[cross[j]] / (2 * np.pi))
        else:
            pm, f_gc = float("inf"), float("nan")
        out.append({"gain_margin": gm, "phase_margin_deg": pm, "gain_crossover_hz": f_gc,
                    "modulus_margin": float(np.min(np.abs(1.0 + L)))})
    return out


def gain_box_radius(loops: Sequence[DSFBLoop], ks_low, ks_high, n: int = 5) -> float:
    """Largest spectral radius of the loops with every fed-back gain frozen anywhere on an
    ``n``-point grid of ``[ks_low, ks_high]`` per channel (corners included): the gains of
    an adaptive DSFB that vary independently between those bounds. < 1: each frozen
    combination is stable (a frozen-gain check: it holds for a gain that varies slowly
    against the closed-loop dynamics)."""
    lo = np.asarray(ks_low, dtype=float)
    hi = np.asarray(ks_high, dtype=float)
    worst = 0.0
    for loop in loops:
        J = loop.Bk.shape[1]
        lo_j, hi_j = np.broadcast_to(lo, (J,)), np.broadcast_to(hi, (J,))
        axes = [np.linspace(a, b, n) if b > a else np.array([a]) for a, b in zip(lo_j, hi_j)]
        for combo in itertools.product(*axes):
            worst = max(worst, loop.radius(np.array(combo)))
    return worst
