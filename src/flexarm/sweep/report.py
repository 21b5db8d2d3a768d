"""``DIR/report.html``: one self-contained page (figures as base64 PNG, no network).

- a summary (points, ok, failed, wall time, the run and its fixed options) and the swept
  parameters;
- for each metric that varies: one panel per swept parameter (the metric of every
  successful point against that parameter, the mean per value as a line where values
  repeat), and for random and Latin-hypercube sampling a histogram of the metric;
- the metrics that are the same at every point, in a table; those left out of the figures
  (beyond :data:`MAX_FIGURES`), by name;
- every failed point with its parameters and message.
"""

from __future__ import annotations

import base64
import html
import io
import math
from pathlib import Path
from typing import Any

from flexarm.io import write_text

#: At most this many metric figures (the rest are listed by name).
MAX_FIGURES = 40

_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:2rem auto;
max-width:1150px;color:#1d2329;line-height:1.45;padding:0 1rem}
h1{font-size:1.6rem;margin-bottom:.2rem} h2{border-bottom:2px solid #dde3ea;margin-top:2rem}
table{border-collapse:collapse;margin:.6rem 0;font-size:.9rem}
th,td{border:1px solid #d5dbe1;padding:.25rem .55rem;vertical-align:top}
th{background:#f2f5f8;text-align:left} td.num{text-align:right;font-variant-numeric:tabular-nums}
.summary{background:#f6f8fa;border-left:4px solid #3b6ea5;padding:.6rem 1rem}
.fig{margin:.5rem 0} .fig img{max-width:100%;border:1px solid #e3e7eb}
.err{color:#b3261e} code{background:#f2f5f8;padding:0 .2rem}
"""


def _esc(v: Any) -> str:
    return html.escape(str(v))


def _num(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)  # tight_layout already: one render, not two
    data = base64.b64encode(buf.getvalue()).decode("ascii")
    return f'<img alt="figure" src="data:image/png;base64,{data}">'


def _positions(values: list[Any]) -> tuple[list[float], list[str] | None]:
    """x positions of a parameter's values (numbers as they are, other values by rank)."""
    if all(_num(v) for v in values):
        return [float(v) for v in values], None
    cats = list(dict.fromkeys(str(v) for v in values))
    return [float(cats.index(str(v))) for v in values], cats


def metric_figure(name: str, params: dict[str, list], y: list[float], histogram: bool):
    """One row of panels: ``name`` against each parameter (+ its histogram)."""
    from matplotlib.figure import Figure

    n = len(params) + int(histogram)
    fig = Figure(figsize=(3.4 * n, 2.7))
    axes = fig.subplots(1, n, squeeze=False)[0]
    for ax, (pname, xs) in zip(axes, params.items()):
        x, cats = _positions(xs)
        ax.plot(x, y, "o", ms=3.5, alpha=0.7, color="#3b6ea5")
        groups: dict[float, list[float]] = {}
        for xi, yi in zip(x, y):
            groups.setdefault(xi, []).append(yi)
        if len(groups) < len(x):  # repeated values: show the mean per value
            gx = sorted(groups)
            ax.plot(gx, [sum(groups[g]) / len(groups[g]) for g in gx], "-", color="#b3261e",
                    lw=1.2, label="mean")
            ax.legend(fontsize=7, loc="best")
        if cats is not None:
            ax.set_xticks(range(len(cats)), cats, fontsize=7)
        ax.set_xlabel(pname, fontsize=8)
        ax.set_ylabel(name, fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    if histogram:
        ax = axes[-1]
        ax.hist(y, bins=min(30, max(5, int(math.sqrt(len(y))))), color="#3b6ea5", alpha=0.8)
        ax.set_xlabel(name, fontsize=8)
        ax.set_ylabel("points", fontsize=8)
        ax.tick_params(labelsize=7)
    fig.tight_layout()
    return fig


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def render_report(plan, table, records: list[dict], summary: dict) -> str:
    """The report page as HTML text."""
    cols = table.to_pydict()
    names = plan.names
    fixed = {"point", "key", "status", "error", "wall_s", "worker", *names}
    ok_rows = [i for i, s in enumerate(cols["status"]) if s == "ok"]
    spec = plan.spec
    histogram = spec.samples.kind != "grid"
    figures, constant, left_out = [], [], []
    for col, vals in cols.items():
        if col in fixed:
            continue
        ys = [vals[i] for i in ok_rows]
        pairs = [(i, v) for i, v in zip(ok_rows, ys) if _num(v)]
        if not pairs:
            continue
        distinct = {v for _, v in pairs}
        if len(distinct) == 1:
            constant.append((col, pairs[0][1]))
            continue
        if len(figures) >= MAX_FIGURES:
            left_out.append(col)
            continue
        params = {p: [cols[p][i] for i, _ in pairs] for p in names}
        fig = metric_figure(col, params, [float(v) for _, v in pairs], histogram)
        figures.append(f'<div class=fig><h3>{_esc(col)}</h3>{_png(fig)}</div>')
    s = summary
    run = spec.run or getattr(plan.evaluator, "name", "python callable")
    opts = ", ".join(f"{k}={_fmt(v)}" for k, v in plan.options.items()) or "none"
    head = (f"<div class=summary><b>{s['points']}</b> points: <b>{s['ok']}</b> ok, "
            f"<b class={'err' if s['failed'] else 'ok'}>{s['failed']}</b> failed"
            + (f", {s['skipped']} from an earlier run" if s["skipped"] else "")
            + f"; wall time {s['wall_s']:.1f} s on {s['workers']} worker(s).<br>"
            f"run: <code>{_esc(run)}</code>; "
            f"robot: <code>{_esc(plan.robot_label or 'none')}</code>; "
            f"fixed options: {_esc(opts)}; sampling: {_esc(spec.samples.kind)}"
            + (f" (n = {spec.samples.n}, seed {spec.samples.seed})" if histogram else "")
            + (f"; {plan.duplicates} duplicate point(s) merged" if plan.duplicates else "")
            + (f"<br>metrics in no result: {_esc(', '.join(s['missing_metrics']))}"
               if s.get("missing_metrics") else "") + "</div>")
    prow = "".join(
        f"<tr><td><code>{_esc(p.name)}</code></td><td>{_esc(p.target)}</td>"
        f"<td>{_esc(_form(p))}</td><td class=num>"
        f"{_esc(_fmt(p.nominal)) if p.nominal is not None else ''}</td></tr>"
        for p in plan.parameters)
    params_html = ("<table><tr><th>parameter</th><th>sets</th><th>varied as</th>"
                   f"<th>nominal</th></tr>{prow}</table>")
    failures = [r for r in records if r["status"] != "ok"]
    frows = "".join(
        f"<tr><td class=num>{r['index']}</td><td>"
        + _esc(", ".join(f"{k}={_fmt(v)}" for k, v in r["values"].items()))
        + f"</td><td class=err>{_esc(r.get('error'))}</td><td>{_esc(r.get('worker'))}</td></tr>"
        for r in failures)
    fail_html = ("<table><tr><th>point</th><th>parameters</th><th>message</th><th>worker</th>"
                 f"</tr>{frows}</table>") if failures else "<p>None: every point ran.</p>"
    const_html = "".join(f"<tr><td><code>{_esc(c)}</code></td><td class=num>{_esc(_fmt(v))}"
                         "</td></tr>" for c, v in constant)
    parts = [
        "<!doctype html><html><head><meta charset=utf-8><title>flexarm sweep</title>",
        f"<style>{_CSS}</style></head><body>",
        f"<h1>Sweep: {_esc(run)}</h1>", head,
        "<h2>Parameters</h2>", params_html,
        f"<h2>Failures ({len(failures)})</h2>", fail_html,
        f"<h2>Metrics against the parameters ({len(figures)})</h2>",
        "<p>Each dot is one successful point.</p>" if figures else
        "<p>No metric varies over the successful points.</p>",
        *figures,
    ]
    if left_out:
        parts.append(f"<p>Not drawn (more than {MAX_FIGURES} metrics vary): "
                     + _esc(", ".join(left_out)) + "; they are in results.parquet.</p>")
    if constant:
        parts += [f"<h2>Metrics equal at every point ({len(constant)})</h2>",
                  f"<table><tr><th>metric</th><th>value</th></tr>{const_html}</table>"]
    parts.append("</body></html>")
    return "\n".join(parts)


def _form(p) -> str:
    s = p.spec
    if s.values is not None:
        return "values " + ", ".join(_fmt(v) for v in s.values)
    if s.distribution == "normal":
        mean, std, lo, hi = p.normal()
        clip = f", clipped to [{lo:g}, {hi:g}]" if math.isfinite(lo) else ""
        return f"normal, mean {mean:g}, std {std:g}{clip}"
    lo, hi = p.interval()
    return f"[{lo:g}, {hi:g}]" + (f", {s.num} values" if s.num else ", uniform")


def write_report(path: Path, plan, table, records: list[dict], summary: dict) -> Path:
    """Write the report atomically and return its path."""
    return write_text(path, render_report(plan, table, records, summary))
