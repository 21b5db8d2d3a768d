"""Section 4 analyses against independent computations: band RMS, slow path error,
root-to-tip delay, steady-strain removal, the sampled DSFB loop, the adaptive law, the
gain-vs-speed bookkeeping, the tabulated steady strain and the torsion channel."""

import control
import numpy as np
import pytest

from flexarm.analysis.strain_feedback import (
    band_rms,
    circle_path_error,
    low_frequency_error,
    root_to_tip_delay,
    steady_strain_removal,
)
from flexarm.errors import FlexarmError
from flexarm.trajectory import CircleTrajectory

FS = 100.0


def test_band_rms_of_two_sinusoids_is_parseval():
    t = np.arange(0, 20, 1 / FS)
    a, b = 0.3, 0.05
    x = a * np.sin(2 * np.pi * 1.0 * t) + b * np.sin(2 * np.pi * 4.0 * t + 0.4)
    assert band_rms(x, FS, 0.0, 2.0) == pytest.approx(a / np.sqrt(2), rel=0.01)
    assert band_rms(x, FS, 3.0, 6.0) == pytest.approx(b / np.sqrt(2), rel=0.01)
    # the whole band: the signal's RMS (mean removed), by Parseval
    assert band_rms(x, FS, 0.0, FS / 2) == pytest.approx(np.std(x), rel=0.02)
    with pytest.raises(FlexarmError, match="band"):
        band_rms(x, FS, 2.0, 1.0)


def test_low_frequency_error_sees_the_slow_radial_error_only():
    c = CircleTrajectory()
    t = np.arange(0, 2 * c.period, 1 / FS)
    p = c.sample(t)[0]
    u = (p - c.centre) / c.radius
    slow, fast = 4e-3, 1e-3
    e = 2e-3 + slow * np.sin(2 * np.pi * 0.7 * t) + fast * np.sin(2 * np.pi * 3.0 * t)
    pts = p + e[:, None] * u
    err = circle_path_error(pts, c)
    np.testing.assert_allclose(err[:, 0], e, atol=1e-12)
    np.testing.assert_allclose(err[:, 1], 0.0, atol=1e-12)
    # the constant 2 mm and the 3 Hz part stay out; the 0.7 Hz part is the answer
    assert low_frequency_error(pts, c, FS) == pytest.approx(slow / np.sqrt(2), rel=0.03)


@pytest.mark.parametrize("lag", [2, 5])
def test_root_to_tip_delay_of_a_pure_delay_pair(lag):
    rng = np.random.default_rng(0)
    n = 4000
    from scipy import signal

    sos = signal.butter(2, [2.0, 4.0], "bandpass", fs=FS, output="sos")
    x = signal.sosfilt(sos, rng.standard_normal(n + lag))
    y = x[:-lag] + 0.05 * np.std(x) * rng.standard_normal(n)  # y(t) = x(t - lag T)
    d = root_to_tip_delay(x[lag:], y, FS, f0=3.0)
    assert d.delay_s == pytest.approx(lag / FS, abs=max(3 * d.delay_std_s, 1e-3))
    assert d.coherence > 0.95 and 2.0 <= d.frequency_hz <= 4.0
    # the tip ahead of the root: a negative delay
    assert root_to_tip_delay(y, x[lag:], FS, f0=3.0).delay_s == pytest.approx(-lag / FS,
                                                                              abs=2e-3)


def test_steady_strain_removal_fraction():
    q = np.zeros((50, 3))
    S = np.tile([2.0, -1.0], (50, 1)) + 0.01 * np.sin(np.arange(50))[:, None]
    out = steady_strain_removal(S, q, lambda qk: np.array([1.5, -1.0]),
                                {"a": 0, "b": 1})
    assert out["a"]["removed_fraction"] == pytest.approx(0.75, abs=0.01)
    assert out["b"]["removed_fraction"] == pytest.approx(1.0, abs=0.01)


# ----------------------------------------------------------------- the sampled DSFB loop
@pytest.fixture(scope="module")
def setup():
    from flexarm.experiments import circle_setup
    from flexarm.experiments.dsfb import DSFBConfig

    return circle_setup.setup(DSFBConfig(seed=0, quick=True))


@pytest.fixture(scope="module")
def loops(setup):
    from flexarm.analysis.circle_run import STRAIN_CHANNELS
    from flexarm.control.dsfb_stability import dsfb_loop
    from flexarm.experiments.gain_speed import circle_poses

    pol = setup.gauge_polarity[list(STRAIN_CHANNELS.values())]
    scale = float(setup.strain_range["volts_per_microstrain"]) * 2e6
    return [dsfb_loop(setup.model, th, scale, polarity=pol, period=setup.period)
            for th in circle_poses(setup, 4)]


def test_dsfb_loop_matches_python_control_feedback(loops):
    """The closed loop built by hand equals python-control's positive-feedback
    interconnection of G(z) with the gain matrix."""
    loop = loops[0]
    k = np.array([0.4, 0.7])
    cl = control.feedback(loop.transfer(), np.diag(k), sign=+1)
    ref = np.sort_complex(np.linalg.eigvals(cl.A))
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(loop.closed_loop(k))), ref,
                               atol=1e-9)


def test_stability_limit_brackets_the_unit_circle(setup, loops):
    from flexarm.experiments.gain_speed import dsfb_limit_on_circle

    lim = dsfb_limit_on_circle(setup, n_poses=4)
    assert 0.4 < lim.ks_limit < np.inf
    radii = [max(lp.radius(f * lim.ks_limit) for lp in loops) for f in (0.98, 1.02)]
    assert radii[0] < 1.0 < radii[1]


def test_adaptive_gain_box_is_stable_up_to_the_limit_and_not_beyond(setup, loops):
    from flexarm.control.dsfb_stability import gain_box_radius
    from flexarm.experiments.gain_speed import dsfb_limit_on_circle

    lim = dsfb_limit_on_circle(setup, n_poses=4).ks_limit
    assert gain_box_radius(loops, 0.0, min(2 * 0.4, lim / 2), n=3) < 1.0
    assert gain_box_radius(loops, 0.0, 1.05 * lim, n=3) > 1.0


def test_dsfb_margins_against_the_eigenvalues_and_a_direct_frequency_response(loops):
    """Per-channel margins at K_S = 0.4 on both joints: the gain margin puts the spectral
    radius at 1 (just below and above it), and the modulus and phase margins agree with
    L_i(z) = -k_i C_i (zI - A)^-1 B_i evaluated with numpy on the same frequencies."""
    from flexarm.control.dsfb_stability import dsfb_margins

    loop, k, n_freq = loops[0], np.array([0.4, 0.4]), 300
    margins = dsfb_margins(loop, k, n_freq=n_freq)
    w = 2 * np.pi * np.geomspace(0.01, 0.5 / loop.period * (1 - 1e-6), n_freq)
    z = np.exp(1j * w * loop.period)
    for i, m in enumerate(margins):
        others, e = k.copy(), np.eye(2)[i] * k[i]
        others[i] = 0.0
        assert 1.0 < m["gain_margin"] < np.inf
        assert (loop.radius(others + 0.99 * m["gain_margin"] * e) < 1.0
                < loop.radius(others + 1.01 * m["gain_margin"] * e))
        A, B, C = loop.closed_loop(others), loop.Bk[:, i], loop.Cs[i]
        eye = np.eye(A.shape[0])
        L = np.array([-k[i] * C @ np.linalg.solve(zk * eye - A, B) for zk in z])
        assert m["modulus_margin"] == pytest.approx(np.min(np.abs(1 + L)), rel=1e-6)
        cross = np.flatnonzero(np.diff(np.sign(np.abs(L) - 1.0)) != 0)
        pm = (np.min(180.0 - np.abs(np.degrees(np.angle(L[cross])))) if cross.size
              else np.inf)
        assert m["phase_margin_deg"] == pytest.approx(pm, rel=1e-6)
    # a channel without feedback has nothing to lose
    assert dsfb_margins(loop, [0.4, 0.0], n_freq=50)[1]["gain_margin"] == np.inf


def test_adaptive_law_converges_to_the_scheduled_gain():
    """A 3 Hz strain of amplitude A on a steady offset: the gain settles at
    ks_max A / (A + a_ref) (the high-pass removes the offset)."""
    from flexarm.control import AdaptiveDSFBController

    ref = np.zeros(3)
    ctrl = AdaptiveDSFBController(ref, ks_max=0.8, amplitude_ref=0.002, joints=(1, 2),
                                  channels=(0, 3))
    A = np.array([0.004, 0.001])
    for k in range(600):
        t = k * 0.01
        s = np.zeros(6)
        s[[0, 3]] = 0.05 + A * np.sin(2 * np.pi * 3 * t)
        u = ctrl.step(t, {"encoder": np.zeros(3), "strain": s})
    np.testing.assert_allclose(ctrl.gain, 0.8 * A / (A + 0.002), rtol=0.06)
    np.testing.assert_allclose(u[[1, 2]], ctrl.gain * s[[0, 3]], rtol=1e-12)
    assert np.all(np.asarray(ctrl.gains) < 0.8)
    ctrl.reset()
    assert ctrl.gains == [] and np.all(ctrl.gain == 0.0)


# ----------------------------------------------------------------- gain vs speed bookkeeping
def _rows():
    peaks = {0.6: [5.0, 2.0, 1.0, 1.05], 1.25: [6.0, 3.0, 2.0, 1.0]}
    return [{"speed_rad_s": w, "ks": k, "peak_3hz_m": p, "rms_error_m": 10 - k}
            for w, ps in peaks.items() for k, p in zip((0.0, 0.1, 0.3, 1.0), ps)]


def test_best_gains_and_common_gain_regret():
    from flexarm.experiments.gain_speed import best_gains, common_gain_regret, gain_grid

    best = best_gains(_rows() + [{"speed_rad_s": 0.6, "ks": 2.0, "error": "boom"}])
    assert [b["best_ks_peak"] for b in best] == [0.3, 1.0]
    assert [b["best_ks_rms"] for b in best] == [1.0, 1.0]
    # k = 1.0: 0.6 rad/s costs 5 %, 1.25 rad/s 0 % -> the common gain, regret 0.05
    reg = common_gain_regret(_rows())
    assert reg["common_ks"] == 1.0 and reg["regret"] == pytest.approx(0.05)
    g = gain_grid(4.0, 5)
    assert g[0] == 0.0 and g[-1] == pytest.approx(3.2) and np.all(np.diff(g) > 0)
    np.testing.assert_allclose(g[2] / g[1], g[3] / g[2])


def test_circle_at_speed_traces_the_same_circle_at_the_new_rate(setup):
    """A sweep point's set-up: the paper's circle (centre, radius, plane, start) traced at
    the point's angular rate, the joint reference its rigid IK after the same hold, and
    the run ``window`` seconds after the hold."""
    from flexarm.experiments.gain_speed import circle_at_speed

    s = circle_at_speed(setup, 2.5, window=1.5)
    c0, c = setup.circle, s.circle
    assert c.omega == 2.5 != c0.omega
    np.testing.assert_allclose(c.centre, c0.centre)
    assert c.radius == c0.radius and c.phase0 == c0.phase0 and c.ramp_time == c0.ramp_time
    assert s.duration == pytest.approx(setup.settle + 1.5)
    for t in (0.0, 0.7, 1.4):
        np.testing.assert_allclose(s.reference.sample(setup.settle + t)[0],
                                   s.ik(c.sample(np.array([t]))[0][0]), atol=1e-9)
    # the angle about the centre advances at the new rate (after any ramp-in)
    t = c.ramp_time + np.array([0.2, 0.3])
    d = c.sample(t)[0] - c.centre
    ang = np.arctan2(d @ c.e2, d @ c.e1)
    assert np.angle(np.exp(1j * (ang[1] - ang[0]))) == pytest.approx(2.5 * 0.1, rel=1e-9)


def test_tabulated_steady_strain_matches_the_statics(setup):
    from flexarm.experiments.dsfb import steady_strain_model
    from flexarm.experiments.gain_speed import circle_poses, steady_strain_table
    from flexarm.sim.rig import strain_gauge

    exact = steady_strain_model(setup.model, strain_gauge(setup.sensors(0)))
    table = steady_strain_table(setup)
    rng = np.random.default_rng(3)
    for th in circle_poses(setup, 5):
        q = th + rng.normal(0.0, 0.03, 3)
        e = exact(q)
        assert np.max(np.abs(table(q) - e)) <= 1e-4 * np.max(np.abs(e))


# ----------------------------------------------------------------- the torsion channel
def test_torsion_channel_is_logged_and_feeds_a_controller(setup):
    """The root torsion channels of the loop log are the gauge model (indicated strain =
    shear strain, same amplifier scale as bending) of the plant's torsional strain, above
    the noise on the circle; a DSFB controller can feed a torsion channel back."""
    from flexarm.control import DSFBController, JointPController
    from flexarm.sim.rig import strain_gauge
    from flexarm.sim.sensors import TORSION

    short = setup.with_reference(setup.reference, setup.settle + 2.0)
    sens = short.sensors(0)
    gauge = strain_gauge(sens)
    log = short.run(JointPController(short.reference), sens)
    c = gauge.channel_index(0, TORSION)
    meas = log.measurements["strain"][:, c]
    model = gauge.polarity[c] * gauge.volts_per_microstrain * 1e6 * log.strain[:, 0, TORSION]
    resid = meas - model
    assert np.std(resid) == pytest.approx(gauge.noise_std, rel=0.15)
    assert np.std(model) > gauge.noise_std
    ctrl = DSFBController(np.zeros(3), ks=0.5, joints=(0,), channels=(c,))
    s = np.zeros(6)
    s[c] = 0.2
    u = ctrl.step(0.0, {"encoder": np.zeros(3), "strain": s})
    assert u[0] == pytest.approx(0.1) and u[1] == 0.0
