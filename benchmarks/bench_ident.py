"""Benchmark of flexarm.ident: speed, memory at 10^6 samples, side by side with nfoursid.

Cases (3 inputs, 3 outputs, order 10, white Gaussian inputs, 40 dB output SNR; system
generator as in tests/_ident_systems.py: 5 well-damped, well-separated discrete pole pairs):

1. 10^5 samples, N4SID / MOESP / CVA: wall time (best of 3) and pole errors.
2. 10^6 samples: wall time, tracemalloc peak of the identification (bounded by the chunked
   LQ), process peak RSS.
3. flexarm vs ``nfoursid`` (PyPI, PO-MOESP/N4SID with dense Hankel matrices and a full
   SVD) on 5000 samples, which nfoursid handles (its full SVD builds an N x N matrix):
   time ratio and pole errors of both.

Run: ``python -m benchmarks`` (all bench_*.py) or ``python benchmarks/bench_ident.py``.

BLAS threads: on a small shared machine multi-threaded OpenBLAS oversubscribes the cores and
its spinning threads make tall-skinny products 10-50x slower and erratic. ``main()``
therefore runs the measurements in a child process with ``OPENBLAS_NUM_THREADS=1`` (and
OMP/MKL likewise) unless the variable is already set; both libraries compared run in that
same process.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np
import scipy.linalg
import scipy.signal

ANGLES = (0.25, 0.6, 1.0, 1.5, 2.1)


def _system(seed: int = 0, n: int = 10, m: int = 3, p: int = 3):
    rng = np.random.default_rng(seed)
    A = np.zeros((n, n))
    for k in range(n // 2):
        r = rng.uniform(0.70, 0.92)
        th = ANGLES[k] + rng.uniform(-0.04, 0.04)
        A[2 * k:2 * k + 2, 2 * k:2 * k + 2] = r * np.array(
            [[np.cos(th), np.sin(th)], [-np.sin(th), np.cos(th)]])
    Q = scipy.linalg.qr(rng.standard_normal((n, n)))[0]
    return Q @ A @ Q.T, rng.standard_normal((n, m)), rng.standard_normal((p, n))


def _record(A, B, C, N: int, seed: int = 0, snr_db: float = 40.0):
    """u (N, m), y (N, p): each input's column of outputs by lfilter of its transfer
    functions (fast for 10^6 samples)."""
    rng = np.random.default_rng(seed + 1000)
    m, p = B.shape[1], C.shape[0]
    u = rng.standard_normal((N, m))
    y = np.zeros((N, p))
    for j in range(m):
        num, den = scipy.signal.ss2tf(A, B, C, np.zeros((p, m)), input=j)
        for i in range(p):
            y[:, i] += scipy.signal.lfilter(num[i], den, u[:, j])
    y += rng.standard_normal(y.shape) * y.std(axis=0) * 10 ** (-snr_db / 20)
    return u, y


def _pole_error(true, est) -> float:
    est = list(est)
    worst = 0.0
    for z in true:
        k = int(np.argmin([abs(e - z) for e in est]))
        worst = max(worst, abs(est.pop(k) - z) / abs(z))
    return worst


def _best_of(fn, k: int = 3):
    best, out = np.inf, None
    for _ in range(k):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def bench_speed(N: int = 100_000) -> dict:
    from flexarm.ident import identify, make_iodata

    A, B, C = _system(0)
    u, y = _record(A, B, C, N)
    data = make_iodata(u, y, dt=0.01)
    true = np.linalg.eigvals(A)
    res = {}
    for method in ("n4sid", "moesp", "cva"):
        t, model = _best_of(lambda method=method: identify(data, order=10, method=method))
        res[method] = {"seconds": t, "pole_error": _pole_error(true, model.poles)}
    return {"N": N, "horizon": 10, "methods": res}


def bench_memory(N: int = 1_000_000) -> dict:
    from flexarm.ident import identify, make_iodata

    A, B, C = _system(1)
    u, y = _record(A, B, C, N)
    data = make_iodata(u, y, dt=0.01)
    data_mb = (data.u.nbytes + data.y.nbytes + data.time.nbytes) / 2**20
    tracemalloc.start()
    t0 = time.perf_counter()
    model = identify(data, order=10, method="cva")
    seconds = time.perf_counter() - t0
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return {"N": N, "seconds": seconds, "tracemalloc_peak_mb": peak / 2**20,
            "data_mb": data_mb, "peak_rss_mb": rss_mb,
            "pole_error": _pole_error(np.linalg.eigvals(A), model.poles)}


def bench_vs_nfoursid(N: int = 5000, horizon: int = 10) -> dict:
    import pandas as pd
    from nfoursid.nfoursid import NFourSID

    from flexarm.ident import identify, make_iodata

    A, B, C = _system(2)
    u, y = _record(A, B, C, N)
    true = np.linalg.eigvals(A)
    data = make_iodata(u, y, dt=0.01)
    df = pd.DataFrame(np.hstack([u, y]), columns=["u1", "u2", "u3", "y1", "y2", "y3"])

    def run_nfoursid():
        nf = NFourSID(df, output_columns=["y1", "y2", "y3"], input_columns=["u1", "u2", "u3"],
                      num_block_rows=horizon)
        nf.subspace_identification()
        ss, _ = nf.system_identification(rank=10)
        return ss

    t_nf, ss = _best_of(run_nfoursid, 1)
    tracemalloc.start()
    run_nfoursid()
    nf_peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    out = {"N": N, "horizon": horizon,
           "nfoursid": {"seconds": t_nf, "pole_error": _pole_error(true, np.linalg.eigvals(ss.a)),
                        "tracemalloc_peak_mb": nf_peak}}
    for method in ("n4sid", "moesp", "cva"):
        t, model = _best_of(lambda method=method: identify(data, order=10, method=method,
                                                           horizon=horizon))
        out[method] = {"seconds": t, "pole_error": _pole_error(true, model.poles),
                       "speedup_vs_nfoursid": t_nf / t}
    tracemalloc.start()
    identify(data, order=10, method="n4sid", horizon=horizon)
    out["n4sid"]["tracemalloc_peak_mb"] = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    return out


_THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def main(argv: list[str] | None = None) -> dict:
    """Run the identification benchmark, print the table, return the numbers as a dict."""
    argv = [] if argv is None else list(argv)
    if "OPENBLAS_NUM_THREADS" not in os.environ:
        env = dict(os.environ, **{v: "1" for v in _THREAD_VARS})
        root = Path(__file__).resolve().parent.parent
        env["PYTHONPATH"] = os.pathsep.join([str(root), env.get("PYTHONPATH", "")])
        proc = subprocess.run([sys.executable, str(Path(__file__).resolve()), *argv,
                               "--result-json"], env=env, stdout=subprocess.PIPE, text=True,
                              check=True)
        lines = proc.stdout.rstrip("\n").split("\n")
        print("\n".join(lines[:-1]))
        return json.loads(lines[-1])
    return _main(argv)


def _main(argv: list[str]) -> dict:
    ap = argparse.ArgumentParser(prog="bench_ident", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller sizes (10^4, 10^5, 2000)")
    ap.add_argument("--result-json", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    n_speed, n_mem, n_nf = (10_000, 100_000, 2000) if args.quick else (100_000, 1_000_000, 5000)

    print("== Identification (flexarm.ident), 3x3, order 10, 40 dB SNR, "
          f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')} ==")
    mem = bench_memory(n_mem)  # first, so that the process peak RSS is its own
    sp = bench_speed(n_speed)
    print(f"-- {sp['N']} samples, horizon {sp['horizon']}")
    for m, r in sp["methods"].items():
        print(f"   {m:6s} {r['seconds']:.3f} s   max pole error {100 * r['pole_error']:.4f} %")
    vs = bench_vs_nfoursid(n_nf)
    print(f"-- side by side with nfoursid, {vs['N']} samples, horizon {vs['horizon']}")
    nf = vs["nfoursid"]
    print(f"   nfoursid {nf['seconds']:.3f} s   max pole error {100 * nf['pole_error']:.4f} %"
          f"   tracemalloc peak {nf['tracemalloc_peak_mb']:.1f} MB")
    for m in ("n4sid", "moesp", "cva"):
        r = vs[m]
        extra = (f"   tracemalloc peak {r['tracemalloc_peak_mb']:.1f} MB"
                 if "tracemalloc_peak_mb" in r else "")
        print(f"   {m:8s} {r['seconds']:.3f} s   max pole error {100 * r['pole_error']:.4f} %"
              f"   speed-up x{r['speedup_vs_nfoursid']:.1f}{extra}")
    print(f"-- {mem['N']} samples (cva): {mem['seconds']:.2f} s, tracemalloc peak "
          f"{mem['tracemalloc_peak_mb']:.1f} MB (data itself {mem['data_mb']:.1f} MB), process "
          f"peak RSS {mem['peak_rss_mb']:.0f} MB, max pole error {100 * mem['pole_error']:.4f} %")
    result = {"speed": sp, "vs_nfoursid": vs, "memory": mem}
    if args.result_json:
        print(json.dumps(result))
    return result


if __name__ == "__main__":
    main(sys.argv[1:])
