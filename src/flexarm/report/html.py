"""The self-contained HTML report: one page, figures embedded, works offline."""

from __future__ import annotations

import base64
import html
from collections.abc import Sequence
from pathlib import Path

from flexarm.experiments.result import ExperimentResult

#: Columns of the side-by-side controller table: metric key, header, unit scale, format.
CONTROLLER_COLUMNS: tuple[tuple[str, str, float, str], ...] = (
    ("radius_error_m", "radius error [mm]", 1e3, "{:.2f}"),
    ("centre_deviation_m", "centre deviation [mm]", 1e3, "{:.2f}"),
    ("rms_error_m", "RMS error [mm]", 1e3, "{:.2f}"),
    ("max_error_m", "max error [mm]", 1e3, "{:.2f}"),
    ("peak_3hz", "3 Hz peak [mm]", 1e3, "{:.3f}"),
    ("peak_7hz", "7 Hz peak [mm]", 1e3, "{:.3f}"),
    ("peak_joint_velocity_rad_s", "peak joint velocity [rad/s]", 1.0, "{:.3f}"),
)

_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:2rem auto;
max-width:1100px;color:#1d2329;line-height:1.45;padding:0 1rem}
h1{font-size:1.7rem;margin-bottom:.2rem}
h2{border-bottom:2px solid #dde3ea;padding-bottom:.2rem;margin-top:2.2rem}
table{border-collapse:collapse;margin:.6rem 0;font-size:.92rem}
th,td{border:1px solid #d5dbe1;padding:.3rem .6rem}
th{background:#f2f5f8;text-align:left}
td.num{text-align:right;font-variant-numeric:tabular-nums}
.yes{color:#0a7a33;font-weight:600} .partly{color:#9a6700;font-weight:600}
.no{color:#b3261e;font-weight:600}
.fig{display:inline-block;margin:.4rem;vertical-align:top;text-align:center;font-size:.85rem;
color:#555}
.fig img{max-width:520px;border:1px solid #e3e7eb}
.summary{background:#f6f8fa;border-left:4px solid #3b6ea5;padding:.6rem 1rem}
.error{background:#fdecea;border-left:4px solid #b3261e;padding:.6rem 1rem;white-space:pre-wrap}
nav a{margin-right:1rem}
"""


# A footer that says whether every figure decoded: readers see it, and the browser test
# reads it back from the rendered DOM.
_SELF_CHECK = """<footer><p id=selfcheck>figures: checking…</p><script>
window.addEventListener('load', function () {
  var imgs = Array.prototype.slice.call(document.images);
  var ok = imgs.filter(function (i) { return i.complete && i.naturalWidth > 0; }).length;
  var el = document.getElementById('selfcheck');
  el.textContent = 'figures loaded: ' + ok + '/' + imgs.length;
  el.setAttribute('data-loaded', ok); el.setAttribute('data-total', imgs.length);
});
</script></footer>"""


def _img(path: Path) -> str:
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    return f'<img alt="{html.escape(Path(path).stem)}" src="data:image/png;base64,{data}">'


def _verdict(f) -> str:
    held = "" if f.held_fraction is None else (
        f" ({f.held_fraction * 100:.0f} % of {f.runs} runs)" if f.runs else
        f" ({f.held_fraction * 100:.0f} %)")
    why = f"<br><small>{html.escape(f.reason)}</small>" if f.reason else ""
    return f"<td class={_VERDICT_CLASS[f.verdict]}>{f.verdict}{held}{why}</td>"


_VERDICT_CLASS = {"reproduced": "yes", "partly": "partly", "not": "no"}


def _findings_table(result: ExperimentResult) -> str:
    if not result.findings:
        return ""
    rows = "".join(
        f"<tr><td>{html.escape(f.claim)}</td><td>{html.escape(f.where)}</td>"
        f"<td class=num>{html.escape(f.ours)}</td>{_verdict(f)}</tr>"
        for f in result.findings
    )
    return (
        f"<p class=count>{html.escape(result.summary())}</p>"
        "<table><tr><th>the seed reports</th><th>where</th><th>ours</th><th>verdict</th></tr>"
        f"{rows}</table>"
    )


def controller_rows(results: Sequence[ExperimentResult]) -> list[tuple[str, dict]]:
    """(label, metrics) for every controller run that an experiment reports under
    ``metrics["controllers"]``, in report order; a label met again (the IK + P baseline
    that several experiments rerun) keeps its first row."""
    rows: dict[str, dict] = {}
    for r in results:
        for label, m in (r.metrics.get("controllers") or {}).items():
            rows.setdefault(label, m)
    return list(rows.items())


def _controller_table(results: Sequence[ExperimentResult]) -> str:
    rows = controller_rows(results)
    if not rows:
        return ""
    head = "".join(f"<th>{html.escape(h)}</th>" for _, h, _, _ in CONTROLLER_COLUMNS)
    body = ""
    for label, m in rows:
        cells = ""
        for key, _, scale, fmt in CONTROLLER_COLUMNS:
            v = m.get(key)
            cells += f"<td class=num>{'—' if v is None else fmt.format(v * scale)}</td>"
        body += f"<tr><td>{html.escape(label)}</td>{cells}</tr>"
    return (
        "<h2 id=controllers>All controllers on the same circle</h2>"
        "<p>Tip of the simulated arm following the paper's circle (radius 0.15 m, centre "
        "y = 0.8 m, z = 0.5 m, 1.25 rad/s). Peaks: amplitude spectrum of the tip position "
        "near 3 Hz and 7 Hz.</p>"
        f"<table><tr><th>controller</th>{head}</tr>{body}</table>"
    )


def render_report(
    results: Sequence[ExperimentResult],
    titles: dict[str, str],
    errors: dict[str, str] | None = None,
    robot: str = "gifu-3dof",
    headline: str = "",
) -> str:
    """The whole report as one HTML string (figures inlined as base64 PNG)."""
    from flexarm import __version__

    errors = errors or {}
    from flexarm.experiments.findings import summary_line

    every = [f for r in results for f in r.findings]
    nav = "".join(
        f'<a href="#{html.escape(r.name)}">{html.escape(titles.get(r.name, r.name))}</a>'
        for r in results
    )
    parts = [
        "<!DOCTYPE html><html lang=en><head><meta charset=utf-8>",
        "<meta name=viewport content='width=device-width, initial-scale=1'>",
        f"<title>flexarm report — {html.escape(robot)}</title><style>{_CSS}</style></head><body>",
        "<h1>flexarm: reproduction of the seeds</h1>",
        f"<p>Robot <b>{html.escape(robot)}</b> · flexarm {__version__}</p>",
        f"<div class=summary>Findings of the seeds: <b>{html.escape(summary_line(every))}</b>."
        f"{' ' + html.escape(headline) if headline else ''}</div>",
        f"<nav>{nav}</nav>",
        _controller_table(results),
    ]
    for r in results:
        parts.append(
            f"<h2 id='{html.escape(r.name)}'>{html.escape(titles.get(r.name, r.name))}</h2>"
        )
        parts.append(_findings_table(r))
        for name, path in r.figures.items():
            if Path(path).exists():
                parts.append(f"<div class=fig>{_img(Path(path))}<br>{html.escape(name)}</div>")
    for name, msg in errors.items():
        parts.append(f"<h2>{html.escape(titles.get(name, name))}</h2>")
        parts.append(f"<div class=error>This stage failed: {html.escape(msg)}</div>")
    parts.append(_SELF_CHECK)
    parts.append("</body></html>")
    return "\n".join(p for p in parts if p)
