"""``flexarm calibrate``: the JSON contract, the written description, and user errors."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from flexarm.calibrate import load_targets
from flexarm.cli import main
from flexarm.errors import FlexarmError
from flexarm.robot import load_robot

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
DMA = str(EXAMPLES / "dma_link.yaml")
DMA_TARGETS = str(EXAMPLES / "dma_link_targets.yaml")
HUB = "joints[0].hub.inertia[2]"


def _calibrate(tmp_path, capsys, *extra, robot=DMA, targets=DMA_TARGETS, free=HUB):
    out = tmp_path / "cal.yaml"
    rc = main(["calibrate", "--robot", robot, "--targets", targets, "--free", free,
               "--out", str(out), *extra])
    cap = capsys.readouterr()
    return rc, cap, out


def test_json_contract_and_the_written_description(tmp_path, capsys):
    rc, cap, out = _calibrate(tmp_path, capsys, "--json")
    assert rc == 0
    res = json.loads(cap.out)
    for key in ("parameters", "initial", "targets", "cost", "success", "condition_number",
                "iterations", "pairing"):
        assert key in res
    assert set(res["parameters"]) == set(res["initial"]) == {HUB}
    assert res["initial"][HUB] == 0.001
    assert [t["name"] for t in res["targets"]] == ["dma.f1", "dma.f2", "dma.f3"]
    for t in res["targets"]:
        assert {"name", "measured", "model", "residual"} <= set(t)
        assert t["residual"] == pytest.approx((t["model"] - t["measured"]) / t["measured"])
    assert [p["model_mode"] for p in res["pairing"]] == [1, 2, 3]
    assert res["success"] is False and res["targets_met"] is False
    assert "outside its 1 % tolerance" in cap.err  # the warning also goes to stderr
    # the calibrated file loads, carries the value, and its modes are the reported ones
    text = out.read_text(encoding="utf-8")
    assert text.startswith("# Calibrated by flexarm calibrate") and HUB in text
    assert load_robot(out).joints[0].hub.inertia[2] == pytest.approx(res["parameters"][HUB])
    assert main(["modes", "--robot", str(out), "--joints", "free", "--pose", "0", "--json"]) == 0
    f = json.loads(capsys.readouterr().out)["frequencies_hz"]
    assert f[1:4] == pytest.approx([t["model"] for t in res["targets"]], rel=1e-9)


def test_table_output(tmp_path, capsys):
    rc, cap, out = _calibrate(tmp_path, capsys)
    assert rc == 0 and "free parameters" in cap.out and "dma.f2" in cap.out
    assert out.exists()


def _write(tmp_path, text, name="targets.yaml"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return str(p)


@pytest.mark.parametrize("free,msg", [
    ("joints[0].hub.inertia[5]", "joints[0].hub.inertia[5]: index [5] out of range"),
    ("joints[0].link.section.heigth", "has no field 'heigth'"),
    ("joints[0].link.section.shape", "joints[0].link.section.shape: is not a number"),
    ("joints[0].link.modes.in_plane", "joints[0].link.modes.in_plane: is a whole number"),
    (f"{HUB}=0.01:0.001", f"{HUB}: bounds must satisfy LO < HI"),
    (f"{HUB}=0.002:0.002", f"{HUB}: bounds must satisfy LO < HI"),
    (f"{HUB}=0.002:0.01", f"{HUB}: initial value 0.001 lies outside its bounds"),
    (f"{HUB}=a:1", f"{HUB}: lower bound 'a' is not a number"),
    (f"{HUB}=0.1", f"{HUB}: bounds must be written LO:HI"),
    ("joints[0].link.payload.mass", "joints[0].link.payload.mass: starts at 0"),
    (f"{HUB},{HUB}", "named twice"),
    (f"{HUB},", "empty entry"),
])
def test_bad_free_parameters_exit_2(tmp_path, capsys, free, msg):
    rc, cap, out = _calibrate(tmp_path, capsys, free=free)
    assert rc == 2 and msg in cap.err and cap.err.count("\n") == 1
    assert not out.exists()


@pytest.mark.parametrize("text,msg", [
    ("[]\n", "no conditions (the list of targets is empty)"),
    ("- loop: free\n  frequencies_hz: [14.4\n", "not valid YAML"),
    ("just text\n", "must be a YAML list of conditions"),
    ("- pose: [0, 0]\n  loop: free\n  frequencies_hz: [14.4]\n",
     "conditions[0].pose: must list 1 joint angles (the robot has 1 joints), got 2"),
    ("- tip: [0, 0.8, 0.5]\n  loop: free\n  frequencies_hz: [14.4]\n",
     "conditions[0].tip: needs a 3-joint arm"),
    ("- loop: clamped\n  frequencies_hz: [14.4]\n", "conditions[0].loop: Input should be"),
    ("- loop: free\n", "no target: give frequencies_hz"),
    ("- loop: free\n  frequencies_hz: [-14.4]\n",
     "conditions[0].frequencies_hz[0]: Input should be greater than 0 (got -14.4)"),
    ("- loop: free\n  frequencies_hz: [{value: 14.4, tol: 0.1}]\n",
     "conditions[0].frequencies_hz[0].tol: unknown field"),
    ("- loop: free\n  frequencies_hz: [14.4]\n  tolerance: 1\n",
     "conditions[0].tolerance: Input should be less than 1"),
    ("- loop: free\n  frequencies_hz: [14.4]\n  kp: 3\n", "kp and sample_period belong"),
    ("- loop: free\n  frequencies_hz: [14.4]\n  colour: red\n", "conditions[0].colour"),
    ("- loop: free\n  frequencies_hz: [14.4, 34.2, 69.3, 129, 211, 300]\n",
     "condition1.f6: the initial model has fewer modes"),
    ("- {name: a, loop: free, frequencies_hz: [14.4]}\n- {name: a, loop: free, "
     "frequencies_hz: [34.2]}\n", "condition names must be unique, repeated: a"),
    ("- loop: free\n  frequencies_hz: [14.4]\n  shapes: {outputs: [tip], modes: [[1, 0]]}\n",
     "conditions[0].shapes.modes[0]: must have 3 entries"),
    ("- loop: free\n  frequencies_hz: [14.4, 34.2]\n  shapes: {outputs: [tip], modes: "
     "[[1, 0, 0]]}\n", "shapes.modes must give one shape per measured mode (2), got 1"),
])
def test_bad_targets_exit_2(tmp_path, capsys, text, msg):
    rc, cap, out = _calibrate(tmp_path, capsys, targets=_write(tmp_path, text))
    assert rc == 2 and msg in cap.err and cap.err.count("\n") == 1, cap.err
    assert not out.exists()


def test_missing_targets_file_and_robot_exit_2(tmp_path, capsys):
    rc, cap, _ = _calibrate(tmp_path, capsys, targets=str(tmp_path / "nope.yaml"))
    assert rc == 2 and "not found" in cap.err and cap.err.count("\n") == 1
    rc, cap, _ = _calibrate(tmp_path, capsys, robot="no-such-robot")
    assert rc == 2 and "neither a preset" in cap.err


def test_required_options_exit_2(capsys):
    assert main(["calibrate", "--targets", DMA_TARGETS, "--out", "x.yaml"]) == 2
    assert "--free" in capsys.readouterr().err


def test_targets_accept_values_with_own_tolerance_and_a_mapping():
    tf = load_targets({"conditions": [{"loop": "held", "tolerance": 0.02,
                                       "frequencies_hz": [3.0, None, {"value": 11.0,
                                                                      "tolerance": 0.05}],
                                       "damping": [None, 0.01]}]})
    c = tf.conditions[0]
    assert c.frequencies_hz[1] is None and c.frequencies_hz[2].tolerance == 0.05
    from flexarm.calibrate import resolve

    conds = resolve(tf, load_robot("gifu-3dof"))
    tg = {t.name: t for t in conds[0].targets}
    assert set(tg) == {"condition1.f1", "condition1.zeta2", "condition1.f3"}
    assert (tg["condition1.f1"].tolerance, tg["condition1.f3"].tolerance) == (0.02, 0.05)
    assert tg["condition1.zeta2"].mode == 1 and tg["condition1.zeta2"].kind == "damping"
    with pytest.raises(FlexarmError, match="pose or tip, not both"):
        load_targets([{"loop": "held", "pose": [0, 0, 0], "tip": [0, 0.8, 0.5],
                       "frequencies_hz": [3.0]}])


def test_the_shipped_targets_file_is_what_the_lecture_prints():
    data = yaml.safe_load(Path(DMA_TARGETS).read_text(encoding="utf-8"))
    assert data[0]["frequencies_hz"] == [14.4, 34.2, 69.3] and data[0]["loop"] == "free"
    link = load_robot(DMA).joints[0].link
    assert (link.length, link.section.rhoA, link.section.EI_in) == (0.655, 0.7733, 6.22)
