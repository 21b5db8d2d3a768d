"""Cost of the sweep engine (``flexarm sweep`` on a Dask LocalCluster).

Measured side by side in one run:

- the engine's own cost: a 200-point sweep of a Python callable that does nothing, on one
  warm worker (scheduling, transfer, the record, the table);
- overhead per point beyond the run itself: a 40-point ``modes`` sweep (planar-2link,
  payload mass) and the 40-point simulation sweep below on one warm worker: the sweep's
  wall time less the commands' own time (each record's ``run_s``, timed in the worker
  around the command), per point: what the engine adds, including the point's description
  YAML, the transfer, the record and the table; beside it the same command lines in a loop
  in this process (which also hosts the clusters' schedulers, so it is no clean baseline);
- throughput of 40 short simulations (``simulate``, gifu-3dof, 5 s, a joint step, payload
  mass swept) on 1 and 2 workers, warm workers, beside the same runs in-process;

each repeated in 5 alternating rounds (minimum reported, every round printed; the 2-vs-1
speed-up also as the median of the rounds' ratios, each round timing both within seconds);
- the same 40 simulations as a loop of ``flexarm simulate ... --json`` processes (what a
  shell script would do: every call pays the start-up and the kernels' cache load).
"""

from __future__ import annotations

import json
import multiprocessing
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

MASS_2LINK = "joints[1].link.payload.mass"
MASS_GIFU = "joints[2].link.payload.mass"
N = 40


def _spec(kind: str, n: int = N) -> dict:
    if kind == "modes":
        return {"run": "modes", "robot": "planar-2link",
                "parameters": {MASS_2LINK: {"range": [0.1, 1.0], "num": n}}}
    return {"run": "simulate", "robot": "gifu-3dof",
            "options": {"duration": 5.0, "step": ["1:0.05@0.5"], "format": "npz"},
            "parameters": {MASS_GIFU: {"range": [0.3, 0.9], "num": n}}}


def _plan_argvs(kind: str, tmp: Path) -> list[list[str]]:
    """The spec's command lines with their robot YAMLs written (not timed)."""
    from flexarm.robot.paths import save_robot, with_values
    from flexarm.sweep import make_plan, parse_spec
    from flexarm.sweep.command import build_argv

    plan = make_plan(parse_spec(_spec(kind)))
    tmp.mkdir(parents=True, exist_ok=True)
    argvs = []
    for job in plan.jobs(None, ""):
        y = save_robot(with_values(plan.robot, job.description), tmp / f"{job.key}.yaml")
        argvs.append(build_argv(plan.evaluator.command, job.options, robot=str(y),
                                out=str(tmp / "o")))
    return argvs


def _direct_loop(argvs: list[list[str]]) -> float:
    """Wall time of the command lines run in-process, one after the other (the runs
    themselves, without the engine)."""
    from flexarm.sweep.command import run_command

    t0 = time.perf_counter()
    for a in argvs:
        run_command(a)
    return time.perf_counter() - t0


def _pool_loop(argvs: list[list[str]], pool) -> float:
    """Wall time of the command lines over a plain process pool (no Dask): what the
    machine gives two processes at this moment, the control for the 2-worker sweep."""
    from flexarm.sweep.command import run_command

    t0 = time.perf_counter()
    pool.map(run_command, argvs, chunksize=1)
    return time.perf_counter() - t0


def _noop(point) -> dict:
    return {"x": point.values["x"]}


def _sweep_wall(client, spec: dict, out: Path, evaluate=None, runs: list | None = None) -> float:
    """Wall time of one sweep; ``runs`` gets the summed time of the commands themselves
    (each record's ``run_s``, measured in the worker around the command)."""
    from flexarm.sweep import run_sweep

    t0 = time.perf_counter()
    res = run_sweep(spec, out, client=client, report=False, evaluate=evaluate)
    wall = time.perf_counter() - t0
    if res.summary["failed"]:
        raise RuntimeError(f"benchmark sweep {out.name}: {res.summary}")
    if runs is not None:
        runs.append(sum(r.get("run_s", 0.0) for r in res.records))
    return wall


def main(cli_loop: bool = True) -> dict:
    from flexarm.sweep.cluster import open_client
    from flexarm.sweep.command import run_command

    tmp = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
    argv_modes = _plan_argvs("modes", tmp / "d-modes")
    argv_sim = _plan_argvs("simulate", tmp / "d-sim")
    run_command(argv_modes[0])
    run_command(argv_sim[0])  # warm this process
    noop = {"parameters": {"x": {"range": [0.0, 1.0], "num": 200}}}
    rounds = 5
    t: dict[str, list[float]] = {k: [] for k in ("noop", "modes_direct", "modes_sweep",
                                                 "modes_runs", "sim_direct", "sim_pool2",
                                                 "sim_1", "sim_1_runs", "sim_2")}
    ctx = multiprocessing.get_context("spawn")
    with open_client(workers=1) as c1, open_client(workers=2) as c2, \
            ctx.Pool(2, initializer=run_command, initargs=(argv_sim[0],)) as pool:
        for c in (c1, c2):  # warm the workers (imports, kernels): not timed
            _sweep_wall(c, _spec("simulate", 4), tmp / f"warm-{len(c.nthreads())}")
            _sweep_wall(c, _spec("modes", 4), tmp / f"warm-m-{len(c.nthreads())}")
            _sweep_wall(c, {"parameters": {"x": {"values": [0.0]}}}, tmp / "warm-noop",
                        evaluate=_noop)
        # side by side, alternating: the machine's load varies from minute to minute
        for r in range(rounds):
            t["noop"].append(_sweep_wall(c1, noop, tmp / f"noop-{r}", evaluate=_noop))
            t["modes_direct"].append(_direct_loop(argv_modes))
            t["modes_sweep"].append(_sweep_wall(c1, _spec("modes"), tmp / f"modes-{r}",
                                                runs=t["modes_runs"]))
            t["sim_direct"].append(_direct_loop(argv_sim))
            t["sim_pool2"].append(_pool_loop(argv_sim, pool))
            t["sim_1"].append(_sweep_wall(c1, _spec("simulate"), tmp / f"sim1-{r}",
                                          runs=t["sim_1_runs"]))
            t["sim_2"].append(_sweep_wall(c2, _spec("simulate"), tmp / f"sim2-{r}"))
    exe = [sys.executable, "-m", "flexarm.cli"]
    t0 = time.perf_counter()
    for a in argv_sim if cli_loop else ():
        proc = subprocess.run(exe + a, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(proc.stderr)
        json.loads(proc.stdout)
    cli_loop = time.perf_counter() - t0 if cli_loop else float("nan")
    best = {k: min(v) for k, v in t.items()}
    res = {
        "points": N, "rounds": rounds, "wall_s": t,
        "noop_overhead_per_point_ms": 1e3 * best["noop"] / 200,
        "modes_direct_per_point_ms": 1e3 * best["modes_direct"] / N,
        "modes_sweep_per_point_ms": 1e3 * best["modes_sweep"] / N,
        "overhead_per_point_ms": 1e3 * min(w - x for w, x in zip(t["modes_sweep"],
                                                                  t["modes_runs"])) / N,
        "overhead_per_point_ms_sim": 1e3 * min(w - x for w, x in zip(t["sim_1"],
                                                                      t["sim_1_runs"])) / N,
        "modes_sweep_minus_loop_per_point_ms":
            1e3 * (best["modes_sweep"] - best["modes_direct"]) / N,
        "sim_direct_points_per_s": N / best["sim_direct"],
        "sim_points_per_s_1worker": N / best["sim_1"],
        "sim_points_per_s_2workers": N / best["sim_2"],
        "speedup_2_vs_1": best["sim_1"] / best["sim_2"],
        "speedup_2_vs_1_per_round": [a / b for a, b in zip(t["sim_1"], t["sim_2"])],
        "speedup_2_vs_1_median_round": statistics.median(
            a / b for a, b in zip(t["sim_1"], t["sim_2"])),
        "pool_2_vs_1": best["sim_direct"] / best["sim_pool2"],
        "cli_loop_wall_s": cli_loop,
        "cli_loop_points_per_s": N / cli_loop,
        "speedup_2workers_vs_cli_loop": cli_loop / best["sim_2"],
    }

    def fmt(v):
        return ", ".join(f"{x:.2f}" for x in v)

    print(f"engine overhead, no-op callable: {res['noop_overhead_per_point_ms']:.1f} ms per "
          f"point (200 points, 1 worker; {fmt(t['noop'])} s)")
    print(f"overhead per point beyond the run, 1 worker, {N} points: "
          f"{res['overhead_per_point_ms']:.1f} ms for modes (planar-2link), "
          f"{res['overhead_per_point_ms_sim']:.1f} ms for simulate (gifu-3dof): the sweep's "
          "wall time less the commands' own time measured in the worker (modes sweep "
          f"{fmt(t['modes_sweep'])} s, commands {fmt(t['modes_runs'])} s; the same 40 "
          f"commands in a loop in this process {fmt(t['modes_direct'])} s)")
    print(f"{N} simulations (gifu-3dof, 5 s): in-process loop {fmt(t['sim_direct'])} s; "
          f"sweep 1 worker {fmt(t['sim_1'])} s, 2 workers {fmt(t['sim_2'])} s -> "
          f"{res['speedup_2_vs_1']:.2f}x best against best, "
          f"{res['speedup_2_vs_1_median_round']:.2f}x the median of the rounds (per round "
          f"{fmt(res['speedup_2_vs_1_per_round'])}); "
          f"plain 2-process pool {fmt(t['sim_pool2'])} s -> {res['pool_2_vs_1']:.2f}x the "
          "in-process loop (the machine's own 2-vs-1 now); "
          f"loop of CLI calls {cli_loop:.1f} s ({res['speedup_2workers_vs_cli_loop']:.1f}x "
          "the 2-worker sweep's time)")
    print(json.dumps(res))
    return res


if __name__ == "__main__":  # --no-cli-loop: skip the 40 command-line processes
    main(cli_loop="--no-cli-loop" not in sys.argv)
