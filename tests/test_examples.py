"""Every script in examples/ runs and prints what it promises."""

import json
import runpy
import sys
from pathlib import Path

import pytest

from flexarm.cli import main

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def _run(name, capsys, *argv):
    old = sys.argv
    sys.argv = [name, *argv]
    try:
        runpy.run_path(str(EXAMPLES / name), run_name="__main__")
    finally:
        sys.argv = old
    return capsys.readouterr().out


def test_single_link(tmp_path, capsys):
    out = _run("single_link.py", capsys, str(tmp_path))
    assert "421.585" in out
    assert (tmp_path / "link_bode.png").exists()


def test_arm_modes(capsys):
    out = _run("arm_modes.py", capsys)
    first = float(out.split("frequencies [Hz]: [")[1].split()[0])
    assert abs(first - 3.0) <= 0.5  # the paper's 3 Hz within its printed digit
    assert "37 states, 3 inputs, 3 outputs" in out  # (q, qd) and 3 servo integrators


def test_identify_and_invert(capsys):
    out = _run("identify_and_invert.py", capsys)
    fits = [float(v) for v in out.split("validation fit [%]: [")[1].split("]")[0].split()]
    assert min(fits) > 95
    errs = [float(v) for v in out.split("after 1 s = [")[1].split("]")[0].split()]
    assert max(errs) < 0.1


def test_rest_to_rest(capsys):
    out = _run("rest_to_rest.py", capsys)
    err = float(out.split("joint error at T [rad]: ")[1].split()[0])
    assert err < 1e-8


def test_own_arm_description(capsys):
    assert main(["modes", "--robot", str(EXAMPLES / "my_arm.yaml"), "--pose", "0.3",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["frequencies_hz"][0] > 1.0 and 0 < out["static_tip_deflection_m"] < 0.01


@pytest.mark.parametrize("script", sorted(p.name for p in EXAMPLES.glob("*.py")))
def test_every_example_is_covered(script):
    covered = {"single_link.py", "arm_modes.py", "identify_and_invert.py", "rest_to_rest.py"}
    assert script in covered, f"add a test for examples/{script}"
