"""The Monte Carlo of the paper findings: held fractions from constructed runs, failed runs
counted as runs that held nothing, the sweep spec it sends, the same numbers twice through
the sweep engine, and the report's deviation and design tables."""

from __future__ import annotations

import pytest

from flexarm.errors import FlexarmError
from flexarm.experiments import monte_carlo as mc
from flexarm.experiments.deviations import PaperDeviation, deviation_record, paper_deviations
from flexarm.experiments.findings import Finding, aggregate, summary_line
from flexarm.report.html import deviations_table, monte_carlo_section
from flexarm.robot import load_robot


def _record(index, experiment, holds, seed=0, error=None):
    values = {"seed": seed, "options.experiment": experiment}
    if error is not None:
        return {"index": index, "values": values, "status": "ok",
                "result": {"experiment": experiment, "error": error}}
    fs = [Finding.check(f"claim {k}", "x", h, "paper", key=f"k{k}")
          for k, h in enumerate(holds)]
    return {"index": index, "values": values, "status": "ok",
            "result": {"experiment": experiment, "held": [int(h) for h in holds],
                       "findings": [mc.finding_record(f) for f in fs]}}


def test_fractions_and_thresholds_over_constructed_runs():
    # 10 runs: claim 0 holds in 8 (0.8: reproduced), claim 1 in 5 (0.5: partly),
    # claim 2 in 4 (0.4: not); the 10th run failed (holds nothing)
    holds = [(True, True, True)] * 4 + [(True, True, False)] * 1 + [(True, False, False)] * 3 \
        + [(False, False, False)] * 1
    recs = [_record(i, "ik", h) for i, h in enumerate(holds)]
    recs.append({"index": 9, "values": {"seed": 1, "options.experiment": "ik"},
                 "status": "error", "error": "FlexarmError: tip target out of reach"})
    recs.append(_record(10, "dsfb", (True,)))
    runs, failures = mc.collect(recs, ("ik", "dsfb"))
    assert len(runs["ik"]) == 10 and len(runs["dsfb"]) == 1
    assert failures == [{"experiment": "ik", "values": recs[9]["values"],
                         "error": "FlexarmError: tip target out of reach"}]
    agg = aggregate(runs["ik"])
    assert [f.held_fraction for f in agg] == pytest.approx([0.8, 0.5, 0.4])
    assert [f.verdict for f in agg] == ["reproduced", "partly", "not"]
    assert all(f.runs == 10 for f in agg)
    assert "tip target out of reach" in agg[2].reason  # the failed run's reason is kept
    assert summary_line(agg) == "1 reproduced, 1 partly, 1 not, of 3"


def test_failed_run_inside_the_result_counts_as_not_held():
    recs = [_record(0, "inverse", (True, True)),
            _record(1, "inverse", (), error="FlexarmError: unreachable")]
    runs, failures = mc.collect(recs, ("inverse",))
    agg = aggregate(runs["inverse"])
    assert [f.held_fraction for f in agg] == [0.5, 0.5] and len(failures) == 1


def test_free_paths_and_spec():
    desc = load_robot("gifu-3dof")
    paths = mc.calibrated_free_paths(desc)
    assert "joints[1].link.section.width" in paths and "joints[2].hub.mass" in paths
    assert "joints[0].hub.mass" not in paths  # zero in the preset: no spread about 0
    cfg = mc.MonteCarloConfig(draws=20)
    spec = mc.sweep_spec(cfg, "gifu-3dof", paths)
    assert spec["samples"] == {"kind": "latin-hypercube", "n": 20, "seed": mc.SAMPLING_SEED,
                               "for_each": ["options.experiment"]}
    assert spec["parameters"]["seed"] == {"values": [0, 1, 2, 3, 4]}
    assert all(spec["parameters"][p] == {"spread": 0.1} for p in paths)
    # the hypercube's strata give every seed the same number of the 20 draws
    from flexarm.sweep import make_plan, parse_spec

    plan = make_plan(parse_spec(spec), evaluate=mc.FindingsEvaluator(cfg))
    assert len(plan.points) == 20 * 3
    seeds = [p["seed"] for p in plan.points[::3]]
    assert sorted(seeds) == sorted([0, 1, 2, 3, 4] * 4)
    from flexarm.robot.paths import get_value

    for p in paths:  # every draw within +-10 % of the preset's value
        v0 = get_value(desc, p)
        assert all(abs(pt[p] / v0 - 1) <= 0.1 + 1e-12 for pt in plan.points)


@pytest.mark.parametrize("kw, msg", [({"draws": 0}, "draws"), ({"spread": 1.5}, "spread"),
                                     ({"experiments": ("lecture",)}, "own model"),
                                     ({"seeds": ()}, "seed")])
def test_config_errors_name_the_field(kw, msg):
    with pytest.raises(FlexarmError, match=msg):
        mc.MonteCarloConfig(**kw)


def test_monte_carlo_through_the_sweep_engine_is_deterministic(tmp_path):
    short = (("periods", 0.4), ("settle", 0.2))
    cfg = mc.MonteCarloConfig(experiments=("ik",), draws=2, quick=True,
                              options=(("ik", short),))
    from distributed import Client, LocalCluster

    # one in-process worker for both runs (the sweep's process cluster is tested elsewhere)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        a = mc.run_monte_carlo(cfg, "gifu-3dof", tmp_path / "a", client=client)
        b = mc.run_monte_carlo(cfg, "gifu-3dof", tmp_path / "b", client=client)
    assert a.failures == [] and len(a.runs["ik"]) == 2
    fa, fb = a.findings["ik"], b.findings["ik"]
    assert [f.to_dict() for f in fa] == [f.to_dict() for f in fb]
    assert [[f.ours for f in run] for run in a.runs["ik"]] == \
        [[f.ours for f in run] for run in b.runs["ik"]]
    assert all(f.held_fraction in (0.0, 0.5, 1.0) and f.runs == 2 for f in fa)
    d = a.to_dict()
    assert d["draws"] == 2 and d["runs"] == {"ik": 2} and d["draw_options"]["ik"]["periods"] == 0.4
    assert set(d["parameters"]) == set(mc.calibrated_free_paths(load_robot("gifu-3dof")))


def test_deviations_table_renders_each_row():
    devs = (PaperDeviation("encoders", "motor shafts, 50:1", "joint side",
                           "measured: x < y"),
            PaperDeviation("circle start", "rate step", "0.1 s ramp", "5 of 6 runs <b>"))
    page = deviations_table(devs)
    assert page.count("<tr><td>") == 2
    assert "<td>motor shafts, 50:1</td><td>joint side</td><td>measured: x &lt; y</td>" in page
    assert "&lt;b&gt;" in page and "<b>" not in page  # escaped
    assert "is empty" in deviations_table(())
    listed = paper_deviations()
    assert isinstance(listed, tuple) and deviations_table(listed).count("<tr><td>") == len(listed)
    assert deviation_record(devs[0]) == {"setting": "encoders", "paper": "motor shafts, 50:1",
                                         "ours": "joint side", "reason": "measured: x < y"}


def test_monte_carlo_section_lists_the_design():
    section = monte_carlo_section({
        "draws": 20, "seeds": [0, 1, 2, 3, 4], "spread": 0.1, "quick": False,
        "sampling": {"kind": "latin-hypercube", "seed": 11}, "runs": {"ik": 20},
        "parameters": {"joints[2].hub.mass": 0.5}, "wall_s": 12.0,
        "failures": [{"experiment": "ik", "values": {"seed": 3}, "error": "boom"}]})
    assert "ran 20 times" in section and "±10 %" in section
    assert "<td class=num>0.45 to 0.55</td>" in section
    assert "ik (seed 3): boom" in section
    assert monte_carlo_section(None) == ""


@pytest.mark.parametrize("argv, msg", [
    (["experiment", "lecture", "--draws", "2"], "apply to the paper's experiments"),
    (["experiment", "ik", "--spread", "0.2"], "--spread needs --draws"),
    (["experiment", "ik", "--draws", "-1"], "--draws must be >= 0"),
    (["reproduce", "--only", "ik", "--spread", "1.5"], "--spread must lie in (0, 1)"),
])
def test_command_line_errors_name_the_option(argv, msg, tmp_path, capsys):
    from flexarm.cli import main

    rc = main([*argv, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2 and msg in err and err.count("\n") == 1
    assert not (tmp_path / "o").exists()
