"""Property-based fuzzing of the command line: whatever the input, the contract holds.

Hypothesis generates argument lists for every command (hostile numbers, paths that are
files, folders, unwritable or missing, text, options repeated or in conflict), robot
descriptions (valid ones with random numbers, and broken ones), and data files (CSV and
NPZ with random headers, cells, shapes and types), and runs each through
``flexarm.cli.main(argv)`` in-process; tests/_cli_harness.py asserts the contract: exit
code in {0, 2}, one ``flexarm: error:`` line for exit 2, no traceback, no file left behind
by a failed run. Derandomized (the same examples every run, with the hypothesis version pinned in
pyproject.toml: another version draws other examples); about 2100 examples in all.

The commands whose valid runs take seconds (experiment, reproduce, sweep, calibrate, bench)
always get one option that must fail before any work starts (a negative seed, an output
path under a file, a binary description ...): the fuzz checks that the pre-flight catches
it whatever else the command line holds. The cheap commands (link, modes, simulate,
identify, model, view) run for real with small sizes.
"""

import json
import os

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from tests._cli_harness import (
    PLANAR,
    check_contract,
    clean,
    make_model_and_log,
    make_workspace,
    run,
    unwritable_dir,
)

#: Exploration: FLEXARM_FUZZ_SEED=N runs other examples (hypothesis seeded with N instead of
#: derandomised), e.g. ``FLEXARM_FUZZ_SEED=3 pytest tests/test_cli_fuzz.py -p no:randomly
#: --hypothesis-seed=3``; the suite itself always runs the derandomised examples.
EXPLORE = os.environ.get("FLEXARM_FUZZ_SEED") is not None


def _settings(n: int):
    # No shrink phase: a failing example is printed as drawn (with its blob to replay), so a
    # failure costs the suite seconds, not the minutes shrinking a CLI run can take.
    return settings(max_examples=n, derandomize=not EXPLORE, deadline=None, database=None,
                    print_blob=True, phases=[Phase.explicit, Phase.reuse, Phase.generate],
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.function_scoped_fixture,
                                           HealthCheck.filter_too_much])


@pytest.fixture(scope="module")
def ws(tmp_path_factory):
    root = tmp_path_factory.mktemp("fuzz")
    f = make_workspace(root)
    make_model_and_log(root, f)
    r = run(["simulate", "--robot", "planar-2link", "--duration", "0.1", "--format", "npz",
             "--out", str(root / "npzlog")], root)
    assert r.rc == 0, r.err
    f["sim.npz"] = str(root / "npzlog" / "simulation.npz")
    old = os.getcwd()
    os.chdir(root)
    try:
        yield root, f
    finally:
        os.chdir(old)


RAN = {"examples": 0, "tests": set()}


def _check(root, argv, test: str):
    import time

    RAN["examples"] += 1
    RAN["tests"].add(test)
    t0 = time.perf_counter()
    r = run(argv, root)
    key = (test, argv[0], r.rc)
    st_ = RAN.setdefault("stats", {}).setdefault(key, [0, 0.0])
    st_[0] += 1
    st_[1] += time.perf_counter() - t0
    try:
        check_contract(r)
    finally:
        clean(r)
    return r


# ------------------------------------------------------------------ vocabularies
TEXT = st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"),
               max_size=10)
HOSTILE = ["0", "-0", "-1", "1e-9", "1e9", "1e308", "-1e308", "1e400", "nan", "-nan", "inf",
           "-inf", "1e-300", "x", "", " ", "1,2", "0x10", "1_0", "٣", "1e", "--", "None",
           "4294967296", "-4294967297", "99999999999999999999999"]


def mostly(good, bad, k: int = 3):
    """``good`` about k times as often as ``bad`` (so that valid runs happen too)."""
    return st.one_of(*([good] * k), bad)


def numbers(*good: str):
    """Option values: the given sensible ones (half the draws), hostile strings, random
    floats and text."""
    return mostly(st.sampled_from(list(good)),
                  st.one_of(st.sampled_from(HOSTILE),
                            st.floats(allow_nan=True, allow_infinity=True).map(repr),
                            st.integers(-10**6, 10**6).map(str), TEXT), k=3)


def paths(f, root, *names: str, new: tuple[str, ...] = ()):
    """Path values: workspace files by name, new names, odd paths."""
    unw = unwritable_dir()
    odd = [f["afile"], f["afile"] + "/x", f["adir"], str(root / "missing" / "deep"), "", ".",
           f["binary.yaml"], *(f"{unw}/flexarm-x{s}" for s in ("", ".png", ".npz")
                               if unw)]
    return mostly(st.sampled_from([f[n] for n in names] + [str(root / n) for n in new]),
                  st.one_of(st.sampled_from(odd), TEXT), k=3)


ROBOTS = ("gifu-3dof", "planar-2link", "planar-2link-horizontal")


def robots(f, root):
    return st.one_of(st.sampled_from(ROBOTS),
                     paths(f, root, "planar.yaml", "thirteen.yaml", "length1e30.yaml",
                           "stiff.yaml", "vstiff.yaml", "buckle.yaml", "damping.yaml",
                           "limited.yaml", "record.csv"))


def _spec(kind: str):
    j = st.sampled_from(["1", "2", "3", "0", "4", "-1", "x", ""])
    amp = st.sampled_from(["0.1", "0.5", "-0.2", "5", "1e6", "nan", "inf", "x", ""])
    third = st.sampled_from(["0.05", "1", "99", "-1", "0", "1e6", "nan", "x", "", "1:2"])
    sep = "@" if kind == "step" else ":"
    return st.builds(lambda a, b, c, form: {0: f"{a}", 1: f"{a}:{b}", 2: f"{a}:{b}{sep}{c}",
                                            3: f"{a}{sep}{b}"}[form],
                     j, amp, third, st.integers(0, 3))


def options(table: dict):
    """A random subset of ``table``'s options (flag -> value strategy, None for a switch),
    each as [flag] or [flag, value], in random order."""
    flags = sorted(table)

    @st.composite
    def build(draw):
        chosen = draw(st.lists(st.sampled_from(flags), max_size=min(4, len(flags)),
                               unique=True))
        out = []
        for fl in chosen:
            v = table[fl]
            if v is None:
                out.append([fl])
            else:
                for _ in range(draw(st.integers(1, 2)) if fl in ("--step", "--sine",
                                                                  "--free") else 1):
                    out.append([fl, draw(v)])
        draw(st.randoms()).shuffle(out)
        return [t for pair in out for t in pair]

    return build()


# ------------------------------------------------------------------ the cheap commands
def cheap_commands(f, root):
    out_dirs = paths(f, root, "adir", new=("o1", "o2/deep"))
    files = paths(f, root, "record.csv", "torques.csv", "torques.npz", "log.csv", "sim.npz",
                  "model.npz", "empty.csv", "nan.csv", "text.csv")
    figs = paths(f, root, new=("p.png", "p.svg", "p.xyz", "q", "sub/p.pdf"))
    link = options({
        "--J0": numbers("0.002", "0", "0.1"), "--mp": numbers("0", "0.1"),
        "--Jp": numbers("0", "0.001"), "--clamped": None,
        "--modes": st.sampled_from(["1", "2", "3", "0", "-1", "31", "1000", "x", "2.5"]),
        "--damping": numbers("0", "0.05", "0.99", "1"), "--plot": out_dirs, "--json": None,
    })
    link_argv = st.builds(lambda L, r, e, rest: ["link", "--length", L, "--rho", r, "--EI", e,
                                                 *rest],
                          numbers("1", "0.5", "2"), numbers("0.5", "1"), numbers("1", "10"),
                          link)
    modes = st.builds(lambda rest: ["modes", *rest], options({
        "--robot": robots(f, root),
        "--pose": st.sampled_from(["0,0,0", "0,0", "0", "0.3,-0.2,0.4", "x", "nan,0,0",
                                   "1e308,0,0", "", "0,,0"]),
        "--tip": st.sampled_from(["0,0.8,0.5", "0,0.5,0.3", "9,9,9", "nan,0,0", "0,0", "x"]),
        "--deg": None, "--joints": st.sampled_from(["held", "free", "loose"]), "--json": None,
        "--reference": st.sampled_from(["fem", "x"]),
        "--elements": st.sampled_from(["1", "4", "0", "-1", "257", "2000", "x"]),
    }))
    sim = st.builds(lambda d, rest: ["simulate", "--duration", d, *rest],
                    st.sampled_from(["0.02", "0.05", "0.1", "0", "-1", "nan", "1e9", "x"]),
                    options({
                        "--robot": robots(f, root),
                        "--dt": st.sampled_from(["0.01", "0.02", "0.005", "0.1", "0.03", "10",
                                                 "0", "-0.01", "1e-9", "nan", "x"]),
                        "--step": _spec("step"), "--sine": _spec("sine"),
                        "--input": files,
                        "--inputs": st.sampled_from(["u1,u2", "tau_a,tau_b", "u1", "y1,u1",
                                                     "", ",", "u1,u1"]),
                        "--actuator": st.sampled_from(["torque", "servo", "jet"]),
                        "--integrator": st.sampled_from(["rk4", "dopri5", "euler"]),
                        "--max-step": numbers("0.001", "0.0005"),
                        "--absolute": None, "--format": st.sampled_from(["csv", "npz", "mat"]),
                        "--view": None, "--out": out_dirs, "--json": None,
                    }))
    ident = st.builds(lambda fs, i, o, rest: ["identify", *fs, "--inputs", i, "--outputs", o,
                                              *rest],
                      st.lists(mostly(st.just(f["record.csv"]), files), min_size=1,
                               max_size=2),
                      mostly(st.just("u1"), st.sampled_from(["u1,u2", "y1", "tau_a", "", ",",
                                                             "u9", "t"])),
                      mostly(st.just("y1"), st.sampled_from(["tip_x", "tip_x,tip_y", "u1", "",
                                                             "y9"])),
                      options({
                          "--order": st.sampled_from(["1", "2", "auto", "0", "-1", "x"]),
                          "--max-order": st.sampled_from(["1", "3", "0", "-2", "x"]),
                          "--method": st.sampled_from(["moesp", "n4sid", "cva", "pbsid", "x"]),
                          "--horizon": st.sampled_from(["2", "5", "0", "-1", "100000", "x"]),
                          "--dt": numbers("0.01", "0.5"),
                          "--time": st.sampled_from(["t", "time", "u1", "junk", "none"]),
                          "--validation-fraction": numbers("0", "0.3", "1", "0.999"),
                          "--nk": st.sampled_from(["0", "1", "1,2", "-1", "x", "100000"]),
                          "--detrend": st.sampled_from(["constant", "linear", "none", "x"]),
                          "--period": st.sampled_from(["10", "0", "-1", "100000", "x"]),
                          "--no-d": None, "--residuals": None, "--keep-unstable": None,
                          "--refine": st.sampled_from(["none", "pem", "x"]),
                          "--uncertainty": None, "--no-detrend": None,
                          "--focus": st.sampled_from(["simulation", "prediction"]),
                          "--save": paths(f, root, new=("m1.npz", "m2", "sub/m.npz")),
                          "--export-mat": paths(f, root, new=("m.mat", "m.txt")),
                          "--plot": figs, "--json": None,
                      }))
    model = st.builds(lambda a, m, rest: ["model", a, m, *rest],
                      st.sampled_from(["show", "compare", "bode", "step", "fly"]),
                      mostly(st.just(f["model.npz"]), files),
                      st.one_of(st.just([]), st.tuples(mostly(st.just(f["record.csv"]),
                                                              files)).map(list)).flatmap(
                          lambda data: options({
                              "--steps": st.sampled_from(["2", "50", "1", "0", "-5",
                                                          "1000000000", "x"]),
                              "--plot": figs, "--dt": numbers("0.01"),
                              "--time": st.sampled_from(["t", "time", "junk"]),
                              "--json": None}).map(lambda o: data + o)))
    view = st.builds(lambda log, rest: ["view", log, *rest],
                     mostly(st.just(f["log.csv"]), files), options({
        "--robot": mostly(st.just("planar-2link"), robots(f, root)),
        "--out": paths(f, root, "adir", new=("v.html", "v.txt", "sub/v.html")),
        "--scale": numbers("1", "10", "0.5"),
        "--compare": files, "--reference": files,
        "--max-frames": st.sampled_from(["1", "10", "0", "-1", "x"]),
        "--title": TEXT, "--json": None,
    }))
    return st.one_of(link_argv, modes, sim, ident, model, view)


# ------------------------------------------------------------------ the costly commands
def costly_commands(f, root):
    """Each with one option that must fail before work; the random rest never repeats it."""
    unw = unwritable_dir() or f["afile"] + "/x"
    fail = {
        "experiment": [["--seed", "-1"], ["--out", f["afile"]], ["--out", unw],
                       ["--robot", f["binary.yaml"]], ["--robot", f["thirteen.yaml"]],
                       ["--robot", "nope.yaml"]],
        "reproduce": [["--seed", "-1"], ["--only", ","], ["--only", ""], ["--jobs", "0"],
                      ["--out", f["afile"]], ["--robot", f["binary.yaml"]],
                      ["--robot", f["thirteen.yaml"]]],
        "sweep": [["--out", f["afile"]], ["--workers", "0"], ["--connect-timeout", "0"],
                  ["--out", unw]],
        "calibrate": [["--max-evaluations", "0"], ["--out", f["afile"] + "/c.yaml"],
                      ["--out", "c.txt"], ["--robot", f["binary.yaml"]],
                      ["--targets", "nope.yaml"]],
        "bench": [["--seconds", "1e9"], ["--seconds", "-1"], ["--seconds", "nan"],
                  ["--robot", f["binary.yaml"]], ["--robot", f["buckle.yaml"]]],
    }
    rest = {
        "experiment": {"--robot": robots(f, root), "--seed": numbers("0", "1"),
                       "--out": paths(f, root, new=("e",)), "--quick": None,
                       "--encoder-gear-ratio": numbers("1", "50"), "--kp": numbers("3"),
                       "--json": None},
        "reproduce": {"--robot": robots(f, root), "--seed": numbers("0"), "--quick": None,
                      "--only": st.sampled_from(["link", "ik,dsfb", "x", "link,,ik"]),
                      "--jobs": st.sampled_from(["1", "2", "x"]), "--json": None,
                      "--out": paths(f, root, new=("r",))},
        "sweep": {"--out": paths(f, root, new=("s",)), "--workers": st.sampled_from(["1", "x"]),
                  "--resume": None, "--json": None,
                  "--connect-timeout": numbers("1")},
        "calibrate": {"--robot": robots(f, root), "--targets": paths(f, root, "targets.yaml"),
                      "--free": st.sampled_from(["joints[0].hub.inertia[2]", "x", "",
                                                 "joints[9].link.length"]),
                      "--out": paths(f, root, new=("c.yaml",)), "--json": None,
                      "--max-evaluations": st.sampled_from(["1", "5", "x"])},
        "bench": {"--robot": robots(f, root), "--seconds": numbers("0.1"), "--json": None},
    }
    positional = {
        "experiment": st.sampled_from(["link", "ik", "dsfb", "inverse", "shaping", "lecture",
                                       "fly"]).map(lambda n: [n]),
        "sweep": paths(f, root, "spec.yaml", "record.csv").map(lambda p: [p]),
    }

    def one(cmd):
        table = rest[cmd]

        @st.composite
        def build(draw):
            bad = draw(st.sampled_from(fail[cmd]))
            others = {k: v for k, v in table.items() if k != bad[0]}
            middle = draw(options(others))
            pos = draw(positional[cmd]) if cmd in positional else []
            return [cmd, *pos, *middle, *bad]

        return build()

    return st.one_of(*(one(c) for c in fail))


# ------------------------------------------------------------------ descriptions
def _mutate(d: dict, path: list, value) -> dict:
    node = d
    for k in path[:-1]:
        if isinstance(node, list):
            if not node:
                return d
            k = k % len(node)
        elif not isinstance(node, dict) or k not in node:
            return d
        node = node[k]
    last = path[-1]
    if isinstance(node, list) and node:
        node[last % len(node)] = value
    elif isinstance(node, dict):
        node[last] = value
    return d


NUM_VALUES = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                       st.floats(1e-6, 1e6), st.integers(-3, 15),
                       st.sampled_from([0, -1, 1e-300, 1e300, 1e30, 1e-30, "x", None, [],
                                        {}, True, [1, 2], "nan", "1e3"]))
FIELDS = [["joints", 0, "link", "length"], ["joints", 1, "link", "length"],
          ["joints", 0, "link", "section", "rhoA"], ["joints", 1, "link", "section", "EI_in"],
          ["joints", 0, "link", "section", "EI_out"], ["joints", 0, "link", "damping"],
          ["joints", 1, "link", "modes", "in_plane"], ["joints", 0, "link", "modes",
                                                       "out_of_plane"],
          ["joints", 1, "link", "modes", "torsion"], ["joints", 0, "hub", "mass"],
          ["joints", 1, "hub", "inertia"], ["joints", 1, "link", "payload", "mass"],
          ["joints", 0, "dh", "alpha"], ["joints", 1, "dh", "a"], ["gravity"], ["home"],
          ["actuator"], ["joints", 0, "motor", "torque_limit"], ["joints", 0, "link", "section",
                                                                 "shape"],
          ["joints", 0, "link", "material"], ["joints"], ["name"], ["joints", 0, "frame"],
          ["joints", 1, "link", "section", "GJ"], ["extra_field"]]
MILD = st.floats(0.2, 5.0)


@st.composite
def descriptions(draw):
    """YAML text of a planar-2link variant: scaled numbers (valid), then mutations
    (mostly invalid), sometimes not YAML or not a mapping at all."""
    d = yaml.safe_load(PLANAR)
    for j in d["joints"]:
        j["link"]["length"] = 0.5 * draw(MILD)
        j["link"]["section"]["EI_in"] *= draw(MILD)
        j["link"]["section"]["rhoA"] *= draw(MILD)
        j["hub"]["mass"] *= draw(MILD)
        j["link"]["modes"] = {"in_plane": draw(st.integers(0, 3)),
                              "out_of_plane": draw(st.integers(0, 1))}
    d["actuator"] = draw(st.sampled_from(["torque", "servo"]))
    for _ in range(draw(st.integers(0, 3))):
        d = _mutate(d, draw(st.sampled_from(FIELDS)), draw(NUM_VALUES))
    kind = draw(st.integers(0, 19))
    if kind == 19:
        return draw(TEXT)
    if kind == 18:
        return "joints: [1, 2\n"
    if kind == 17:
        return yaml.safe_dump([d])
    try:
        return yaml.safe_dump(d, allow_unicode=True)
    except yaml.YAMLError:
        return "{}"


# ------------------------------------------------------------------ data files
CELLS = st.one_of(st.floats(-10, 10).map(repr), st.sampled_from(
    ["nan", "inf", "-inf", "", "x", "1e308", "1e-320", " 1 ", "1,5", '"2"', "0x1"]),
    st.integers(-5, 5).map(str))
HEADERS = st.lists(st.sampled_from(["t", "time", "u1", "u2", "u3", "y1", "tip_x", "",
                                    "u1", " t", "x y"]), min_size=0, max_size=5)


GOOD_HEADERS = st.sampled_from([["t", "u1", "u2"], ["t", "u1", "y1"], ["time", "u1", "y1", "u2"]])


@st.composite
def data_files(draw, root):
    """The path of a CSV (a header that fits the commands half the time, else random;
    mostly numeric cells, sometimes odd ones and ragged rows) or an NPZ (random arrays)."""
    if draw(st.integers(0, 4)) == 4:
        arrays = {}
        for name in draw(st.lists(st.sampled_from(["t", "time", "u", "y", "u1", "q",
                                                   "input_names", "n_joints", "tip"]),
                                  max_size=4, unique=True)):
            shape = draw(st.sampled_from([(0,), (5,), (40,), (40, 2), (40, 3), (2, 2, 2), ()]))
            kind = draw(st.sampled_from(["f", "i", "U", "b"]))
            a = np.zeros(shape)
            if kind == "f" and a.size:
                a = np.asarray(draw(st.lists(st.floats(allow_nan=True, allow_infinity=True),
                                             min_size=a.size, max_size=a.size))).reshape(shape)
            elif kind == "i":
                a = a.astype(int)
            elif kind == "U":
                a = a.astype(str)
            else:
                a = a.astype(bool)
            arrays[name] = a
        p = root / "fuzz_data.npz"
        np.savez(p, **arrays) if arrays else p.write_bytes(b"PK\x05\x06" + b"\0" * 18)
        return str(p)
    header = draw(st.one_of(GOOD_HEADERS, HEADERS))
    width = len(header) if header and draw(st.integers(0, 3)) < 3 else draw(st.integers(1, 4))
    n = draw(st.sampled_from([40, 120, 5, 2, 1, 0]))
    lines = [",".join(header)] if header else []
    base = draw(st.floats(0.0, 1.0))
    for k in range(n):
        w = width if draw(st.integers(0, 9)) < 9 else draw(st.integers(0, 5))
        if draw(st.integers(0, 30)) < 30:
            cells = [repr(round(0.01 * k, 6))] + [
                repr(round(float(base * np.sin(1.7 * k * (c + 1) + c)), 6)) for c in range(w - 1)]
        else:
            cells = [draw(CELLS) for _ in range(w)]
        lines.append(",".join(cells))
    p = root / "fuzz_data.csv"
    p.write_text("\n".join(lines) + ("\n" if draw(st.booleans()) else ""), encoding="utf-8")
    return str(p)


# ------------------------------------------------------------------ the properties
_STRATEGIES: dict = {}


def _argv_strategy(f, root):
    """Built once per module run: building hypothesis strategies per example costs more
    than most commands."""
    if "argv" not in _STRATEGIES:
        cheap = cheap_commands(f, root)
        _STRATEGIES["argv"] = st.one_of(cheap, cheap, cheap, costly_commands(f, root))
    return _STRATEGIES["argv"]


@_settings(1250)
@given(data=st.data())
def test_fuzz_argument_lists(ws, data):
    root, f = ws
    argv = data.draw(_argv_strategy(f, root))
    r = _check(root, argv, "args")
    if argv[0] in ("experiment", "reproduce", "sweep", "calibrate", "bench"):
        assert r.rc == 2 or "--help" in argv or "-h" in argv, (argv, r.err)


@_settings(350)
@given(text=descriptions(), cmd=st.sampled_from(["modes", "simulate"]))
def test_fuzz_robot_descriptions(ws, text, cmd):
    root, _ = ws
    p = root / "fuzz_robot.yaml"
    p.write_text(text, encoding="utf-8")
    argv = (["modes", "--robot", str(p), "--json"] if cmd == "modes" else
            ["simulate", "--robot", str(p), "--duration", "0.05", "--out", str(root / "fr"),
             "--json"])
    r = _check(root, argv, "descriptions")
    if r.rc == 0:
        assert isinstance(json.loads(r.out)["warnings"], list)


@_settings(300)
@given(data=st.data())
def test_fuzz_data_files(ws, data):
    root, f = ws
    if "data" not in _STRATEGIES:
        _STRATEGIES["data"] = data_files(root)
    path = data.draw(_STRATEGIES["data"])
    which = data.draw(st.integers(0, 2))
    if which == 0:
        argv = ["simulate", "--robot", "planar-2link", "--duration", "0.05", "--input", path,
                "--out", str(root / "fd")]
        if data.draw(st.booleans()):
            argv += ["--inputs", data.draw(st.sampled_from(["u1,u2", "y1,u1", "t,u1", "u3,u2"]))]
    elif which == 1:
        argv = ["identify", path, "--inputs", data.draw(st.sampled_from(["u1", "u1,u2", "u"])),
                "--outputs", data.draw(st.sampled_from(["y1", "u2", "tip_x", "y"])),
                "--order", data.draw(st.sampled_from(["1", "2", "auto"])), "--max-order", "3"]
    else:
        argv = ["model", data.draw(st.sampled_from(["compare", "bode"])), f["model.npz"], path]
    _check(root, argv, "data")


@_settings(200)
@given(L=mostly(st.floats(1e-2, 1e2), st.floats(allow_nan=True, allow_infinity=True), k=2),
       rho=mostly(st.floats(1e-2, 1e2), st.floats(allow_nan=True, allow_infinity=True), k=2),
       EI=mostly(st.floats(1e-3, 1e4), st.floats(allow_nan=True, allow_infinity=True), k=2),
       J0=st.one_of(st.none(), st.floats(0, 1e200)),
       mp=st.floats(0, 1e200), modes=st.integers(1, 3))
def test_fuzz_link_numbers(ws, L, rho, EI, J0, mp, modes):
    root, _ = ws
    argv = ["link", "--length", repr(L), "--rho", repr(rho), "--EI", repr(EI), "--mp", repr(mp),
            "--modes", str(modes), "--json"]
    if J0 is not None:
        argv += ["--J0", repr(J0)]
    r = _check(root, argv, "link")
    if r.rc == 0:
        res = json.loads(r.out)
        assert all(m["freq_hz"] is not None and m["freq_hz"] > 0 for m in res["modes"])


def test_fuzz_ran_at_least_2000_examples():
    """Counted, not configured: the four properties above ran >= 2000 examples (this test
    runs last in the module; alone, or with some of them deselected, it skips)."""
    if os.environ.get("FLEXARM_FUZZ_STATS"):
        for k, (n, t) in sorted(RAN["stats"].items(), key=lambda kv: -kv[1][1]):
            print(f"{k}: {n} runs, {t:.2f} s")
    if RAN["tests"] != {"args", "descriptions", "data", "link"}:
        pytest.skip("not every fuzz property ran in this session")
    assert RAN["examples"] >= 2000
