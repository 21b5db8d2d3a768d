"""``flexarm sweep --scheduler``: a real ``dask scheduler`` and ``dask worker`` started as
separate processes on 127.0.0.1 (free ports), stopped at the end even on failure."""

import json
import os
import signal
import socket
import subprocess
import sys
import time

import pandas as pd
import pytest

from flexarm.cli import main


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop(procs):
    for p in procs:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGTERM)
    for p in procs:
        try:
            p.wait(timeout=15)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait(timeout=15)


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory):
    """Address of a running scheduler with one single-threaded worker (its own process)."""
    from distributed import Client

    logs = tmp_path_factory.mktemp("dask-logs")
    port = free_port()
    addr = f"tcp://127.0.0.1:{port}"
    procs = []
    try:
        for name, argv in (
            ("scheduler", ["distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port",
                           str(port), "--no-dashboard"]),
            ("worker", ["distributed.cli.dask_worker", addr, "--host", "127.0.0.1",
                        "--nthreads", "1", "--nworkers", "1", "--no-dashboard",
                        "--name", "remote-0"]),
        ):
            with open(logs / f"{name}.log", "w") as log:
                procs.append(subprocess.Popen([sys.executable, "-m", *argv], stdout=log,
                                              stderr=subprocess.STDOUT, cwd=logs,
                                              start_new_session=True))
            time.sleep(0.5)
        with Client(addr, timeout=60, set_as_default=False) as c:
            c.wait_for_workers(1, timeout=90)
            workers = list(c.nthreads())
        yield addr, workers
    finally:
        _stop(procs)


def test_sweep_on_a_separately_started_scheduler(scheduler, tmp_path, capsys):
    addr, workers = scheduler
    spec = tmp_path / "modes.yaml"
    spec.write_text("robot: gifu-3dof\nrun: modes\nparameters:\n"
                    "  joints[2].link.payload.mass: {values: [0.3, 0.6, 0.9, -0.5]}\n")
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out), "--scheduler", addr, "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert {k: summary[k] for k in ("points", "ok", "failed")} == \
        {"points": 4, "ok": 3, "failed": 1}
    df = pd.read_parquet(summary["results"])
    assert set(df["worker"].dropna()) == set(workers)  # ran there, not in a local cluster
    f1 = df.loc[df.status == "ok", "frequencies_hz.0"].tolist()
    assert f1[0] > f1[1] > f1[2]
    from distributed import Client

    with Client(addr, timeout=30, set_as_default=False) as c:  # dask worker's nanny pins BLAS
        env = c.run(lambda: os.environ.get("OPENBLAS_NUM_THREADS"))
    assert set(env.values()) == {"1"}


def test_scheduler_errors_are_one_line_exit_2(scheduler, tmp_path, capsys):
    addr, _ = scheduler
    spec = tmp_path / "s.yaml"
    spec.write_text("run: modes\nparameters:\n  joints[2].link.payload.mass: {values: [0.3]}\n")
    out = str(tmp_path / "out")
    dead = f"tcp://127.0.0.1:{free_port()}"
    t0 = time.perf_counter()
    assert main(["sweep", str(spec), "--out", out, "--scheduler", dead,
                 "--connect-timeout", "1"]) == 2
    assert time.perf_counter() - t0 < 30
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and dead in err and "cannot connect" in err
    assert main(["sweep", str(spec), "--out", out, "--scheduler", "nonsense://x:1",
                 "--connect-timeout", "1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "nonsense://x:1" in err
    assert main(["sweep", str(spec), "--out", out, "--scheduler", addr, "--workers", "2"]) == 2
    assert "--workers" in capsys.readouterr().err
