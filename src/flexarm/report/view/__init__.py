"""Interactive 3D view of the deforming arm: a self-contained page that plays a log.

>>> from flexarm.report.view import write_view
>>> write_view(model, log, "view.html", reference=circle)          # doctest: +SKIP

Each link is drawn as a bent bar from its modal coordinates (the model's shape functions,
:mod:`flexarm.dynamics.centreline`), with joints, hubs, counterweights, payload, the
tip's trace and the reference path; deflections from the rigid arm are magnified by a
slider (default from the data, :func:`flexarm.report.view.scene.default_scale`). The page
uses three.js (vendored, MIT) and works offline. ``log`` is a
:class:`flexarm.sim.log.SimulationLog` or :class:`flexarm.sim.loop.LoopLog`, or several
(a list or a label -> log mapping), drawn ghosted in one scene.

For a report: put :func:`view_head` once in the page's head, then :func:`view_fragment`
per view (each a ``<div>`` that mounts itself; several views share one three.js).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

from flexarm.errors import FlexarmError
from flexarm.io import write_text
from flexarm.report.view.page import fragment_html, page_html, scene_json, view_head
from flexarm.report.view.scene import ArmTrack, arm_track, as_arms, default_scale, geometry

__all__ = ["build_scene", "render_view", "view_fragment", "view_head", "write_scene",
           "write_view"]


FRAME_BUDGET = 2000
"""Frames per page by default, shared by its logs: 10 s at 100 Hz of two logs in full,
about 4 MB with three.js."""


def build_scene(model, log, *, reference=None, scale: float | None = None, compare=None,
                labels=None, max_frames: int | None = None, n_points: int = 21,
                title: str | None = None) -> dict:
    """The player's data for ``log`` (and ``compare``) on ``model``.

    Parameters
    ----------
    model : flexarm.dynamics.ArmModel
        The robot the log was made with (a log of another nq is refused).
    log : SimulationLog, LoopLog, a list of them, or a mapping label -> log
    reference : tip path: a trajectory (``sample(t)``, n = 3) or callable ``t -> (3,)``
        [m], or a (K, 3) array aligned with the first log's samples; or a mapping
        label -> such a path, one per log (logs without one get none); optional.
    scale : deflection magnification K >= 1 (default: from the data).
    compare : a second log (or several), drawn ghosted with the first.
    labels : legend names, one per log.
    max_frames : frame intervals kept per log (longer logs are decimated); default
        ``FRAME_BUDGET`` shared by the logs.
    n_points : points per link along its centre line.
    """
    arms = as_arms(log, compare, labels)
    if max_frames is None:
        max_frames = max(FRAME_BUDGET // len(arms), 2)
    tracks: list[ArmTrack] = []
    t_first = None
    if isinstance(reference, Mapping):
        unknown = set(reference) - {lab for lab, _ in arms}
        if unknown:
            raise FlexarmError(f"references for unknown logs {sorted(unknown)}; the logs are "
                               f"{[lab for lab, _ in arms]}")
    for label, lg in arms:
        ref = reference.get(label) if isinstance(reference, Mapping) else reference
        tr = arm_track(model, lg, label=label, reference=ref, max_frames=max_frames,
                       n_points=n_points, t_first=t_first)
        if t_first is None:
            t_first = getattr(lg, "t", None)
        tracks.append(tr)
    geo = geometry(model)
    if scale is None:
        scale = default_scale(tracks, geo.reach)
    elif not (float(scale) >= 1.0 and float(scale) < 1e6):
        raise FlexarmError(f"scale (deflection magnification) must be in [1, 1e6), got {scale}")
    name = getattr(model.description, "name", "arm")
    title = title if title is not None else f"{name}: " + " vs ".join(lab for lab, _ in arms)
    return scene_json(tracks, geo, model, float(scale), title)


def render_view(model, log, **kw) -> str:
    """The whole page (str) for :func:`write_view`'s arguments."""
    data = build_scene(model, log, **kw)
    return page_html(data, data["title"] or "flexarm view")


def view_fragment(model, log, dom_id: str = "flexarm-view", **kw) -> str:
    """One embeddable view (``<div>`` + data + mount call) for a page that already holds
    :func:`view_head`; ``dom_id`` must be unique on that page. Keywords as
    :func:`build_scene` (``reference``, ``scale``, ``compare``, ``labels``, ...)."""
    return fragment_html(build_scene(model, log, **kw), dom_id)


def write_scene(data: dict, path: str | os.PathLike[str]) -> Path:
    """Write the page of a :func:`build_scene` result to ``path`` (atomically); raises
    FlexarmError when ``path`` cannot be written."""
    path = Path(path)
    page = page_html(data, data["title"] or "flexarm view")
    try:
        return write_text(path, page)
    except OSError as exc:
        blocker = next((p for p in path.parents if p.exists()), None)
        why = (f"{str(blocker)!r} is a file, not a folder" if blocker is not None
               and not blocker.is_dir() else exc.strerror or str(exc))
        raise FlexarmError(f"cannot write the view to {str(path)!r}: {why}") from None


def write_view(model, log, path: str | os.PathLike[str], **kw) -> Path:
    """Write the self-contained 3D view of ``log`` to ``path`` (HTML, atomically).
    Keywords as :func:`build_scene`. Raises FlexarmError if ``path`` cannot be written."""
    return write_scene(build_scene(model, log, **kw), path)
