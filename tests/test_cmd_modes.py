"""``flexarm modes``, ``flexarm simulate`` and ``flexarm bench`` command contracts."""

from __future__ import annotations

import json

import numpy as np
import pytest

from flexarm.cli import main


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_modes_json_contract(capsys):
    res = _json(capsys, ["modes", "--json"])
    assert set(res) == {"frequencies_hz", "damping", "static_tip_deflection_m", "pose_rad",
                        "warnings"}
    assert res["warnings"] == []
    f = np.array(res["frequencies_hz"])
    assert len(res["damping"]) == f.size == 14  # 2 links x (3 + 3 bending + 1 torsion)
    # held joints: the paper's 3 and 7 Hz within their printed digit (the operated arm the
    # preset is calibrated on rings at 3.13 and 6.83 Hz; the servos' stiffness adds)
    assert abs(f[0] - 3.0) <= 0.5 and np.any(np.abs(f - 7.0) <= 0.5)
    assert 0.003 <= res["static_tip_deflection_m"] <= 0.009  # Fig. 4a's target, 6 mm +- 50 %
    assert res["pose_rad"][0] == pytest.approx(np.pi / 2)
    assert res["pose_rad"][2] > 0  # eq. 3.13 branch: theta3 = +acos(...)


def test_modes_fem_reference(capsys):
    res = _json(capsys, ["modes", "--json", "--robot", "planar-2link", "--reference", "fem",
                         "--elements", "12"])
    ref = res["reference"]
    assert ref["method"] == "fem" and ref["elements_per_link"] == 12
    assert ref["frequencies_hz"][0] == pytest.approx(1.323, abs=1e-3)
    assert max(abs(d) for d in ref["frequency_rel_diff"]) < 0.01
    assert main(["modes", "--reference", "fem", "--elements", "0"]) == 2
    assert "--elements" in capsys.readouterr().err


def test_modes_tip_and_pose_options(capsys):
    a = _json(capsys, ["modes", "--json", "--tip", "0,0.8,0.5"])
    b = _json(capsys, ["modes", "--json", "--pose", ",".join(str(v) for v in a["pose_rad"])])
    assert np.allclose(a["frequencies_hz"], b["frequencies_hz"])
    c = _json(capsys, ["modes", "--json", "--pose", "90,0,90", "--deg"])
    assert c["pose_rad"] == pytest.approx([np.pi / 2, 0, np.pi / 2])


def test_modes_table_prints(capsys):
    assert main(["modes", "--robot", "planar-2link"]) == 0
    out = capsys.readouterr().out
    assert "frequency [Hz]" in out and "static tip deflection" in out


@pytest.mark.parametrize("argv,msg", [
    (["modes", "--pose", "1,2"], "--pose must have 3 values"),
    (["modes", "--tip", "3,0,0"], "unreachable"),
    (["modes", "--robot", "no-such-robot"], "neither a preset"),
])
def test_modes_user_errors_exit_2(capsys, argv, msg):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert msg in err and err.count("\n") == 1


def test_modes_bad_file_exit_2(tmp_path, capsys):
    p = tmp_path / "bad.yaml"
    p.write_text("joints:\n  - dh: {alpha: 0}\n    link: {length: -1, section: "
                 "{shape: raw, rhoA: 1, EI_in: 1, EI_out: 1}}\n", encoding="utf-8")
    assert main(["modes", "--robot", str(p)]) == 2
    err = capsys.readouterr().err
    assert "joints[0].link.length" in err and err.count("\n") == 1


def test_simulate_writes_log(tmp_path, capsys):
    res = _json(capsys, ["simulate", "--step", "2:0.05@0.2", "--duration", "1", "--out",
                         str(tmp_path), "--json"])
    data = np.genfromtxt(tmp_path / "simulation.csv", delimiter=",", names=True)
    assert data.size == res["samples"] == 101
    assert {"t", "theta2", "tip_z", "strain1_in", "u2"} <= set(data.dtype.names)
    # at rest before the step, moving after
    assert np.ptp(data["theta2"][:20]) < 1e-6 and np.ptp(data["theta2"][30:]) > 1e-2


def test_simulate_csv_input(tmp_path, capsys):
    csv = tmp_path / "u.csv"
    csv.write_text("t,u1,u2,u3\n0,0,0,0\n0.5,0.1,0,0\n", encoding="utf-8")
    res = _json(capsys, ["simulate", "--input", str(csv), "--duration", "1", "--format", "npz",
                         "--out", str(tmp_path), "--json"])
    z = np.load(tmp_path / "simulation.npz")
    assert z["q"].shape[0] == res["samples"]
    assert z["u"][60, 0] - z["u"][10, 0] == pytest.approx(0.1)


def test_simulate_bad_input_exit_2(tmp_path, capsys):
    csv = tmp_path / "u.csv"
    csv.write_text("t,u1\n0,0\n", encoding="utf-8")
    assert main(["simulate", "--input", str(csv), "--out", str(tmp_path)]) == 2
    assert "no column u2, u3" in capsys.readouterr().err


def test_bench_json(capsys):
    res = _json(capsys, ["bench", "--json", "--seconds", "0.5"])
    assert {"realtime_factor", "tip_error_vs_reference_m", "eval_us", "method",
            "warnings"} <= set(res)
    assert res["realtime_factor"] > 0 and res["eval_us"] > 0
    assert res["method"] == "gauss" and 0 < res["tip_error_vs_reference_m"] < 1e-5


def test_bench_own_arm(capsys):
    """``flexarm bench --robot examples/my_arm.yaml`` (a 484 Hz mode: RK4 at 1 kHz diverged)."""
    from pathlib import Path

    arm = Path(__file__).resolve().parents[1] / "examples" / "my_arm.yaml"
    res = _json(capsys, ["bench", "--robot", str(arm), "--json", "--seconds", "0.5"])
    assert res["realtime_factor"] > 0 and res["tip_error_vs_reference_m"] < 1e-5
