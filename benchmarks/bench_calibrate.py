"""Speed of ``flexarm calibrate`` (issue 11: a 2-parameter gifu-3dof calibration against
4 frequencies in under 10 s).

Cases (measured side by side in one run, best of ``REPEATS``):

1. gifu-3dof, 2 free parameters (link 1 section height, tip payload mass) against its own
   4 lowest held frequencies after a +4 % / -10 % perturbation (the recovery test);
2. the same against the 4 lowest operated-loop frequencies (servos + P loop, Kp = 3);
3. the DMA link, hub inertia against the lecture's 3 frequencies.

For each: wall time, solver iterations, model builds, and the split of one evaluation into
the model build (``ArmModel``: modal integrals) and the modal analysis of the built model.

Run: ``python -m benchmarks calibrate`` or ``python benchmarks/bench_calibrate.py``.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

REPEATS = 3
ROOT = Path(__file__).resolve().parent.parent
FACTORS = {"joints[1].link.section.height": 1.04, "joints[2].link.payload.mass": 0.9}


def _gifu_case(loop: str):
    from flexarm.calibrate import model_targets
    from flexarm.robot import load_robot
    from flexarm.robot.paths import get_value, with_values

    desc = load_robot("gifu-3dof")
    truth = with_values(desc, {p: get_value(desc, p) * f for p, f in FACTORS.items()})
    cond = {"name": loop, "loop": loop, "frequencies_hz": [1.0] * 4}
    comp = model_targets(truth, [cond])
    targets = [{**cond, "frequencies_hz": [t.model for t in comp.targets]}]
    return desc, targets, list(FACTORS)


def _split(desc, targets) -> dict:
    """Mean cost [ms] of one model build and of one modal analysis of the built model."""
    from flexarm.calibrate.evaluate import compare_model
    from flexarm.calibrate.targets import load_targets, resolve
    from flexarm.dynamics import load_model
    from flexarm.robot import load_robot

    d = load_robot(desc)
    conds = resolve(load_targets(targets), d)
    n = 10
    t0 = time.perf_counter()
    for _ in range(n):
        model = load_model(d)
    t1 = time.perf_counter()
    for _ in range(n):
        compare_model(model, conds)
    t2 = time.perf_counter()
    return {"build_ms": 1e3 * (t1 - t0) / n, "modes_ms": 1e3 * (t2 - t1) / n}


def _time(desc, targets, free) -> dict:
    from flexarm.calibrate import calibrate

    best = None
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        res = calibrate(desc, targets, free)
        dt = time.perf_counter() - t0
        best = dt if best is None else min(best, dt)
    return {"seconds": best, "iterations": res.iterations, "builds": res.builds,
            "success": res.success, "cost": res.cost, **_split(desc, targets)}


def main() -> int:
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    from flexarm.calibrate import calibrate

    dma = (str(ROOT / "examples/dma_link.yaml"), str(ROOT / "examples/dma_link_targets.yaml"),
           "joints[0].hub.inertia[2]")
    calibrate(*dma)  # loads the compiled kernels once, outside the timings
    cases = {
        "gifu-3dof held, 2 parameters, 4 frequencies": _time(*_gifu_case("held")),
        "gifu-3dof operated, 2 parameters, 4 frequencies": _time(*_gifu_case("operated")),
        "dma-link free, hub inertia, 3 frequencies": _time(*dma),
    }
    for name, r in cases.items():
        print(f"{name}: {r['seconds']:.2f} s (best of {REPEATS}), {r['iterations']} iterations, "
              f"{r['builds']} model builds; one build {r['build_ms']:.1f} ms, modes of the "
              f"built model {r['modes_ms']:.1f} ms")
    print(json.dumps(cases))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
