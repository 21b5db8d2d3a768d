"""The lecture's statements about the zeros of a single link, computed.

On the lecture's numerical link (J0 = 0.002, l = 1, rho = 0.5, EI = 1, "A numerical
example"), for n = 1..10 modes:

- :func:`interlacing` — the zeros of P_c(s) lie on the imaginary axis and precede and
  alternate with the poles, also for other hubs and payloads ("Control-oriented remarks");
- :func:`centre_of_mass` — the output at the centre of mass has no finite zeros:
  P(s) = 1/(J s^2), a total pole-zero cancellation, unlike the tip;
- :func:`zero_free_point` — the zeros of P_x(s) as x moves along the link: is there a
  single x* where all of them vanish together at infinity (relative degree 2(n_e + 1)),
  and is the rest-to-rest design output the point x*_n, with x*_n -> x* ("Control-oriented
  remarks", "Rest-to-rest motion — remarks")?
"""

from __future__ import annotations

import control
import numpy as np
from scipy.optimize import minimize_scalar

from flexarm.experiments.result import ExperimentPart, Finding
from flexarm.inversion.flat import flat_output_coefficients
from flexarm.link import (
    LinkParameters,
    link_modes,
    transfer_function,
    transfer_zeros,
    zero_crossings,
)
from flexarm.link import interlacing as link_interlacing

SRC = "lecture seeds/002"
LINK = LinkParameters(length=1.0, rho=0.5, EI=1.0, J0=0.002)
N_MAX = 10
VARIANTS = (
    ("lecture link", {}),
    ("hub J0 x10", {"J0": 0.02}),
    ("hub J0 x100", {"J0": 0.2}),
    ("tip mass 0.1 kg", {"mp": 0.1}),
    ("tip mass and inertia", {"mp": 0.1, "Jp": 0.002}),
)


def interlacing(n_max: int = N_MAX) -> ExperimentPart:
    """P_c's zeros against its poles for n = 1..n_max on the lecture's link and variants."""
    rows = {}
    for name, upd in VARIANTS:
        p = LinkParameters(**{**LINK.__dict__, **upd})
        held = [link_interlacing(link_modes(p, n))[0] for n in range(1, n_max + 1)]
        rows[name] = held
    ok, z, w = link_interlacing(link_modes(LINK, 5))
    tip_ok = [link_interlacing(link_modes(LINK, n), "tip")[0] for n in range(1, n_max + 1)]
    metrics = {"n_modes": list(range(1, n_max + 1)), "clamped_interlaced": rows,
               "zeros_5_modes_rad_s": z, "poles_5_modes_rad_s": w,
               "tip_interlaced": tip_ok}
    parts = [all(v) for v in rows.values()]
    bad = [f"{k} (n = {[i + 1 for i, h in enumerate(v) if not h]})"
           for k, v in rows.items() if not all(v)]
    findings = [Finding.check(
        "in the pole-zero pattern of P_c(s), zeros always precede and alternate with poles "
        "on the imaginary axis",
        f"n = 1..{n_max} on {len(VARIANTS)} links ({', '.join(k for k, _ in VARIANTS)}): "
        f"interlaced in {sum(map(sum, rows.values()))} of {n_max * len(VARIANTS)} cases; "
        f"5 modes: zeros {', '.join(f'{v:.1f}' for v in z)} rad/s before poles "
        f"{', '.join(f'{v:.1f}' for v in w)}; the tip's zeros: not imaginary in "
        f"{n_max - sum(tip_ok)} of {n_max}",
        parts, f"{SRC}, 'Control-oriented remarks: single flexible link'",
        key="clamped_interlacing", reason="not interlaced: " + "; ".join(bad),
    )]
    return ExperimentPart("interlacing", metrics, findings, {"z": z, "w": w})


def centre_of_mass(n_max: int = N_MAX) -> ExperimentPart:
    """P from the torque to the centre-of-mass angle theta, n = 1..n_max: minimal
    realisation and its distance from 1/(J s^2)."""
    gain_err, order, cancel, tip_rhp = [], [], [], []
    for n in range(1, n_max + 1):
        m = link_modes(LINK, n)
        P = control.minreal(transfer_function(m, "com"), tol=1e-6, verbose=False)
        num, den = np.asarray(P.num[0][0], float), np.asarray(P.den[0][0], float)
        order.append(int(den.size - 1) - int(num.size - 1))
        gain_err.append(float(abs(num[-1] / den[0] * m.J - 1.0)) if num.size == 1 else np.inf)
        z = transfer_zeros(m, "com")
        cancel.append(float(np.max(np.abs(np.sort(np.abs(z)) - np.sort(np.repeat(m.omega, 2)))
                                / m.omega[-1])))
        tip_rhp.append(int(np.sum(transfer_zeros(m, "tip").real > 1e-6)))
    metrics = {"n_modes": list(range(1, n_max + 1)), "relative_degree_after_minreal": order,
               "gain_error_rel": gain_err, "zero_pole_distance_rel": cancel,
               "tip_rhp_zeros": tip_rhp}
    parts = [order[i] == 2 and gain_err[i] < 1e-9 for i in range(n_max)]
    findings = [Finding.check(
        "total pole-zero cancellation when pointing at the centre of mass: P(s) = 1/(J s^2), "
        "no finite zeros (unlike the tip)",
        f"n = 1..{n_max}: every zero on a pole (largest distance {max(cancel):.0e} of "
        f"omega_n), minimal realisation of relative degree 2 with gain 1/J (error "
        f"{max(gain_err):.0e}); the tip has {min(tip_rhp)}..{max(tip_rhp)} RHP zeros",
        parts, f"{SRC}, 'Control-oriented remarks: single flexible link'",
        key="centre_of_mass_no_zeros",
        reason="n with a zero left after cancellation: "
               + ", ".join(str(i + 1) for i, p in enumerate(parts) if not p),
    )]
    return ExperimentPart("centre_of_mass", metrics, findings)


def zero_locus(m, xs) -> np.ndarray:
    """Zeros of the undamped P_x(s) in ``u = s^2`` [rad^2/s^2] at each point of ``xs``,
    shape ``(len(xs), n)`` (NaN where a pair has escaped: the numerator's degree drops).

    ``N(u) = (1/J) prod_j (u + w_j^2) + u sum_i b_i(x) prod_{j != i} (u + w_j^2)``,
    ``b_i = phi_i'(0) phi_i(x)/x`` (lecture, "Transfer functions"), roots computed in
    ``u / w_n^2``: ``u < 0`` is a pair on the imaginary axis, ``u > 0`` a real pair
    (non-minimum phase), complex ``u`` a quadruplet.
    """
    n = m.n
    sc = m.omega[-1] ** 2
    om = (m.omega / m.omega[-1]) ** 2
    P = np.poly(-om)  # prod (v + w_j^2 / sc), descending powers of v = u / sc
    others = [np.poly(-np.delete(om, i)) for i in range(n)]
    xs = np.atleast_1d(np.asarray(xs, dtype=float))
    out = np.full((xs.size, n), np.nan, dtype=complex)
    B = m.dphi0[:, None] * m.phi(xs) / xs[None, :]
    for k in range(xs.size):
        b = B[:, k]
        num = P / m.J
        for i in range(n):
            num = num + np.r_[b[i] * others[i], 0.0]  # u * prod_{j != i}: one degree up
        num = num / np.max(np.abs(num))
        j = 0
        while j < num.size - 1 and abs(num[j]) < 1e-12:
            j += 1
        r = np.roots(num[j:]) * sc
        out[k, : r.size] = np.sort_complex(r)
    return out


def _point_fit(m, c) -> tuple[float, float]:
    """The point x whose weights phi_i(x)/x come closest to ``c`` (relative 2-norm) and
    that distance."""
    ell = m.params.length

    def dist(x):
        return float(np.linalg.norm(m.phi(x)[:, 0] / x - c) / np.linalg.norm(c))

    xs = np.linspace(0.01 * ell, ell, 400)
    x0 = xs[int(np.argmin([dist(x) for x in xs]))]
    r = minimize_scalar(dist, bounds=(max(0.01 * ell, x0 - ell / 400), min(ell, x0 + ell / 400)),
                        method="bounded", options={"xatol": 1e-12 * ell})
    return float(r.x), float(r.fun)


def zero_free_point(n_max: int = N_MAX, samples: int = 240) -> ExperimentPart:
    """Zeros of P_x(s) along the link for n = 1..n_max, the points where pairs escape to
    infinity, and the rest-to-rest design output against point outputs."""
    ell = LINK.length
    xs = np.linspace(0.02 * ell, ell, samples)
    crossings, fit_x, fit_res, c1, max_rd, loci, tip_real = [], [], [], [], [], {}, []
    for n in range(1, n_max + 1):
        m = link_modes(LINK, n)
        zc = zero_crossings(m)
        crossings.append(zc)
        # relative degree of P_x at each escape point: 2 (n + 1) minus the finite zeros
        rd = [2 * (n + 1) - 2 * int(np.sum(np.isfinite(u))) for u in zero_locus(m, zc)]
        max_rd.append(int(max(rd)) if rd else 2)
        c = flat_output_coefficients(m.omega, m.dphi0, m.J)
        x_fit, r_fit = _point_fit(m, c)
        fit_x.append(x_fit)
        fit_res.append(r_fit)
        c1.append(float(c[0]))
        loci[n] = zero_locus(m, xs)
        u_tip = zero_locus(m, [ell])[0]
        tip_real.append(int(np.sum((np.abs(u_tip.imag) <= 1e-9 * np.abs(u_tip))
                                   & (u_tip.real > 0))))
    single = [max_rd[n - 1] == 2 * (n + 1) for n in range(1, n_max + 1)]
    spread = [float(z[-1] - z[0]) for z in crossings]
    metrics = {
        "n_modes": list(range(1, n_max + 1)),
        "escape_points_m": [list(z) for z in crossings],
        "escape_spread_m": spread,
        "max_relative_degree_point_output": max_rd,
        "zero_free_point_m": [float(z[0]) if s else None for z, s in zip(crossings, single)],
        "design_output_c1": c1,
        "design_output_best_point_m": fit_x,
        "design_output_point_misfit_rel": fit_res,
        "tip_real_zero_pairs": tip_real,
    }
    n_single = sum(single)
    findings = [
        Finding.check(
            "for a special x* in (0, l), all zeros of P_x(s) vanish together at infinity: "
            "P_x* has the maximum relative degree 2(n_e + 1)",
            f"n = 1: x* = {crossings[0][0]:.4f} m (relative degree 4); n = 2..{n_max}: the n "
            f"pairs escape at n distinct points (n = {n_max}: {crossings[-1][0]:.2f} .. "
            f"{crossings[-1][-1]:.2f} m, spread {spread[-1]:.2f} m, growing with n), the "
            f"largest relative degree of a point output is {max(max_rd[1:])}",
            single, f"{SRC}, 'Control-oriented remarks: single flexible link'",
            key="zero_free_point",
            reason=f"a single zero-free point exists for {n_single} of {n_max} mode counts "
                   "(n = 1 only): the leading numerator coefficient of P_x vanishes at n "
                   "distinct points, and only one pair escapes at each",
        ),
        Finding.check(
            "the design output is a point: c_i = phi_i(x*_n)/x*_n for a given n_e, and "
            "lim x*_n = x* (misfit < 1 %)",
            f"closest point output: misfit {fit_res[0]:.0e} at n = 1 (x = {fit_x[0]:.4f} m), "
            f"{fit_res[1]:.0%} at n = 2, {fit_res[-1]:.0%} at n = {n_max} (x = "
            f"{fit_x[-1]:.3f} m); the design coefficients converge (c_1 = "
            f"{c1[-2]:.4f}, {c1[-1]:.4f} at n = {n_max - 1}, {n_max}) to weights that decay "
            f"with the mode index, which a point output (weights phi_i(x)/x of order one) "
            f"does not have",
            [r < 0.01 for r in fit_res], f"{SRC}, 'Rest-to-rest motion — remarks'",
            key="design_output_point",
            reason=f"the zero-free design output is a point on the beam only for n = 1; for "
                   f"n >= 2 the closest point output misses it by {min(fit_res[1:]):.0%} "
                   f"or more, and the misfit grows with n",
        ),
    ]
    tip_all_real = [tip_real[n - 1] == n for n in range(1, n_max + 1)]
    findings.append(Finding.check(
        "beyond x* (e.g. at the tip, x = l) all pairs of zeros reappear on the real axis "
        "(R+/R-)",
        f"real pairs of P_t's zeros for n = 1..{n_max}: {tip_real} (the rest in complex "
        f"quadruplets, also non-minimum phase)",
        tip_all_real, f"{SRC}, 'Control-oriented remarks: single flexible link'",
        key="tip_zeros_real",
        reason="n with complex quadruplets of tip zeros: "
               + ", ".join(str(n) for n, ok in zip(range(1, n_max + 1), tip_all_real)
                           if not ok),
    ))
    return ExperimentPart("zero_free_point", metrics, findings,
                          {"xs": xs, "loci": loci, "crossings": crossings, "fit_x": fit_x,
                           "fit_res": fit_res})
