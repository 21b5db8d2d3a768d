"""Cost of the steady-strain signal model: the statics per call against the bicubic table.

The compensated DSFB subtracts, every 0.01 s sample, the amplifier output the static
gravity deflection gives at the measured pose. Measured side by side in one run on the
gifu-3dof circle set-up (the paper's settings, seed 0):

- ``exact``: :func:`flexarm.experiments.dsfb.steady_strain_model` (``model.equilibrium``
  solved at each call), per call;
- ``table``: :func:`flexarm.experiments.steady_strain.tabulated_steady_strain_model`
  over 16 poses of the circle (as :func:`flexarm.experiments.gain_speed.steady_strain_table`
  builds it), per call, and the one-off cost of building it;

the same poses (the circle's rigid IK plus 0.03 rad noise) for both, in 5 alternating
rounds (minimum reported, every round printed), and the largest difference of the two
relative to the largest steady signal.
"""

from __future__ import annotations

import time

import numpy as np

N_CALLS = 200
ROUNDS = 5


def _per_call(fn, poses) -> float:
    t0 = time.perf_counter()
    for q in poses:
        fn(q)
    return (time.perf_counter() - t0) / len(poses)


def main() -> dict:
    from flexarm.experiments import circle_setup
    from flexarm.experiments.dsfb import DSFBConfig, steady_strain_model
    from flexarm.experiments.gain_speed import circle_poses
    from flexarm.experiments.steady_strain import tabulated_steady_strain_model
    from flexarm.sim.rig import strain_gauge

    s = circle_setup.setup(DSFBConfig(seed=0))
    exact = steady_strain_model(s.model, strain_gauge(s.sensors(0)))
    t0 = time.perf_counter()
    table = tabulated_steady_strain_model(exact, circle_poses(s, 16))
    build = time.perf_counter() - t0
    rng = np.random.default_rng(0)
    base = circle_poses(s, 16)
    poses = base[rng.integers(0, len(base), N_CALLS)] + rng.normal(0.0, 0.03, (N_CALLS, 3))
    exact(poses[0])
    table(poses[0])  # warm both (first calls import and compile): not timed
    t = {"exact": [], "table": []}
    for r in range(ROUNDS):
        t["exact"].append(_per_call(exact, poses))
        t["table"].append(_per_call(table, poses))
        print(f"  round {r}: exact {t['exact'][-1] * 1e3:.3f} ms, table "
              f"{t['table'][-1] * 1e6:.1f} us per call", flush=True)
    e = np.array([exact(q) for q in poses[:40]])
    a = np.array([table(q) for q in poses[:40]])
    rel = float(np.max(np.abs(a - e)) / np.max(np.abs(e)))
    out = {"exact_ms": min(t["exact"]) * 1e3, "table_us": min(t["table"]) * 1e6,
           "speedup": min(t["exact"]) / min(t["table"]), "build_s": build,
           "max_rel_difference": rel}
    print(f"steady strain per call: statics {out['exact_ms']:.3f} ms, table "
          f"{out['table_us']:.1f} us ({out['speedup']:.0f}x); table built in "
          f"{build:.2f} s; largest difference {rel:.1e} of the largest signal")
    return out


if __name__ == "__main__":
    main()
