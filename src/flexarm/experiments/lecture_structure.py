"""The lecture's structural property of the multi-link model, computed along random
trajectories of every preset ("Dynamic model of planar robots with multiple flexible links
— model properties": with the centrifugal and Coriolis terms factorised by the Christoffel
symbols of M, ``c = S(q, q̇) q̇`` and ``M-dot - 2S`` is skew-symmetric, also blockwise, e.g.
``M-dot_δδ - 2 S_δδ``).

With ``S_ij = Σ_k Γ_ijk q̇_k``, ``Γ_ijk = ½(∂M_ij/∂q_k + ∂M_ik/∂q_j - ∂M_jk/∂q_i)``, the sum
``S + Sᵀ`` is ``M-dot`` term by term for any matrix function M(q): the skew-symmetry of
``M-dot - 2S`` (and of its blocks) is an identity, reported here to rounding. What a model
can get wrong is whether its own centrifugal and Coriolis forces ``c(q, q̇)`` (flexarm's
kernels) are ``S(q, q̇) q̇``, and so whether ``q̇ᵀ(M-dot - 2S) q̇ = q̇ᵀ M-dot q̇ - 2 q̇ᵀ c = 0``
(the passivity identity, with the model's c) holds. :func:`skew_symmetry` computes all of
them from ``M(q)`` alone (central differences) against the model's ``c``.
"""

from __future__ import annotations

import numpy as np

from flexarm.experiments.result import ExperimentPart, Finding

SRC = "lecture seeds/002"
FD_STEP = 1e-4
"""Step of the fourth-order central differences of ∂M/∂q [rad or modal unit] (and 10 times
it in time [s] for dM/dt): truncation O(h⁴) ~ 1e-16, rounding O(eps/h) ~ 2e-12 of M."""
FD_TOL = 1e-6
"""Margin of the finite-difference comparisons (relative to c, q̇ᵀ M-dot q̇ or M-dot, which
are smaller than M by the motion's rates: a rounding of 2e-12 of M stays below it while
they exceed 2e-6 of M)."""
ROUNDING_TOL = 1e-12
"""Margin of the identities (relative to max |M-dot|): rounding."""


def _derivative(f, h: float):
    """Fourth-order central difference of ``f`` at 0 with step ``h``:
    ``(-f(2h) + 8 f(h) - 8 f(-h) + f(-2h)) / (12 h)``."""
    return (-f(2 * h) + 8 * f(h) - 8 * f(-h) + f(-2 * h)) / (12 * h)


def mass_matrix_gradient(model, q, data=None, h: float = FD_STEP) -> np.ndarray:
    """``∂M/∂q_k`` by fourth-order central differences, shape ``(n, n, n)`` indexed
    ``[k, i, j]``."""
    n = q.size
    out = np.empty((n, n, n))
    for k in range(n):
        e = np.zeros(n)
        e[k] = 1.0
        out[k] = _derivative(lambda s, e=e: model.mass_matrix(q + s * e, data), h)
    return out


def christoffel_S(dM: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(S, M-dot)`` from ``dM[k, i, j] = ∂M_ij/∂q_k``: ``S_ij = Σ_k Γ_ijk q̇_k`` with the
    Christoffel symbols of the first kind (module docstring), ``M-dot = Σ_k ∂M/∂q_k q̇_k``."""
    mdot = np.einsum("kij,k->ij", dM, qd)
    b = np.einsum("jik,k->ij", dM, qd)  # Σ_k ∂M_ik/∂q_j q̇_k
    c = np.einsum("ijk,k->ij", dM, qd)  # Σ_k ∂M_jk/∂q_i q̇_k
    return 0.5 * (mdot + b - c), mdot


def random_trajectory(model, seed: int):
    """``(q(t), q̇(t))`` of a smooth random motion ``q0 + a sin(w t + p)``: joints of
    0.3-1.2 rad about a random pose in [-1.5, 1.5] rad, modal coordinates at 0.4-2 % of the
    stiffest-to-softest scale (small deformations), frequencies 0.5-3 rad/s."""
    rng = np.random.default_rng(seed)
    n, N = model.nq, model.n_joints
    kd = np.diag(model.stiffness)
    amp = np.r_[rng.uniform(0.3, 1.2, N),
                0.02 * rng.uniform(0.2, 1.0, n - N) / np.sqrt(kd / np.min(kd))]
    q0 = np.r_[rng.uniform(-1.5, 1.5, N), np.zeros(n - N)]
    w = rng.uniform(0.5, 3.0, n)
    p = rng.uniform(0.0, 2 * np.pi, n)
    return (lambda t: q0 + amp * np.sin(w * t + p)), (lambda t: amp * w * np.cos(w * t + p))


def structure_along(model, q_of, qd_of, times) -> dict[str, np.ndarray]:
    """At each time: the skew residual of ``M-dot - 2S`` (whole, and its worst block),
    the asymmetry of M, the model's ``c`` against ``S q̇``, the passivity identity with
    the model's ``c`` and ``M-dot`` against the time derivative of M along the motion; all
    relative (to max |M-dot|, max |M|, max |c|, |q̇ᵀ M-dot q̇|, max |M-dot|)."""
    data = model.create_data()
    N = model.n_joints
    rows = {k: [] for k in ("skew", "skew_blocks", "asymmetry", "coriolis", "passivity",
                            "mdot_time")}
    for t in times:
        q, qd = q_of(t), qd_of(t)
        M = model.mass_matrix(q, data)
        S, mdot = christoffel_S(mass_matrix_gradient(model, q, data), qd)
        Nm = mdot - 2 * S
        scale = np.max(np.abs(mdot))
        blocks = (np.max(np.abs(Nm[:N, :N] + Nm[:N, :N].T)),
                  np.max(np.abs(Nm[N:, N:] + Nm[N:, N:].T)),
                  np.max(np.abs(Nm[:N, N:] + Nm[N:, :N].T)))
        c = model.bias_forces(q, qd, data)
        mdot_t = _derivative(lambda s, t=t: model.mass_matrix(q_of(t + s), data),
                             10 * FD_STEP)
        rows["skew"].append(np.max(np.abs(Nm + Nm.T)) / scale)
        rows["skew_blocks"].append(max(blocks) / scale)
        rows["asymmetry"].append(np.max(np.abs(M - M.T)) / np.max(np.abs(M)))
        rows["coriolis"].append(np.max(np.abs(c - S @ qd)) / np.max(np.abs(c)))
        rows["passivity"].append(abs(qd @ mdot @ qd - 2 * qd @ c) / abs(qd @ mdot @ qd))
        rows["mdot_time"].append(np.max(np.abs(mdot_t - mdot)) / scale)
    return {k: np.asarray(v, float) for k, v in rows.items()}


def skew_symmetry(quick: bool, robots=None) -> ExperimentPart:
    """``M-dot - 2S`` along a random trajectory of each preset (module docstring); seed
    of each preset's trajectory: the sum of its name's character codes."""
    from flexarm.dynamics import load_model
    from flexarm.robot.description import PRESETS

    robots = PRESETS if robots is None else tuple(robots)
    times = np.linspace(0.0, 3.0, 4 if quick else 12)
    per, data = {}, {}
    for name in robots:
        model = load_model(name)
        q_of, qd_of = random_trajectory(model, seed=sum(map(ord, name)))
        rows = structure_along(model, q_of, qd_of, times)
        per[name] = {"nq": model.nq, **{f"{k}_max": float(np.max(v)) for k, v in rows.items()}}
        data[name] = rows
    worst = {k: max(p[f"{k}_max"] for p in per.values())
             for k in ("skew", "skew_blocks", "asymmetry", "coriolis", "passivity",
                       "mdot_time")}
    metrics = {"robots": list(robots), "samples_per_trajectory": int(times.size),
               "fd_step": FD_STEP, "fd_tolerance": FD_TOL, "per_robot": per, "worst": worst}
    parts = [per[r]["coriolis_max"] < FD_TOL and per[r]["passivity_max"] < FD_TOL
             and per[r]["mdot_time_max"] < FD_TOL and per[r]["skew_max"] < ROUNDING_TOL
             and per[r]["skew_blocks_max"] < ROUNDING_TOL for r in robots]
    findings = [Finding.check(
        "with c = S(q, q̇) q̇ from the Christoffel symbols of M, M-dot - 2S is "
        "skew-symmetric, also blockwise (e.g. M-dot_δδ - 2 S_δδ)",
        f"{len(robots)} presets ({', '.join(robots)}), {times.size} points of a random "
        f"motion each: the model's c equals S q̇ to {worst['coriolis']:.0e} (relative, S "
        f"from finite differences of M), q̇ᵀ M-dot q̇ - 2 q̇ᵀ c = 0 to "
        f"{worst['passivity']:.0e}, M-dot against dM/dt along the motion "
        f"{worst['mdot_time']:.0e}; M-dot - 2S and its blocks skew to {worst['skew']:.0e} / "
        f"{worst['skew_blocks']:.0e} (an identity for any M(q) once S is built this way)",
        parts, f"{SRC}, 'Dynamic model of planar robots with multiple flexible links — "
        "model properties'", key="mdot_minus_2s_skew",
        reason="presets where the model's c is not S q̇ (or the identity fails) to the "
               "finite-difference margin: "
               + ", ".join(r for r, p in zip(robots, parts) if not p),
    )]
    return ExperimentPart("skew_symmetry", metrics, findings, {"times": times, "rows": data})
