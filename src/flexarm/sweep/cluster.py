"""The Dask cluster a sweep runs on: a local cluster of processes, or one at an address.

Local: :class:`distributed.LocalCluster` with ``workers`` processes of one thread each
(default: the cores this process may use), BLAS and OpenMP pinned to one thread in the
workers (:data:`~flexarm.sweep.evaluate.THREAD_ENV`), the scheduler's HTTP endpoint on a
free port of 127.0.0.1 (not 8787, which another cluster may hold). Remote: a running
scheduler (``tcp://HOST:PORT``) whose workers can import flexarm (the same version) and
whose nanny sets the same thread variables (``dask worker`` does by default, config
``distributed.nanny.pre-spawn-environ``).
"""

from __future__ import annotations

import logging
import os
from contextlib import contextmanager

from flexarm.errors import FlexarmError
from flexarm.sweep.evaluate import THREAD_ENV

#: Dask settings of the local cluster's workers: no statistical profiler (it samples the
#: task thread every 10 ms, a cost the runs share on a small machine; the dashboard's
#: profile page stays empty).
LOCAL_WORKER_CONFIG = {"distributed.worker.profile.enabled": False}


def core_count() -> int:
    """Cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def probe(address: str, timeout: float) -> None:
    """Open and close one connection to ``address``; :class:`FlexarmError` if that fails.

    Done before creating the :class:`distributed.Client`, whose failed construction leaves
    an object that blocks for 20 s and prints a traceback when it is collected.
    """
    import asyncio
    from concurrent.futures import ThreadPoolExecutor

    from distributed.comm import connect

    async def once():
        comm = await connect(address, timeout=timeout)
        await comm.close()

    try:  # in a thread of its own: run_sweep may be called where an event loop runs
        with ThreadPoolExecutor(1) as pool:
            pool.submit(asyncio.run, once()).result()
    except (OSError, ValueError, TypeError, TimeoutError) as exc:
        raise FlexarmError(f"--scheduler {address}: cannot connect: {_first_line(exc)}") \
            from None


@contextmanager
def open_client(scheduler: str | None = None, workers: int | None = None,
                connect_timeout: float = 10.0):
    """Yield a :class:`distributed.Client`: to ``scheduler`` if given, else to a new local
    cluster of ``workers`` single-threaded processes, closed at the end.

    Raises :class:`FlexarmError` (one line) for a bad address, a scheduler that does not
    answer within ``connect_timeout`` [s], or one without workers.
    """
    from distributed import Client, LocalCluster

    if scheduler is not None:
        if workers is not None:
            raise FlexarmError("--workers sizes the local cluster; a running cluster "
                               "(--scheduler) has its own workers")
        probe(scheduler, connect_timeout)
        try:
            client = Client(scheduler, timeout=connect_timeout, set_as_default=False)
        except (OSError, ValueError, TypeError, TimeoutError) as exc:
            raise FlexarmError(f"--scheduler {scheduler}: cannot connect: "
                               f"{_first_line(exc)}") from None
        try:
            try:
                client.wait_for_workers(1, timeout=connect_timeout)
            except (TimeoutError, OSError) as exc:
                raise FlexarmError(f"--scheduler {scheduler}: no worker joined within "
                                   f"{connect_timeout:g} s ({_first_line(exc)})") from None
            yield client
        finally:
            client.close()
        return
    n = core_count() if workers is None else int(workers)
    if n < 1:
        raise FlexarmError(f"--workers must be >= 1, got {workers}")
    import dask

    with dask.config.set(LOCAL_WORKER_CONFIG):  # the nannies hand it to their workers
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR,
                               env=dict(THREAD_ENV, MPLBACKEND="Agg"),
                               preload=["flexarm.sweep.worker_setup"])
    try:
        client = Client(cluster, set_as_default=False)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()
