"""Sweep specs, sampling, points and the results table, without a cluster."""

import json
import math

import numpy as np
import pytest

from flexarm.cli import main
from flexarm.errors import FlexarmError
from flexarm.robot import load_robot
from flexarm.robot.paths import get_value
from flexarm.sweep import make_plan, parse_spec, run_command
from flexarm.sweep.command import build_argv, resolve_command
from flexarm.sweep.evaluate import CallableEvaluator, CommandEvaluator, Job, run_point
from flexarm.sweep.store import build_table, flatten, select_metrics

MASS = "joints[2].link.payload.mass"


def plan_of(data, evaluate=None):
    return make_plan(parse_spec(data), None, evaluate)


def test_grid_is_the_product_first_parameter_slowest():
    plan = plan_of({"run": "experiment ik", "options": {"quick": True},
                    "parameters": {MASS: {"values": [0.3, 0.6, 0.9]},
                                   "options.kp": {"range": [2.0, 4.0], "num": 5},
                                   "seed": {"values": [0, 1, 2]}}})
    assert len(plan.points) == 45 and len(set(plan.keys)) == 45
    assert [p[MASS] for p in plan.points[:15]] == [0.3] * 15
    assert [p["options.kp"] for p in plan.points[:3]] == [2.0, 2.0, 2.0]
    assert sorted({p["options.kp"] for p in plan.points}) == [2.0, 2.5, 3.0, 3.5, 4.0]
    job = plan.jobs(None, "r")[7]
    assert job.description == {MASS: 0.3}
    assert job.options == {"quick": True, "kp": 3.0, "seed": 1} and job.seed == 1
    argv = build_argv(plan.evaluator.command, job.options, robot="R.yaml", out="O")
    assert argv == ["experiment", "ik", "--quick", "--kp=3.0", "--seed=1", "--robot=R.yaml",
                    "--out=O", "--json"]


def test_keys_are_stable_and_change_with_what_the_point_runs():
    spec = {"run": "modes", "parameters": {MASS: {"values": [0.3, 0.6]}}}
    a, b = plan_of(spec), plan_of(spec)
    assert a.keys == b.keys
    held = plan_of(spec | {"options": {"joints": "free"}})
    assert set(held.keys).isdisjoint(a.keys)
    other = plan_of(spec | {"robot": "planar-2link",
                            "parameters": {"joints[1].link.payload.mass": {"values": [0.3]}}})
    assert other.keys[0] not in a.keys


def test_random_and_latin_hypercube_are_reproducible_and_stay_in_their_bounds():
    params = {MASS: {"range": [0.3, 0.9]},
              "joints[1].link.damping": {"distribution": "normal", "mean": 0.01, "std": 0.02,
                                         "clip": [0.001, 0.05]}}
    for kind in ("random", "latin-hypercube"):
        spec = {"run": "modes", "parameters": params,
                "samples": {"kind": kind, "n": 40, "seed": 3}}
        p1, p2 = plan_of(spec), plan_of(spec)
        assert p1.points == p2.points and len(p1.points) == 40
        m = np.array([p[MASS] for p in p1.points])
        d = np.array([p["joints[1].link.damping"] for p in p1.points])
        assert m.min() >= 0.3 and m.max() <= 0.9
        assert d.min() >= 0.001 and d.max() <= 0.05
        # std 0.02 about 0.01 puts ~31 % of the draws below the lower bound: clipped there
        assert 0.1 < np.mean(d == 0.001) < 0.55
        other = plan_of(spec | {"samples": {"kind": kind, "n": 40, "seed": 4}})
        assert other.points != p1.points
    lhs = plan_of({"run": "modes", "parameters": params,
                   "samples": {"kind": "latin-hypercube", "n": 40, "seed": 3}})
    strata = np.floor((np.array([p[MASS] for p in lhs.points]) - 0.3) / 0.6 * 40)
    assert sorted(strata) == list(range(40))  # one draw per stratum: a Latin hypercube


def test_spread_about_the_nominal_and_for_each():
    plan = plan_of({"run": "experiment ik",
                    "parameters": {MASS: {"spread": 0.1},
                                   "seed": {"values": [0, 1, 2, 3, 4]}},
                    "samples": {"kind": "random", "n": 20, "seed": 1, "for_each": ["seed"]}})
    assert len(plan.points) == 100
    masses = [p[MASS] for p in plan.points]
    nominal = get_value(load_robot("gifu-3dof"), MASS)
    assert min(masses) >= 0.9 * nominal and max(masses) <= 1.1 * nominal  # preset +- 10 %
    assert [p["seed"] for p in plan.points[:5]] == [0, 1, 2, 3, 4]
    assert len(set(masses[:5])) == 1 and len(set(masses)) == 20
    normal = plan_of({"run": "modes", "parameters": {MASS: {"distribution": "normal",
                                                             "spread": 0.1}},
                      "samples": {"kind": "random", "n": 400, "seed": 0}})
    m = np.array([p[MASS] for p in normal.points])
    sd = 0.1 * nominal
    assert abs(m.mean() - nominal) < 3 * sd / math.sqrt(400) and abs(m.std() / sd - 1) < 0.15


@pytest.mark.parametrize("data, words", [
    ({"run": "modes", "parameters": {"joints[2].link.payload.mas": {"values": [1]}}},
     ["payload", "mas"]),
    ({"run": "modes", "parameters": {"joints[7].link.payload.mass": {"values": [1]}}},
     ["out of range"]),
    ({"run": "modes", "parameters": {MASS: {"range": [0.9, 0.3], "num": 3}}}, ["range"]),
    ({"run": "modes", "parameters": {MASS: {"range": [0.3, 0.9]}}}, ["needs num"]),
    ({"run": "modes", "parameters": {MASS: {"values": [0.3], "range": [0, 1]}}},
     ["exactly one"]),
    ({"run": "fly", "parameters": {MASS: {"values": [1]}}}, ["unknown command", "fly"]),
    ({"run": "reproduce", "parameters": {MASS: {"values": [1]}}}, ["cannot be swept"]),
    ({"run": "modes", "parameters": {"options.kp": {"values": [1]}}}, ["no option", "kp"]),
    ({"run": "modes", "options": {"jionts": "free"}, "parameters": {MASS: {"values": [1]}}},
     ["options.jionts"]),
    ({"run": "modes", "options": {"joints": "loose"}, "parameters": {MASS: {"values": [1]}}},
     ["loose", "held"]),
    ({"run": "modes", "parameters": {"seed": {"values": [1]}}}, ["no --seed"]),
    ({"run": "experiment ik", "parameters": {"options.seed": {"range": [0, 3], "num": 3}}},
     ["whole numbers"]),
    ({"run": "experiment ik", "parameters": {"options.kp": {"values": ["fast"]}}},
     ["fast", "float"]),
    ({"run": "experiment nonsense", "parameters": {"seed": {"values": [1]}}}, ["nonsense"]),
    ({"run": "modes", "options": {"pose": "0,0,0"},
      "parameters": {"options.tip": {"values": ["0,0.8,0.5"]}}}, ["not allowed with"]),
    ({"run": "identify x.csv", "parameters": {MASS: {"values": [1]}}}, ["no robot"]),
    ({"run": "modes", "parameters": {MASS: {"values": [1]}}, "samples": {"kind": "random"}},
     ["samples.n"]),
    ({"run": "modes", "parameters": {MASS: {"values": [1]}}, "extra": 1}, ["extra"]),
    ({"run": "modes", "options": {"out": "x"}, "parameters": {MASS: {"values": [1]}}},
     ["--out is set by"]),
    ({"run": "modes", "parameters": {MASS: {"valus": [1]}}}, ["valus", "unknown field"]),
    ({"run": "modes", "parameters": {MASS: {"values": [[1]]}}},
     ["values[0]", "expected a number"]),
    ({"run": "modes", "parameters": {MASS: {"values": ["heavy"]}}}, ["takes numbers"]),
])
def test_spec_errors_name_the_field(data, words):
    with pytest.raises(FlexarmError) as err:
        plan_of(data)
    msg = str(err.value)
    assert len(msg.splitlines()) == 1
    for w in words:
        assert w in msg


def test_cli_spec_error_is_exit_2_one_line_before_anything_runs(tmp_path, capsys):
    spec = tmp_path / "s.yaml"
    spec.write_text("run: modes\nparameters:\n  joints[2].link.payload.weight: {values: [1]}\n")
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "payload" in err and "weight" in err
    assert not out.exists()
    spec.write_text("run: modes\nparameters: [1, 2\n")
    assert main(["sweep", str(spec), "--out", str(out)]) == 2
    assert "not valid YAML" in capsys.readouterr().err
    assert main(["sweep", str(tmp_path / "missing.yaml"), "--out", str(out)]) == 2
    assert "file not found" in capsys.readouterr().err


def test_run_command_in_process_matches_the_command_line(capsys):
    res = run_command(["modes", "--robot", "planar-2link"])
    assert main(["modes", "--robot", "planar-2link", "--json"]) == 0
    assert res == json.loads(capsys.readouterr().out)
    with pytest.raises(FlexarmError, match="--pose"):
        run_command(["modes", "--pose", "1,x"])
    with pytest.raises(FlexarmError, match="invalid choice"):
        run_command(["modes", "--joints", "loose"])


def test_run_point_applies_the_description_and_records_failures(tmp_path):
    ev = CommandEvaluator("modes", "gifu-3dof")
    from flexarm.robot import load_robot

    robot = load_robot("gifu-3dof")
    f = []
    for i, mass in enumerate((0.3, 0.9, -1.0)):
        job = Job(f"k{i}", i, {MASS: mass}, {MASS: mass}, {}, None)
        f.append(run_point(ev, robot, job))
    assert [r["status"] for r in f] == ["ok", "ok", "error"]
    assert f[0]["result"]["frequencies_hz"][0] > f[1]["result"]["frequencies_hz"][0]
    assert MASS in f[2]["error"] and "\n" not in f[2]["error"]
    short = run_point(ev, robot, Job("k8", 8, {}, {}, {"pose": "0,0"}, None))
    assert short["status"] == "error" and "3 values" in short["error"]
    assert "traceback" not in short  # a user error is its message

    def boom(point):
        return {"x": 1 / (point.values["p"] - 1)}

    crash = run_point(CallableEvaluator(boom), None, Job("k9", 9, {"p": 1}, {}, {}, None))
    assert crash["error"] == "ZeroDivisionError: division by zero"
    assert "boom" in crash["traceback"] and crash["wall_s"] >= 0


def test_flatten_metrics_and_table_types():
    res = {"a": 1.5, "b": {"x": 1, "y": [2.0, 3.0]}, "name": "ik", "ok": True, "n": None}
    assert flatten(res) == {"a": 1.5, "b.x": 1, "b.y.0": 2.0, "b.y.1": 3.0, "name": "ik",
                            "ok": True, "n": None}
    assert select_metrics(res, ["b.y", "a", "b.y.1", "zz"]) == {"b.y.0": 2.0, "b.y.1": 3.0,
                                                                "a": 1.5}
    recs = [{"key": "k0", "index": 0, "values": {"p": 1.0}, "status": "ok", "result": res,
             "wall_s": 0.1, "worker": "w"},
            {"key": "k1", "index": 1, "values": {"p": 2.0}, "status": "error", "error": "bad",
             "wall_s": 0.2, "worker": "w"},
            {"key": "k2", "index": 2, "values": {"p": 3.0}, "status": "ok",
             "result": res | {"a": 2, "status": "mine"}, "wall_s": 0.1, "worker": "w"}]
    t = build_table(recs, ["p"], None)
    cols = t.to_pydict()
    assert cols["a"] == [1.5, None, 2.0] and str(t.schema.field("a").type) == "double"
    assert cols["b.x"] == [1, None, 1] and str(t.schema.field("b.x").type) == "int64"
    assert cols["ok"] == [True, None, True] and cols["name"] == ["ik", None, "ik"]
    assert cols["result.status"] == [None, None, "mine"]  # never hides the status column
    assert cols["status"] == ["ok", "error", "ok"] and cols["error"] == [None, "bad", None]
    named = build_table(recs, ["p"], ["b.y", "missing"]).column_names
    assert named == ["point", "key", "p", "b.y.0", "b.y.1", "missing", "status", "error",
                     "wall_s", "worker"]


def test_resolve_command_reads_the_parser():
    cmd = resolve_command("experiment ik")
    assert cmd.fixed == {"name": "ik"} and cmd.takes("seed") and cmd.takes("quick")
    assert cmd.options["encoder_gear_ratio"].numeric
    assert cmd.option("encoder-gear-ratio", "x").dest == "encoder_gear_ratio"
    with pytest.raises(FlexarmError, match="positional"):
        resolve_command("modes extra")


def test_experiment_kp_reaches_the_circle_experiments_only(tmp_path, capsys, monkeypatch):
    from flexarm.experiments import registry
    from flexarm.experiments.result import ExperimentResult

    seen = {}

    def fake_run(info, **kwargs):
        seen.update(kwargs)
        return ExperimentResult(info.name, {"kp": kwargs.get("kp")}, {}, [])

    monkeypatch.setattr(registry, "run", fake_run)
    assert main(["experiment", "ik", "--kp", "2.5", "--out", str(tmp_path), "--json"]) == 0
    assert seen["kp"] == 2.5 and json.loads(capsys.readouterr().out) == {"kp": 2.5, "findings": [],
                                                                   "warnings": []}
    assert main(["experiment", "link", "--kp", "2", "--out", str(tmp_path)]) == 2
    assert "--kp applies to the circle experiments" in capsys.readouterr().err


def test_the_peak_sensitivity_example_spans_half_to_twice_the_servo_gains():
    from pathlib import Path

    from flexarm.sweep.spec import load_spec

    path = Path(__file__).resolve().parents[1] / "examples/gifu-3dof_peak_sensitivity.yaml"
    spec, base = load_spec(path)
    plan = make_plan(spec, base)
    jobs = list(plan.jobs(None, "t"))
    assert len(jobs) == 40
    robot = load_robot("gifu-3dof")
    for j in range(3):
        path_j = f"joints[{j}].motor.velocity_gain"
        nominal = get_value(robot, path_j)
        vals = [job.description[path_j] for job in jobs]
        assert 0.5 * nominal <= min(vals) and max(vals) <= 2.0 * nominal
        assert max(vals) - min(vals) > 1.2 * nominal  # the draws cover the range
