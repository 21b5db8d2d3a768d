"""Dask preload for the local cluster's worker processes (``dask_setup`` runs in each
worker's main thread as it starts).

The workers share the terminal's process group with the client, so Ctrl-C reaches them
too; they ignore it and the client, which catches it, cancels the points and closes the
cluster in order (the finished points are kept, the table written).
"""

from __future__ import annotations

import os
import signal


def dask_setup(worker) -> None:
    """Ignore SIGINT in this worker process; matplotlib without a display."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread: leave the default
        pass
