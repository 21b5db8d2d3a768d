"""Regularised Coulomb joint friction τ_f = F_c tanh(θ̇ / v_s) (``motor.coulomb``,
``motor.coulomb_velocity``): energy balance, the analytic spin-down and breakaway of a rigid
joint, the model unchanged when it is off, and the schema's messages."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from scipy.integrate import quad

from flexarm.cli import main
from flexarm.dynamics import load_model
from flexarm.errors import FlexarmError
from flexarm.robot import load_robot, parse_robot
from flexarm.sim.errors import SimulationDiverged
from flexarm.sim.simulator import ArmSimulator

J_HUB = 0.2  # [kg m^2] the rigid one-joint arm's inertia


def _with_friction(preset: str, fc: float, vs: float = 1e-3, damping: float | None = None):
    d = load_robot(preset).model_dump()
    for j in d["joints"]:
        j["motor"]["coulomb"] = fc
        j["motor"]["coulomb_velocity"] = vs
        if damping is not None and j.get("link"):
            j["link"]["damping"] = damping
    return load_model(parse_robot(d))


def _one_joint(fc: float, vs: float = 1e-3):
    """A rigid joint (a hub of inertia J_HUB about the joint axis), no gravity torque."""
    return load_model(parse_robot({
        "name": "one-joint", "gravity": False, "actuator": "torque",
        "joints": [{"dh": {"alpha": 0.0}, "hub": {"inertia": [0.0, 0.0, J_HUB]},
                    "motor": {"coulomb": fc, "coulomb_velocity": vs}}]}))


def test_energy_decreases_by_the_friction_work():
    """planar-2link (vertical plane, torque joints) released from a bent pose at rest with
    no input: the total energy never rises and E(0) - E(t) = ∫ τ_f·θ̇ dt (trapezoid on the
    1 ms log) within 1e-4 of the energy dissipated (no structural damping, no viscous
    friction: Coulomb friction is the only loss)."""
    m = _with_friction("planar-2link", 0.3, vs=0.01, damping=0.0)
    sim = ArmSimulator(m)
    q0 = m.join(np.array([-1.0, 0.6]))
    sim.reset(np.r_[q0, np.zeros(m.nq)])
    dt = 1e-3
    log = sim.run(np.zeros((2000, 2)), dt)
    E = np.array([m.energy(q, qd)["total"] for q, qd in zip(log.q, log.qd)])
    w = log.qd[:, :2]
    power = np.array([m.joint_friction(wi) @ wi for wi in w])
    dissipated = np.concatenate([[0.0], np.cumsum(0.5 * dt * (power[1:] + power[:-1]))])
    loss = E[0] - E
    assert loss[-1] > 0.5  # [J] friction took a good part of the swing's energy
    assert np.all(np.diff(E) <= 1e-9 * abs(E[0]))
    assert np.max(np.abs(loss - dissipated)) <= 1e-4 * loss[-1]
    assert np.all(power >= 0.0)


@pytest.mark.parametrize("integrator", ["auto", "dopri5"])
def test_spin_down_at_constant_deceleration(integrator):
    """A joint spinning at w0 under Coulomb friction alone decelerates at F_c / J and stops
    at t_s = J w0 / F_c after turning J w0² / (2 F_c): the rate follows w0 - F_c t / J to
    1e-9 rad/s until 0.95 t_s, lies within 0.01 v_s of 0 from 1.05 t_s on, and the stopping
    angle is the analytic one to 1e-6 rad."""
    fc, vs, w0 = 0.5, 1e-3, 2.0
    m = _one_joint(fc, vs)
    sim = ArmSimulator(m, integrator=integrator)
    sim.reset(np.array([0.0, w0]))
    dt = 0.01
    log = sim.run(np.zeros((150, 1)), dt)
    t_s = J_HUB * w0 / fc
    t, w, th = log.t, log.qd[:, 0], log.q[:, 0]
    sliding = t <= 0.95 * t_s
    assert np.max(np.abs(w[sliding] - (w0 - fc / J_HUB * t[sliding]))) < 1e-9
    assert np.max(np.abs(w[t >= 1.05 * t_s])) < 0.01 * vs
    assert th[-1] == pytest.approx(J_HUB * w0**2 / (2 * fc), abs=1e-6)


def _breakaway_offset(tau: float, fc: float, vs: float) -> float:
    """lim (w(t) - a t), a = (τ - F_c)/J, from rest under J ẇ = τ - F_c tanh(w / v_s):
    ∫_0^∞ F_c (1 - tanh(w/v_s)) / (τ - F_c tanh(w/v_s)) dw (independent of J)."""
    val, _ = quad(lambda w: fc * (1 - math.tanh(w / vs)) / (tau - fc * math.tanh(w / vs)),
                  0.0, 60 * vs, limit=200)
    return val


def test_breakaway_below_and_above_the_coulomb_torque():
    """From rest, a torque below F_c leaves the joint creeping at the regularised law's
    v_s artanh(τ / F_c) (0.55 v_s at τ = F_c / 2: at rest to the law's resolution) to
    1e-3 v_s from 0.2 s and 1e-6 v_s at 1 s; a
    torque of 2 F_c accelerates it at (τ - F_c) / J, ahead of a t by the breakaway offset
    of the law (quadrature), to 0.5 % of v_s."""
    fc, vs = 0.5, 1e-3
    m = _one_joint(fc, vs)
    dt = 0.01
    sim = ArmSimulator(m)
    sim.reset(np.zeros(2))
    log = sim.run(np.full((100, 1), 0.5 * fc), dt)
    creep = vs * math.atanh(0.5)
    # Gauss damps the start transient (time constant J v_s / F_c = 0.4 ms) by |R| = 0.55 per
    # 10 ms step, not e^-25: A-stable, not L-stable
    assert np.max(np.abs(log.qd[20:, 0] - creep)) < 1e-3 * vs
    assert abs(log.qd[-1, 0] - creep) < 1e-6 * vs
    assert abs(log.q[-1, 0]) < 1.1 * creep * log.t[-1]

    sim.reset(np.zeros(2))
    tau = 2 * fc
    log = sim.run(np.full((100, 1), tau), dt)
    a = (tau - fc) / J_HUB
    late = log.t >= 0.1
    offset = _breakaway_offset(tau, fc, vs)
    assert np.max(np.abs(log.qd[late, 0] - a * log.t[late] - offset)) < 0.005 * vs


def test_off_is_bit_identical_whatever_the_smoothing_velocity():
    """coulomb = 0 switches the law off entirely: logs of the servo arm (Gauss, with its
    Newton matrix and history) and the torque arm (RK4 plan) do not depend on
    coulomb_velocity in a single bit, and the linearisation neither."""
    for preset, steps in (("gifu-3dof", 30), ("planar-2link", 30)):
        logs = []
        for vs in (1e-3, 0.37):
            m = _with_friction(preset, 0.0, vs)
            sim = ArmSimulator(m)
            sim.reset()
            N = m.n_joints
            U = 0.05 * np.sin(np.arange(steps)[:, None] * 0.3 + np.arange(N)[None, :])
            logs.append((sim.run(U, 0.01), m.linearize(m.description.home).A))
        (a, Aa), (b, Ab) = logs
        assert np.array_equal(a.q, b.q) and np.array_equal(a.qd, b.qd)
        assert np.array_equal(a.tip, b.tip)
        assert np.array_equal(Aa, Ab)


def test_linearisation_holds_the_rest_slope():
    """About rest the regularised law is the viscous F_c / v_s: the linearised one-joint arm
    has the single pole -F_c / (v_s J)."""
    fc, vs = 0.5, 1e-3
    m = _one_joint(fc, vs)
    lam = np.linalg.eigvals(m.linearize([0.0]).A)
    assert np.min(lam.real) == pytest.approx(-fc / (vs * J_HUB), rel=1e-12)


def test_stiff_friction_on_the_servo_arm_converges():
    """gifu-3dof with 3 N m on each joint (F_c / v_s = 3000 N m s/rad, 50x the servo's
    velocity gain) under sinusoidal joint rate commands of 0.3 rad/s, whose sign changes
    make the joints stick and slip again: the Gauss stepper converges (no failure) and its
    tip stays within 1e-5 m of the adaptive DOPRI5 reference (rtol 1e-10) for 1.5 s, over
    joint 3's stick at 0.7 s (a step accepted on an earlier step's contraction put 1.2 mm
    there)."""
    m = _with_friction("gifu-3dof", 3.0)
    t = np.arange(150) * 0.01
    U = 0.3 * np.stack([np.sin(np.pi * t), np.cos(np.pi * t), np.sin(1.4 * np.pi * t)], 1)
    runs = []
    for kw in ({}, {"integrator": "dopri5", "rtol": 1e-10, "atol": 1e-13}):
        sim = ArmSimulator(m, **kw)
        sim.reset()
        runs.append(sim.run(U, 0.01))
    g, ref = runs
    assert np.max(np.linalg.norm(g.tip - ref.tip, axis=1)) < 1e-5
    assert np.max(np.abs(ref.qd[:, 2])) > 0.1  # the joints do move (the servos beat F_c)


def test_too_stiff_friction_fails_loudly():
    """F_c / v_s = 1.5e7 N m s/rad (15 N m, v_s = 1 urad/s) on the servo arm: the run either
    ends with a finite state or raises the numerical failure naming the remedy
    (motor.coulomb_velocity); it does not hang (4096 sub-steps per sample at most)."""
    m = _with_friction("gifu-3dof", 15.0, 1e-6)
    t = np.arange(30) * 0.01
    U = 0.3 * np.sin(np.pi * t)[:, None] * np.ones(3)
    sim = ArmSimulator(m)
    sim.reset()
    try:
        log = sim.run(U, 0.01)
    except SimulationDiverged as exc:
        assert exc.kind == "numerical"
        assert "motor.coulomb_velocity" in str(exc) and "1.5e+07" in str(exc)
    else:
        assert np.all(np.isfinite(log.q))


@pytest.mark.parametrize("field,value", [("coulomb", -0.1), ("coulomb_velocity", 0.0)])
def test_schema_rejects_bad_friction(tmp_path, capsys, field, value):
    d = load_robot("planar-2link").model_dump()
    d["joints"][1]["motor"][field] = value
    with pytest.raises(FlexarmError) as exc:
        parse_robot(d, "bad.yaml")
    assert f"joints[1].motor.{field}" in str(exc.value)
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(d), encoding="utf-8")
    capsys.readouterr()
    assert main(["modes", "--robot", str(p)]) == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and f"joints[1].motor.{field}" in err[0]
