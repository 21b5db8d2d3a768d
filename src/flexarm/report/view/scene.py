"""What the 3D view plays: per frame, the deformed and the rigid arm, from a log.

For every shown sample the arm is computed from the model, not drawn from a stored tip:
the deformed centre line of each link (:func:`flexarm.dynamics.centreline.centrelines`),
the joints, hubs, counterweights and payload, and the tip. The same is computed for the
rigid arm at the same joint angles (δ = 0); the page draws

    p_shown = p + (K - 1) (p - p_rigid)

for a deflection magnification K (K = 1: the arm as simulated; the rigid motion is never
magnified). Arrays are float32 in the page (0.1 µm at 1 m), times float64.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from flexarm.dynamics.centreline import Centrelines
from flexarm.errors import FlexarmError

TIP_CHECK_M = 1e-5
"""Largest disagreement [m] allowed between a log's own tip column and the model's tip
for the same q; more means the log was made with another robot."""
STEEL_DENSITY = 7850.0
"""Density [kg/m³] used only to size the drawn mass spheres (volume = m / ρ)."""
VISIBLE_FRACTION = 0.1
"""The default magnification brings the largest deflection to this fraction of the reach."""


@dataclass(frozen=True)
class ArmTrack:
    """One arm's playback data over F frames (see the module notes).

    Attributes
    ----------
    label : name shown in the legend.
    t : (F,) time [s].
    links, links_d : (F, n_links, P, 3) centre-line points [m] and their displacement
        from the rigid arm [m].
    link_e2 : (F, n_links, 3) the link body's y axis (in-plane bending direction).
    joints, joints_d, joint_axis : (F, N, 3) joint origins [m], their displacement, and
        the joint axes (unit).
    bodies, bodies_d : (F, B, 3) hub, counterweight and payload centres [m], displacement.
    tip, tip_d : (F, 3) the tip [m] (the model's tip for the log's q) and its
        displacement from the rigid tip.
    reference : (F, 3) reference tip path [m] or None.
    truncated_at : time [s] of the first non-finite sample when the log was cut there.
    """

    label: str
    t: np.ndarray
    links: np.ndarray
    links_d: np.ndarray
    link_e2: np.ndarray
    joints: np.ndarray
    joints_d: np.ndarray
    joint_axis: np.ndarray
    bodies: np.ndarray
    bodies_d: np.ndarray
    tip: np.ndarray
    tip_d: np.ndarray
    reference: np.ndarray | None = None
    truncated_at: float | None = None
    stride: int = 1
    meta: dict = field(default_factory=dict)


@dataclass(frozen=True)
class ArmGeometry:
    """What does not change over time: link sections, body kinds and sizes [m]."""

    link_sections: list[tuple[float, float]]  # (height along e2, width along e3) [m]
    bodies: list[dict]  # {"kind", "joint", "mass", "radius"}
    reach: float


def public_states(model, log) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """(t (K,), q (K, nq) public order, the log's own tip (K, 3) or None) from a
    :class:`flexarm.sim.log.SimulationLog` (``q`` holds θ then δ) or a
    :class:`flexarm.sim.loop.LoopLog` (``q`` holds θ, ``delta`` δ; else ``x``)."""
    t = np.asarray(getattr(log, "t", None), dtype=float)
    q = getattr(log, "q", None)
    if q is None or t.ndim != 1:
        raise FlexarmError("the log holds no time and joint-angle samples (t, q)")
    q = np.asarray(q, dtype=float)
    if q.ndim != 2 or q.shape[0] != t.size:
        raise FlexarmError(f"the log's q has shape {q.shape}, expected ({t.size}, nq)")
    N, M = model.n_joints, model.n_modes
    delta = getattr(log, "delta", None)
    if q.shape[1] == N and M and not hasattr(log, "n_joints"):  # LoopLog: θ only in q
        x = getattr(log, "x", None)
        if isinstance(delta, np.ndarray) and delta.ndim == 2 and delta.shape[1]:
            q = np.hstack([q, np.asarray(delta, dtype=float)])
        elif x is not None and np.asarray(x).shape[1] >= model.nq:
            q = np.asarray(x, dtype=float)[:, : model.nq]
    n_log_joints = int(getattr(log, "n_joints", N if q.shape[1] >= N else q.shape[1]))
    if q.shape[1] != model.nq or n_log_joints != N:
        name = getattr(model.description, "name", "the robot")
        raise FlexarmError(
            f"the log has {q.shape[1]} coordinates per sample ({n_log_joints} joint angles + "
            f"{q.shape[1] - n_log_joints} modal coordinates) but robot {name!r} has "
            f"nq = {model.nq} ({N} joint angles + {M} modal coordinates): pass the robot "
            "the log was made with (--robot)")
    tip = getattr(log, "tip", None)
    tip = None if tip is None else np.asarray(tip, dtype=float)
    if tip is not None and tip.shape != (t.size, 3):
        tip = None
    return t, q, tip


def geometry(model) -> ArmGeometry:
    """Link sections, hub/counterweight/payload spheres and the reach of the model."""
    desc = model.description
    sections = [(float(ln.props.get("h_in", 0.0)), float(ln.props.get("h_out", 0.0)))
                for ln in model.built.links]
    bodies: list[dict] = []

    def radius(m):
        return (3.0 * m / (4.0 * math.pi * STEEL_DENSITY)) ** (1.0 / 3.0)

    for i, jt in enumerate(desc.joints):
        if jt.hub.mass > 0:
            bodies.append({"kind": "hub", "joint": i, "mass": jt.hub.mass, "x": 0.0,
                           "radius": radius(jt.hub.mass)})
        if jt.counterweight is not None:
            cw = jt.counterweight
            bodies.append({"kind": "counterweight", "joint": i, "mass": cw.mass,
                           "x": -cw.distance, "radius": radius(cw.mass)})
        if jt.link is not None and jt.link.payload.mass > 0:
            bodies.append({"kind": "payload", "joint": i, "mass": jt.link.payload.mass,
                           "x": jt.link.length, "radius": radius(jt.link.payload.mass)})
    reach = 0.0
    for jt in desc.joints:
        reach += jt.link.length if jt.link is not None else 0.0
        if jt.dh is not None:
            reach += abs(jt.dh.a or 0.0) + abs(jt.dh.d or 0.0)
        elif jt.frame is not None:
            reach += float(np.linalg.norm(jt.frame.xyz))
    return ArmGeometry(sections, bodies, reach if reach > 0 else 1.0)


def _snapshots(model, geo: ArmGeometry, lines: Centrelines, Q: np.ndarray) -> dict:
    """The drawn arm for every configuration of Q (F, nq): centre lines, joints, bodies,
    the links' y axes, the joint axes R_i post_Rᵢᵀ aᵢ in the base frame (the body frame is
    rotated about aᵢ before the fixed post-transform) and the tip."""
    pts, R, r = lines(Q)
    d = model.data
    N = model.n_joints
    link_bodies = [ln.joint for ln in model.built.links]
    axes = np.einsum("fnij,nj->fni", R[:, :N], np.einsum("nji,nj->ni", d.post_R, d.axis))
    bodies = np.empty((Q.shape[0], len(geo.bodies), 3))
    for k, b in enumerate(geo.bodies):
        if b["kind"] == "payload":  # on the deformed link's end, not on its rigid axis
            bodies[:, k] = pts[:, link_bodies.index(b["joint"]), -1]
        else:
            bodies[:, k] = r[:, b["joint"]] + R[:, b["joint"], :, 0] * b["x"]
    return {"links": pts, "joints": r[:, :N], "bodies": bodies,
            "link_e2": R[:, link_bodies][..., 1], "joint_axis": axes, "tip": r[:, -1]}


def _reference(reference, t: np.ndarray, t_first: np.ndarray) -> np.ndarray | None:
    if reference is None:
        return None
    if hasattr(reference, "sample") or callable(reference):
        from flexarm.trajectory.base import as_trajectory

        traj = as_trajectory(reference)
        if int(getattr(traj, "n", 3)) != 3:
            raise FlexarmError(f"the reference must be a tip path (3 coordinates), it has "
                               f"{traj.n}")
        p = np.asarray(traj.sample(t)[0], dtype=float).reshape(t.size, 3)
    else:
        ref = np.asarray(reference, dtype=float)
        if ref.ndim != 2 or ref.shape[1] != 3 or ref.shape[0] != t_first.size:
            raise FlexarmError(f"a reference array must be ({t_first.size}, 3), one tip "
                               f"position [m] per sample of the first log; got {ref.shape}")
        p = np.column_stack([np.interp(t, t_first, ref[:, k]) for k in range(3)])
    if not np.all(np.isfinite(p)):
        raise FlexarmError("the reference path contains NaN or infinite values")
    return p


def arm_track(model, log, *, label: str = "arm", reference=None, max_frames: int = 1000,
              n_points: int = 21, t_first: np.ndarray | None = None) -> ArmTrack:
    """Playback data of one log (module notes): every ``stride``-th of its K samples,
    ``stride = ceil((K - 1) / max_frames)`` (so at most ``max_frames`` intervals; the
    last sample always kept), the model evaluated at each."""
    t, q, log_tip = public_states(model, log)
    if t.size == 0:
        raise FlexarmError("the log is empty")
    finite = np.all(np.isfinite(q), axis=1) & np.isfinite(t)
    truncated = None
    if not finite.all():
        first_bad = int(np.argmin(finite))
        if first_bad == 0:
            raise FlexarmError("the log's first sample is not finite; nothing to show")
        truncated = float(t[first_bad]) if np.isfinite(t[first_bad]) else float(t[first_bad - 1])
        t, q = t[:first_bad], q[:first_bad]
        log_tip = None if log_tip is None else log_tip[:first_bad]
    if np.any(np.diff(t) <= 0):
        raise FlexarmError("the log's times must increase")
    max_frames = int(max_frames)
    if max_frames < 1:
        raise FlexarmError(f"max_frames must be at least 1, got {max_frames}")
    stride = max(1, math.ceil((t.size - 1) / max_frames))
    idx = np.arange(0, t.size, stride)
    if idx[-1] != t.size - 1 and t.size > 1:
        idx = np.append(idx, t.size - 1)
    geo = geometry(model)
    lines = Centrelines(model, n_points)
    Q = q[idx]
    rigid = Q.copy()
    rigid[:, model.n_joints:] = 0.0
    out = _snapshots(model, geo, lines, Q)
    r = _snapshots(model, geo, lines, rigid)
    for name in ("links", "joints", "bodies", "tip"):
        out[name + "_d"] = out[name] - r[name]
    if log_tip is not None:
        lt = log_tip[idx]
        ok = np.all(np.isfinite(lt), axis=1)
        if ok.any():
            err = np.linalg.norm(lt[ok] - out["tip"][ok], axis=1)
            worst = int(np.argmax(err))
            if err[worst] > TIP_CHECK_M:
                name = getattr(model.description, "name", "the robot")
                raise FlexarmError(
                    f"the log's tip column differs from robot {name!r}'s tip for the same q "
                    f"by {err[worst] * 1e3:.3g} mm (t = {t[idx][ok][worst]:.3f} s): the log "
                    "was made with another robot; pass it with --robot")
    ts = t[idx]
    ref = _reference(reference, ts, t if t_first is None else t_first)
    return ArmTrack(label=label, t=ts, reference=ref, truncated_at=truncated, stride=stride,
                    meta={"samples": int(t.size)}, **out)


def nice_length(x: float) -> float:
    """The largest of 1, 2, 5 × 10^k not above x > 0 (grid squares, scale bars) [m]."""
    e = math.floor(math.log10(x))
    return max(m * 10.0**e for m in (1, 2, 5) if m * 10.0**e <= x * (1 + 1e-12))


def default_scale(tracks: Sequence[ArmTrack], reach: float,
                  fraction: float = VISIBLE_FRACTION) -> float:
    """Default deflection magnification K: the largest of 1, 2, 5, 10, 20, ... for which
    the largest displacement from the rigid arm (any link point, any frame, any arm),
    magnified, stays within ``fraction`` of the reach [m]; 1 for a rigid arm."""
    d = max((float(np.max(np.linalg.norm(tr.links_d, axis=-1))) if tr.links_d.size else 0.0)
            for tr in tracks)
    if not d > 0:
        return 1.0
    k = fraction * reach / d
    if k <= 1:
        return 1.0
    e = math.floor(math.log10(k))
    best = 1.0
    for m in (1, 2, 5, 10):
        v = m * 10.0**e
        if v <= k * (1 + 1e-12):
            best = v
    return float(best)


VIEW_AZIMUTH = math.radians(35.0)
"""Default camera azimuth off the direction the arm spreads least in (toward front-left)."""
VIEW_ELEVATION = (math.radians(20.0), math.radians(50.0))
"""Default camera elevation above the horizontal: upright arms, flat (horizontal) arms."""


def default_view(points: np.ndarray, gravity) -> dict:
    """Default camera direction (unit, from the scene toward the camera) and up vector.

    Up is against gravity (z without gravity), as in the paper's axes (section 2: z
    vertical, +x horizontal left and +y forward for a viewer in front of the robot). The
    camera looks across the horizontal direction along which the shown points spread
    least (an arm moving in a vertical plane is seen nearly face-on), turned
    :data:`VIEW_AZIMUTH` toward the front-left (+x, +y); from the front-left itself when
    the spread is round. Elevation :data:`VIEW_ELEVATION`: 20° for upright arms, 50° when
    the points are flat (vertical spread under 30 % of the horizontal one).
    """
    g = np.asarray(gravity, dtype=float)
    up = -g / np.linalg.norm(g) if np.linalg.norm(g) > 0 else np.array([0.0, 0.0, 1.0])
    front_left = np.array([1.0, 1.0, 0.0])
    front_left -= (front_left @ up) * up
    if np.linalg.norm(front_left) < 1e-9:
        front_left = np.array([1.0, 0.0, 0.0]) - up[0] * up
    front_left /= np.linalg.norm(front_left)
    side = np.cross(up, front_left)
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    p = p - p.mean(axis=0)
    h = np.column_stack([p @ front_left, p @ side])  # horizontal coordinates
    vals, vecs = np.linalg.eigh(h.T @ h / max(len(p), 1))
    spread_h = math.sqrt(max(vals[1], 0.0))
    if vals[1] > 0 and vals[0] < 0.5 * vals[1]:
        e = vecs[:, 0] if vecs[0, 0] >= 0 else -vecs[:, 0]  # least spread, toward front-left
        a = math.atan2(e[1], e[0])
        a -= math.copysign(VIEW_AZIMUTH, a) if abs(a) > 1e-9 else -VIEW_AZIMUTH
        horiz = math.cos(a) * front_left + math.sin(a) * side
    else:
        horiz = front_left
    spread_v = float(np.sqrt(np.mean((p @ up) ** 2)))
    el = VIEW_ELEVATION[1] if spread_v < 0.3 * spread_h else VIEW_ELEVATION[0]
    d = math.cos(el) * horiz + math.sin(el) * up
    return {"direction": (d / np.linalg.norm(d)).tolist(), "up": up.tolist()}


def as_arms(log, compare=None, labels=None) -> list[tuple[str, object]]:
    """(label, log) pairs from one log, a sequence or mapping of logs, plus ``compare``."""
    if isinstance(log, Mapping):
        arms = [(str(k), v) for k, v in log.items()]
    elif isinstance(log, Sequence) and not isinstance(log, str | bytes):
        arms = [(f"arm {k + 1}", v) for k, v in enumerate(log)]
    else:
        arms = [("arm", log)]
    if compare is not None:
        if len(arms) == 1 and arms[0][0] == "arm":
            arms = [("log 1", arms[0][1])]
        for lab, v in as_arms(compare):
            arms.append((f"log {len(arms) + 1}" if lab == "arm" else lab, v))
    if labels is not None:
        labels = list(labels)
        if len(labels) != len(arms):
            raise FlexarmError(f"{len(labels)} labels for {len(arms)} logs")
        arms = [(str(lab), v) for lab, (_, v) in zip(labels, arms)]
    if not arms:
        raise FlexarmError("no log to show")
    return arms
