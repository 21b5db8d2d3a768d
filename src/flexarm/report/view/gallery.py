"""The report's 3D views: one per controller on the circle, a selector to switch.

Each experiment that runs the circle hands over its runs' view data
(:attr:`flexarm.experiments.result.ExperimentResult.views`); :func:`views_section` puts
them into one section of the report with three.js inlined once. All views share one
deflection magnification (the smallest of their defaults, so the run that bends most
stays readable) and switching keeps the time, magnification, speed and play state, so
a reader watches the same moment of the circle under each controller.
"""

from __future__ import annotations

import html
import json
import re
from collections.abc import Sequence

from flexarm.report.view.page import fragment_html, view_head

__all__ = ["collect_views", "views_section"]

_CSS = """<style>
.fv-gallery .fv-tabs{display:flex;flex-wrap:wrap;gap:4px;margin:.4rem 0}
.fv-gallery .fv-tab{font:inherit;padding:.3rem .7rem;border:1px solid #c8d0d8;
border-radius:4px 4px 0 0;background:#eef1f4;cursor:pointer}
.fv-gallery .fv-tab[aria-selected=true]{background:#3b6ea5;color:#fff;border-color:#3b6ea5}
</style>"""

# switching: show one pane, carry the time, magnification, speed and play state over
_SWITCH = """<script>(function () {
  var g = document.getElementById("fv-gallery");
  var tabs = Array.prototype.slice.call(g.querySelectorAll(".fv-tab"));
  function viewOf(id) {
    return (window.flexarmViews || []).filter(function (v) { return v.root.id === id; })[0];
  }
  function show(id) {
    var cur = g.getAttribute("data-current");
    if (id === cur) return;
    var a = viewOf(cur), b = viewOf(id);
    tabs.forEach(function (t) {
      var on = t.getAttribute("data-view") === id;
      t.setAttribute("aria-selected", on ? "true" : "false");
      document.getElementById(t.getAttribute("data-view") + "-pane").hidden = !on;
    });
    g.setAttribute("data-current", id);
    if (a && b) {
      var playing = a.playing();
      a.pause();
      b.setSpeed(a.speed());
      b.setScale(a.scale());
      b.seek(a.time());
      if (playing) b.play();
    }
  }
  tabs.forEach(function (t) {
    t.addEventListener("click", function () { show(t.getAttribute("data-view")); });
  });
  g.flexarmShow = show;
})();</script>"""


def collect_views(results: Sequence) -> list[tuple[str, dict]]:
    """(label, view data) of every controller's circle run the results carry, in report
    order; a label met again (the IK + P baseline several experiments rerun) keeps its
    first view."""
    views: dict[str, dict] = {}
    for r in results:
        for label, data in (getattr(r, "views", None) or {}).items():
            views.setdefault(label, data)
    return list(views.items())


def _dom_id(k: int, label: str) -> str:
    slug = re.sub(r"[^a-z0-9]+", "-", label.lower()).strip("-")
    return f"view-{k + 1}-{slug}" if slug else f"view-{k + 1}"


def views_section(results: Sequence) -> str:
    """The report's section of 3D views (empty when no result carries one): a heading,
    a tab per controller and one :func:`flexarm.report.view.page.fragment_html` each
    (the first shown), all drawn at the smallest of their default magnifications."""
    views = collect_views(results)
    if not views:
        return ""
    scale = min(float(d["scale"]) for _, d in views)
    ids = [_dom_id(k, label) for k, (label, _) in enumerate(views)]
    tabs = "".join(
        f'<button type=button role=tab class=fv-tab data-view="{i}" '
        f'aria-selected={"true" if k == 0 else "false"}>{html.escape(label)}</button>'
        for k, (i, (label, _)) in enumerate(zip(ids, views)))
    panes = "".join(
        f'<div class=fv-pane id="{i}-pane"{"" if k == 0 else " hidden"}>'
        f"{fragment_html({**d, 'scale': scale}, i)}</div>\n"
        for k, (i, (_, d)) in enumerate(zip(ids, views)))
    return (
        "<h2 id=views>The arm on the circle, in 3D</h2>"
        "<p>The simulated arm following the circle under each controller: the links bent "
        "from their modal coordinates, the tip's trace and the ideal circle (dashed). "
        f"Bending drawn ×{scale:g} in every view (slider: another factor, 1 = true size); "
        "switching controllers keeps the time, the factor and play/pause. Drag to rotate, "
        "wheel to zoom, space to play.</p>"
        f"{_CSS}\n{view_head()}\n"
        f'<div class=fv-gallery id=fv-gallery data-current="{ids[0]}" '
        f"data-labels='{html.escape(json.dumps([lab for lab, _ in views]))}'>"
        f"<div class=fv-tabs role=tablist>{tabs}</div>\n{panes}</div>\n{_SWITCH}"
    )
