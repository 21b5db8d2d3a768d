"""Sweeps on a real Dask LocalCluster (one cluster for the module: two single-threaded
worker processes)."""

import json
import re

import pandas as pd
import pytest

from flexarm.sweep import run_sweep
from flexarm.sweep.cluster import open_client
from flexarm.sweep.evaluate import THREAD_ENV, warm_worker

MASS = "joints[2].link.payload.mass"


@pytest.fixture(scope="module")
def client():
    with open_client(workers=2) as c:
        yield c


def test_workers_are_processes_with_one_thread_and_blas_pinned(client):
    assert list(client.nthreads().values()) == [1, 1]
    pids = client.run(lambda: __import__("os").getpid())
    assert len(set(pids.values())) == 2
    env = client.run(lambda: {k: __import__("os").environ.get(k) for k in THREAD_ENV})
    assert all(e == THREAD_ENV for e in env.values())
    # Ctrl-C in the terminal reaches the workers too: they leave it to the client
    sigint = client.run(lambda: __import__("signal").getsignal(2) == __import__("signal").SIG_IGN)
    assert all(sigint.values())


def test_payload_sweep_of_modes_with_one_bad_point(client, tmp_path):
    masses = [0.2, 0.5, -1.0, 0.8, 1.1]
    res = run_sweep({"run": "modes", "parameters": {MASS: {"values": masses}}},
                    tmp_path, client=client)
    assert (res.summary["points"], res.summary["ok"], res.summary["failed"]) == (5, 4, 1)
    df = pd.read_parquet(tmp_path / "results.parquet")
    assert list(df[MASS]) == masses and list(df["point"]) == [0, 1, 2, 3, 4]
    assert list(df["status"]) == ["ok", "ok", "error", "ok", "ok"]
    bad = df[df.status == "error"].iloc[0]
    assert MASS in bad["error"] and "greater than or equal to 0" in bad["error"]
    assert pd.isna(bad["frequencies_hz.0"])
    good = df[df.status == "ok"]
    f1 = list(good["frequencies_hz.0"])
    assert all(a > b for a, b in zip(f1, f1[1:]))  # heavier payload, lower first mode
    assert set(good["worker"]) <= set(client.nthreads())
    assert (good["wall_s"] > 0).all()
    # every point's record is on disk, the bad one with its message
    recs = [json.loads(p.read_text()) for p in (tmp_path / "points").glob("*.json")]
    assert sorted(r["index"] for r in recs) == [0, 1, 2, 3, 4]
    page = (tmp_path / "report.html").read_text()
    assert "Failures (1)" in page and "greater than or equal to 0" in page
    assert "frequencies_hz.0" in page and page.count("data:image/png;base64,") >= 1
    assert not re.search(r"(src|href)=[\"']?https?:", page)  # self-contained


def test_resume_runs_only_what_is_missing(client, tmp_path):
    spec = {"run": "modes", "robot": "planar-2link",
            "parameters": {"joints[1].link.payload.mass": {"values": [0.1, 0.3, 0.5]}}}
    first = run_sweep(spec, tmp_path, client=client)
    assert first.summary["ran"] == 3
    files = sorted((tmp_path / "points").glob("*.json"))
    before = {p.name: p.read_bytes() for p in files}
    again = run_sweep(spec, tmp_path, client=client, resume=True)
    assert again.summary["ran"] == 0 and again.summary["skipped"] == 3
    files[1].unlink()
    third = run_sweep(spec, tmp_path, client=client, resume=True)
    assert third.summary["ran"] == 1 and third.summary["skipped"] == 2
    assert third.table.column("frequencies_hz.0").to_pylist() == \
        first.table.column("frequencies_hz.0").to_pylist()
    for p in files[::2]:
        assert p.read_bytes() == before[p.name]  # the points kept were not run again


def test_keep_files_keeps_each_points_description(client, tmp_path):
    from flexarm.robot import load_robot
    from flexarm.robot.paths import get_value

    res = run_sweep({"run": "modes", "robot": "planar-2link", "keep_files": True,
                     "parameters": {"joints[1].link.payload.mass": {"values": [0.25, 0.75]}}},
                    tmp_path, client=client, report=False)
    for rec in res.records:
        (yaml_file,) = (tmp_path / "files" / rec["key"]).glob("robot-*.yaml")
        assert get_value(load_robot(yaml_file), "joints[1].link.payload.mass") == \
            rec["values"]["joints[1].link.payload.mass"]
    assert not (tmp_path / "report.html").exists()


def _tip_model(point):
    """A Python callable swept like a command: a closed-form 'metric' of the point."""
    v = point.values
    if v["gain"] >= 3.75:
        raise RuntimeError("unstable loop")
    return {"error_m": 0.01 / v["gain"] + 0.001 * point.seed, "gain": v["gain"],
            "peaks": [v["gain"], 2 * v["gain"]]}


def test_python_callable_latin_hypercube_with_for_each_seed(client, tmp_path):
    spec = {"parameters": {"gain": {"range": [1.0, 4.0]}, "seed": {"values": [0, 1]}},
            "samples": {"kind": "latin-hypercube", "n": 12, "seed": 5, "for_each": ["seed"]}}
    res = run_sweep(spec, tmp_path, client=client, evaluate=_tip_model)
    df = res.to_pandas()
    assert len(df) == 24 and list(df["seed"][:4]) == [0, 1, 0, 1]
    ok = df[df.status == "ok"]
    assert ((ok["error_m"] - (0.01 / ok["gain"] + 0.001 * ok["seed"])).abs() < 1e-15).all()
    assert list(ok["peaks.1"]) == list(2 * ok["peaks.0"])
    failed = df[df.status == "error"]
    assert len(failed) == 2  # the one draw in the top stratum [3.75, 4), at both seeds
    assert (failed["gain"] >= 3.75).all()
    assert (failed["error"] == "RuntimeError: unstable loop").all()
    page = (tmp_path / "report.html").read_text()
    assert "latin-hypercube" in page and "RuntimeError: unstable loop" in page
    rec = res.failures[0]
    assert "unstable loop" in rec["traceback"]


def test_warm_once_per_worker(client):
    from flexarm.sweep.evaluate import CallableEvaluator

    calls = CallableEvaluator(_tip_model, name="warm-check", warm=lambda: None)
    first = client.run(warm_worker, calls)
    second = client.run(warm_worker, calls)
    assert len(first) == 2 and all("warm_s" in i for i in first.values())
    assert all("warm_s" not in i for i in second.values())


def _fails_on_odd(point) -> dict:
    if int(point.values["i"]) % 7 == 3:
        raise RuntimeError(f"bad point {int(point.values['i'])}")
    return {"twice": 2 * point.values["i"]}


def test_short_points_are_batched_and_each_keeps_its_own_record(client, tmp_path):
    from flexarm.sweep.runner import MAX_BATCH, batch_size

    assert [batch_size(n, 2) for n in (1, 15, 16, 40, 45, 10_000)] == [1, 1, 1, 2, 2,
                                                                        MAX_BATCH]
    n = 64  # 4 points per task on the 2 workers
    res = run_sweep({"parameters": {"i": {"values": list(range(n))}}}, tmp_path,
                    client=client, evaluate=_fails_on_odd)
    df = res.to_pandas()
    bad = [i for i in range(n) if i % 7 == 3]
    assert len(df) == n and list(df["i"]) == list(range(n))
    assert sorted(df[df.status == "error"]["i"]) == bad
    assert (df[df.status == "error"]["error"].str.startswith("RuntimeError: bad point")).all()
    ok = df[df.status == "ok"]
    assert list(ok["twice"]) == [2 * i for i in ok["i"]]
    assert len(list((tmp_path / "points").glob("*.json"))) == n
