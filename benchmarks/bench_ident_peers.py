"""flexarm.ident side by side with nfoursid, SIPPY (``sippy-unipi``) and llsi, one process.

Optional: needs the ``peers`` extra (``pip install -e .[peers]``); every peer that is not
installed is reported as missing, not failed. Cases:

1. The DaISy records (last 30 % held out, customary order): held-out simulation VAF
   (mean over outputs, initial state by least squares for every library's model, through
   flexarm's ``compare``) and wall time of each library's subspace estimate with its
   defaults (horizons 10 / 20 where the library asks for them).
2. The P-controlled plant of ``tests/test_ident_closed_loop.py`` at 5000 and 40000
   samples: largest plant-pole error of flexarm's pbsid and moesp, SIPPY's PARSIM-K
   (closed-loop consistent) and N4SID.

Run: ``python benchmarks/bench_ident_peers.py`` (single-threaded BLAS as bench_ident).
"""

from __future__ import annotations

import os
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_ident import DAISY, _daisy_dir  # noqa: E402


def _wrap(A, B, C, D, est):
    from flexarm.ident import IdentifiedModel

    A, B, C, D = (np.atleast_2d(np.asarray(x, float)) for x in (A, B, C, D))
    p, m = C.shape[0], B.shape[1]
    return IdentifiedModel(A=A, B=B, C=C, D=D.reshape(p, m), K=np.zeros((A.shape[0], p)),
                           dt=est.dt, singular_values=np.zeros(0), method="peer",
                           order=A.shape[0], u_offset=est.u_offset, y_offset=est.y_offset)


def _peers(est, n):
    """name -> callable returning (A, B, C, D) for the estimation record."""
    out = {}
    try:
        import pandas as pd
        from nfoursid.nfoursid import NFourSID

        def nf():
            cols_u = [f"u{j}" for j in range(est.n_inputs)]
            cols_y = [f"y{i}" for i in range(est.n_outputs)]
            df = pd.DataFrame(np.hstack([est.u, est.y]), columns=cols_u + cols_y)
            s = NFourSID(df, output_columns=cols_y, input_columns=cols_u, num_block_rows=20)
            s.subspace_identification()
            ss, _ = s.system_identification(rank=n)
            return ss.a, ss.b, ss.c, ss.d

        out["nfoursid (i=20)"] = nf
    except ImportError:
        out["nfoursid"] = None
    try:
        from sippy_unipi import system_identification

        for meth in ("N4SID", "MOESP", "CVA", "PARSIM-K"):
            def sp(meth=meth):
                r = system_identification(est.y.T, est.u.T, meth, SS_fixed_order=n, SS_f=20,
                                          SS_p=20, SS_D_required=True)
                return r.A, r.B, r.C, r.D

            out[f"sippy {meth} (f=p=20)"] = sp
    except ImportError:
        out["sippy-unipi"] = None
    try:
        import llsi

        def ll():
            d = llsi.iddata(est.y, est.u, est.dt)
            mod = llsi.n4sid(d, n)
            return mod.A, mod.B, mod.C, mod.D

        out["llsi n4sid"] = ll
    except ImportError:
        out["llsi"] = None
    return out


def bench_daisy_peers() -> dict:
    from flexarm.ident import identify, load_csv
    from flexarm.ident.validation import compare

    d = _daisy_dir()
    res = {}
    if d is None:
        return res
    for name, (ins, outs, n) in DAISY.items():
        data = load_csv(d / f"{name}.csv", ins, outs).detrend()
        est, val = data.split(0.3)
        row = {}
        t0 = time.perf_counter()
        m = identify(est, order=n)
        row["flexarm default"] = {"seconds": time.perf_counter() - t0,
                                  "vaf": float(np.mean(compare(m, val).vaf_percent))}
        for peer, fn in _peers(est, n).items():
            if fn is None:
                row[peer] = "not installed"
                continue
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    t0 = time.perf_counter()
                    A, B, C, D = fn()
                    sec = time.perf_counter() - t0
                vaf = float(np.mean(compare(_wrap(A, B, C, D, est), val).vaf_percent))
                rho = float(np.max(np.abs(np.linalg.eigvals(np.atleast_2d(A)))))
                row[peer] = {"seconds": sec, "vaf": vaf if np.isfinite(vaf) else None,
                             "spectral_radius": rho}
            except Exception as exc:  # noqa: BLE001 - a peer's failure is a result
                row[peer] = f"failed: {type(exc).__name__}: {str(exc)[:80]}"
        res[name] = row
    return res


def bench_closed_loop_peers() -> dict:
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    from tests.test_ident_closed_loop import _pole_error, _record

    from flexarm.ident import identify

    out = {}
    try:
        from sippy_unipi import system_identification
    except ImportError:
        system_identification = None
    for N in (5000, 40000):
        row = {}
        for seed in (0, 1):
            rec = _record(N, seed)
            for meth in ("pbsid", "moesp", "n4sid", "cva"):
                m = identify(rec, order=3, method=meth, horizon=15, focus="prediction")
                row.setdefault(f"flexarm {meth}", []).append(_pole_error(m))
            if system_identification is not None:
                for meth in ("PARSIM-K", "N4SID"):
                    r = system_identification(rec.y.T, rec.u.T, meth, SS_fixed_order=3,
                                              SS_f=15, SS_p=15)
                    row.setdefault(f"sippy {meth}", []).append(
                        _pole_error(type("M", (), {"poles": np.linalg.eigvals(r.A)})))
        out[N] = {k: float(np.mean(v)) for k, v in row.items()}
    return out


def main(argv=None) -> dict:
    if "OPENBLAS_NUM_THREADS" not in os.environ:
        os.environ["OPENBLAS_NUM_THREADS"] = "1"  # effective only for a fresh process
    res = {"daisy": bench_daisy_peers(), "closed_loop": bench_closed_loop_peers()}
    print("== Peers on the DaISy records (last 30 % held out): mean VAF [%], time [s]")
    for name, row in res["daisy"].items():
        cells = []
        for k, v in row.items():
            if isinstance(v, dict):
                vaf = "nan" if v["vaf"] is None else f"{v['vaf']:.1f}"
                cells.append(f"{k}: {vaf} ({v['seconds']:.2f} s)")
            else:
                cells.append(f"{k}: {v}")
        print(f"   {name}: " + " | ".join(cells))
    print("== Closed loop (P control), largest plant-pole error, mean of 2 seeds")
    for N, row in res["closed_loop"].items():
        print(f"   N={N}: " + ", ".join(f"{k} {v:.4f}" for k, v in row.items()))
    return res


if __name__ == "__main__":
    main(sys.argv[1:])
