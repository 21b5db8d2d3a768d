"""The checks a physicist would make on a command's numbers before trusting its results.

Two kinds, with one rule each:

- **Scales that cannot be computed** are user errors (:class:`FlexarmError`): a link whose
  frequency scale ω_c² = EI/(ρA ℓ⁴) [1/s²], mass ρA ℓ [kg] or inertia ρA ℓ³ [kg m²] lies
  outside ``REPRESENTABLE`` = 1e-150 .. 1e150 (their squares, the ω² and Gram entries of
  the model, must stay finite doubles), or whose hub/payload-to-link mass ratios exceed
  1e150.
- **Results outside a model's range** are warnings (:func:`flexarm.commands._common.warn`):
  a link whose fundamental bending frequency (clamped-free estimate
  f₁ = 1.875²/(2π) ω_c) lies outside ``FREQUENCY_RANGE_HZ`` = 1 mHz .. 100 kHz (no flexible
  arm: check the units); a deflection |w(x)| of a link from its rigid chord beyond
  ``SMALL_DEFLECTION`` = 10 % of its length (the assumed-modes model is linear in the
  deflection: lecture seed, "assumed modes", small deformations); a torque command beyond
  the motor's ``torque_limit`` (a torque actuator applies it unsaturated); a servo command
  that saturates the amplifier (Kv |u − θ̇| > τ_max); an input frequency above the Nyquist
  frequency 1/(2 dt) of the held samples (it aliases); an event after the simulated time.
"""

from __future__ import annotations

import math

import numpy as np

from flexarm.commands._common import warn
from flexarm.errors import FlexarmError

REPRESENTABLE = (1e-150, 1e150)
FREQUENCY_RANGE_HZ = (1e-3, 1e5)
SMALL_DEFLECTION = 0.10
#: Clamped-free fundamental: (β₁ℓ)² / (2π) with β₁ℓ = 1.8751 (lecture seed, clamped link).
_CLAMPED_F1 = 1.8751040687**2 / (2 * math.pi)


def _in_range(v: float) -> bool:
    lo, hi = REPRESENTABLE
    return math.isfinite(v) and lo <= v <= hi


def link_scales(where: str, length: float, rho: float, EI: float, masses=(), inertias=(),
                frequency: bool = True) -> float:
    """Check one link's scales (module rule); returns the clamped-free estimate f₁ [Hz].

    ``masses`` [kg] and ``inertias`` [kg m²] (hub, payload) are compared with the link's
    own mass ρℓ and inertia ρℓ³; ``frequency``: warn for f₁ outside the range (False for
    a link modelled rigid)."""
    length, rho, EI = np.float64(length), np.float64(rho), np.float64(EI)
    with np.errstate(all="ignore"):
        m = float(rho * length)
        J = float(rho * length**3)
        w2 = float(EI / (rho * length**4))
    for name, v, unit in (("mass ρℓ", m, "kg"), ("inertia ρℓ³", J, "kg m²"),
                          ("frequency scale EI/(ρℓ⁴)", w2, "1/s²")):
        if not _in_range(v):
            raise FlexarmError(f"{where}: {name} = {v:.3g} {unit} is outside "
                               f"{REPRESENTABLE[0]:g}..{REPRESENTABLE[1]:g}: these numbers "
                               "cannot describe a physical link in double precision "
                               "(check the units: m, kg/m, N m²)")
    for v in masses:
        if v > m * REPRESENTABLE[1]:
            raise FlexarmError(f"{where}: a mass of {v:g} kg is more than 1e150 times the "
                               f"link's {m:.3g} kg")
    for v in inertias:
        if v > J * REPRESENTABLE[1]:
            raise FlexarmError(f"{where}: an inertia of {v:g} kg m² is more than 1e150 times "
                               f"the link's {J:.3g} kg m²")
    f1 = _CLAMPED_F1 * math.sqrt(w2)
    lo, hi = FREQUENCY_RANGE_HZ
    if frequency and not lo <= f1 <= hi:
        warn(f"{where}: its first bending frequency is about {f1:.3g} Hz (clamped-free "
             f"estimate), outside the {lo * 1e3:g} mHz - {hi / 1e3:g} kHz of flexible arms: "
             "check the units (m, kg, N m²)")
    return f1


def load_arm(robot, actuator: str | None = None):
    """The :class:`~flexarm.dynamics.ArmModel` of ``robot`` (preset or YAML file) after the
    scale rule of the module on its description (:func:`check_description`)."""
    from flexarm.dynamics import load_model
    from flexarm.robot.description import load_robot

    desc = load_robot(robot)
    check_description(desc)
    return load_model(desc, actuator)


def check_description(desc) -> None:
    """The scale rule of the module for every link of a robot description (errors), and
    its frequency warnings."""
    from flexarm.robot.description import section_properties

    for j, joint in enumerate(desc.joints):
        link = joint.link
        if link is None:
            continue
        sp = section_properties(link)
        flexible = [v for v, n in ((sp["EI_in"], link.modes.in_plane),
                                   (sp["EI_out"], link.modes.out_of_plane)) if n and v > 0]
        EI = min(flexible) if flexible else max(sp["EI_in"], sp["EI_out"])
        masses = [joint.hub.mass, link.payload.mass]
        inertias = [*joint.hub.inertia, *link.payload.inertia]
        link_scales(f"joints[{j}].link", link.length, sp["rhoA"], EI, masses, inertias,
                    frequency=bool(flexible))


def link_deflections(model, q: np.ndarray, n_points: int = 11) -> list[tuple[float, int]]:
    """Per link: (largest |w(x)| / ℓ over the samples and abscissae, sample index), with
    w = (w_y, w_z) the deflection of the centre line from the link's rigid chord,
    w_y(x) = Σ φ_a^in(x) δ_a^in (:mod:`flexarm.dynamics.centreline`). ``q`` (K, nq)
    public order."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    out = []
    for info in model.built.links:
        xs = np.linspace(0.0, info.length, n_points)
        w2 = np.zeros((q.shape[0], n_points))
        for modes, idx in ((info.modes_in, info.public_in), (info.modes_out, info.public_out)):
            if modes is not None and len(idx):
                w2 += (q[:, np.asarray(idx)] @ modes.phi(xs, 0)) ** 2
        per_sample = np.sqrt(w2.max(axis=1)) / info.length
        k = int(np.argmax(per_sample)) if per_sample.size else 0
        out.append((float(per_sample[k]) if per_sample.size else 0.0, k))
    return out


def check_deflection(model, q: np.ndarray, t: np.ndarray | None = None,
                     what: str = "") -> None:
    """Warn for every link whose deflection exceeds ``SMALL_DEFLECTION`` of its length."""
    for i, (ratio, k) in enumerate(link_deflections(model, q)):
        if not ratio > SMALL_DEFLECTION:
            continue
        length = model.built.links[i].length
        when = f" at t = {t[k]:.4g} s" if t is not None and len(t) > k else ""
        when += f" in {what}" if what else ""
        warn(f"link {i + 1} deflects up to {ratio * length:.3g} m ({100 * ratio:.3g} % of its "
             f"{length:g} m){when}: beyond the small-deflection range of the "
             f"assumed-modes model ({100 * SMALL_DEFLECTION:g} %), the motion is not physical")


def check_inputs(model, log) -> None:
    """Warn when the inputs of a simulation log exceed the description's actuator limits:
    torques beyond ``torque_limit``, servo commands that saturate the amplifier."""
    N = model.n_joints
    u = np.asarray(log.u, dtype=float)
    if u.size == 0:
        return
    tmax = np.asarray(model.data.tau_max, dtype=float)
    if model.actuator != "servo":
        peak = np.max(np.abs(u), axis=0)
        for j in range(N):
            if peak[j] > tmax[j]:
                warn(f"joint {j + 1}: commanded torque up to {peak[j]:.4g} N m, beyond its "
                     f"motor's torque_limit {tmax[j]:.4g} N m (the torque actuator applies "
                     "it unsaturated)")
        return
    Kv = np.asarray(model.data.Kv, dtype=float)
    qd = np.asarray(log.qd, dtype=float)[:, :N]
    demand = Kv[None, :] * np.abs(u - qd)
    peak = demand.max(axis=0)
    for j in range(N):
        if peak[j] > tmax[j]:
            warn(f"joint {j + 1}: the velocity command saturates the servo amplifier "
                 f"(Kv |u - dθ/dt| up to {peak[j]:.4g} N m, torque_limit {tmax[j]:.4g} N m): "
                 "the joint moves at its torque limit, not as commanded")


def alias_frequency(f: float, dt: float) -> float:
    """The frequency [Hz] samples held every ``dt`` [s] show for a sine of ``f`` [Hz]."""
    fs = 1.0 / dt
    return abs(f - round(f / fs) * fs)


def check_sine(text: str, f: float, dt: float) -> None:
    """Warn when ``f`` [Hz] is at or above the Nyquist frequency of ``dt``."""
    nyq = 0.5 / dt
    if f >= nyq:
        warn(f"--sine {text}: {f:g} Hz is at or above the Nyquist frequency {nyq:g} Hz of "
             f"--dt {dt:g} s: the held samples show it as {alias_frequency(f, dt):.4g} Hz")
