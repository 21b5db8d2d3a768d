"""The self-contained HTML of the 3D view: styles, the vendored three.js, the player, data.

Nothing is loaded from the network: three.js (MIT, :file:`assets/LICENSE.three`, its notice
kept in the page) and the player are inlined as classic scripts, the arm tracks as
base64 float32 arrays inside a JSON block. ``view_head()`` holds what a page needs once;
``fragment_html`` one view, so a report can carry several views on one copy of three.js.
"""

from __future__ import annotations

import base64
import html
import json
import math
import re
from functools import cache
from importlib import resources

import numpy as np

from flexarm.report.view.scene import ArmGeometry, ArmTrack, default_view, nice_length

ARM_COLOURS = ("#3b6ea5", "#c0392b", "#2e8b57", "#8e44ad", "#d35400")
"""Colours of the arms, in order (one arm: the first)."""

_CSS = """
.flexarm-view{position:relative;height:560px;min-height:320px;border:1px solid #d5dbe1;
font:13px/1.35 system-ui,-apple-system,Segoe UI,Roboto,sans-serif;color:#1d2329;
background:#f4f6f8;display:flex;flex-direction:column;outline:none}
.flexarm-view .fv-stage{flex:1;position:relative;overflow:hidden;min-height:0}
.flexarm-view .fv-stage canvas{display:block;width:100%;height:100%}
.flexarm-view .fv-hud{position:absolute;left:10px;top:8px;pointer-events:none;
max-width:calc(100% - 20px)}
.flexarm-view .fv-title{font-weight:600;font-size:14px}
.flexarm-view .fv-info{white-space:pre-wrap;font-variant-numeric:tabular-nums}
.flexarm-view .fv-legend,.flexarm-view .fv-key{pointer-events:auto;margin-top:3px}
.flexarm-view .fv-item{margin-right:12px;cursor:pointer}
.flexarm-view .fv-keyitem{margin-right:12px;white-space:nowrap;font-size:12px;color:#39424a}
.flexarm-view .fv-toggle{cursor:pointer}
.flexarm-view .fv-toggle input{margin:0 3px 0 0;vertical-align:-2px}
.flexarm-view .fv-swatch{display:inline-block;width:11px;height:11px;margin:0 4px -1px 2px;
border-radius:2px}
.flexarm-view .fv-line{display:inline-block;width:18px;height:0;margin:0 4px 3px 2px}
.flexarm-view .fv-help{color:#66707a;font-size:11.5px;margin-top:3px}
.flexarm-view .fv-scalebar{position:absolute;right:14px;bottom:10px;text-align:right;
font-size:12px;color:#39424a;pointer-events:auto}
.flexarm-view .fv-scalebar-line{height:5px;margin-left:auto;border:2px solid #39424a;
border-top:0}
.flexarm-view .fv-bar{display:flex;gap:10px;align-items:center;padding:6px 10px;
background:#e9edf1;border-top:1px solid #d5dbe1}
.flexarm-view .fv-time{flex:1;min-width:60px}
.flexarm-view .fv-scale{width:120px;vertical-align:middle}
.flexarm-view .fv-scale-text{display:inline-block;min-width:84px;margin-left:4px}
.flexarm-view .fv-note{padding:2rem;color:#b3261e}
"""

_PAGE_CSS = """html,body{margin:0;height:100%}
body>.flexarm-view{height:100vh;border:0}"""


@cache
def _asset(name: str) -> str:
    return resources.files("flexarm.report.view").joinpath("assets", name).read_text("utf-8")


def _script(js: str) -> str:
    # a script body must not close its own element
    return "<script>" + re.sub(r"</(script)", r"<\\/\1", js, flags=re.I) + "</script>"


def view_head() -> str:
    """Styles and scripts a page needs once before any :func:`fragment_html`: the
    vendored three.js bundle (with its MIT notice), the arms (arm.js) and the player."""
    notice = _asset("LICENSE.three").strip().replace("*/", "* /")
    three = f"/*! three.js licence:\n{notice}\n*/\n" + _asset("three.bundle.min.js")
    return (f"<style>{_CSS}</style>\n{_script(three)}\n{_script(_asset('arm.js'))}\n"
            f"{_script(_asset('player.js'))}")


def _b64(a: np.ndarray | None, dtype) -> str | None:
    if a is None:
        return None
    return base64.b64encode(np.ascontiguousarray(a, dtype=dtype).tobytes()).decode("ascii")


def scene_json(tracks: list[ArmTrack], geo: ArmGeometry, model, scale: float,
               title: str = "") -> dict:
    """The JSON object the player mounts (arrays base64: float64 times, float32 rest)."""
    pts = np.concatenate([a.reshape(-1, 3) for tr in tracks for a in (
        tr.links, tr.joints, tr.tip, tr.reference) if a is not None])
    lo, hi = np.minimum(pts.min(axis=0), 0.0), np.maximum(pts.max(axis=0), 0.0)
    centre = 0.5 * (lo + hi)
    radius = max(0.5 * float(np.linalg.norm(hi - lo)), 0.05)
    view = default_view(pts, model.data.gvec)
    up = np.array(view["up"])
    cell = nice_length(radius / 5.0)
    floor = min(float(np.min(pts @ up)), 0.0)
    for tr in tracks:  # the hanging masses stay above the floor
        for k, b in enumerate(geo.bodies):
            floor = min(floor, float(np.min(tr.bodies[:, k] @ up)) - b["radius"])
    g0 = np.round(centre / cell) * cell
    g0 -= (g0 @ up - floor) * up
    r = geo.reach
    arms = []
    for k, tr in enumerate(tracks):
        arms.append({
            "label": tr.label, "color": ARM_COLOURS[k % len(ARM_COLOURS)],
            "t": _b64(tr.t, "<f8"), "truncated_at": tr.truncated_at, "stride": tr.stride,
            "frames": int(tr.t.size), "samples": int(tr.meta.get("samples", tr.t.size)),
            **{name: _b64(getattr(tr, name), "<f4") for name in (
                "links", "links_d", "link_e2", "joints", "joints_d", "joint_axis", "bodies",
                "bodies_d", "tip", "tip_d", "reference")},
        })
    return {
        "title": title, "scale": float(scale), "n_links": int(model.n_links),
        "n_joints": int(model.n_joints), "n_points": int(tracks[0].links.shape[2]),
        # drawn sections: the real ones, at least 1 % of the reach thick to stay visible
        "sections": [[max(h, 0.01 * r), max(b, 0.01 * r)] for h, b in geo.link_sections],
        "bodies": [{"kind": b["kind"], "joint": b["joint"], "radius": b["radius"]}
                   for b in geo.bodies],
        "joint_size": 0.025 * r, "reach": r, "tip_size": 0.008 * r,
        "centre": centre.tolist(), "radius": radius, "view": view,
        # floor grid: squares of a round size [m] in the plane normal to up, at the lowest point
        "grid": {"cell": cell, "n": 2 * math.ceil(2.0 * radius / cell), "origin": g0.tolist()},
        "arms": arms,
    }


def fragment_html(data: dict, dom_id: str = "flexarm-view") -> str:
    """One view: its container, its data block and the call that mounts it (needs
    :func:`view_head` earlier on the page)."""
    if not re.fullmatch(r"[A-Za-z][\w-]*", dom_id):
        raise ValueError(f"dom_id must be an HTML id, got {dom_id!r}")
    blob = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    return (f'<div id="{dom_id}" class="flexarm-view"></div>\n'
            f'<script type="application/json" id="{dom_id}-data">{blob}</script>\n'
            f"<script>FlexarmView.mount(document.getElementById({json.dumps(dom_id)}), "
            f"JSON.parse(document.getElementById({json.dumps(dom_id + '-data')})"
            ".textContent));</script>")


def page_html(data: dict, title: str) -> str:
    """A whole page holding one full-window view."""
    return ("<!DOCTYPE html>\n<html lang=en>\n<head>\n<meta charset=utf-8>\n"
            f"<title>{html.escape(title)}</title>\n"
            '<meta name=viewport content="width=device-width, initial-scale=1">\n'
            f"<style>{_PAGE_CSS}</style>\n{view_head()}\n</head>\n<body>\n"
            f"{fragment_html(data)}\n</body>\n</html>\n")
