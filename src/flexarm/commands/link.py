"""``flexarm link``: the modal table of one exact flexible link."""

from __future__ import annotations

import argparse

import numpy as np

from flexarm.commands._common import add_json, print_json, warn
from flexarm.errors import FlexarmError

#: Largest --modes: the modal table of 30 modes takes about 2 s; the zero analysis
#: (polynomials of degree 2N in s) runs out of double precision beyond.
MAX_MODES = 30


def add_parser(sub) -> None:
    p = sub.add_parser(
        "link",
        help="exact modes, frequencies and zeros of one flexible link",
        description="Exact Euler–Bernoulli link: roots β_i, ω_i², f_i, φ_i'(0), φ_i(ℓ) and the "
        "zero-free point x* (lecture seed, single flexible link). SI units. Scales that "
        "double precision cannot carry (ρℓ, ρℓ³ or EI/(ρℓ⁴) outside 1e-150..1e150) are "
        "errors; a first frequency outside 1 mHz..100 kHz is a warning (check the units).",
    )
    p.add_argument("--length", type=float, required=True,
                   help="link length ℓ [m]")
    p.add_argument("--rho", type=float, required=True,
                   help="mass per unit length ρ [kg/m]")
    p.add_argument("--EI", type=float, required=True,
                   help="bending stiffness EI [N m²]")
    p.add_argument("--J0", type=float, default=None, help="hub inertia [kg m²] (default 0)")
    p.add_argument("--mp", type=float, default=0.0, help="payload mass [kg] (default 0)")
    p.add_argument("--Jp", type=float, default=0.0, help="payload inertia [kg m²] (default 0)")
    p.add_argument("--clamped", action="store_true", help="clamped base (no hub; J0 → ∞)")
    p.add_argument("--modes", type=int, default=5,
                   help=f"number of modes N, 1..{MAX_MODES} (default 5)")
    p.add_argument("--damping", type=float, default=0.0, help="modal damping ζ (default 0)")
    p.add_argument(
        "--plot", metavar="DIR", default=None, help="write mode-shape, pole-zero, Bode PNGs"
    )
    add_json(p)
    p.set_defaults(func=run)


def compute(args: argparse.Namespace) -> dict:
    """The modal table as a JSON-able dict (the ``--json`` contract)."""
    from flexarm.commands._validity import link_scales
    from flexarm.errors import require_positive
    from flexarm.link import LinkParameters, link_modes, zero_crossings, zero_free_point

    if args.clamped and args.J0 is not None:
        raise FlexarmError("--J0 cannot be given with --clamped: a clamped base has no hub")
    if not 1 <= args.modes <= MAX_MODES:
        raise FlexarmError(f"--modes must be in 1..{MAX_MODES}, got {args.modes}")
    for flag in ("length", "rho", "EI"):
        require_positive(f"--{flag}", getattr(args, flag))
    for flag in ("J0", "mp", "Jp"):
        v = getattr(args, flag)
        if v is not None and not 0.0 <= v < float("inf"):
            raise FlexarmError(f"--{flag} must be non-negative and finite, got {v:g}")
    link_scales("link", args.length, args.rho, args.EI,
                masses=[args.mp], inertias=[args.J0 or 0.0, args.Jp])
    p = LinkParameters(
        length=args.length,
        rho=args.rho,
        EI=args.EI,
        J0=0.0 if args.J0 is None else args.J0,
        mp=args.mp,
        Jp=args.Jp,
        clamped=args.clamped,
        damping=args.damping,
    )
    with np.errstate(all="ignore"):
        m = link_modes(p, args.modes)
    table = np.column_stack([m.beta, m.omega, m.freq_hz, m.dphi0, m.phiL])
    if not np.all(np.isfinite(table)) or not np.all(m.omega > 0):
        raise FlexarmError("the modal table of these numbers is not finite in double "
                           "precision (check the units: m, kg/m, N m²)")
    modes = [
        {"beta": b, "omega": w, "freq_hz": f, "dphi0": d, "phiL": pl}
        for b, w, f, d, pl in zip(m.beta, m.omega, m.freq_hz, m.dphi0, m.phiL)
    ]
    result = {"modes": modes, "x_star": None, "zero_crossings": []}
    if not p.clamped:
        try:
            with np.errstate(over="raise", invalid="raise", divide="raise", under="ignore"):
                result["x_star"] = zero_free_point(m)
                result["zero_crossings"] = list(zero_crossings(m))
        except (FloatingPointError, ValueError):
            result["x_star"], result["zero_crossings"] = None, None
            warn(f"the zero analysis (x*, zero crossings) is not available for {args.modes} "
                 "modes at these scales: its numerator polynomials of degree 2N leave double "
                 "precision (try fewer --modes)")
    return result, m


def run(args: argparse.Namespace) -> int:
    if args.plot:
        from flexarm.io import check_output_dir

        check_output_dir(args.plot, "--plot")
    result, m = compute(args)
    if args.plot:
        from flexarm.link.plots import plot_all

        plot_all(m, args.plot)
    if args.json:
        print_json(result)
        return 0
    from rich.console import Console
    from rich.table import Table

    t = Table(
        title=f"Exact modes: ℓ={m.params.length} m, ρ={m.params.rho} kg/m, EI={m.params.EI} N m²"
    )
    for col in ("i", "β_i [1/m]", "ω_i² [rad²/s²]", "f_i [Hz]", "φ_i'(0)", "φ_i(ℓ)"):
        t.add_column(col, justify="right")
    for i, row in enumerate(result["modes"], 1):
        t.add_row(
            str(i),
            f"{row['beta']:.6f}",
            f"{row['omega'] ** 2:.3f}",
            f"{row['freq_hz']:.4f}",
            f"{row['dphi0']:.4f}",
            f"{row['phiL']:.4f}",
        )
    c = Console()
    c.print(t)
    if not m.params.clamped and result["zero_crossings"] is not None:
        xs = result["x_star"]
        where = f"none for {m.n} modes" if xs is None else f"{xs:.6f} m"
        c.print(f"x* (no finite zeros): {where}")
        c.print(
            "zero pairs escape to infinity at x = "
            + ", ".join(f"{x:.4f}" for x in result["zero_crossings"])
            + " m"
        )
    if args.plot:
        c.print(f"figures written to {args.plot}/")
    return 0
