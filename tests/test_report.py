"""The HTML report: content, self-containment, and a real headless-Chromium check."""

import json
import re
import subprocess
from pathlib import Path

import pytest
from matplotlib.figure import Figure

from flexarm.cli import main
from flexarm.experiments.result import ExperimentResult, Finding
from flexarm.io import save_figure
from flexarm.report.html import render_report


def _result(tmp_path):
    fig = Figure()
    fig.subplots().plot([0, 1], [0, 1])
    png = save_figure(fig, tmp_path / "f.png")
    return ExperimentResult(
        "ik",
        {"controllers": {"IK + P": {"radius_error_m": 0.004, "rms_error_m": 0.006}}},
        {"tip path": png},
        [Finding.check("radius error < 1 cm", "4.0 mm", True, "paper, sec. 3"),
         Finding.check("3 Hz resonance", "2.1 Hz", False, "paper, Fig. 4b",
                       reason="no peak 5x above the floor"),
         Finding("7 Hz peak", "paper, Fig. 7", "0.3 mm", "partly", held_fraction=0.6, runs=20)],
    )


def test_report_holds_findings_figures_and_controller_table(tmp_path):
    page = render_report([_result(tmp_path)], {"ik": "Experiment 1"}, {"dsfb": "boom"})
    assert "1 reproduced, 1 partly, 1 not, of 3</b>" in page
    assert "radius error &lt; 1 cm" in page and "no peak 5x above the floor" in page
    assert "partly (60 % of 20 runs)" in page
    assert page.count("data:image/png;base64,") == 1
    assert "<td class=num>4.00</td>" in page  # radius error in mm
    assert "This stage failed: boom" in page
    # self-contained: no external resources
    assert not re.search(r"""(src|href)=["']?(https?:|//)""", page)


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    rc = main(["reproduce", "--quick", "--out", str(out)])
    assert rc == 0
    return out


def test_reproduce_writes_report_and_metrics(quick_report):
    metrics = json.loads((quick_report / "metrics.json").read_text())
    assert "link" in metrics and metrics["errors"] == {}
    assert all(f["verdict"] == "reproduced" for f in metrics["findings"]["link"])
    page = (quick_report / "report.html").read_text()
    assert page.startswith("<!DOCTYPE html>") and page.rstrip().endswith("</html>")


from tests._browser import CHROMIUM, FLAGS  # noqa: E402


@pytest.mark.browser
@pytest.mark.skipif(CHROMIUM is None, reason="headless Chromium not installed (Debian: chromium)")
def test_report_in_headless_chromium(quick_report, tmp_path):
    page = (quick_report / "report.html").as_uri()
    dom = subprocess.run(
        [CHROMIUM, *FLAGS, f"--user-data-dir={tmp_path / 'u1'}", "--enable-logging=stderr",
         "--v=0", "--virtual-time-budget=10000", "--dump-dom", page],
        capture_output=True, text=True, timeout=120,
    )
    m = re.search(r'data-loaded="(\d+)" data-total="(\d+)"', dom.stdout)
    assert m, "the report's self-check did not run"
    loaded, total = int(m.group(1)), int(m.group(2))
    assert total >= 3 and loaded == total
    console_errors = [ln for ln in dom.stderr.splitlines()
                      if "CONSOLE" in ln and ("ERROR" in ln or "Uncaught" in ln)]
    assert console_errors == []
    shot = tmp_path / "report.png"
    subprocess.run(
        [CHROMIUM, *FLAGS, f"--user-data-dir={tmp_path / 'u2'}", "--window-size=1200,2000",
         f"--screenshot={shot}", page],
        capture_output=True, text=True, timeout=120,
    )
    assert shot.stat().st_size > 20000


def test_reproduce_on_an_arm_the_circle_does_not_fit(tmp_path, capsys):
    """Stages that cannot run on a 1-joint arm give one grouped message and exit 2, while
    the stages that can still land in the report."""
    arm = Path(__file__).resolve().parent.parent / "examples" / "my_arm.yaml"
    rc = main(["reproduce", "--robot", str(arm), "--out", str(tmp_path), "--quick",
               "--only", "link,ik,dsfb"])
    err = capsys.readouterr().err
    assert rc == 2
    assert "ik, dsfb: the circle experiments need the 3-joint spatial arm" in err
    assert err.count("\n") == 1
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert "link" in metrics and set(metrics["errors"]) == {"ik", "dsfb"}
    assert "This stage failed" in (tmp_path / "report.html").read_text()


def _big_result(tmp_path):
    fig = Figure(figsize=(12, 8))  # over 1000 px wide at 120 dpi: shown smaller in the page
    fig.subplots().plot([0, 1], [0, 1])
    png = save_figure(fig, tmp_path / "big.png")
    return ExperimentResult("ik", {}, {"Tip path against the ideal circle (x-z)": png}, [])


def test_report_figures_have_captions_and_failed_stages_in_place(tmp_path):
    page = render_report([_big_result(tmp_path)], {"ik": "Experiment 1", "link": "Link"},
                         {"link": "robot 'x' not found"}, stages=["link", "ik"],
                         own_model=["link"])
    assert "<figcaption>Tip path against the ideal circle (x-z)</figcaption>" in page
    assert "big</" not in page and 'alt="big"' not in page  # no file names as captions
    summary = page[page.index("<div class='summary failed'>"):]
    assert summary.index("1 of 2 stages failed (link)") < summary.index("findings")
    assert page.index("<h2 id='link'>") < page.index("<h2 id='ik'>")  # in stage order
    assert '<a href="#link" class=failed>Link (failed)</a>' in page
    assert "is not used here" in page


@pytest.mark.browser
@pytest.mark.skipif(CHROMIUM is None, reason="headless Chromium not installed (Debian: chromium)")
def test_report_figure_opens_full_size_on_click(tmp_path):
    from tests._browser import browser_context, playwright_missing

    if playwright_missing():
        pytest.skip(playwright_missing())
    path = tmp_path / "report.html"
    path.write_text(render_report([_big_result(tmp_path)], {"ik": "Experiment 1"}))
    with browser_context(tmp_path / "profile", width=900, height=700) as ctx:
        page = ctx.new_page()
        page.goto(path.as_uri())
        shown = page.evaluate("document.querySelector('figure.fig img').getBoundingClientRect()"
                              ".width")
        natural = page.evaluate("document.querySelector('figure.fig img').naturalWidth")
        assert natural > 1000 and shown < 600
        assert page.evaluate("document.getElementById('selfcheck').dataset.total") == "1"
        page.click("figure.fig img")
        assert page.evaluate("document.getElementById('zoom').open")
        full = page.evaluate("document.getElementById('zoom-img').getBoundingClientRect().width")
        assert full == pytest.approx(natural, abs=1)
        assert page.evaluate("document.getElementById('zoom-caption').textContent") == \
            "Tip path against the ideal circle (x-z)"
        page.click("#zoom")
        assert not page.evaluate("document.getElementById('zoom').open")
