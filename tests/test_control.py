"""Controllers on small plants: P, DSFB (damping sign), inversion torque, regulator, shapers."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from flexarm.analysis import amplitude_spectrum, peak_amplitude
from flexarm.control import (
    Controller,
    DSFBController,
    JointPController,
    JointTrackingController,
    PDGravityRegulator,
    ShapedTrajectory,
    check_regulation_gains,
    convolve,
    desired_deflection,
    dsfb_polarity,
    gravity_gradient_bound,
    inversion_torque,
    residual_vibration,
    shaper_for_modes,
    zv_shaper,
    zvd_shaper,
)
from flexarm.errors import FlexarmError
from flexarm.sim.loop import run_loop
from flexarm.sim.sensors import Encoder, StateSensor, StrainGauge, Tachometer
from flexarm.trajectory import CycloidalTrajectory, PolynomialTrajectory

from .test_loop import FlexLinkPlant


class ToyModel:
    """One joint + one mode under gravity, constant inertia (implements the model API).

    M = [[J, b], [b, 1]], g = [G cos th + H d sin th... ] from U = G sin th + h d sin th."""

    n_joints, n_modes, nq = 1, 1, 2

    def __init__(self, J=1.0, b=0.3, G=4.0, h=2.0, k=100.0, d=0.5):
        self.J, self.b, self.G, self.h = J, b, G, h
        self.stiffness = np.array([[k]])
        self.damping = np.array([[d]])

    def join(self, theta, delta=None):
        return np.r_[np.asarray(theta, float).reshape(1), 0.0 if delta is None else delta]

    def mass_matrix(self, q):
        return np.array([[self.J, self.b], [self.b, 1.0]])

    def bias_forces(self, q, qd):
        return np.zeros(2)

    def gravity_forces(self, q):  # gradient of U = G sin th + h delta sin th
        th, d = q
        return np.array([self.G * np.cos(th) + self.h * d * np.cos(th), self.h * np.sin(th)])

    def static_deflection(self, theta):
        th = float(np.asarray(theta).reshape(-1)[0])
        return np.array([-self.h * np.sin(th) / self.stiffness[0, 0]])

    def forward_dynamics(self, q, qd, tau):
        f = np.r_[np.atleast_1d(tau), 0.0] - self.gravity_forces(q) - np.r_[
            0.0, self.stiffness[0, 0] * q[1] + self.damping[0, 0] * qd[1]]
        return np.linalg.solve(self.mass_matrix(q), f)

    def tip_position(self, q):
        th, d = q
        return np.array([np.cos(th) - d * np.sin(th), np.sin(th) + d * np.cos(th), 0.0])

    def root_strains(self, q):
        return np.array([[-1e-4 * q[1], 0.0, 0.0]])


class TorquePlant:
    """Integrates a model's forward dynamics with the torque held (RK45, tight tolerances)."""

    def __init__(self, model):
        self.model = model
        self.n_inputs = model.n_joints
        self.nq = model.nq
        self.reset()

    def reset(self, x0=None, t0=0.0):
        self.x = np.zeros(2 * self.nq) if x0 is None else np.array(x0, float)
        self.t = t0

    def advance(self, u, dt):
        nq = self.nq
        f = lambda t, x: np.r_[x[nq:], self.model.forward_dynamics(x[:nq], x[nq:], u)]
        self.x = solve_ivp(f, (0, dt), self.x, rtol=1e-10, atol=1e-12).y[:, -1]
        self.t += dt

    def outputs(self):
        n = self.model.n_joints
        return {"q": self.x[:n].copy(), "qd": self.x[self.nq:self.nq + n].copy(),
                "x": self.x.copy(), "delta": self.x[n:self.nq].copy(),
                "tip": self.model.tip_position(self.x[:self.nq]),
                "strain": self.model.root_strains(self.x[:self.nq])}


def test_controllers_follow_protocol():
    assert isinstance(JointPController([0.0]), Controller)
    assert isinstance(DSFBController([0, 0, 0]), Controller)


def test_p_control_command_and_feedforward():
    ref = PolynomialTrajectory([0.0, 0.0], [1.0, 2.0], T=2.0)
    c = JointPController(ref, kp=3.0)
    u = c.step(1.0, {"encoder": np.array([0.1, 0.2])})
    assert np.allclose(u, 3.0 * (np.array([0.5, 1.0]) - [0.1, 0.2]))
    cf = JointPController(ref, kp=3.0, feedforward=True)
    uf = cf.step(1.0, {"encoder": np.array([0.1, 0.2])})
    assert np.allclose(uf - u, ref.sample(1.0)[1])
    with pytest.raises(FlexarmError, match="encoder"):
        c.step(0.0, {"mocap": np.zeros(3)})
    with pytest.raises(FlexarmError, match="kp"):
        JointPController(ref, kp=[1, 2, 3])


def _strain_peak(ks, polarity=1.0):
    plant = FlexLinkPlant(f=3.0, zeta=0.01, gamma=1.0, kappa=3e-4)
    ref = lambda t: np.array([0.3 * t])  # ramp: a velocity step excites the mode
    gauge = StrainGauge(channels=[(0, 0)], noise_std=0.0, polarity=[polarity])
    ctrl = DSFBController(ref, kp=3.0, ks=ks, joints=(0,), channels=(0,))
    log = run_loop(plant, ctrl, 8.0, sensors=[Encoder(), gauge])
    s = log.measurements["strain"][:, 0]
    f, A = amplitude_spectrum(s, log.fs)
    return peak_amplitude(f, A, 3.0, 0.5)


def test_dsfb_adds_damping_with_right_polarity_only():
    p0 = _strain_peak(0.0)
    p1 = _strain_peak(0.4)
    pm = _strain_peak(0.4, polarity=-1.0)
    assert p1 < 0.5 * p0
    assert pm > p0


def test_dsfb_strain_model_compensation_and_channel_errors():
    ref = np.zeros(3)
    ctrl = DSFBController(ref, ks=0.4, strain_model=lambda q: np.full(6, 0.5))
    y = {"encoder": np.zeros(3), "strain": np.r_[1.0, 0, 0, 2.0, 0, 0]}
    assert np.allclose(ctrl.step(0, y), [0, 0.4 * 0.5, 0.4 * 1.5])
    plain = DSFBController(ref, ks=0.4)
    assert np.allclose(plain.step(0, y), [0, 0.4, 0.8])
    with pytest.raises(FlexarmError, match="channel"):
        DSFBController(ref, joints=(1, 2), channels=(0,))
    with pytest.raises(FlexarmError, match="out of range"):
        DSFBController(ref, joints=(3,), channels=(0,))


def test_dsfb_polarity_from_model():
    # ToyModel: strain = -1e-4 delta, and delta > 0 bends the tip towards +theta -> -1
    assert dsfb_polarity(ToyModel(), [0.3], joint=0, link=0) == -1.0


def test_inversion_torque_imposes_joint_acceleration():
    m = ToyModel()
    q, qd = np.array([0.4, 0.01]), np.array([0.2, -0.3])
    a = np.array([1.7])
    tau = inversion_torque(m, q, qd, a)
    assert np.allclose(m.forward_dynamics(q, qd, tau)[0], a)


def test_joint_tracking_controller_on_toy_model():
    m = ToyModel()
    ref = CycloidalTrajectory([0.0], [np.pi / 4], T=4.0)
    ctrl = JointTrackingController(m, ref, kp=4.0, kd=4.0)
    log = run_loop(TorquePlant(m), ctrl, 5.0, sensors=[StateSensor()], period=0.005,
                   x0=[0, m.static_deflection([0.0])[0], 0, 0])
    e = log.q[:, 0] - ref.sample(log.t)[0][:, 0]
    assert np.max(np.abs(np.degrees(e))) < 0.05


def test_pd_gravity_regulator_reaches_equilibrium_on_toy_model():
    m = ToyModel(d=2.0)
    th_d = np.array([0.8])
    d_d = desired_deflection(m, th_d)
    assert np.allclose(d_d, -np.linalg.solve(m.stiffness, [m.h * np.sin(0.8)]))
    assert np.allclose(desired_deflection(m, th_d, linear=True), d_d)
    reg = PDGravityRegulator(m, th_d, kp=20.0, kd=8.0)
    sensors = [Encoder(pulses_per_rev=10**7), Tachometer()]
    log = run_loop(TorquePlant(m), reg, 8.0, sensors=sensors, period=0.01)
    assert abs(log.q[-1, 0] - 0.8) < 1e-3 and abs(log.delta[-1, 0] - d_d[0]) < 1e-4
    reg2 = PDGravityRegulator(m, th_d, kp=20.0, kd=8.0, velocity_sensor=None)
    log2 = run_loop(TorquePlant(m), reg2, 8.0, sensors=[Encoder(pulses_per_rev=10**7)])
    assert abs(log2.q[-1, 0] - 0.8) < 1e-3


def test_gravity_bound_and_gain_check():
    m = ToyModel()
    b = gravity_gradient_bound(m, n_samples=100, seed=0)
    # ||dg/dq|| at delta = 0 is max over th of ||[[-G sin, h cos], [h cos, 0]]|| >= G
    assert m.G * 0.95 < b.alpha0 <= np.hypot(m.G, m.h) + 1e-6
    assert b.alpha >= b.alpha0 and b.delta_max > 0
    assert check_regulation_gains(m, 20.0, b.alpha)[0]
    ok, lam = check_regulation_gains(m, 1.0, b.alpha)
    assert not ok and lam == 1.0
    strict = gravity_gradient_bound(m, n_samples=100, seed=0, use_lambda_min=True)
    assert strict.delta_max >= b.delta_max


def test_zv_zvd_shapers():
    for f, z in [(3.0, 0.0), (3.0, 0.05), (7.0, 0.02)]:
        zv, zvd = zv_shaper(f, z), zvd_shaper(f, z)
        assert zv.amplitudes.sum() == pytest.approx(1) and zvd.amplitudes.sum() == pytest.approx(1)
        assert residual_vibration(zv, f, z) < 1e-12
        assert residual_vibration(zvd, f, z) < 1e-12
        # ZVD is more robust to a 10 % frequency error
        assert residual_vibration(zvd, 1.1 * f, z) < residual_vibration(zv, 1.1 * f, z)
    assert zv_shaper(2.0).times[-1] == pytest.approx(0.25)
    two = shaper_for_modes([3.0, 7.0], 0.01)
    assert residual_vibration(two, 3.0, 0.01) < 1e-12 and residual_vibration(two, 7.0, 0.01) < 1e-12
    assert len(convolve(zv_shaper(3.0), zv_shaper(3.0)).times) == 3
    with pytest.raises(FlexarmError, match="zeta"):
        zv_shaper(3.0, 1.0)


def test_shaped_reference_removes_residual_vibration_on_plant():
    def residual(ref):
        plant = FlexLinkPlant(f=3.0, zeta=0.005, gamma=1.0)
        log = run_loop(plant, JointPController(ref, kp=20.0), 4.0, sensors=[Encoder(
            pulses_per_rev=10**7)], period=0.002)
        return np.max(np.abs(log.delta[log.t > 2.0, 0]))
    step = PolynomialTrajectory([0.0], [0.5], T=0.2)
    shaped = ShapedTrajectory(step, zvd_shaper(3.0, 0.005))
    assert residual(shaped) < 0.2 * residual(step)
    p, v, a = shaped.sample(np.array([0.0, 10.0]))
    assert np.allclose(p[1], 0.5) and np.allclose(v, 0)


def test_nominal_feedforward_pd_and_state_feedback_on_toy_model():
    from flexarm.control import (
        FeedforwardPDController,
        NominalJointFeedforward,
        StateFeedbackController,
    )
    m = ToyModel(d=1.0)
    ref = CycloidalTrajectory([0.0], [np.pi / 4], T=3.0)
    ff = NominalJointFeedforward(m, ref, duration=4.0, dt=0.005)
    d0 = m.static_deflection([0.0])[0]
    x0 = [0.0, d0, 0.0, 0.0]
    ctrl = FeedforwardPDController(ref, ff, kp=30.0, kd=10.0)
    sensors = [Encoder(pulses_per_rev=10**8), Tachometer()]
    log = run_loop(TorquePlant(m), ctrl, 4.0, sensors=sensors, period=0.005, x0=x0)
    e = log.q[:, 0] - ref.sample(log.t)[0][:, 0]
    assert np.max(np.abs(np.degrees(e))) < 0.5
    # feedforward alone (zero gains would drift); check the nominal deflection matches the run
    assert np.max(np.abs(np.interp(log.t, ff.t, ff.delta[:, 0]) - log.delta[:, 0])) < 2e-3
    th_d = 0.5
    xd = np.array([th_d, m.static_deflection([th_d])[0], 0, 0])
    sf = StateFeedbackController([[25.0, 0.0, 10.0, 0.0]], xd,
                                 u_ff=m.gravity_forces(xd[:2])[:1])
    log2 = run_loop(TorquePlant(m), sf, 10.0, sensors=[StateSensor()], x0=x0)
    assert abs(log2.q[-1, 0] - th_d) < 1e-3
    with pytest.raises(FlexarmError, match="gain expects"):
        sf.step(0, {"state": np.zeros(3)})
