"""Experiment 3's models: identification, operating point on the circle, the references the
filtered inverse computes off line, and the identified model driven by them.

Two models (paper, section 5):

* ``paper``: joint angles -> tip, ``y - y0 = G (u - u0)`` (the paper's model, eq. 1);
* ``deviation``: the rigid-kinematics target ``p = FK(u)`` -> tip. The exact rigid
  kinematics is taken out of the model, which keeps only the servo, flexibility and
  gravity effects about it (nearly linear); a linear joint -> tip model must otherwise
  also absorb the curvature of FK over the 0.15 m circle. Target and tip are taken in a
  cylindrical frame about joint 1's axis (``frame="cylindrical"``,
  :mod:`flexarm.trajectory.cylindrical`: arc, reach, height), the frame the arm's modes
  turn with: link 1's sway is a tangential mode. In fixed Cartesian axes
  (``frame="cartesian"``) the model reads the reach changes at the circle's sides
  (theta_1 = 90 +- 11 deg) as tangential motion, and its inverse adds a joint-1
  correction that rings the sway.

References off line: the filtered inverse H runs in continuous time on a fine grid for
the known circle (started in its steady state at the first point), ``u = u0 + H (r - y0)``
(non-causally when H has unstable poles, :func:`flexarm.lti.bounded_response`); the
deviation model's output is a corrected Cartesian target turned into joint angles by the
exact IK. With ``hold_advance`` the model input is averaged over one loop period and the
loop samples it half a period ahead (:func:`flexarm.inversion.filtered.interval_mean`): the
held sample is then the mean of the continuous input over the period, what the ZOH model
needs (the plain sample at ``t_k`` lags by T/2, ~1 mm on the circle).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexarm.errors import FlexarmError
from flexarm.inversion.filtered import interval_mean
from flexarm.lti import bounded_response, discrete_response
from flexarm.trajectory import A1, A2, DelayedTrajectory, SampledTrajectory, forward_kinematics
from flexarm.trajectory.cylindrical import from_frame, to_frame

MODELS = ("paper", "deviation")


def model_input(kind: str, q, frame: str = "cylindrical",
                link_lengths: tuple[float, float] = (A1, A2)) -> np.ndarray:
    """Input of model ``kind`` for joint angles q (N, 3): q itself (``paper``) or the
    rigid-kinematics tip point FK(q) [m] (links ``link_lengths``) in ``frame``
    (``deviation``, :func:`flexarm.trajectory.cylindrical.to_frame`)."""
    if kind == "paper":
        return np.asarray(q, dtype=float)
    return to_frame(forward_kinematics(q, *link_lengths), frame)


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


@dataclass(frozen=True)
class IdentifiedRecord:
    """An identified model with its estimation and validation data (IOData)."""

    model: object
    estimation: object
    validation: object


def identify_model(data, kind: str, input_kind: str = "commanded", order: int = 10,
                   method: str = "cva", horizon: int = 30, n_periods: int = 4,
                   refit: bool = True, frame: str = "cylindrical",
                   link_lengths: tuple[float, float] = (A1, A2)) -> IdentifiedRecord:
    """Identify model ``kind`` from the record ``data``
    (:class:`~flexarm.experiments.inverse_data.LoopRecord`); validation = the last of
    ``n_periods`` periods.

    ``refit``: keep the subspace A and C and re-estimate B for the least simulation error
    on the estimation data (``identify(..., focus="simulation")``). ``frame``: coordinates
    of the deviation model.
    """
    from flexarm.ident import identify, make_iodata

    inames, onames = signal_names(kind, frame)
    rec = make_iodata(model_input(kind, data.joints(input_kind), frame, link_lengths),
                      model_output(kind, data.tip, frame),
                      dt=float(data.t[1] - data.t[0]), input_names=inames,
                      output_names=onames)
    est, val = rec.detrend().split(1.0 / n_periods)
    model = identify(est, order=order, method=method, include_d=False, horizon=horizon,
                     focus="simulation" if refit else "prediction")
    return IdentifiedRecord(model, est, val)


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
    u = model_input(kind, s.reference.sample(tail.t[keep])[0], frame, s.link_lengths)
    return u.mean(axis=0), model_output(kind, tail.measurements["mocap"][keep], frame).mean(axis=0)


def references(s, kind: str, model, fi, fine_dt: float = 1e-3,
               hold_advance: bool = True, tail: float = 0.5,
               frame: str = "cylindrical") -> SampledTrajectory:
    """Joint references [rad] for the circle (after ``s.settle`` s at its first point) from
    the filtered inverse ``fi`` of model ``kind``, on a ``fine_dt`` grid (module notes)."""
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
            q = s.ik(from_frame(u, frame))
        except FlexarmError as exc:
            raise FlexarmError(f"the inverse of the {kind} model asks for a tip target the "
                               f"arm cannot reach ({exc}); the identified model is not "
                               "usable for inversion (see its validation fit)") from None
    return SampledTrajectory(tf, q, shift=0.5 * s.period if hold_advance else 0.0)


@dataclass(frozen=True)
class ModelTracking:
    """The identified model driven by the inverse's references at the loop samples: ``t``
    from the circle start [s], tip ``y`` and error ``e = y - circle`` (K, 3) [m]."""

    t: np.ndarray
    y: np.ndarray
    e: np.ndarray


def model_tracking(s, kind: str, model, ref: SampledTrajectory,
                   frame: str = "cylindrical") -> ModelTracking:
    """Drive the identified (discrete) model ``kind`` with ``ref`` sampled at the loop
    period, from its steady state (Fig. 13); errors in Cartesian coordinates."""
    tk = np.arange(int(round(s.duration / s.period))) * s.period
    lengths = (A1, A2) if kind == "paper" else s.link_lengths
    u = model_input(kind, ref.sample(tk)[0], frame, lengths) - model.u_offset
    y = discrete_response((model.A, model.B, model.C, model.D), u) + model.y_offset
    if kind != "paper":
        y = from_frame(y, frame)
    keep = tk >= s.settle - 1e-9
    ideal = s.circle.sample(tk[keep] - s.settle)[0]
    return ModelTracking(tk[keep] - s.settle, y[keep], y[keep] - ideal)
