"""Figures of the order choice: the stabilisation diagram and the order scan."""

from __future__ import annotations

import numpy as np


def plot_order_scan(model, path, data=None):
    """PNG: left, the scan's held-out fit and AIC per order; right, the stabilisation
    diagram -- the poles' frequencies [Hz] of every scanned order (from the singular
    values' subspace at that order) -- with the chosen order marked."""
    from matplotlib.figure import Figure

    from flexarm.io import save_figure

    scan = [s for s in model.order_scan if s["fit_percent"] is not None]
    fig = Figure(figsize=(10, 3.8))
    a1, a2 = fig.subplots(1, 2)
    n = [s["order"] for s in scan]
    a1.plot(n, [s["fit_percent"] for s in scan], "o-", label="held-out fit [%]")
    a1.axvline(model.order, color="k", ls=":", lw=1)
    a1.set_xlabel("order")
    a1.set_ylabel("fit [%]")
    ax = a1.twinx()
    aic = [np.nan if s["aic"] is None else s["aic"] for s in scan]
    ax.plot(n, aic, "s--", color="C1", ms=3)
    ax.set_ylabel("AIC", color="C1")
    for s in scan:
        poles = s.get("poles")
        if not poles:
            continue
        z = np.array([complex(re, im) for re, im in poles])
        f = np.abs(np.angle(z)) / (2 * np.pi * model.dt)
        a2.plot(f, np.full(f.size, s["order"]), "x", color="C0", ms=4)
    a2.axhline(model.order, color="k", ls=":", lw=1)
    a2.set_xlabel("pole frequency [Hz]")
    a2.set_ylabel("order")
    a2.set_title("stabilisation diagram")
    fig.tight_layout()
    return save_figure(fig, path)
