"""The ``flexarm link`` command: JSON contract, plots and clear errors."""

import json

import pytest

from flexarm.cli import main


def test_json_contract(capsys):
    rc = main(["link", "--length", "1", "--rho", "0.5", "--EI", "1", "--J0", "0.002", "--json"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) >= {"modes", "x_star"}
    assert len(out["modes"]) == 5
    assert set(out["modes"][0]) == {"beta", "omega", "freq_hz", "dphi0", "phiL"}
    assert out["modes"][0]["omega"] ** 2 == pytest.approx(421.585, abs=5e-4)
    assert out["modes"][3]["freq_hz"] == pytest.approx(28.2751, abs=5e-5)
    assert out["x_star"] is None


EXAMPLE = ["link", "--length", "1", "--rho", "0.5", "--EI", "1"]


def test_one_mode_reports_x_star(capsys):
    assert main([*EXAMPLE, "--J0", "0.002", "--modes", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert 0.0 < out["x_star"] < 1.0


def test_table_and_plots(tmp_path, capsys):
    assert main([*EXAMPLE, "--clamped", "--modes", "3", "--plot", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert "1.8751" in text or "1.875104" in text
    for name in ("link_mode_shapes.png", "link_pole_zero.png", "link_bode.png"):
        assert (tmp_path / name).stat().st_size > 5000


@pytest.mark.parametrize(
    "args, word",
    [
        (["--length", "0", "--rho", "1", "--EI", "1"], "length"),
        (["--length", "1", "--rho", "-1", "--EI", "1"], "rho"),
        (["--length", "1", "--rho", "1", "--EI", "nan"], "EI"),
        (["--length", "1", "--rho", "1", "--EI", "1", "--J0", "-1"], "J0"),
        (["--length", "1", "--rho", "1", "--EI", "1", "--mp", "-1"], "mp"),
        (["--length", "1", "--rho", "1", "--EI", "1", "--Jp", "-1"], "Jp"),
        (["--length", "1", "--rho", "1", "--EI", "1", "--damping", "-0.1"], "damping"),
        (["--length", "1", "--rho", "1", "--EI", "1", "--modes", "0"], "modes"),
        (["--length", "1", "--rho", "1", "--EI", "1", "--clamped", "--J0", "1"], "J0"),
        (["--length", "abc", "--rho", "1", "--EI", "1"], "length"),
    ],
)
def test_bad_input_exit_2_one_line(args, word, capsys):
    rc = main(["link", *args])
    err = capsys.readouterr().err
    assert rc == 2
    assert word in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
