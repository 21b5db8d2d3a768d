"""The Monte Carlo of the paper findings beside ``reproduce``'s and ``experiment``'s single
runs: started in a thread (its Dask workers are processes of their own) and swapped into
the results when it ends (:mod:`flexarm.experiments.monte_carlo`)."""

from __future__ import annotations

import threading
from concurrent.futures import Future
from pathlib import Path

#: Most --draws: the sweep that runs the draws takes at most this many samples
#: (``samples.n`` of :mod:`flexarm.sweep.spec`).
MAX_DRAWS = 1_000_000


def add_options(p, default_help: str) -> None:
    """``--draws N`` and ``--spread S`` of a command that runs the Monte Carlo."""
    p.add_argument("--draws", type=int, default=None, metavar="N",
                   help="Monte Carlo draws of the seeds and the calibrated parameters for the "
                   f"paper's findings ({default_help}; 0: single runs only; at most {MAX_DRAWS})")
    p.add_argument("--spread", type=float, default=None, metavar="S",
                   help="relative spread of each calibrated free parameter in the Monte Carlo "
                   "(default 0.1: +-10 %%)")


def config(names, draws: int, spread: float | None, quick: bool, robot=None):
    """The :class:`~flexarm.experiments.monte_carlo.MonteCarloConfig` of the paper
    experiments among ``names`` (None when there is none, ``draws`` is 0 or ``robot`` is
    not a 3-joint arm; a FlexarmError names a bad ``--draws`` / ``--spread`` or a robot
    without a calibrated free parameter to spread)."""
    from flexarm.errors import FlexarmError
    from flexarm.experiments.monte_carlo import PAPER_EXPERIMENTS, SPREAD, MonteCarloConfig

    if draws < 0:
        raise FlexarmError(f"--draws must be >= 0, got {draws}")
    if draws > MAX_DRAWS:
        raise FlexarmError(f"--draws must be at most {MAX_DRAWS}, got {draws}")
    if spread is not None and not 0.0 < spread < 1.0:
        raise FlexarmError(f"--spread must lie in (0, 1), got {spread!r}")
    exps = tuple(n for n in PAPER_EXPERIMENTS if n in names)
    if not exps or draws == 0:
        return None
    if robot is not None:
        from flexarm.experiments.monte_carlo import calibrated_free_paths
        from flexarm.robot import load_robot

        desc = load_robot(robot)
        if len(desc.joints) != 3:
            return None
        if not calibrated_free_paths(desc):
            raise FlexarmError(f"--robot {robot}: none of the calibrated free parameters "
                               "the Monte Carlo spreads has a non-zero value; run with "
                               "--draws 0")
    return MonteCarloConfig(experiments=exps, draws=draws,
                            spread=SPREAD if spread is None else spread, quick=quick)


def start(cfg, robot: str, out: Path, workers: int) -> Future:
    """Start :func:`~flexarm.experiments.monte_carlo.run_monte_carlo` in a daemon thread
    (the sweep's records in ``out``; an interrupted command does not wait for it) and
    return the future of its result."""
    from flexarm.experiments.monte_carlo import run_monte_carlo

    fut: Future = Future()

    def work() -> None:
        if not fut.set_running_or_notify_cancel():
            return
        try:
            fut.set_result(run_monte_carlo(cfg, robot, out, workers=workers))
        except BaseException as exc:  # noqa: BLE001 - handed to the caller
            fut.set_exception(exc)

    threading.Thread(target=work, name="monte-carlo", daemon=True).start()
    return fut


def apply(results: dict, mc) -> dict:
    """Replace the single-run findings of the Monte Carlo's experiments in ``results``
    (name -> ExperimentResult) by the aggregated ones; returns the single runs' findings
    as JSON (name -> list), kept in the metrics as ``findings_single_run``."""
    single = {}
    for name, fs in mc.findings.items():
        if name in results:
            single[name] = results[name].findings_json()
            results[name].findings = list(fs)
    return single
