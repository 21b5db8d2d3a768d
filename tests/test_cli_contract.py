"""The command line's contract on a fixed corpus: every case of issue 15, and more.

Each case runs ``flexarm.cli.main(argv)`` in-process (tests/_cli_harness.py checks exit code
in {0, 2}, one stderr line for exit 2, no traceback, nothing left behind) and then what
the case is about: the message names the cause, the warning is given, the file is kept.
"""

import json
import os
from pathlib import Path

import numpy as np
import pytest

from tests._cli_harness import (
    REPO,
    check_contract,
    clean,
    make_model_and_log,
    make_workspace,
    run,
    unwritable_dir,
)

UNW = unwritable_dir()
MY_ARM = str(REPO / "examples" / "my_arm.yaml")
DMA = str(REPO / "examples" / "dma_link.yaml")
LINK = ["link", "--length", "1", "--rho", "0.5", "--EI", "1", "--J0", "0.002"]
SIM = ["simulate", "--robot", "planar-2link", "--duration", "0.2"]


@pytest.fixture(scope="module")
def ws(tmp_path_factory):
    root = tmp_path_factory.mktemp("contract")
    f = make_workspace(root)
    make_model_and_log(root, f)
    old = os.getcwd()
    os.chdir(root)
    try:
        yield root, f
    finally:
        os.chdir(old)


def _id(f, *extra):
    return ["identify", f["record.csv"], "--inputs", "u1", "--outputs", "y1", "--order", "2",
            *extra]


def _cal(f, out):
    return ["calibrate", "--robot", DMA, "--targets", f["targets.yaml"], "--free",
            "joints[0].hub.inertia[2]", "--out", out]


# (case id, argv from the workspace files, exit code, words the stderr line must hold)
ERRORS = [
    # a file where a folder is expected, a path under a file, an unwritable folder
    ("link-plot-file", lambda f: [*LINK, "--plot", f["afile"]], "is a file, not a folder"),
    ("link-plot-under-file", lambda f: [*LINK, "--plot", f["afile"] + "/x"],
     "is a file, not a folder"),
    ("link-plot-unwritable", lambda f: [*LINK, "--plot", f"{UNW}/flexarm-x"], "cannot write"),
    ("simulate-out-file", lambda f: [*SIM, "--out", f["afile"]], "is a file, not a folder"),
    ("simulate-out-under-file", lambda f: [*SIM, "--out", f["afile"] + "/o"], "is a file"),
    ("simulate-out-unwritable", lambda f: [*SIM, "--out", f"{UNW}/flexarm-x"], "cannot write"),
    ("simulate-view-under-file", lambda f: [*SIM, "--view", "--out", f["afile"] + "/o"],
     "is a file"),
    ("experiment-out-file", lambda f: ["experiment", "link", "--out", f["afile"]], "is a file"),
    ("experiment-out-unwritable", lambda f: ["experiment", "link", "--out", f"{UNW}/x"],
     "cannot write"),
    ("reproduce-out-file", lambda f: ["reproduce", "--only", "link", "--out", f["afile"]],
     "is a file, not a folder"),
    ("reproduce-out-unwritable", lambda f: ["reproduce", "--only", "link", "--out",
                                            f"{UNW}/x"], "cannot write"),
    ("identify-save-under-file", lambda f: _id(f, "--save", f["afile"] + "/m.npz"), "is a file"),
    ("identify-save-unwritable", lambda f: _id(f, "--save", f"{UNW}/m.npz"), "cannot write"),
    ("identify-save-folder", lambda f: _id(f, "--save", f["adir"]), "is a folder, not a file"),
    ("identify-save-no-suffix", lambda f: _id(f, "--save", "model"), "unknown file type"),
    ("identify-mat-under-file", lambda f: _id(f, "--export-mat", f["afile"] + "/m.mat"),
     "is a file"),
    ("identify-plot-under-file", lambda f: _id(f, "--plot", f["afile"] + "/p.png"), "is a file"),
    ("identify-plot-xyz", lambda f: _id(f, "--plot", "p.xyz"), "unknown file type '.xyz'"),
    ("model-plot-under-file", lambda f: ["model", "step", f["model.npz"], "--plot",
                                         f["afile"] + "/s.png"], "is a file"),
    ("model-plot-xyz", lambda f: ["model", "step", f["model.npz"], "--plot", "s.xyz"],
     "unknown file type"),
    ("model-show-plot", lambda f: ["model", "show", f["model.npz"], "--plot", "s.png"],
     "draws no figure"),
    ("model-steps-huge", lambda f: ["model", "step", f["model.npz"], "--steps", "1000000000"],
     "--steps must be in 2..1000000"),
    ("calibrate-out-under-file", lambda f: _cal(f, f["afile"] + "/c.yaml"), "is a file"),
    ("calibrate-out-unwritable", lambda f: _cal(f, f"{UNW}/c.yaml"), "cannot write"),
    ("view-out-under-file", lambda f: ["view", f["log.csv"], "--robot", "planar-2link", "--out",
                                       f["afile"] + "/v.html"], "is a file"),
    ("view-out-unwritable", lambda f: ["view", f["log.csv"], "--robot", "planar-2link", "--out",
                                       f"{UNW}/v.html"], "cannot write"),
    ("sweep-out-file", lambda f: ["sweep", f["spec.yaml"], "--out", f["afile"]], "not a folder"),
    ("sweep-out-unwritable", lambda f: ["sweep", f["spec.yaml"], "--out", f"{UNW}/x"],
     "cannot write"),
    ("experiment-out-under-file", lambda f: ["experiment", "link", "--out", f["afile"] + "/o"],
     "is a file, not a folder"),
    ("reproduce-out-under-file", lambda f: ["reproduce", "--only", "link", "--out",
                                            f["afile"] + "/o"], "is a file, not a folder"),
    ("identify-mat-unwritable", lambda f: _id(f, "--export-mat", f"{UNW}/m.mat"),
     "cannot write"),
    ("identify-plot-unwritable", lambda f: _id(f, "--plot", f"{UNW}/p.png"), "cannot write"),
    ("model-plot-unwritable", lambda f: ["model", "step", f["model.npz"], "--plot",
                                         f"{UNW}/s.png"], "cannot write"),
    ("sweep-out-under-file", lambda f: ["sweep", f["spec.yaml"], "--out", f["afile"] + "/s"],
     "is a file, not a folder"),
    ("sweep-workers-huge", lambda f: ["sweep", f["spec.yaml"], "--out", "s", "--workers",
                                      "100000"], "--workers must be in 1..64"),
    # a binary file as --robot, --seed -1
    ("modes-robot-binary", lambda f: ["modes", "--robot", f["binary.yaml"]], "not a text file"),
    ("simulate-robot-binary", lambda f: ["simulate", "--robot", f["binary.yaml"]],
     "not a text file"),
    ("experiment-robot-binary", lambda f: ["experiment", "ik", "--quick", "--robot",
                                           f["binary.yaml"], "--out", "o"], "not a text file"),
    ("calibrate-robot-binary", lambda f: ["calibrate", "--robot", f["binary.yaml"], "--targets",
                                          f["targets.yaml"], "--free",
                                          "joints[0].hub.inertia[2]", "--out", "c.yaml"],
     "not a text file"),
    ("bench-robot-binary", lambda f: ["bench", "--robot", f["binary.yaml"]], "not a text file"),
    ("view-robot-binary", lambda f: ["view", f["log.csv"], "--robot", f["binary.yaml"], "--out",
                                     "v.html"], "not a text file"),
    ("experiment-seed-negative", lambda f: ["experiment", "ik", "--seed", "-1", "--out", "o"],
     "--seed must be in 0..4294967295, got -1"),
    # sizes bounded by a memory estimate, counts capped as --help says
    ("simulate-duration-1e9", lambda f: [*SIM[:3], "--duration", "1e9", "--out", "o"],
     "of memory"),
    ("simulate-dt-1e-9", lambda f: [*SIM[:3], "--dt", "1e-9", "--out", "o"], "of memory"),
    ("bench-seconds-1e9", lambda f: ["bench", "--seconds", "1e9"], "in 0.02..3600"),
    ("bench-seconds-one-sample", lambda f: ["bench", "--robot", "planar-2link", "--seconds",
                                            "0.01"], "in 0.02..3600 (two 10 ms samples"),
    ("bench-diverges", lambda f: ["bench", "--robot", f["buckle.yaml"], "--seconds", "0.5"],
     "diverged"),
    ("link-length-1e308", lambda f: ["link", "--length", "1e308", "--rho", "0.5", "--EI", "1"],
     "double precision"),
    ("link-modes-1000", lambda f: [*LINK, "--modes", "1000"], "--modes must be in 1..30"),
    ("link-modes-100", lambda f: [*LINK, "--modes", "100"], "--modes must be in 1..30"),
    ("link-EI-1e-300", lambda f: ["link", "--length", "1", "--rho", "0.5", "--EI", "1e-300"],
     "EI/(ρℓ⁴) = 2e-300"),
    ("modes-elements-2000", lambda f: ["modes", "--reference", "fem", "--elements", "2000"],
     "--elements must be in 1..256, got 2000"),
    ("modes-elements-1e9", lambda f: ["modes", "--reference", "fem", "--elements",
                                      "1000000000"], "--elements must be in 1..256"),
    ("link-length-nan", lambda f: ["link", "--length", "nan", "--rho", "0.5", "--EI", "1"],
     "--length must be finite"),
    ("simulate-max-step-1e-9", lambda f: [*SIM, "--integrator", "rk4", "--max-step", "1e-9",
                                          "--out", "o"],
     "1e+07 sub-steps per --dt 0.01 s sample, more than the 10000"),
    ("simulate-max-step-subnormal", lambda f: [*SIM, "--integrator", "rk4", "--max-step",
                                               "5e-324", "--out", "o"],
     "raise --max-step to at least 1e-06 s"),
    ("simulate-rk4-stiff", lambda f: [*SIM[:1], "--robot", f["vstiff.yaml"], "--integrator",
                                      "rk4", "--duration", "0.1", "--out", "o"],
     "use --integrator auto"),
    ("simulate-dopri5-stiff", lambda f: [*SIM[:1], "--robot", f["vstiff.yaml"], "--integrator",
                                         "dopri5", "--duration", "0.1", "--out", "o"],
     "use --integrator auto"),
    # physically meaningless: errors
    ("simulate-step-negative-time", lambda f: [*SIM, "--step", "1:0.2@-1", "--out", "o"],
     "step time must be >= 0"),
    ("simulate-sine-negative-freq", lambda f: [*SIM, "--sine", "1:0.1:-1", "--out", "o"],
     "frequency must be > 0"),
    ("simulate-sine-nan", lambda f: [*SIM, "--sine", "1:nan:1", "--out", "o"],
     "must be finite"),
    ("simulate-dt-10-duration-1", lambda f: [*SIM[:3], "--dt", "10", "--duration", "1",
                                             "--out", "o"], "not one sample"),
    ("identify-same-io", lambda f: ["identify", f["record.csv"], "--inputs", "y1",
                                    "--outputs", "y1"], "both an input and an output"),
    ("identify-dt-vs-time", lambda f: _id(f, "--dt", "0.5"), "disagrees with the time column"),
    ("modes-length-1e30", lambda f: ["modes", "--robot", f["length1e30.yaml"]],
     "check the units"),
    ("simulate-singular-mass-matrix", lambda f: [*SIM[:1], "--robot", f["far-elbow.yaml"],
                                                 "--duration", "0.05", "--out", "o"],
     "numerically singular"),
    # messages that name the cause
    ("simulate-input-nan", lambda f: [*SIM, "--input", f["nan.csv"], "--out", "o"],
     "column u2: nan is not a finite number"),
    ("simulate-input-inf", lambda f: [*SIM, "--input", f["inf.csv"], "--out", "o"],
     "column u2: inf is not a finite number"),
    ("simulate-input-text", lambda f: [*SIM, "--input", f["text.csv"], "--out", "o"],
     "column u2: not a number ('abc')"),
    ("simulate-input-empty", lambda f: [*SIM, "--input", f["empty.csv"], "--out", "o"],
     "empty file"),
    ("simulate-input-missing-column", lambda f: [*SIM, "--input", f["torques.csv"], "--out",
                                                 "o"], "no column u1, u2"),
    ("robot-union-branch", lambda f: ["modes", "--robot", f["damping.yaml"]],
     "joints[0].link.damping[1]: Input should be a valid number"),
    ("robot-thirteen-joints", lambda f: ["modes", "--robot", f["thirteen.yaml"]],
     "List should have at most 12 items, not 13"),
    # reproduce: a run that cannot start writes nothing
    ("reproduce-seed-negative", lambda f: ["reproduce", "--only", "link", "--seed", "-1",
                                           "--out", "o"], "--seed must be"),
    ("reproduce-robot-binary", lambda f: ["reproduce", "--only", "ik", "--robot",
                                          f["binary.yaml"], "--out", "o"], "not a text file"),
    ("reproduce-seed-negative-all-stages", lambda f: ["reproduce", "--seed", "-1", "--out",
                                                      "o"], "--seed must be"),
    ("reproduce-robot-binary-all-stages", lambda f: ["reproduce", "--robot", f["binary.yaml"],
                                                     "--out", "o"], "not a text file"),
    ("reproduce-robot-missing", lambda f: ["reproduce", "--robot", "nope.yaml", "--out", "o"],
     "neither a preset"),
    ("reproduce-robot-thirteen", lambda f: ["reproduce", "--robot", f["thirteen.yaml"],
                                            "--out", "o"], "at most 12 items"),
    ("reproduce-only-comma", lambda f: ["reproduce", "--only", ",", "--out", "o"],
     "names no stage"),
    ("reproduce-only-empty", lambda f: ["reproduce", "--only", "", "--out", "o"],
     "names no stage"),
    ("reproduce-only-unknown", lambda f: ["reproduce", "--only", "ik,fly", "--out", "o"],
     "unknown experiment 'fly'"),
    ("reproduce-only-own-model-robot", lambda f: ["reproduce", "--only", "link,lecture",
                                                  "--robot", MY_ARM, "--out", "o"],
     "drop --robot"),
    ("experiment-draws-huge", lambda f: ["experiment", "ik", "--quick", "--draws", "1000000000",
                                         "--out", "o"], "--draws must be at most 1000000"),
    ("reproduce-draws-huge", lambda f: ["reproduce", "--only", "ik", "--quick", "--draws",
                                        "1000000000", "--out", "o"],
     "--draws must be at most 1000000"),
    ("reproduce-jobs-huge", lambda f: ["reproduce", "--jobs", "100000", "--out", "o"],
     "--jobs must be at most 64"),
    ("experiment-workers-huge", lambda f: ["experiment", "ik", "--quick", "--draws", "2",
                                           "--workers", "100000", "--out", "o"],
     "--workers must be in 1..64"),
    ("experiment-kp-negative", lambda f: ["experiment", "ik", "--quick", "--kp", "-3", "--out",
                                          "o"], "--kp must be positive and finite, got -3"),
    ("experiment-kp-nan", lambda f: ["experiment", "ik", "--quick", "--kp", "nan", "--out", "o"],
     "--kp must be finite, got nan"),
    ("reproduce-jobs-zero", lambda f: ["reproduce", "--jobs", "0", "--out", "o"],
     "--jobs must be >= 1"),
    ("experiment-link-robot", lambda f: ["experiment", "link", "--robot", "planar-2link",
                                         "--out", "o"], "drop --robot planar-2link"),
    ("experiment-lecture-robot", lambda f: ["experiment", "lecture", "--robot", MY_ARM,
                                            "--out", "o"], "runs on its own model"),
    # interop: identify names the columns a simulate NPZ log has
    ("identify-npz-bad-name", lambda f: ["identify", f["sim.npz"], "--inputs", "u9",
                                         "--outputs", "tip_x"], "missing column(s) u9"),
]

WARNINGS = [
    ("simulate-step-100", ["simulate", "--robot", "planar-2link", "--step", "1:100"],
     "deflects up to"),
    ("simulate-gifu-step-1e6", ["simulate", "--step", "1:1e6", "--duration", "1"],
     "saturates the servo amplifier"),
    ("simulate-step-at-99", [*SIM, "--step", "1:0.2@99"], "it has no effect"),
    ("simulate-sine-1e6", [*SIM, "--sine", "1:0.1:1e6"], "above the Nyquist frequency"),
    ("simulate-duration-not-multiple", [*SIM[:3], "--duration", "0.25", "--dt", "0.1"],
     "not a whole number of --dt"),
    ("simulate-torque-limit", ["simulate", "--robot", "limited.yaml", "--step", "1:8",
                               "--duration", "0.1"], "beyond its motor's torque_limit 5"),
    ("link-EI-1e-20", ["link", "--length", "1", "--rho", "0.5", "--EI", "1e-20", "--J0", "0.002"],
     "check the units"),
    ("link-zero-analysis-overflow", ["link", "--length", "1", "--rho", "0.5", "--EI", "1e3",
                                     "--J0", "0.002", "--modes", "30"], "try fewer --modes"),
]


@pytest.mark.skipif(UNW is None, reason="no folder here that this user cannot write in")
@pytest.mark.parametrize("case,argv,words", ERRORS, ids=[c[0] for c in ERRORS])
def test_user_errors_are_one_line_exit_2_and_leave_nothing(ws, case, argv, words):
    root, f = ws
    if "sim.npz" not in f:
        r = run(["simulate", "--robot", "planar-2link", "--duration", "0.1", "--format", "npz",
                 "--out", str(root / "npzlog")], root)
        assert r.rc == 0, r.err
        f["sim.npz"] = str(root / "npzlog" / "simulation.npz")
    r = run(argv(f), root)
    try:
        check_contract(r)
        assert r.rc == 2, r.err
        assert words in r.err, r.err
        assert "RuntimeWarning" not in r.err and "np.float64" not in r.err
        assert "constrained-float" not in r.err and "more problem" not in r.err
    finally:
        clean(r)


@pytest.mark.parametrize("case,argv,words", WARNINGS, ids=[c[0] for c in WARNINGS])
def test_validity_warnings_on_stderr_and_in_the_json(ws, case, argv, words):
    root, _ = ws
    out = ["--out", str(root / "w")] if argv[0] == "simulate" else []
    r = run([*argv, *out, "--json"], root)
    try:
        check_contract(r)
        assert r.rc == 0, r.err
        assert any(words in w for w in r.warnings), r.err
        assert "RuntimeWarning" not in r.err
        listed = json.loads(r.out)["warnings"]
        assert [f"flexarm: warning: {w}" for w in listed] == r.warnings
    finally:
        clean(r)


@pytest.mark.parametrize("robot", ["planar-2link", "gifu-3dof"])
def test_bench_runs_at_its_shortest_seconds(ws, robot):
    root, _ = ws
    r = run(["bench", "--robot", robot, "--seconds", "0.02", "--json"], root)
    check_contract(r)
    assert r.rc == 0, r.err
    res = json.loads(r.out)
    assert res["seconds"] == 0.02 and res["realtime_factor"] > 0


def test_a_diverged_simulation_keeps_its_partial_log_and_says_so(ws):
    root, f = ws
    r = run(["simulate", "--robot", f["buckle.yaml"], "--duration", "1", "--out",
             str(root / "div")], root)
    try:
        check_contract(r)
        assert r.rc == 2 and "partial log written to" in r.err
        log = root / "div" / "simulation.csv"
        assert log.is_file() and str(log) in r.err
    finally:
        clean(r)


def test_a_run_that_fails_after_writing_takes_its_files_back(ws, monkeypatch):
    from flexarm.errors import FlexarmError
    from flexarm.report import view

    def refuse(*a, **k):
        raise FlexarmError("the view cannot be written")

    monkeypatch.setattr(view, "write_view", refuse)
    root, _ = ws
    r = run([*SIM, "--view", "--out", str(root / "rolled" / "back")], root)
    check_contract(r)  # the log was written before the view failed: it is gone again
    assert r.rc == 2 and r.new == [] and not (root / "rolled").exists()


def test_internal_failure_is_exit_1_one_line_and_debug_shows_the_traceback(ws, monkeypatch):
    from flexarm.commands import link

    def boom(args):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(link, "compute", boom)
    root, _ = ws
    r = run(LINK, root)
    assert r.rc == 1 and len(r.err_lines) == 1 and "Traceback" not in r.err
    assert r.err_lines[0].startswith("flexarm: internal error: ZeroDivisionError: a bug")
    assert "--debug" in r.err
    for argv in (["--debug", *LINK], [*LINK, "--debug"]):
        r = run(argv, root)
        assert r.rc == 1 and "Traceback" in r.err and "ZeroDivisionError" in r.err


def test_help_states_the_caps():
    from flexarm.cli import build_parser

    sub = build_parser()._subparsers._group_actions[0].choices
    text = {name: p.format_help() for name, p in sub.items()}
    assert "1..30" in text["link"]
    assert "1..256" in text["modes"]
    assert "at most 3600" in text["bench"]
    assert "0..4294967295" in text["experiment"] and "0..4294967295" in text["reproduce"]
    assert "2..1000000" in text["model"]
    assert "1..64" in text["sweep"]
    assert "bounded by the memory" in " ".join(text["simulate"].split())
    assert "at most 10000 sub-steps per --dt sample" in " ".join(text["simulate"].split())
    for name in ("experiment", "reproduce"):
        assert "at most 1000000" in " ".join(text[name].split()), name
    assert "--jobs JOBS parallel worker processes, 1..64" in " ".join(text["reproduce"].split())
    assert "Dask worker processes, 1..64" in " ".join(text["experiment"].split())


def test_reproduce_own_arm_counts_failed_stages_first(ws):
    """A 1-joint arm: the circle stages fail on it, link runs; the banner, the report and
    the error line count the failures before any finding."""
    root, _ = ws
    out = root / "repro"
    r = run(["reproduce", "--robot", MY_ARM, "--quick", "--only", "link,ik,dsfb", "--out",
             str(out)], root)
    try:
        check_contract(r)
        assert r.rc == 2
        assert r.err_lines[0].startswith("flexarm: error: 2 of 3 stages failed: ik, dsfb: the "
                                         "circle experiments need the 3-joint spatial arm")
        assert f"results are kept in {out}/" in r.err and (out / "report.html").is_file()
        banner = next(ln for ln in r.out.splitlines() if "stages failed" in ln)
        assert banner.index("2 of 3 stages failed") < banner.index("reproduced")
        assert "link: runs on the lecture's own model, not on --robot" in r.out
        page = (out / "report.html").read_text()
        summary = page[page.index("<div class='summary failed'>"):]
        assert summary.index("2 of 3 stages failed (ik, dsfb)") < summary.index("reproduced")
        assert "class=failed>Experiment 1: inverse kinematics + P joint control (failed)</a>" \
            in page
        assert "is not used here" in page  # the link stage says it ignores --robot
        metrics = json.loads((out / "metrics.json").read_text())
        assert metrics["summary"]["failed"] == ["ik", "dsfb"]
        assert metrics["summary"]["own_model"] == ["link"]
        assert "Traceback" not in page
    finally:
        clean(r)


def test_experiment_link_with_the_default_robot_runs(ws):
    root, _ = ws
    r = run(["experiment", "link", "--robot", "gifu-3dof", "--out", str(root / "el"), "--json"],
            root)
    try:
        check_contract(r)
        assert r.rc == 0 and json.loads(r.out)["warnings"] == []
    finally:
        clean(r)


def test_simulate_and_identify_read_each_others_files(ws):
    root, f = ws
    made = []
    try:
        r = run(["simulate", "--robot", "planar-2link", "--input", f["torques.csv"], "--inputs",
                 "tau_a,tau_b", "--duration", "3", "--format", "npz", "--out",
                 str(root / "io1"), "--json"], root)
        made.append(r)
        check_contract(r)
        assert r.rc == 0, r.err
        npz = root / "io1" / "simulation.npz"
        r = run(["identify", str(npz), "--inputs", "u1,u2", "--outputs", "tip_x,tip_y",
                 "--order", "4", "--save", str(root / "io1" / "m.npz"), "--json"], root)
        made.append(r)
        check_contract(r)
        assert r.rc == 0, r.err
        res = json.loads(r.out)
        assert res["inputs"] == ["u1", "u2"] and res["n_samples"] == 301
        # an identification record (u, y, time, names) drives simulate by its names
        r = run(["simulate", "--robot", "planar-2link", "--input", f["torques.npz"],
                 "--duration", "2", "--out", str(root / "io2"), "--json"], root)
        made.append(r)
        check_contract(r)
        assert r.rc == 0, r.err
        log = np.genfromtxt(root / "io2" / "simulation.csv", delimiter=",", names=True)
        rec = np.load(f["torques.npz"])
        rest = log["u1"][0] - rec["u"][0, 0]
        assert log["u1"][150] - rest == pytest.approx(rec["u"][150, 0], abs=1e-12)
        # --inputs picks an NPZ record's columns by name, in the order given
        r = run(["simulate", "--robot", "planar-2link", "--input", f["torques.npz"],
                 "--inputs", "y2,y1", "--duration", "2", "--out", str(root / "io3")], root)
        made.append(r)
        check_contract(r)
        assert r.rc == 0, r.err
        picked = np.genfromtxt(root / "io3" / "simulation.csv", delimiter=",", names=True)
        for col, k in (("u1", 1), ("u2", 0)):
            rest = picked[col][0] - rec["y"][0, k]
            assert picked[col][150] - rest == pytest.approx(rec["y"][150, k], abs=1e-12)
            assert picked[col][150] != pytest.approx(log[col][150], abs=1e-6)
        # a simulate CSV log back into identify (named columns both ways)
        r = run(["identify", str(root / "io2" / "simulation.csv"), "--inputs", "u1,u2",
                 "--outputs", "tip_x", "--order", "2", "--json"], root)
        made.append(r)
        check_contract(r)
        assert r.rc == 0, r.err
    finally:
        for m in reversed(made):
            clean(m)


def test_chunked_simulation_is_the_single_run_bitwise():
    """simulate runs in chunks to advance its progress bar; the samples are those of one
    call of ArmSimulator.run."""
    from flexarm.commands.simulate import _run
    from flexarm.dynamics import load_model
    from flexarm.sim.simulator import ArmSimulator

    m = load_model("planar-2link")
    rng = np.random.default_rng(3)
    rest = m.rest_input(ArmSimulator(m).rest_state()[: m.nq])
    U = 0.1 * rng.standard_normal((237, m.n_joints)) + rest
    a = ArmSimulator(m).run(U, 0.01)
    b = _run(ArmSimulator(m), U, 0.01)
    for k in ("t", "q", "qd", "tip", "strain", "u"):
        assert np.array_equal(getattr(a, k), getattr(b, k)), k


class _BarRecorder:
    """Stands in for ``flexarm.commands._progress.bar``: records each bar's total and every
    value the command reports to it."""

    def __init__(self):
        self.bars = []

    def __call__(self, description, total, unit="s", console=None):
        import contextlib

        seen = {"description": description, "total": total, "unit": unit, "done": []}
        self.bars.append(seen)
        return contextlib.nullcontext(seen["done"].append)


def test_simulate_bar_advances_with_simulated_time(ws, monkeypatch):
    """Not 0 then 100 %: simulate reports its simulated time after every chunk."""
    from flexarm.commands import _progress

    rec = _BarRecorder()
    monkeypatch.setattr(_progress, "bar", rec)
    root, _ = ws
    r = run(["simulate", "--robot", "planar-2link", "--duration", "6", "--out",
             str(root / "pb")], root)
    try:
        check_contract(r)
        assert r.rc == 0, r.err
        (b,) = rec.bars
        assert b["total"] == pytest.approx(6.0) and b["unit"] == "s"
        done = b["done"]
        assert len(done) >= 5 and done == sorted(set(done)), done
        assert done[0] <= 0.25 * 6.0 and done[-1] == pytest.approx(6.0)
    finally:
        clean(r)


def test_experiment_bar_advances_with_the_simulators_time(ws, monkeypatch):
    """experiment feeds its bar the seconds the arm simulators integrated, while running."""
    import time

    from flexarm.commands import _progress
    from flexarm.dynamics import load_model
    from flexarm.experiments import registry
    from flexarm.experiments.result import ExperimentResult
    from flexarm.sim.simulator import ArmSimulator

    def fake_run(info, config=None, out=None, **options):
        sim = ArmSimulator(load_model("planar-2link"))
        rest = sim.model.rest_input(sim.rest_state()[: sim.model.nq])
        for _ in range(3):
            time.sleep(0.11)  # the bar hears from the simulators at most every 0.1 s
            sim.run(np.zeros((20, 2)) + rest, 0.01)
        for _ in range(4):
            time.sleep(0.11)
            sim.advance(rest, 0.01)
        return ExperimentResult(info.name)

    rec = _BarRecorder()
    monkeypatch.setattr(_progress, "bar", rec)
    monkeypatch.setattr(registry, "run", fake_run)
    root, _ = ws
    r = run(["experiment", "link", "--out", str(root / "eb")], root)
    try:
        check_contract(r)
        assert r.rc == 0, r.err
        (b,) = rec.bars
        assert b["unit"] == "s" and "link" in b["description"]
        done = b["done"]
        assert len(done) >= 4 and done == sorted(done), done
        assert done[0] == pytest.approx(0.2) and done[-1] == pytest.approx(0.64)
    finally:
        clean(r)


def test_track_simulated_time_counts_runs_and_single_steps():
    from flexarm.commands._progress import track_simulated_time
    from flexarm.dynamics import load_model
    from flexarm.sim.simulator import ArmSimulator

    reports = []
    sim = ArmSimulator(load_model("planar-2link"))
    with track_simulated_time(reports.append, every_s=0.0):
        sim.run(np.zeros((30, 2)) + sim.model.rest_input(sim.rest_state()[:sim.model.nq]),
                0.01)
        for _ in range(5):
            sim.advance(np.zeros(2), 0.01)
    assert reports == sorted(reports) and reports[-1] == pytest.approx(0.35)
    assert ArmSimulator.advance.__name__ == "advance"  # restored


def test_pydantic_messages_show_values_and_other_fields():
    import yaml

    from flexarm.errors import FlexarmError
    from flexarm.robot.description import parse_robot

    d = yaml.safe_load((REPO / "src/flexarm/robot/presets/planar-2link.yaml").read_text())
    d["joints"][0]["link"]["length"] = np.float64(-0.5)
    d["joints"][1]["hub"]["mass"] = -1
    with pytest.raises(FlexarmError) as exc:
        parse_robot(d, "arm.yaml")
    msg = str(exc.value)
    assert msg == ("arm.yaml: joints[0].link.length: Input should be greater than 0 (got -0.5); "
                   "also wrong: joints[1].hub.mass")
    d = yaml.safe_load((REPO / "src/flexarm/robot/presets/planar-2link.yaml").read_text())
    d["joints"][0]["link"]["damping"] = "x"
    with pytest.raises(FlexarmError) as exc:
        parse_robot(d, "arm.yaml")
    assert str(exc.value) == ("arm.yaml: joints[0].link.damping: Input should be a valid number, "
                              "unable to parse string as a number (got 'x')")
    d["joints"][0]["link"]["damping"] = 0.1
    d["gravity"] = [0, "a", 0]
    with pytest.raises(FlexarmError) as exc:
        parse_robot(d, "arm.yaml")
    assert "gravity[1]: Input should be a valid number" in str(exc.value)


def test_reproduce_progress_counts_stages_in_a_log(ws):
    """Without a terminal (a CI log) each finished stage is one line, counting up."""
    root, _ = ws
    r = run(["reproduce", "--only", "link", "--quick", "--out", str(root / "rp")], root)
    try:
        check_contract(r)
        assert r.rc == 0
        assert "[1/1] link: done after" in r.out
        assert "1 of 1 stages ran; findings: 6 reproduced" in r.out
        page = (root / "rp" / "report.html").read_text()
        assert "<figcaption>Bode magnitude and phase of P_c and P_t</figcaption>" in page
        assert "<dialog id=zoom>" in page
    finally:
        clean(r)


def test_unwritable_folder_is_found_for_every_user():
    if UNW is None:
        pytest.skip("no unwritable folder here")
    from flexarm.errors import FlexarmError
    from flexarm.io import check_output_dir

    with pytest.raises(FlexarmError, match="cannot write"):
        check_output_dir(Path(UNW) / "x" / "y")


def test_reproduce_counts_the_monte_carlo_as_its_last_stage():
    """The stage lines and the banner count the same stages: the Monte Carlo is the last."""
    import io
    import time
    from concurrent.futures import Future
    from types import SimpleNamespace

    from rich.console import Console

    from flexarm.commands.reproduce import _finish_mc

    fut = Future()
    fut.set_result(SimpleNamespace(runs={"ik": [1, 2], "dsfb": [1, 2]},
                                   design={"draws": 2, "experiments": ["ik", "dsfb"]}))
    buf = io.StringIO()
    mc = _finish_mc({"future": fut}, {}, {}, Console(file=buf, width=120), time.monotonic(), 3)
    assert mc is fut.result()
    assert buf.getvalue().startswith("[3/3] Monte Carlo: 4 runs (2 draws x ik, dsfb) done")
