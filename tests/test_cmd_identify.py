"""``flexarm identify``: the JSON contract, the table, the model file, user errors."""

import json

import numpy as np
import pytest

from flexarm.cli import main
from flexarm.ident import load_identified_model
from tests._ident_systems import pole_errors, random_discrete_system, simulate_record


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    sys = random_discrete_system(n=4, m=2, p=2, seed=7)
    t, u, y = simulate_record(sys, N=4000, snr_db=40.0, seed=7)
    path = tmp_path_factory.mktemp("rec") / "log.csv"
    lines = ["t,u1,u2,y1,y2,extra"] + [
        ",".join(f"{v:.17g}" for v in (t[k], *(u[k] + [0.5, -0.2]), *(y[k] + 1.0), 0.0))
        for k in range(t.size)
    ]
    path.write_text("\n".join(lines) + "\n")
    return sys, path


def _run(capsys, argv):
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_json_contract(capsys, record):
    sys, path = record
    code, out, err = _run(capsys, ["identify", str(path), "--inputs", "u1,u2", "--outputs",
                                   "y1,y2", "--order", "4", "--method", "cva", "--json"])
    assert code == 0, err
    obj = json.loads(out)  # exactly one JSON object
    for key in ("dt", "order", "A", "B", "C", "D", "poles", "singular_values", "fit_percent"):
        assert key in obj
    assert obj["dt"] == pytest.approx(0.01) and obj["order"] == 4
    assert np.shape(obj["A"]) == (4, 4) and np.shape(obj["B"]) == (4, 2)
    assert np.shape(obj["C"]) == (2, 4) and np.shape(obj["D"]) == (2, 2)
    poles = np.array([complex(re, im) for re, im in obj["poles"]])
    assert np.allclose(np.linalg.eigvals(np.array(obj["A"])).prod(), poles.prod())
    assert pole_errors(np.linalg.eigvals(sys.A), poles).max() < 0.01
    assert len(obj["singular_values"]) == obj["horizon"] * 2
    assert len(obj["fit_percent"]) == 2 and min(obj["fit_percent"]) > 95.0


def test_auto_order_no_d_validate_and_save(capsys, record, tmp_path):
    _, path = record
    model_path = tmp_path / "m.npz"
    code, out, err = _run(capsys, ["identify", str(path), "--inputs", "u1,u2", "--outputs",
                                   "y1,y2", "--no-d", "--validate", "0.3", "--json",
                                   "--save", str(model_path)])
    assert code == 0, err
    obj = json.loads(out)
    assert obj["order"] == 4 and obj["fit_on"] == "validation"
    assert np.all(np.array(obj["D"]) == 0.0)
    m = load_identified_model(model_path)
    assert np.allclose(m.A, obj["A"]) and m.output_names == ("y1", "y2")
    assert np.allclose(m.u_offset, [0.5, -0.2], atol=0.1)


def test_rich_table(capsys, record, tmp_path):
    _, path = record
    png = tmp_path / "cmp.png"
    code, out, err = _run(capsys, ["identify", str(path), "--inputs", "u1,u2", "--outputs",
                                   "y1,y2", "--order", "4", "--plot", str(png)])
    assert code == 0, err
    assert "Singular values" in out and "Poles" in out and "fit" in out
    assert "◀ order" in out
    assert png.exists() and png.stat().st_size > 0


@pytest.mark.parametrize("argv, message", [
    (["--inputs", "u1,u2", "--outputs", "y1,nope"], "missing column(s) nope"),
    (["--inputs", "u1,extra", "--outputs", "y1,y2"], "no excitation"),
    (["--inputs", "u1,u2", "--outputs", "y1,y2", "--order", "0"], "order must be >= 1"),
    (["--inputs", "u1,u2", "--outputs", "y1,y2", "--validate", "2"], "fraction"),
    (["--inputs", "u1,u2", "--outputs", "y1,y2", "--horizon", "1000"], "too few samples"),
])
def test_user_errors_exit_2_with_one_line(capsys, record, argv, message):
    _, path = record
    code, out, err = _run(capsys, ["identify", str(path), *argv])
    assert code == 2
    assert message in err and err.count("\n") == 1 and "Traceback" not in err


def test_bad_files(capsys, tmp_path):
    code, _, err = _run(capsys, ["identify", str(tmp_path / "none.csv"), "--inputs", "a",
                                 "--outputs", "b"])
    assert code == 2 and "not found" in err
    bad = tmp_path / "nan.csv"
    rows = ["t,a,b"] + [f"{k * 0.01},{np.sin(k)},{np.cos(k)}" for k in range(500)]
    rows[100] = "0.99,nan,1"
    bad.write_text("\n".join(rows) + "\n")
    code, _, err = _run(capsys, ["identify", str(bad), "--inputs", "a", "--outputs", "b"])
    assert code == 2 and "NaN" in err
    jitter = tmp_path / "jitter.csv"
    rows = ["t,a,b"] + [f"{k * 0.01 + (0.003 if k == 50 else 0)},{np.sin(k)},{np.cos(k)}"
                        for k in range(500)]
    jitter.write_text("\n".join(rows) + "\n")
    code, _, err = _run(capsys, ["identify", str(jitter), "--inputs", "a", "--outputs", "b"])
    assert code == 2 and "non-uniform time" in err


def test_npz_input(capsys, tmp_path):
    from flexarm.ident import make_iodata, save_npz

    sys = random_discrete_system(n=2, m=1, p=1, seed=3)
    t, u, y = simulate_record(sys, N=2000, seed=3)
    path = save_npz(tmp_path / "r.npz", make_iodata(u, y, time=t, input_names=["q"],
                                                    output_names=["x"]))
    code, out, err = _run(capsys, ["identify", str(path), "--inputs", "q", "--outputs", "x",
                                   "--order", "2", "--json"])
    assert code == 0, err
    assert json.loads(out)["order"] == 2


def test_simulation_focus_option(tmp_path, capsys):
    """--focus simulation goes through to identify() and keeps the JSON contract."""
    import control

    rng = np.random.default_rng(5)
    A = np.array([[0, 1], [-40, -4.0]])
    sysd = control.c2d(control.ss(A, [[0], [40]], [[1, 0]], 0), 0.01)
    u = rng.standard_normal(2000)
    y = control.forced_response(sysd, U=u).outputs
    t = np.arange(u.size) * 0.01
    csv = tmp_path / "rec.csv"
    np.savetxt(csv, np.column_stack([t, u, y]), delimiter=",", header="t,u1,y1", comments="")
    rc = main(["identify", str(csv), "--inputs", "u1", "--outputs", "y1", "--order", "2",
               "--no-d", "--focus", "simulation", "--json"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert out["order"] == 2 and out["fit_percent"][0] > 99


def test_pbsid_keeps_its_own_b_d_by_default(capsys, record):
    """--method pbsid without --focus: the JSON says prediction (no output-error refit)."""
    _, path = record
    base = ["identify", str(path), "--inputs", "u1,u2", "--outputs", "y1,y2", "--order", "4",
            "--json"]
    code, out, err = _run(capsys, base + ["--method", "pbsid"])
    assert code == 0, err
    assert json.loads(out)["focus"] == "prediction"
    code, out, err = _run(capsys, base)
    assert code == 0 and json.loads(out)["focus"] == "simulation"


def test_experiments_delay_linear_detrend_pem_and_mat(capsys, tmp_path):
    """Two files, --nk, --detrend linear, --refine pem and --export-mat from the command
    line: a plant driven by u(k - 2) with a drifting output."""
    import control
    import scipy.io

    sys = random_discrete_system(n=4, m=2, p=2, seed=7)
    files = []
    for seed in (1, 2):
        t, u, _ = simulate_record(sys, N=3000, snr_db=None, seed=seed)
        y = control.forced_response(sys, U=np.vstack([np.zeros((2, 2)), u[:-2]]).T).outputs.T
        rng = np.random.default_rng(seed)
        y = y + 0.01 * y.std(axis=0) * rng.standard_normal(y.shape) + 0.5 + 0.3 * t[:, None]
        files.append(tmp_path / f"r{seed}.csv")
        np.savetxt(files[-1], np.column_stack([t, u, y]), delimiter=",",
                   header="t,u1,u2,y1,y2", comments="", fmt="%.17g")
    mat = tmp_path / "m.mat"
    base = ["identify", *map(str, files), "--inputs", "u1,u2", "--outputs", "y1,y2",
            "--order", "4", "--json"]
    code, out, err = _run(capsys, base + ["--nk", "2", "--detrend", "linear", "--refine",
                                          "pem", "--export-mat", str(mat)])
    assert code == 0, err
    assert err == ""
    obj = json.loads(out)
    assert obj["n_experiments"] == 2 and obj["input_delay"] == [2, 2]
    assert obj["method"] == "moesp+pem" and obj["fit_on"] == "validation"
    assert min(obj["fit_percent"]) > 95.0
    assert pole_errors(np.linalg.eigvals(sys.A),
                       np.array([complex(*z) for z in obj["poles"]])).max() < 0.01
    z = scipy.io.loadmat(mat)
    assert np.allclose(z["A"], obj["A"]) and list(z["InputDelay"].ravel()) == [2, 2]
    code, out, err = _run(capsys, base)  # no delay, means only: the drift and delay hurt
    assert code == 0, err
    assert min(json.loads(out)["fit_percent"]) < 80.0


# ----------------------------------------------------------------- held-out fit, logs, time
def _log(tmp_path, fmt, N=3000, dt=0.01, seed=2):
    """A SimulationLog whose tip and strain respond linearly to its two inputs."""
    from flexarm.sim.log import SimulationLog

    sys = random_discrete_system(n=4, m=2, p=2, seed=seed)
    t, u, y = simulate_record(sys, N=N, snr_db=40.0, seed=seed)
    tip = np.column_stack([y[:, 0], 0.3 * u[:, 0], y[:, 1]])
    log = SimulationLog(t=t, q=np.zeros((N, 3)), qd=np.zeros((N, 3)), tip=tip,
                        strain=np.zeros((N, 1, 3)), u=u, n_joints=3)
    return log.save(tmp_path / f"log.{fmt}")


@pytest.mark.parametrize("fmt", ["npz", "csv"])
def test_reads_simulate_logs_by_column_name(capsys, tmp_path, fmt):
    path = _log(tmp_path, fmt)
    code, out, err = _run(capsys, ["identify", str(path), "--inputs", "u1,u2", "--outputs",
                                   "tip_x,tip_z", "--order", "4", "--json"])
    assert code == 0, err
    obj = json.loads(out)
    assert obj["outputs"] == ["tip_x", "tip_z"] and obj["dt"] == pytest.approx(0.01)
    assert min(obj["vaf_percent"]) > 99.0 and obj["fit_on"] == "validation"
    code, _, err = _run(capsys, ["identify", str(path), "--inputs", "u1", "--outputs", "tip_q"])
    assert code == 2 and "missing column(s) tip_q" in err and "tip_x" in err


def test_validation_fraction_zero_says_so(capsys, record):
    _, path = record
    code, out, err = _run(capsys, ["identify", str(path), "--inputs", "u1,u2", "--outputs",
                                   "y1,y2", "--order", "4", "--validation-fraction", "0",
                                   "--json"])
    assert code == 0
    obj = json.loads(out)
    assert obj["fit_on"] == "estimation" and obj["n_validation"] == 0
    assert "estimated on all data" in err


def test_order_auto_scan_in_json(capsys, record):
    _, path = record
    code, out, err = _run(capsys, ["identify", str(path), "--inputs", "u1,u2", "--outputs",
                                   "y1,y2", "--max-order", "8", "--json"])
    assert code == 0, err
    obj = json.loads(out)
    scan = obj["order_scan"]
    assert [s["order"] for s in scan] == list(range(1, 9))
    assert all({"order", "fit_percent", "aic"} <= set(s) for s in scan)
    assert obj["order"] == 4
    best = max(s["fit_percent"] for s in scan)
    assert next(s for s in scan if s["order"] == 4)["fit_percent"] >= best - 0.5
    # 4-fold blocked cross-validation by default: the fit is the mean over the folds
    for s in scan:
        assert len(s["fit_folds"]) == 4
        assert s["fit_percent"] == pytest.approx(np.mean(s["fit_folds"]))
    code, out, err = _run(capsys, ["identify", str(path), "--inputs", "u1,u2", "--outputs",
                                   "y1,y2", "--max-order", "8", "--order-cv", "1", "--json"])
    assert code == 0, err
    one = json.loads(out)
    assert one["order"] == 4 and "fit_folds" not in one["order_scan"][0]
    code, _, err = _run(capsys, ["identify", str(path), "--inputs", "u1,u2", "--outputs",
                                 "y1,y2", "--order-cv", "0"])
    assert code == 2 and "--order-cv" in err and err.count("\n") == 1


def test_dt_and_time_column_must_agree(capsys, record):
    _, path = record
    code, _, err = _run(capsys, ["identify", str(path), "--inputs", "u1,u2", "--outputs",
                                 "y1,y2", "--order", "4", "--dt", "0.02"])
    assert code == 2 and "disagrees with the time column" in err and err.count("\n") == 1
    code, out, err = _run(capsys, ["identify", str(path), "--inputs", "u1,u2", "--outputs",
                                   "y1,y2", "--order", "4", "--dt", "0.01", "--json"])
    assert code == 0, err


def test_no_time_column_uses_dt_or_sample_index(capsys, tmp_path):
    sys = random_discrete_system(n=2, m=1, p=1, seed=9)
    _, u, y = simulate_record(sys, N=2000, seed=9)
    path = tmp_path / "nt.csv"
    np.savetxt(path, np.column_stack([u, y]), delimiter=",", header="a,b", comments="")
    for extra, dt in (([], 1.0), (["--dt", "0.05"], 0.05)):
        code, out, err = _run(capsys, ["identify", str(path), "--inputs", "a", "--outputs", "b",
                                       "--order", "2", "--json", *extra])
        assert code == 0, err
        assert json.loads(out)["dt"] == pytest.approx(dt)


def test_small_jitter_is_a_warning_large_an_error(capsys, tmp_path):
    sys = random_discrete_system(n=2, m=1, p=1, seed=4)
    t, u, y = simulate_record(sys, N=2000, seed=4)
    for jit, ok in ((0.00005, True), (0.0005, False)):
        tt = t.copy()
        tt[100] += jit  # 0.5 % resp. 5 % of the 10 ms step
        path = tmp_path / f"j{ok}.csv"
        np.savetxt(path, np.column_stack([tt, u, y]), delimiter=",", header="t,a,b",
                   comments="", fmt="%.17g")
        code, out, err = _run(capsys, ["identify", str(path), "--inputs", "a", "--outputs",
                                       "b", "--order", "2", "--json"])
        if ok:
            assert code == 0 and "time jitter" in err and "sample 101" in err
        else:
            assert code == 2 and "non-uniform time" in err and "sample 101" in err
            assert "np.float64" not in err


def test_unstable_estimate_stabilised_and_reported(capsys, tmp_path):
    """CD-arm-like case: the n4sid estimate at horizon 10 is unstable; the default says so
    on one stderr line and in the JSON; --keep-unstable keeps it."""
    from tests._daisy import daisy_file

    path = daisy_file("cd_player_arm")
    argv = ["identify", str(path), "--inputs", "u1,u2", "--outputs", "y1,y2", "--order", "8",
            "--method", "n4sid", "--horizon", "10", "--json"]
    code, out, err = _run(capsys, argv)
    assert code == 0, err
    obj = json.loads(out)
    assert obj["stabilised"] is True and obj["raw_spectral_radius"] > 1.0
    assert obj["spectral_radius"] < 1.0
    assert sum("stabilised" in line for line in err.splitlines()) == 1
    code, out, err = _run(capsys, argv + ["--keep-unstable", "--focus", "prediction"])
    obj = json.loads(out)
    assert obj["stabilised"] is False and obj["spectral_radius"] > 1.0


def test_residuals_plots_and_model_commands(capsys, record, tmp_path):
    _, path = record
    model = tmp_path / "m.npz"
    png = tmp_path / "id.png"
    code, out, err = _run(capsys, ["identify", str(path), "--inputs", "u1,u2", "--outputs",
                                   "y1,y2", "--max-order", "6", "--residuals", "--uncertainty",
                                   "--save",
                                   str(model), "--plot", str(png), "--json"])
    assert code == 0, err
    obj = json.loads(out)
    res = obj["residuals"]
    assert res["confidence"] == 0.99 and np.shape(res["auto"]) == (26, 2)
    unc = obj["pole_uncertainty"]
    assert len(unc) == obj["order"]
    assert all(0 < u["std_frequency_hz"] < 0.05 * max(u["frequency_hz"], 1.0) for u in unc)
    for name in ("id.png", "id_bode.png", "id_order.png", "id_resid.png"):
        assert (tmp_path / name).read_bytes()[:4] == b"\x89PNG"
    code, out, _ = _run(capsys, ["model", "show", str(model), "--json"])
    show = json.loads(out)
    assert code == 0 and len(show["poles"]) == show["order"]
    code, out, _ = _run(capsys, ["model", "compare", str(model), str(path), "--json"])
    assert code == 0 and min(json.loads(out)["fit_percent"]) > 90.0
    code, out, _ = _run(capsys, ["model", "step", str(model), "--steps", "2000", "--json"])
    step = json.loads(out)
    assert np.allclose(step["final"], step["dc_gain"], rtol=0.02, atol=1e-3)
    bode_png = tmp_path / "b.png"
    code, out, _ = _run(capsys, ["model", "bode", str(model), str(path), "--plot",
                                 str(bode_png), "--json"])
    assert code == 0 and bode_png.exists()
    code, _, err = _run(capsys, ["model", "compare", str(model)])
    assert code == 2 and "needs DATA" in err


def test_weak_excitation_is_one_stderr_line(capsys, tmp_path):
    import control
    import scipy.signal

    sys = random_discrete_system(n=2, m=1, p=1, seed=6)
    rng = np.random.default_rng(6)
    b, a = scipy.signal.butter(6, 0.1)  # band up to 5 % of the Nyquist frequency
    u = scipy.signal.lfilter(b, a, rng.standard_normal(6000))
    y = np.ravel(control.forced_response(sys, U=u).outputs)
    path = tmp_path / "bl.csv"
    np.savetxt(path, np.column_stack([u, y]), delimiter=",", header="a,b", comments="")
    code, out, err = _run(capsys, ["identify", str(path), "--inputs", "a", "--outputs", "b",
                                   "--order", "2", "--horizon", "10", "--json"])
    assert code == 0
    lines = [ln for ln in err.splitlines() if "weak excitation" in ln]
    assert len(lines) == 1 and lines[0].startswith("flexarm: warning: weak excitation")
    assert "Warning:" not in err and "warnings.warn" not in err


def test_identify_command_imports_no_plotting_or_control(record):
    """A JSON-only run of the command loads neither python-control nor matplotlib nor
    scipy.signal (their import is most of a short run's time: the 2 s modal-test budget)."""
    import subprocess
    import sys

    _, path = record
    code = ("import sys; from flexarm.cli import main; "
            f"rc = main(['identify', {str(path)!r}, '--inputs', 'u1,u2', '--outputs', "
            "'y1,y2', '--order', '4', '--json']); "
            "print(rc, sorted(m for m in ('control', 'matplotlib', 'scipy.signal') "
            "if m in sys.modules))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    assert proc.stdout.strip().splitlines()[-1] == "0 []", proc.stdout[-300:]


def test_command_pins_blas_to_one_thread():
    """The command's BLAS runs one thread (spinning OpenBLAS threads oversubscribe a busy
    2-core machine), whatever OPENBLAS_NUM_THREADS says."""
    import os
    import subprocess
    import sys

    code = ("import numpy; from threadpoolctl import threadpool_info; "
            "from flexarm.commands.identify import _pin_blas_threads; _pin_blas_threads(); "
            "print(sorted({i['num_threads'] for i in threadpool_info() "
            "if i['user_api'] == 'blas'}))")
    env = dict(os.environ, OPENBLAS_NUM_THREADS="2")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True, env=env)
    assert proc.stdout.strip() == "[1]", proc.stdout


def test_period_option_averages_before_identifying(capsys, tmp_path):
    """--period P: six periods of a periodic input averaged into one (n_samples = P), the
    noise variance / 6; the model fits the averaged period."""
    import control

    sys = random_discrete_system(n=4, m=2, p=2, seed=7)
    rng = np.random.default_rng(3)
    P = 500
    u = np.tile(rng.standard_normal((P, 2)), (6, 1))
    y = control.forced_response(sys, U=u.T).outputs.T
    y = y + 0.05 * y.std(axis=0) * rng.standard_normal(y.shape)
    path = tmp_path / "per.csv"
    np.savetxt(path, np.column_stack([np.arange(6 * P) * 0.01, u, y]), delimiter=",",
               header="t,u1,u2,y1,y2", comments="", fmt="%.17g")
    code, out, err = _run(capsys, ["identify", str(path), "--inputs", "u1,u2", "--outputs",
                                   "y1,y2", "--order", "4", "--period", str(P),
                                   "--validation-fraction", "0", "--json"])
    assert code == 0, err
    obj = json.loads(out)
    assert obj["n_samples"] == P and min(obj["fit_percent"]) > 95.0
