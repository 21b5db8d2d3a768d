"""``flexarm sweep --resume`` after the sweep was killed midway (SIGKILL of its whole
process group: the client, its local cluster's scheduler, nannies and workers)."""

import json
import os
import signal
import subprocess
import sys
import time

import pandas as pd

N = 10


def _gone(pgid: int, timeout: float = 20.0) -> bool:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.1)
    return False


def test_killed_sweep_resumes_without_rerunning_or_losing_points(tmp_path):
    spec = tmp_path / "sim.yaml"
    spec.write_text(
        "robot: gifu-3dof\nrun: simulate\n"
        "options: {duration: 5.0, step: ['1:0.05@0.5'], format: npz}\n"
        "parameters:\n"
        f"  joints[2].link.payload.mass: {{range: [0.3, 0.9], num: {N}}}\n")
    out = tmp_path / "out"
    points = out / "points"
    argv = [sys.executable, "-m", "flexarm.cli", "sweep", str(spec), "--out", str(out),
            "--workers", "1", "--json"]
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        t0 = time.monotonic()
        while time.monotonic() - t0 < 240:
            if points.is_dir() and len(list(points.glob("*.json"))) >= 3:
                break
            assert proc.poll() is None, "the sweep ended before it could be killed"
            time.sleep(0.02)
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert _gone(proc.pid), "processes of the killed sweep are still running"
    kept = {p.name: p.read_bytes() for p in points.glob("*.json")}
    assert 3 <= len(kept) < N, "killed too late to test resuming"
    assert not (out / "results.parquet").exists()
    assert not [p for p in points.iterdir() if p.suffix != ".json"]  # no half-written file
    first_run = {json.loads(b)["run_id"] for b in kept.values()}
    assert len(first_run) == 1

    done = subprocess.run(argv + ["--resume"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    assert summary["points"] == N and summary["ok"] == N and summary["failed"] == 0
    assert summary["skipped"] == len(kept)
    recs = [json.loads(p.read_text()) for p in points.glob("*.json")]
    assert sorted(r["index"] for r in recs) == list(range(N))  # none lost, none twice
    for name, data in kept.items():
        assert (points / name).read_bytes() == data  # the finished points did not run again
    resumed = [r for r in recs if r["run_id"] not in first_run]
    assert len(resumed) == N - len(kept)
    assert len({r["run_id"] for r in resumed}) == 1
    df = pd.read_parquet(out / "results.parquet")
    assert len(df) == N and df["key"].is_unique and (df["status"] == "ok").all()
    assert df["joints[2].link.payload.mass"].is_monotonic_increasing
