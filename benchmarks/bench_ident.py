"""Benchmark of flexarm.ident: speed, memory at 10^6 samples, side by side with nfoursid.

Cases (3 inputs, 3 outputs, order 10, white Gaussian inputs, 40 dB output SNR; system
generator as in tests/_ident_systems.py: 5 well-damped, well-separated discrete pole pairs):

1. 10^5 samples, N4SID / MOESP / CVA: wall time (best of 3) and pole errors.
2. 10^6 samples: wall time, tracemalloc peak of the identification (bounded by the chunked
   LQ), process peak RSS.
3. flexarm vs ``nfoursid`` (PyPI, PO-MOESP/N4SID with dense Hankel matrices and a full
   SVD) on 5000 samples, which nfoursid handles (its full SVD builds an N x N matrix):
   time ratio and pole errors of both.

4. DaISy records (``FLEXARM_DAISY``, ``../shared/data/daisy``): held-out simulation VAF of
   the defaults (customary order, and ``order=None``) against the best hand-picked
   options (method x horizon x focus grid, and PEM from the default) and the best
   least-squares ARX (na = nb = 1..10, nk = 1), for 30 % and 40 % held back.
5. Whole process: ``flexarm identify`` on a modal-test record (2 inputs, 28 outputs,
   8.5e3 samples, order 20) and on a 1e5-sample 3 x 3 record (BLAS threads pinned by the
   command itself), against the algorithm's own time in process.
6. Peak RSS of the whole estimation path at 1e6 (and with ``--big`` 1e7) samples, each in
   a fresh process, against the size of the record itself.
7. Closed loop: the plant's frequency-response error under P control, pbsid (its own
   B, D; with the simulation-error refit) against moesp, as N grows.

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
        res[method] = {"seconds": t, "pole_error": _pole_error(true, model.poles),
                       "horizon": model.horizon}
    return {"N": N, "horizon": model.horizon, "methods": res}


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


DAISY = {
    "cd_player_arm": (["u1", "u2"], ["y1", "y2"], 8),
    "steam_generator": (["u1", "u2", "u3", "u4"], ["y1", "y2", "y3", "y4"], 9),
    "evaporator": (["u1", "u2", "u3"], ["y1", "y2", "y3"], 4),
    "cstr": (["u"], ["y1", "y2"], 5),
}


def _daisy_dir() -> Path | None:
    root = Path(__file__).resolve().parent.parent
    for cand in (os.environ.get("FLEXARM_DAISY"), root.parent / "shared" / "data" / "daisy",
                 Path("/work/shared/data/daisy")):
        if cand and (Path(cand) / "cd_player_arm.csv").is_file():
            return Path(cand)
    return None


def bench_daisy(frac: float = 0.3, pem: bool = True) -> dict:
    """Per record: default, default with the order scanned (4-fold blocked CV, and the
    single split), best hand-picked, best ARX."""
    import warnings

    from flexarm.ident import arx, identify, load_csv
    from flexarm.ident.pem import refine_pem
    from flexarm.ident.validation import compare

    d = _daisy_dir()
    if d is None:
        return {}
    out = {}
    for name, (ins, outs, n) in DAISY.items():
        data = load_csv(d / f"{name}.csv", ins, outs).detrend()
        est, val = data.split(frac)

        def vaf(model, val=val):
            return float(np.mean(compare(model, val).vaf_percent))

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t0 = time.perf_counter()
            default = identify(est, order=n)
            t_default = time.perf_counter() - t0
            t0 = time.perf_counter()
            auto = identify(est)  # the order scan's 4-fold blocked cross-validation
            t_auto = time.perf_counter() - t0
            t0 = time.perf_counter()
            single = identify(est, order_folds=1)  # one split: last quarter held out
            t_single = time.perf_counter() - t0
            grid = {}
            for method in ("moesp", "n4sid", "cva", "pbsid"):
                for h in (10, 20, 30):
                    for focus in ("simulation", "prediction"):
                        try:
                            m = identify(est, order=n, method=method, horizon=h, focus=focus)
                            grid[f"{method} i={h} {focus}"] = vaf(m)
                        except Exception:  # noqa: BLE001 - an option that does not apply
                            continue
            if pem:
                t0 = time.perf_counter()
                grid["default + refine pem"] = vaf(refine_pem(default, est))
                t_pem = time.perf_counter() - t0
            arxs = {k: vaf(arx(est, k)) for k in range(1, 11)}
        best = max(grid, key=grid.get)
        na = max(arxs, key=arxs.get)
        out[name] = {"order": n, "default": vaf(default), "default_horizon": default.horizon,
                     "default_seconds": t_default, "default_stable":
                     bool(np.max(np.abs(default.poles)) < 1),
                     "auto_order": auto.order, "auto": vaf(auto), "auto_seconds": t_auto,
                     "single_order": single.order, "single": vaf(single),
                     "single_seconds": t_single,
                     "best_hand_picked": grid[best], "best_options": best,
                     "grid": grid, "pem_seconds": t_pem if pem else None,
                     "arx": arxs[na], "arx_na": na}
    return out


def bench_closed_loop(sizes=(5000, 40000, 160000)) -> dict:
    """Frequency-response error of the P-controlled plant of tests/test_ident_closed_loop
    (order 3, horizon 15, D = 0, mean of seeds 0 and 1) per N and variant: pbsid with its
    own B, D (default), pbsid with the simulation-error refit, moesp (default: refit) and
    moesp with the subspace B, D."""
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    from tests.test_ident_closed_loop import _frf_error, _record

    from flexarm.ident import identify

    variants = {"pbsid": ("pbsid", None), "pbsid + refit": ("pbsid", "simulation"),
                "moesp": ("moesp", None), "moesp, subspace B, D": ("moesp", "prediction")}
    out = {}
    for N in sizes:
        recs = [_record(N, s) for s in (0, 1)]
        out[N] = {name: float(np.mean([_frf_error(identify(r, order=3, method=meth,
                                                          horizon=15, include_d=False,
                                                          focus=focus)) for r in recs]))
                  for name, (meth, focus) in variants.items()}
    return out


def _write_record(path: Path, u, y, dt) -> None:
    from flexarm.ident import make_iodata, save_npz

    names_u = [f"u{j + 1}" for j in range(u.shape[1])]
    names_y = [f"y{i + 1}" for i in range(y.shape[1])]
    save_npz(path, make_iodata(u, y, dt=dt, input_names=names_u, output_names=names_y))


def _cli_time(argv: list[str], env: dict, k: int = 3) -> float:
    best = np.inf
    for _ in range(k):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "flexarm.cli", *argv], env=env, check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        best = min(best, time.perf_counter() - t0)
    return best


def _algorithm_time(path: Path, inputs, outputs, order, k: int = 3) -> float:
    """The CLI's steps in process: load, detrend, split, identify, held-out compare."""
    from flexarm.ident import identify
    from flexarm.ident.loaders import load_record
    from flexarm.ident.validation import compare

    def run():
        d = load_record(path, inputs, outputs).detrend()
        est, val = d.split(0.3)
        compare(identify(est, order=order), val)

    return _best_of(run, k)[0]


def _modal_record(N=8500, seed=0):
    """2 inputs, 28 outputs, ten modes 2-40 Hz at 1 % damping, sampled at 256 Hz."""
    import control

    rng = np.random.default_rng(seed)
    n, m, p = 20, 2, 28
    A = np.zeros((n, n))
    for k, f in enumerate(np.linspace(2, 40, 10)):
        w = 2 * np.pi * f
        A[2 * k:2 * k + 2, 2 * k:2 * k + 2] = [[0, 1], [-w * w, -0.02 * w]]
    B = np.zeros((n, m))
    B[1::2] = rng.standard_normal((10, m)) * 100
    C = np.zeros((p, n))
    C[:, 0::2] = rng.standard_normal((p, 10))
    sd = control.c2d(control.ss(A, B, C, np.zeros((p, m))), 1 / 256)
    u = rng.standard_normal((N, m))
    y = control.forced_response(sd, U=u.T).outputs.T
    return u, y + 0.01 * y.std(axis=0) * rng.standard_normal(y.shape), 1 / 256


def bench_whole_process(tmp: Path) -> dict:
    """Whole-process ``flexarm identify`` wall time vs the same steps in process."""
    env = {k: v for k, v in os.environ.items() if k not in _THREAD_VARS}
    root = Path(__file__).resolve().parent.parent
    env["PYTHONPATH"] = os.pathsep.join([str(root / "src"), env.get("PYTHONPATH", "")])
    out = {}
    u, y, dt = _modal_record()
    path = tmp / "modal.npz"
    _write_record(path, u, y, dt)
    ins, outs = ["u1", "u2"], [f"y{i + 1}" for i in range(28)]
    argv = ["identify", str(path), "--inputs", ",".join(ins), "--outputs", ",".join(outs),
            "--order", "20", "--json"]
    t0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    wall = _cli_time(argv, env)
    t1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    out["modal"] = {"wall_seconds": wall, "cpu_seconds_per_run":
                    (t1.ru_utime + t1.ru_stime - t0.ru_utime - t0.ru_stime) / 3,
                    "algorithm_seconds": _algorithm_time(path, ins, outs, 20)}
    A, B, C = _system(0)
    u, y = _record(A, B, C, 100_000)
    path = tmp / "r1e5.npz"
    _write_record(path, u, y, 0.01)
    ins, outs = ["u1", "u2", "u3"], ["y1", "y2", "y3"]
    argv = ["identify", str(path), "--inputs", ",".join(ins), "--outputs", ",".join(outs),
            "--order", "10", "--json"]
    wall = _cli_time(argv, env)
    alg = _algorithm_time(path, ins, outs, 10)
    out["n1e5"] = {"wall_seconds": wall, "algorithm_seconds": alg, "ratio": wall / alg}
    return out


_RSS_SCRIPT = """
import sys, resource, json, time
import numpy as np, scipy.signal
sys.path.insert(0, {bench!r})
from bench_ident import _system, _record
from flexarm.ident import identify, make_iodata
N = {N}
A, B, C = _system(1)
u, y = _record(A, B, C, N)
data = make_iodata(u, y, dt=0.01)
del u, y
def status(key):
    return int(open('/proc/self/status').read().split(key + ':')[1].split()[0]) / 1024
rss0 = status('VmRSS')
try:  # reset the peak (VmHWM) so that it is the estimation's own
    open('/proc/self/clear_refs', 'w').write('5')
except OSError:
    pass
t0 = time.perf_counter()
m = identify(data, order=10)
sec = time.perf_counter() - t0
peak = status('VmHWM')
print(json.dumps({{"N": N, "rss_before_mb": rss0, "peak_rss_mb": peak, "seconds": sec,
                  "record_mb": (data.u.nbytes + data.y.nbytes + data.time.nbytes) / 2**20,
                  "horizon": m.horizon}}))
"""


def bench_rss(N: int) -> dict:
    """Peak RSS of the default estimation of an N-sample 3 x 3 record, fresh process.

    The record is generated first; the peak (VmHWM) is reset before identify, so that it
    is the estimation path's own."""
    code = _RSS_SCRIPT.format(bench=str(Path(__file__).resolve().parent), N=int(N))
    proc = subprocess.run([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True,
                          check=True)
    return json.loads(proc.stdout.strip().splitlines()[-1])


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
    ap.add_argument("--big", action="store_true", help="also the 1e7-sample memory run")
    ap.add_argument("--result-json", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    n_speed, n_mem, n_nf = (10_000, 100_000, 2000) if args.quick else (100_000, 1_000_000, 5000)

    print("== Identification (flexarm.ident), 3x3, order 10, 40 dB SNR, "
          f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')} ==")
    mem = bench_memory(n_mem)  # first, so that the process peak RSS is its own
    sp = bench_speed(n_speed)
    print(f"-- {sp['N']} samples, default horizon (here {sp['horizon']}), simulation focus")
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
    for frac in (0.3, 0.4):
        dz = bench_daisy(frac, pem=not args.quick)
        result[f"daisy_{int(frac * 100)}"] = dz
        if dz:
            print(f"-- DaISy records, last {int(frac * 100)} % held out, mean VAF [%] of the "
                  "held-out simulation")
        for name, r in dz.items():
            print(f"   {name:16s} n={r['order']}: default {r['default']:.1f} "
                  f"(i={r['default_horizon']}, {r['default_seconds']:.2f} s) | order scan "
                  f"4-fold CV -> n={r['auto_order']}: {r['auto']:.1f} "
                  f"({r['auto_seconds']:.2f} s), single split -> n={r['single_order']}: "
                  f"{r['single']:.1f} ({r['single_seconds']:.2f} s) "
                  f"| best hand-picked {r['best_hand_picked']:.1f} "
                  f"({r['best_options']}) | ARX({r['arx_na']},{r['arx_na']},1) {r['arx']:.1f}")
    cl = bench_closed_loop((5000, 40000) if args.quick else (5000, 40000, 160000))
    result["closed_loop_frf"] = cl
    print("-- closed loop (P control, coloured noise): plant frequency-response error / peak")
    for N, row in cl.items():
        print(f"   N={N:6d} " + " | ".join(f"{k} {v:.4f}" for k, v in row.items()))
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        wp = bench_whole_process(Path(tmp))
    result["whole_process"] = wp
    print(f"-- whole process (BLAS threads left to the command): modal 2x28, 8.5e3 samples, "
          f"order 20: {wp['modal']['wall_seconds']:.2f} s wall, "
          f"{wp['modal']['cpu_seconds_per_run']:.2f} s CPU (algorithm in process "
          f"{wp['modal']['algorithm_seconds']:.2f} s); 1e5 samples 3x3 order 10: "
          f"{wp['n1e5']['wall_seconds']:.2f} s vs {wp['n1e5']['algorithm_seconds']:.2f} s "
          f"in process (x{wp['n1e5']['ratio']:.2f})")
    sizes = [10**6] + ([10**7] if args.big else [])
    result["rss"] = [bench_rss(N) for N in sizes]
    for r in result["rss"]:
        print(f"-- peak RSS, {r['N']:.0e} samples: {r['peak_rss_mb']:.0f} MB (record "
              f"{r['record_mb']:.0f} MB, process before identify {r['rss_before_mb']:.0f} MB), "
              f"{r['seconds']:.1f} s, horizon {r['horizon']}")
    if args.result_json:
        print(json.dumps(result))
    return result


if __name__ == "__main__":
    main(sys.argv[1:])
