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
figure.fig{display:inline-block;margin:.4rem;vertical-align:top;max-width:520px}
.fig img{max-width:520px;width:100%;border:1px solid #e3e7eb;cursor:zoom-in}
.fig figcaption{font-size:.85rem;color:#444;margin-top:.2rem}
.summary{background:#f6f8fa;border-left:4px solid #3b6ea5;padding:.6rem 1rem}
.summary.failed{background:#fdecea;border-left-color:#b3261e}
.error{background:#fdecea;border-left:4px solid #b3261e;padding:.6rem 1rem;white-space:pre-wrap}
.note{color:#555;font-style:italic}
nav a{margin-right:1rem} nav a.failed{color:#b3261e}
#zoom{border:0;padding:0;max-width:98vw;max-height:98vh;overflow:auto;background:#fff;
cursor:zoom-out}
#zoom::backdrop{background:rgba(0,0,0,.6)}
#zoom img{display:block;max-width:none}
#zoom p{margin:.4rem .8rem;font-size:.9rem;color:#333}
"""

# Click a figure: the same image at its full size in a modal dialog (Esc or a click closes
# it). No second copy of the image data: the dialog borrows the figure's src.
_ZOOM = """<dialog id=zoom><img id=zoom-img alt=""><p id=zoom-caption></p></dialog><script>
(function () {
  var dlg = document.getElementById('zoom'), img = document.getElementById('zoom-img');
  var cap = document.getElementById('zoom-caption');
  document.querySelectorAll('figure.fig img').forEach(function (el) {
    el.addEventListener('click', function () {
      img.src = el.src; img.alt = el.alt; cap.textContent = el.alt;
      if (dlg.showModal) { dlg.showModal(); } else { window.open(el.src); }
    });
  });
  dlg.addEventListener('click', function () { dlg.close(); img.removeAttribute('src'); });
})();
</script>"""


# A footer that says whether every figure decoded: readers see it, and the browser test
# reads it back from the rendered DOM.
_SELF_CHECK = """<footer><p id=selfcheck>figures: checking…</p><script>
window.addEventListener('load', function () {
  var imgs = Array.prototype.slice.call(document.querySelectorAll('figure.fig img'));
  var ok = imgs.filter(function (i) { return i.complete && i.naturalWidth > 0; }).length;
  var el = document.getElementById('selfcheck');
  el.textContent = 'figures loaded: ' + ok + '/' + imgs.length;
  el.setAttribute('data-loaded', ok); el.setAttribute('data-total', imgs.length);
});
</script></footer>"""


def _figure(caption: str, path: Path) -> str:
    """One figure, inlined, with its caption (what it shows); a click shows it full size."""
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    cap = html.escape(caption)
    return (f'<figure class=fig><img alt="{cap}" title="click: full size" '
            f'src="data:image/png;base64,{data}"><figcaption>{cap}</figcaption></figure>')


def _error_box(msg: str) -> str:
    """A failed stage: its one-line message; a traceback (internal failure) folded away."""
    lines = [ln for ln in str(msg).strip().splitlines() if ln.strip()]
    if len(lines) <= 1:
        return f"<div class=error>This stage failed: {html.escape(' '.join(lines))}</div>"
    return (f"<div class=error>This stage failed: {html.escape(lines[-1])}"
            f"<details><summary>traceback (an internal failure: please report it)"
            f"</summary><pre>{html.escape(chr(10).join(lines))}</pre></details></div>")


def banner(n_stages: int, failed: Sequence[str], findings_line: str) -> str:
    """The summary line of a reproduction, failed stages first: ``"2 of 6 stages failed
    (ik, dsfb); the 4 that ran: 17 reproduced, ..."`` or ``"6 of 6 stages ran: ..."``."""
    ran = n_stages - len(failed)
    if failed:
        return (f"{len(failed)} of {n_stages} stage{'s' * (n_stages != 1)} failed "
                f"({', '.join(failed)}); findings of the {ran} that ran: {findings_line}")
    return f"{n_stages} of {n_stages} stages ran; findings: {findings_line}"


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
    stages: Sequence[str] | None = None,
    own_model: Sequence[str] = (),
) -> str:
    """The whole report as one HTML string (figures inlined as base64 PNG).

    ``stages``: every stage in report order (default: the results', then the failed
    ones); a failed stage (``errors``) sits in its place, in the navigation, and is
    counted first in the summary; the stages in ``own_model`` say that they do not use
    ``robot``."""
    from flexarm import __version__

    errors = errors or {}
    from flexarm.experiments.findings import summary_line

    by_name = {r.name: r for r in results}
    order = list(stages) if stages is not None else [*by_name, *(n for n in errors
                                                                 if n not in by_name)]
    failed = [n for n in order if n in errors]
    every = [f for r in results for f in r.findings]
    line = banner(len(order), failed, summary_line(every))
    nav = "".join(
        f'<a href="#{html.escape(n)}"{" class=failed" if n in errors else ""}>'
        f'{html.escape(titles.get(n, n))}{" (failed)" if n in errors else ""}</a>'
        for n in order if n in by_name or n in errors
    )
    own = [n for n in order if n in own_model]
    note = (f" The stages {', '.join(titles.get(n, n) for n in own)} run on their own "
            f"models and do not use the robot." if own and robot else "")
    parts = [
        "<!DOCTYPE html><html lang=en><head><meta charset=utf-8>",
        "<meta name=viewport content='width=device-width, initial-scale=1'>",
        f"<title>flexarm report — {html.escape(robot)}</title><style>{_CSS}</style></head><body>",
        "<h1>flexarm: reproduction of the seeds</h1>",
        f"<p>Robot <b>{html.escape(robot)}</b> · flexarm {__version__}{html.escape(note)}</p>",
        f"<div class='summary{' failed' if failed else ''}'><b>{html.escape(line)}</b>."
        f"{' ' + html.escape(headline) if headline else ''}</div>",
        f"<nav>{nav}</nav>",
        _controller_table(results),
    ]
    for name in order:
        if name not in by_name and name not in errors:
            continue
        parts.append(f"<h2 id='{html.escape(name)}'>{html.escape(titles.get(name, name))}</h2>")
        if name in own_model:
            parts.append(f"<p class=note>Runs on its own model (the lecture's): --robot "
                         f"{html.escape(robot)} is not used here.</p>")
        if name in errors:
            parts.append(_error_box(errors[name]))
            continue
        r = by_name[name]
        parts.append(_findings_table(r))
        for caption, path in r.figures.items():
            if Path(path).exists():
                parts.append(_figure(caption, Path(path)))
    parts.append(_ZOOM)
    parts.append(_SELF_CHECK)
    parts.append("</body></html>")
    return "\n".join(p for p in parts if p)
