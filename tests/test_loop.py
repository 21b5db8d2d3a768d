"""Sampled-data loop (ZOH, delay, logging) on small plants written here."""

import numpy as np
import pytest
from scipy.linalg import expm

from flexarm.control import ControllerBase, JointPController
from flexarm.errors import FlexarmError
from flexarm.sim.loop import LoopLog, run_loop
from flexarm.sim.plant import Plant
from flexarm.sim.sensors import Encoder, MotionCapture, StrainGauge


class IntegratorPlant:
    """theta_dot = u (ideal velocity servo), n joints."""

    def __init__(self, n=1):
        self.n_inputs = n
        self.t = 0.0
        self.x = np.zeros(n)

    def reset(self, x0=None, t0=0.0):
        self.x = np.zeros(self.n_inputs) if x0 is None else np.array(x0, float)
        self.t = t0

    def advance(self, u, dt):
        self.x = self.x + np.asarray(u) * dt
        self.t += dt

    def outputs(self):
        return {"q": self.x.copy(), "qd": np.zeros_like(self.x), "x": self.x.copy(),
                "tip": np.r_[self.x[:1], 0.0, 0.0], "strain": np.zeros((1, 3))}


class FlexLinkPlant:
    """Velocity-servo joint (time constant tau_s) carrying one flexible mode, exact ZOH.

    theta_dd = (u - theta_d) / tau_s ; delta_dd + 2 zeta w delta_d + w^2 delta = -gamma theta_dd
    strain = kappa * delta ; tip = rigid link of length l plus phiL * delta sideways.
    """

    def __init__(self, f=3.0, zeta=0.01, gamma=1.0, tau_s=0.01, kappa=1e-4, l=0.5, phiL=1.0):
        w = 2 * np.pi * f
        self.n_inputs = 1
        self.t = 0.0
        self.A = np.array([[0, 0, 1, 0], [0, 0, 0, 1], [0, 0, -1 / tau_s, 0],
                           [0, -w * w, gamma / tau_s, -2 * zeta * w]])
        self.B = np.array([0, 0, 1 / tau_s, -gamma / tau_s])
        self.kappa, self.l, self.phiL = kappa, l, phiL
        self._cache = {}
        self.reset()

    def reset(self, x0=None, t0=0.0):
        self.x = np.zeros(4) if x0 is None else np.array(x0, float)
        self.t = t0

    def advance(self, u, dt):
        key = round(dt, 12)
        if key not in self._cache:
            E = np.zeros((5, 5))
            E[:4, :4], E[:4, 4] = self.A * dt, self.B * dt
            F = expm(E)
            self._cache[key] = (F[:4, :4], F[:4, 4])
        Phi, Gam = self._cache[key]
        self.x = Phi @ self.x + Gam * float(np.asarray(u).reshape(-1)[0])
        self.t += dt

    def outputs(self):
        th, d = self.x[0], self.x[1]
        w = self.phiL * d
        tip = np.array([self.l * np.cos(th) - w * np.sin(th), self.l * np.sin(th) + w * np.cos(th),
                        0.0])
        return {"q": self.x[:1].copy(), "qd": self.x[2:3].copy(), "delta": self.x[1:2].copy(),
                "tip": tip, "strain": np.array([[self.kappa * d, 0.0, 0.0]]), "x": self.x.copy()}


class Recorder(ControllerBase):
    def __init__(self, u):
        self.u = np.atleast_1d(u).astype(float)
        self.seen = []

    def reset(self):
        self.seen = []

    def step(self, t, y):
        self.seen.append((t, dict(y)))
        return self.u


def test_plants_satisfy_protocol():
    assert isinstance(IntegratorPlant(), Plant)
    assert isinstance(FlexLinkPlant(), Plant)


def test_zoh_p_control_matches_difference_equation():
    kp, T, r = 3.0, 0.01, 0.5
    log = run_loop(IntegratorPlant(), JointPController([r], kp=kp, sensor="exact"), 1.0,
                   sensors=[Encoder(name="exact", pulses_per_rev=10**9)], period=T)
    th = 0.0
    for k in range(len(log.t)):
        assert log.q[k, 0] == pytest.approx(th, abs=1e-8)
        th = th + T * kp * (r - th)
    assert log.t[1] - log.t[0] == pytest.approx(T) and len(log.t) == 100
    assert isinstance(log, LoopLog) and log.fs == pytest.approx(100.0)


@pytest.mark.parametrize("delay", [0.01, 0.004, 0.016])
def test_computation_delay(delay):
    kp, T, r = 3.0, 0.01, 1.0
    log = run_loop(IntegratorPlant(), JointPController([r], kp=kp, sensor="exact"), 0.5,
                   sensors=[Encoder(name="exact", pulses_per_rev=10**9)], period=T, delay=delay)
    m, frac = int(np.floor(delay / T + 1e-9)), (delay / T) % 1.0
    u = log.commands[:, 0]
    th = 0.0
    for k in range(len(log.t) - 1):
        u_prev = u[k - m - 1] if k - m - 1 >= 0 else 0.0
        u_now = u[k - m] if k - m >= 0 else 0.0
        th = th + (frac * u_prev + (1 - frac) * u_now) * T
        assert log.q[k + 1, 0] == pytest.approx(th, abs=1e-8)
    assert log.applied[0, 0] == 0.0


def test_zero_order_hold_on_flexible_link_is_exact():
    p = FlexLinkPlant()
    log = run_loop(p, Recorder(0.2), 0.3, period=0.01)
    E = np.zeros((5, 5))
    E[:4, :4], E[:4, 4] = p.A * 0.3, p.B * 0.3
    x = expm(E)[:4, 4] * 0.2
    assert np.allclose(p.x, x, atol=1e-12)
    assert log.strain.shape == (30, 1, 3) and log.tip.shape == (30, 3)
    assert log.delta.shape == (30, 1)


def test_controller_sees_sensor_readings_and_time():
    rec = Recorder(0.0)
    run_loop(IntegratorPlant(), rec, 0.05, sensors=[Encoder(), MotionCapture(), StrainGauge(
        channels=[(0, 0)])], seed=3)
    t, y = rec.seen[2]
    assert t == pytest.approx(0.02)
    assert set(y) == {"t", "encoder", "mocap", "strain"}


def test_seeded_runs_repeat_and_differ_by_seed():
    def once(seed):
        return run_loop(FlexLinkPlant(), Recorder(0.1), 0.2, sensors=[MotionCapture()],
                        seed=seed).measurements["mocap"]
    assert np.array_equal(once(4), once(4))
    assert not np.array_equal(once(4), once(5))


def test_log_after_and_errors():
    log = run_loop(IntegratorPlant(), Recorder(1.0), 1.0)
    tail = log.after(0.5)
    assert tail.t[0] == pytest.approx(0.5) and len(tail.t) == 50
    with pytest.raises(FlexarmError, match="commands"):
        run_loop(IntegratorPlant(), Recorder([1.0, 2.0]), 0.1)
    with pytest.raises(FlexarmError, match="period"):
        run_loop(IntegratorPlant(), Recorder(1.0), 0.1, period=0)
    with pytest.raises(FlexarmError, match="sensor"):
        run_loop(IntegratorPlant(), JointPController([0.0]), 0.1)
    with pytest.raises(FlexarmError, match="unique"):
        run_loop(IntegratorPlant(), Recorder(1.0), 0.1, sensors=[Encoder(), Encoder()])


def test_to_simulation_log_round_trip(tmp_path):
    log = run_loop(FlexLinkPlant(), Recorder(0.1), 0.2)
    sl = log.to_simulation_log()
    assert sl.q.shape == (20, 2) and np.allclose(sl.theta[:, 0], log.q[:, 0])
    sl.save(tmp_path / "run.csv")
    assert (tmp_path / "run.csv").read_text().startswith("t,theta1,delta1")
