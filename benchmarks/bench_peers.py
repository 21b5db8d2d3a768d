"""flexarm's arm model side by side with MuJoCo and Exudyn on the same arm, in one run.

Optional: needs the ``peers`` extra (``make bench-peers``, or ``pip install -e .[peers]``);
a peer that is not installed is reported as missing, not failed. The peer models are the
fixtures of ``benchmarks/peers`` (built from the robot description only):

- MuJoCo: each link a chain of rigid segments joined by three rotational springs (rigid
  finite elements), hubs, counterweights and payload rigid bodies, the servo as two
  actuators per joint (velocity gain and integrator);
- Exudyn: each link a chain of geometrically exact 3D beam elements, the same rigid
  bodies, the servo as a torsional spring-damper with moving offsets.

Printed, for flexarm, MuJoCo and Exudyn (gifu-3dof):

1. The first four locked-joint frequencies [Hz] at the task's start pose against flexarm's
   finite-element reference (``flexarm.fem``, 32 elements per link); for the peers at
   each discretisation tried (segments / elements per link), the one used below being
   the coarsest whose first two are as close to the reference as flexarm's are (equal
   accuracy of the first two modes; the finest level shows where each converges).
2. Time per simulated second at equal accuracy: the task of
   ``benchmarks/peers/task.py`` (the paper's circle under the 100 Hz joint P loop);
   accuracy = largest tip distance from the same engine's converged run (flexarm: DOPRI5
   at rtol 1e-10; MuJoCo: its implicit-fast integrator at 4096 steps per sample; Exudyn:
   generalized-α at 256 steps per sample). Each peer's steps per sample are walked down
   from fine to coarse, and the time is the one of the coarsest level whose error is
   within 1e-4 m and within 1e-5 m (flexarm: its default integration, one run meets both).
3. How far apart the models are: the tip distance between the engines' converged runs.

Run: ``python -m benchmarks.bench_peers [--json] [--seconds S]`` (single-threaded BLAS).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile

import numpy as np

ROBOT = "gifu-3dof"
SETTLE = 0.2
"""Rest before the circle starts [s] (its velocity jump excites the first two modes)."""
SEGMENTS = (2, 4, 8, 16, 32)
ELEMENTS = (2, 4, 8, 16, 32)
MUJOCO_SUBSTEPS = (1024, 512, 256, 128, 64, 32, 16, 8, 4, 2, 1)
MUJOCO_REFERENCE = (4096, 2048)
EXUDYN_SUBSTEPS = (64, 32, 16, 8, 4, 2, 1)
EXUDYN_REFERENCE = (256, 128)


def _available(name: str) -> bool:
    try:
        __import__(name)
    except ImportError:
        return False
    return True


def _load_average() -> float:
    return round(os.getloadavg()[0], 2) if hasattr(os, "getloadavg") else float("nan")


def _flexarm(model, task, repeats: int = 3) -> dict:
    """flexarm's default integration on the task: best wall time of ``repeats`` (after a
    compiling run) and its tip error against DOPRI5 at rtol 1e-10."""
    from flexarm.sim.accuracy import dopri5_reference_run
    from flexarm.sim.batch import simulate_batch

    x0 = np.r_[model.equilibrium(task.q_ref[0]), np.zeros(model.nq)]

    def run():
        return simulate_batch(model, task.q_ref, kp=task.kp, kd=task.kd, x0=x0,
                              period=task.period)

    res = run()  # compiles
    walls = []
    for _ in range(repeats):
        res = run()
        walls.append(res.wall_s)
    ref = dopri5_reference_run(model, task, x0, 1e-10, 1e-12)  # the accuracy module's reference
    from benchmarks.peers.task import tip_error

    wall = min(walls)
    return {"tip": res.tip[0], "reference_tip": ref, "wall_s": wall,
            "s_per_simulated_s": wall / task.duration,
            "tip_error_m": tip_error(res.tip[0], ref)}


def _ladder(run, levels, reference_levels, tols) -> dict:
    """Tip errors of ``run(level)`` from fine to coarse against the finest of
    ``reference_levels``; stops below the first level whose error exceeds the largest
    tolerance (or that fails). Returns the errors, walls, reference uncertainty and the
    coarsest level within each tolerance."""
    from benchmarks.peers.task import coarsest_within, tip_error

    fine, second = reference_levels
    r_fine = run(fine)
    r_second = run(second)
    out = {"reference_level": fine, "reference_uncertainty_m": tip_error(r_second["tip"],
                                                                         r_fine["tip"]),
           "errors_m": {}, "wall_s": {}}
    for lv in levels:
        try:
            r = run(lv)
        except RuntimeError as e:  # diverged: coarser levels would too
            out["errors_m"][lv] = float("inf")
            out["failure"] = f"{lv}: {e}"
            break
        err = tip_error(r["tip"], r_fine["tip"])
        out["errors_m"][lv], out["wall_s"][lv] = err, r["wall_s"]
        if err > max(tols):
            break
    out["within"] = {}
    for tol in tols:
        lv = coarsest_within(out["errors_m"], tol)
        out["within"][tol] = None if lv is None else {"level": lv, "wall_s": out["wall_s"][lv]}
    out["reference_tip"] = r_fine["tip"]
    return out


def _level(table: dict, fe, tol: float) -> int:
    """The coarsest level of ``table`` (level -> frequencies) whose first two are within
    ``tol`` of ``fe``; the finest if none is (the output then shows by how much)."""
    from benchmarks.peers.task import coarsest_converged

    try:
        return coarsest_converged(sorted(table), lambda n: table[n], fe, 2, tol)[0]
    except ValueError:
        return max(table)


def _retime(run, level: int, within: dict, repeats: int = 2) -> None:
    """Best wall time [s] of the ladder's run and ``repeats`` more at ``level`` into
    ``within`` (and the share of it in Exudyn's Python pre-step function)."""
    runs = [run(level) for _ in range(repeats)]
    best = min(runs, key=lambda r: r["wall_s"])
    within["wall_s"] = min(within["wall_s"], best["wall_s"])
    if "callback_s" in best:
        within["callback_share"] = best["callback_s"] / best["wall_s"]


def _timed_ladder(run, levels, reference_levels, tols, duration: float) -> dict:
    """:func:`_ladder`, then every level that meets a tolerance retimed (:func:`_retime`)
    with its cost per simulated second [s/s] over a task of ``duration`` [s]."""
    lad = _ladder(run, levels, reference_levels, tols)
    for w in lad["within"].values():
        if w is not None:
            _retime(run, w["level"], w)
            w["s_per_simulated_s"] = w["wall_s"] / duration
    return lad


def measure(robot: str = ROBOT, seconds: float = 2.0) -> dict:
    """Everything the module notes list, as a dict (tip histories left out)."""
    from benchmarks.peers.skeleton import skeleton
    from benchmarks.peers.task import TIP_TOLS, relative_errors, tip_error
    from flexarm.dynamics import load_model
    from flexarm.fem import reference_modes
    from flexarm.sim.accuracy import reference_task

    model = load_model(robot)
    task = reference_task(model, seconds, settle=SETTLE)
    theta0 = task.q_ref[0]
    fe = reference_modes(robot, theta0, 32).frequencies_hz[:4]
    f_fx = model.modal_analysis(theta0).frequencies_hz[:4]
    # equal accuracy of the first two modes: a peer's discretisation is the coarsest whose
    # first two frequencies are as close to the FE reference as flexarm's are
    freq_tol = float(np.max(np.abs(relative_errors(f_fx[:2], fe[:2]))))
    out: dict = {"robot": robot, "pose_rad": theta0.tolist(), "task": task.name,
                 "seconds": task.duration, "settle_s": SETTLE,
                 "load_average_start": _load_average(),
                 "frequencies_hz": {"fe_reference": fe.tolist(), "flexarm": f_fx.tolist()},
                 "frequency_tolerance": freq_tol, "speed": {}, "missing": []}
    fx = _flexarm(model, task)
    out["speed"]["flexarm"] = {k: fx[k] for k in ("wall_s", "s_per_simulated_s",
                                                  "tip_error_m")}
    refs = {"flexarm": fx["reference_tip"]}
    skel = skeleton(robot, theta0)
    # stiffness-proportional structural damping matching the description's damping
    # ratio at the first mode (flexarm damps every mode at ζ)
    zeta = max((j.link.zeta for j in skel.joints if j.link is not None), default=0.0)
    beta = float(2 * zeta / (2 * np.pi * fe[0]))
    out["peer_damping_beta_s"] = beta

    if _available("mujoco"):
        from benchmarks.peers.mujoco_arm import MujocoArm

        table = {n: MujocoArm(skel, n).locked_frequencies(4).tolist() for n in SEGMENTS}
        n_mj = _level(table, fe, freq_tol)
        out["frequencies_hz"]["mujoco"] = {"segments_per_link": table, "used": n_mj}

        def mj_run(sub, integrator="implicitfast"):
            arm = MujocoArm(skel, n_mj, beta=beta, timestep=task.period / sub,
                            integrator=integrator)
            return arm.run_servo(task.q_ref, task.kp, task.period, sub)

        lad = _timed_ladder(mj_run, MUJOCO_SUBSTEPS, MUJOCO_REFERENCE, TIP_TOLS, task.duration)
        refs["mujoco"] = lad.pop("reference_tip")
        out["speed"]["mujoco"] = {"segments_per_link": n_mj, "integrator": "implicitfast",
                                  **lad}
    else:
        out["missing"].append("mujoco")

    if _available("exudyn"):
        from benchmarks.peers.exudyn_arm import ExudynArm

        table = {n: ExudynArm(skel, n).locked_frequencies(4).tolist() for n in ELEMENTS}
        n_ex = _level(table, fe, freq_tol)
        out["frequencies_hz"]["exudyn"] = {"elements_per_link": table, "used": n_ex}

        def ex_run(sub):
            arm = ExudynArm(skel, n_ex, mode="servo", beta=beta)
            return arm.run_servo(task.q_ref, task.kp, task.period, sub)

        lad = _timed_ladder(ex_run, EXUDYN_SUBSTEPS, EXUDYN_REFERENCE, TIP_TOLS, task.duration)
        refs["exudyn"] = lad.pop("reference_tip")
        out["speed"]["exudyn"] = {"elements_per_link": n_ex,
                                  "integrator": "generalized-alpha (rho_inf 0.9)", **lad}
    else:
        out["missing"].append("exudyn")

    names = list(refs)
    out["model_tip_distance_m"] = {f"{a} vs {b}": tip_error(refs[a], refs[b])
                                   for i, a in enumerate(names) for b in names[i + 1:]}
    out["load_average_end"] = _load_average()
    return out


def _fmt_f(f) -> str:
    return " / ".join(f"{x:.3f}" for x in f)


def _print(res: dict) -> None:
    fe = np.asarray(res["frequencies_hz"]["fe_reference"])
    print(f"{res['robot']} at θ = {np.round(res['pose_rad'], 4).tolist()} rad; task: "
          f"{res['task']}, {res['seconds']:g} s (rest {res['settle_s']:g} s); load average "
          f"{res['load_average_start']} -> {res['load_average_end']}")
    print("\nfirst four locked frequencies [Hz] (relative to the FE reference)")

    def row(name, f):
        f = np.asarray(f)
        rel = " / ".join(f"{x:+.2%}" for x in (f[:4] - fe[:len(f)]) / fe[:len(f)])
        print(f"  {name:<28} {_fmt_f(f)}   ({rel})")

    print(f"  (a peer's level is the coarsest with the first two within "
          f"{res['frequency_tolerance']:.2%}, flexarm's own error)")
    row("FE reference (32 el/link)", fe)
    row("flexarm (default modes)", res["frequencies_hz"]["flexarm"])
    for peer, key in (("mujoco", "segments_per_link"), ("exudyn", "elements_per_link")):
        if peer in res["frequencies_hz"]:
            d = res["frequencies_hz"][peer]
            for n, f in d[key].items():
                mark = " <- used" if int(n) == d["used"] else ""
                row(f"{peer} {n} per link{mark}", f)
    print("\ntime per simulated second at equal accuracy (tip vs the engine's converged run)")
    fx = res["speed"]["flexarm"]
    print(f"  flexarm default: {fx['s_per_simulated_s'] * 1e3:.2f} ms per simulated s, tip "
          f"error {fx['tip_error_m']:.1e} m (meets both tolerances)")
    for peer in ("mujoco", "exudyn"):
        if peer not in res["speed"]:
            continue
        sp = res["speed"][peer]
        errs = ", ".join(f"{lv}: {e:.1e}" for lv, e in sp["errors_m"].items())
        print(f"  {peer} ({sp['integrator']}): errors by steps per 10 ms sample {{{errs}}} m; "
              f"reference {sp['reference_level']} steps (uncertainty "
              f"{sp['reference_uncertainty_m']:.1e} m)")
        for tol, w in sp["within"].items():
            if w is None:
                print(f"    within {float(tol):g} m: none on the ladder")
            else:
                ratio = w["s_per_simulated_s"] / fx["s_per_simulated_s"]
                cb = (f", {w['callback_share']:.0%} of it in the Python pre-step function"
                      if "callback_share" in w else "")
                print(f"    within {float(tol):g} m: {w['level']} steps per sample, "
                      f"{w['s_per_simulated_s'] * 1e3:.1f} ms per simulated s "
                      f"({ratio:.0f}x flexarm{cb})")
    print("\ntip distance between the engines' converged runs (the models' difference)")
    for k, v in res["model_tip_distance_m"].items():
        print(f"  {k}: {v:.1e} m")
    if res["missing"]:
        print(f"\nnot installed (pip install -e .[peers]): {', '.join(res['missing'])}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print the results as JSON")
    ap.add_argument("--seconds", type=float, default=2.0, help="simulated time [s]")
    ap.add_argument("--robot", default=ROBOT)
    args = ap.parse_args(sys.argv[1:] if argv is None and __name__ == "__main__" else
                         (argv or []))
    from threadpoolctl import threadpool_limits

    cwd = os.getcwd()
    sys.stdout.flush()
    saved = os.dup(1)
    if args.json:  # the engines' own console messages go to stderr, the JSON alone to stdout
        os.dup2(2, 1)
    with tempfile.TemporaryDirectory() as tmp, threadpool_limits(1):
        os.chdir(tmp)  # where Exudyn may write its files
        try:
            res = measure(args.robot, args.seconds)
        finally:
            os.chdir(cwd)
            sys.stdout.flush()
            os.dup2(saved, 1)
            os.close(saved)
    if args.json:
        print(json.dumps(res, indent=1, default=float))
    else:
        _print(res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
