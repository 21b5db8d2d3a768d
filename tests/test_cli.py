"""One coherent command line: the commands, shared options and exit codes."""

import subprocess
import sys

import pytest

from flexarm.cli import COMMANDS, build_parser, main


def test_help_lists_every_command(capsys):
    assert main(["--help"]) == 0
    text = capsys.readouterr().out
    for name in ("link", "modes", "calibrate", "simulate", "identify", "model", "experiment",
                 "reproduce", "bench", "view", "sweep"):
        assert name in text
    assert set(COMMANDS) == {"link", "modes", "calibrate", "simulate", "identify", "model",
                             "experiment", "reproduce", "bench", "view", "sweep"}


@pytest.mark.parametrize("command", ["modes", "calibrate", "simulate", "experiment",
                                     "reproduce", "view"])
def test_shared_options_spelled_the_same(command):
    sub = build_parser()._subparsers._group_actions[0].choices[command]
    opts = {o for a in sub._actions for o in a.option_strings}
    assert "--robot" in opts and "--json" in opts
    if command != "modes":
        assert "--out" in opts
    if command in ("experiment", "reproduce"):
        assert "--seed" in opts


def test_no_command_and_unknown_command_exit_2(capsys):
    assert main([]) == 2
    assert main(["fly"]) == 2
    assert "invalid choice" in capsys.readouterr().err


def test_bad_robot_file_is_one_line_exit_2(tmp_path):
    bad = tmp_path / "arm.yaml"
    bad.write_text("joints: [{dh: {alpha: 0}, link: {length: -1, material: SUS304}}]\n")
    proc = subprocess.run([sys.executable, "-m", "flexarm.cli", "modes", "--robot", str(bad)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "length" in proc.stderr and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_version(capsys):
    assert main(["--version"]) == 0
    assert "flexarm" in capsys.readouterr().out


def test_encoder_gear_ratio_is_checked_and_only_for_circle_experiments(tmp_path, capsys):
    assert main(["experiment", "link", "--encoder-gear-ratio", "50", "--out", str(tmp_path)]) == 2
    assert "circle experiments" in capsys.readouterr().err
    assert main(["experiment", "ik", "--quick", "--encoder-gear-ratio", "0",
                 "--out", str(tmp_path)]) == 2
    assert "encoder_gear_ratio" in capsys.readouterr().err
