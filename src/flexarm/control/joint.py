"""Joint P control and direct strain feedback (DSFB) for velocity-servo driven joints.

The paper's joints are driven by speed-control servo amplifiers: the controller's output is
a joint velocity command [rad/s] (the D/A voltage times the servo's speed gain).

References
----------
Paper (Maeno et al.), section 2 (P control, gain 3, speed-control servo amplifiers) and
section 4 (DSFB on joints 2 and 3 with K_S = 0.4; steady-strain compensation suggested at
the end of section 4).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from flexarm.control.base import ControllerBase, gain_vector
from flexarm.errors import FlexarmError, require_nonnegative
from flexarm.lti import abcd
from flexarm.trajectory.base import as_trajectory

PAPER_KP = 3.0
"""Proportional joint gain of the paper [(rad/s)/rad] (section 2)."""
PAPER_KS = 0.4
"""Strain feedback gain of the paper (section 4) [(rad/s)/V] in flexarm's scaling."""


class JointPController(ControllerBase):
    """Joint P control: ``u = K_p (q_ref(t) - q_meas) [+ q_dot_ref(t)]``.

    Parameters
    ----------
    reference : Trajectory, array or callable
        Joint reference ``q_ref(t)`` [rad] (e.g. :class:`flexarm.trajectory.IKJointTrajectory`).
    kp : float or (n,)
        Proportional gain [(rad/s)/rad] (paper: 3).
    feedforward : bool
        Add the reference joint velocity ``q_dot_ref`` [rad/s] to the command (default
        False, as the paper, which uses P control alone).
    sensor : str
        Name of the joint angle reading (default ``"encoder"``).

    Returns (from :meth:`step`) joint velocity commands [rad/s], shape (n,).
    """

    def __init__(self, reference, kp=PAPER_KP, feedforward: bool = False,
                 sensor: str = "encoder") -> None:
        self.reference = as_trajectory(reference)
        self.n = int(self.reference.n)
        self.kp = gain_vector("kp", kp, self.n)
        self.feedforward = bool(feedforward)
        self.sensor = sensor

    def joint_command(self, t, measurement):
        q = self.read(measurement, self.sensor)
        if q.shape != (self.n,):
            raise FlexarmError(f"sensor {self.sensor!r} gives {q.shape} angles, the reference "
                               f"has {self.n}")
        qr, qdr, _ = self.reference.sample(float(t))
        u = self.kp * (qr - q)
        if self.feedforward:
            u = u + qdr
        return u, q

    def step(self, t, measurement):
        return self.joint_command(t, measurement)[0]


class DSFBController(JointPController):
    """P control plus direct strain feedback (DSFB) on selected joints.

    ``u_j = K_p (q_ref,j - q_j) + K_S (s_c(j) - s_model,c(j)(q))`` for the joints in
    ``joints``; other joints get plain P control.

    Parameters
    ----------
    reference, kp, feedforward, sensor : as :class:`JointPController`.
    ks : float or sequence
        Strain feedback gain [(rad/s)/V] per fed-back joint (paper: 0.4 on joints 2 and 3).
    joints : sequence of int
        0-based joints that receive strain feedback (default (1, 2): the paper's joints 2
        and 3, the elevation joints).
    channels : sequence of int
        Index, in the strain reading, of the channel fed back to each joint (default
        (0, 3): in-plane bending of link 1 to joint 2, of link 2 to joint 3, with the
        default 6-channel :class:`flexarm.sim.sensors.StrainGauge`).
    strain_sensor : str
        Name of the strain reading (default ``"strain"``).
    strain_model : callable q -> signal, optional
        Steady-strain compensation: the static gravity strain signal expected at the
        measured pose, in the sensor's units (same shape as the strain reading), e.g.
        ``lambda q: gauge.ideal(model.root_strains(np.r_[q, model.static_deflection(q)]))``.
        It is subtracted before the gain, so only the vibration is fed back (paper, end of
        section 4).

    Notes
    -----
    Units and scaling. The strain reading is the amplifier output [V]
    (:class:`flexarm.sim.sensors.StrainGauge`; e.g. at the 10000 ue range 0.0005 V per
    indicated microstrain, i.e. 0.001 V per microstrain of surface bending strain with the
    2-gauge bridge). With ``K_S = 0.4 (rad/s)/V`` a 10 microstrain vibration then gives
    0.004 rad/s of joint rate; :func:`strain_amplifier_range` picks the range that gives
    K_S the paper's effect on a model.
    The sign must add damping: with a velocity-driven joint, ``theta_dot = u``, a modal
    coordinate obeys ``delta_ddot + omega^2 delta = -gamma theta_ddot`` (the base
    acceleration drives the link backwards); feeding back ``u = +k delta`` gives
    ``theta_ddot = k delta_dot`` and thus the damping term ``gamma k delta_dot``. So the
    joint must move towards the side to which its link is bent — the gauge polarity
    (``StrainGauge.polarity``) is wired that way, as Luo's DSFB requires. A wrong
    polarity destabilises the first mode; :func:`dsfb_polarity` finds the right one from a
    model.
    """

    def __init__(self, reference, kp=PAPER_KP, ks=PAPER_KS, joints: Sequence[int] = (1, 2),
                 channels: Sequence[int] = (0, 3), strain_sensor: str = "strain",
                 strain_model: Callable[[np.ndarray], np.ndarray] | None = None,
                 feedforward: bool = False, sensor: str = "encoder") -> None:
        super().__init__(reference, kp=kp, feedforward=feedforward, sensor=sensor)
        self.joints = np.asarray(joints, dtype=int)
        self.channels = np.asarray(channels, dtype=int)
        if self.joints.shape != self.channels.shape:
            raise FlexarmError("DSFB needs one strain channel per fed-back joint "
                               f"(joints {list(self.joints)}, channels {list(self.channels)})")
        if np.any(self.joints < 0) or np.any(self.joints >= self.n):
            raise FlexarmError(f"DSFB joints {list(self.joints)} out of range for {self.n} joints")
        self.ks = gain_vector("ks", ks, len(self.joints))
        for k in self.ks:
            require_nonnegative("ks", k)
        self.strain_sensor = strain_sensor
        self.strain_model = strain_model

    def strain_signal(self, measurement, q) -> np.ndarray:
        """The fed-back strain signals [V] (after steady-strain compensation if any)."""
        s = self.read(measurement, self.strain_sensor).reshape(-1)
        if np.any(self.channels >= s.size):
            raise FlexarmError(f"strain channel {int(self.channels.max())} not in the "
                               f"{s.size}-channel reading {self.strain_sensor!r}")
        if self.strain_model is not None:
            s = s - np.asarray(self.strain_model(q), dtype=float).reshape(-1)
        return s[self.channels]

    def step(self, t, measurement):
        u, q = self.joint_command(t, measurement)
        u = u.copy()
        u[self.joints] += self.ks * self.strain_signal(measurement, q)
        return u


def dsfb_polarity(model, theta, joint: int, link: int, component: int = 0,
                  kp: float = PAPER_KP, method: str = "auto", h: float = 1e-6) -> float:
    """Gauge polarity (+1 or -1) that makes DSFB on ``joint`` add damping.

    On the rig the bridge polarity is chosen so that strain feedback damps the vibration
    (Luo's DSFB); this finds it from a model at pose ``theta`` [rad].

    Parameters
    ----------
    model : arm model; theta : (N,) joint angles [rad]; joint : 0-based fed-back joint;
    link, component : the strain channel (0-based link; 0 in-plane, 1 out-of-plane bending).
    kp : joint P gain [(rad/s)/rad] closing the joint loops (``method="linear"``).
    method : {"auto", "linear", "kinematic"}
        ``"linear"``: from ``model.linearize(theta, inputs="velocity", outputs=("joints",
        "strain"))`` with all joints under P control, the first-order eigenvalue sensitivity
        ``d lambda / d k = (w^H b_j c_s v) / (w^H v)`` of every oscillatory mode to a strain
        feedback gain k; the mode with the largest sensitivity decides: polarity
        ``= -sign(Re d lambda / d k)`` (moves it left). This holds for any servo bandwidth.
        ``"kinematic"``: Luo's rule for an ideal velocity source (``theta_dot = u``): the
        signal must be positive when the link is bent towards the joint's positive
        rotation, i.e. ``sign(d strain / d delta) * sign(d tip / d delta . d tip / d theta_j)``
        for the modal coordinate that dominates the strain. ``"auto"``: linear when the
        model can be linearised, else kinematic.
    """
    theta = np.asarray(theta, dtype=float)
    N, M = int(model.n_joints), int(model.n_modes)
    if method == "auto":
        method = "linear" if hasattr(model, "linearize") else "kinematic"
    if method == "linear":
        inputs = "velocity" if getattr(model, "actuator", "servo") == "servo" else None
        lin = model.linearize(theta, inputs=inputs, outputs=("joints", "strain"))
        A, B, C, _, _ = abcd(lin)
        A0 = A - kp * B @ C[:N]
        b = B[:, joint]
        c = C[N + 3 * link + component]
        if not np.any(c):
            raise FlexarmError(f"no modal coordinate strains link {link} component {component}")
        lam, V = np.linalg.eig(A0)
        W = np.linalg.inv(V).conj().T  # left eigenvectors: W^H A0 = diag(lam) W^H
        osc = np.flatnonzero(lam.imag > 1e-6)
        if osc.size == 0:
            raise FlexarmError("the linearised arm has no oscillatory mode; DSFB polarity "
                               "undefined")
        sens = np.array([(W[:, i].conj() @ b) * (c @ V[:, i]) / (W[:, i].conj() @ V[:, i])
                         for i in osc])
        k = int(np.argmax(np.abs(sens) / np.maximum(np.abs(lam[osc]), 1e-12)))
        return float(-np.sign(sens[k].real) or 1.0)
    if method != "kinematic":
        raise FlexarmError(f"method must be 'auto', 'linear' or 'kinematic', got {method!r}")
    q0 = np.r_[theta, np.asarray(model.static_deflection(theta), dtype=float)]

    def d_dq(f, i):
        e = np.zeros(N + M)
        e[i] = h
        return (np.asarray(f(q0 + e), dtype=float) - np.asarray(f(q0 - e), dtype=float)) / (2 * h)

    Jj = d_dq(model.tip_position, joint)
    ds = np.array([d_dq(model.root_strains, N + i)[link, component] for i in range(M)])
    if not np.any(ds):
        raise FlexarmError(f"no modal coordinate strains link {link} component {component}")
    i = int(np.argmax(np.abs(ds)))
    align = float(d_dq(model.tip_position, N + i) @ Jj)
    if align == 0.0:
        raise FlexarmError(f"the mode straining link {link} does not move the tip along joint "
                           f"{joint}'s motion; DSFB polarity undefined")
    return float(np.sign(ds[i]) * np.sign(align))


AMPLIFIER_RANGES_UE = (100.0, 200.0, 500.0, 1000.0, 2000.0, 5000.0, 10000.0, 20000.0)
"""Full-scale ranges [indicated microstrain] of a strain amplifier with +-5 V output
(Kyowa DPM-700/900 series style settings)."""


def dsfb_closed_loop_modes(model, theta, gain_v_per_strain, ks=PAPER_KS, kp=PAPER_KP,
                           joints=(1, 2), channels=((0, 0), (1, 0)), polarity=None):
    """Oscillatory modes (frequency [Hz], damping ratio) of the linearised arm under P
    control plus DSFB, continuous time (no sampling).

    ``gain_v_per_strain`` is the sensor scale [V per unit surface strain]; the feedback
    is ``u_j += ks * polarity_j * gain * strain(link, component)``. Needs
    ``model.linearize(theta, inputs="velocity", outputs=("joints", "strain"))``.
    """
    N = int(model.n_joints)
    lin = model.linearize(np.asarray(theta, float), inputs="velocity",
                          outputs=("joints", "strain"))
    A, B, C, _, _ = abcd(lin)
    if polarity is None:
        polarity = [dsfb_polarity(model, theta, j, link, comp, kp=kp)
                    for j, (link, comp) in zip(joints, channels)]
    K = np.zeros((N, C.shape[0]))
    K[:, :N] = -kp * np.eye(N)
    for j, (link, comp), p in zip(joints, channels, polarity):
        K[j, N + 3 * link + comp] += ks * p * gain_v_per_strain
    lam = np.linalg.eigvals(A + B @ K @ C)
    lam = lam[lam.imag > 1e-6]
    f = np.abs(lam) / (2 * np.pi)
    z = -lam.real / np.abs(lam)
    o = np.argsort(f)
    return f[o], z[o]


def dsfb_damping_gain(model, theta, f_target: float, gain_v_per_strain: float, **kw) -> float:
    """Factor by which DSFB multiplies the damping ratio of the mode nearest ``f_target``
    [Hz] (closed-loop, linearised; 0 if that mode becomes overdamped: returns inf)."""
    f0, z0 = dsfb_closed_loop_modes(model, theta, 0.0, **kw)
    i = int(np.argmin(np.abs(f0 - f_target)))
    f1, z1 = dsfb_closed_loop_modes(model, theta, gain_v_per_strain, **kw)
    near = np.abs(f1 - f0[i]) < 0.35 * f0[i]
    if not np.any(near):
        return float("inf")
    j = np.flatnonzero(near)[np.argmin(np.abs(f1[near] - f0[i]))]
    return float(z1[j] / z0[i])


def strain_amplifier_range(model, theta, f_target: float, damping_factor: float = 3.0,
                           ks=PAPER_KS, bridge_factor: float = 2.0,
                           ranges=AMPLIFIER_RANGES_UE, full_scale_v: float = 5.0, **kw):
    """Amplifier range that gives K_S its paper effect on the mode near ``f_target`` [Hz].

    The paper gives K_S = 0.4 but not the amplifier setting, without which the gain has no
    meaning. For each standard range R [indicated ue at ``full_scale_v``], the scale is
    ``full_scale_v / R`` V per indicated ue, i.e. ``full_scale_v / R * bridge_factor * 1e6``
    V per unit surface strain (2-gauge bending bridge); the range whose damping
    multiplication (:func:`dsfb_damping_gain`) is closest to ``damping_factor`` in log terms
    is returned as ``(range_ue, volts_per_microstrain, factor)``. A damping factor of about 3
    cuts a resonance peak to about a third ("significantly suppressed", paper section 4).
    """
    best = None
    facs = []
    for R in ranges:
        vpu = full_scale_v / R
        fac = dsfb_damping_gain(model, theta, f_target, vpu * bridge_factor * 1e6, ks=ks, **kw)
        facs.append(fac)
        score = abs(np.log(fac / damping_factor)) if np.isfinite(fac) and fac > 0 else np.inf
        if best is None or score < best[0]:
            best = (score, R, vpu, fac)
    if all(np.isfinite(f) and abs(np.log(f)) < 0.05 for f in facs):
        raise FlexarmError(f"DSFB does not change the damping of the mode near {f_target} Hz "
                           "at any amplifier range (the mode is not seen by the fed-back "
                           "gauges or not moved by the fed-back joints)")
    if best is None or not np.isfinite(best[0]):
        raise FlexarmError(f"no amplifier range gives a finite DSFB damping near {f_target} Hz")
    return best[1], best[2], best[3]


def dsfb_controllable_mode(model, theta, probe_gain: float = 1000.0, **kw) -> float:
    """Frequency [Hz] of the lowest closed-loop mode whose damping DSFB changes (by more than
    5 % at ``probe_gain`` V per unit strain, i.e. the 10000-microstrain amplifier range).

    Raises :class:`FlexarmError` if DSFB changes no mode."""
    f0, z0 = dsfb_closed_loop_modes(model, theta, 0.0, **kw)
    for i in range(f0.size):
        fac = dsfb_damping_gain(model, theta, f0[i], probe_gain, **kw)
        if not np.isfinite(fac) or abs(np.log(max(fac, 1e-300))) > 0.05:
            return float(f0[i])
    raise FlexarmError("DSFB changes the damping of no mode of the linearised arm")
