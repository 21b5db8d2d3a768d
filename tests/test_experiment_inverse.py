"""Experiment 3 (paper, section 5): identification + filtered inverse on the simulated arm.

One quick run per module (fixture), its findings and its metrics/JSON contract, the
command line, and unit tests of the private helpers (sampled references, interval means,
non-causal inversion, the off-line references reproducing a circle on a linear model).
"""

import json
from types import SimpleNamespace

import control
import numpy as np
import pytest
import scipy.signal

from flexarm.errors import FlexarmError
from flexarm.experiments import circle_setup, inverse, inverse_models
from flexarm.experiments.findings import PEAK_FLOOR_FACTOR
from flexarm.experiments.inverse import InverseConfig
from flexarm.experiments.inverse_data import excitation_references
from flexarm.ident import IdentifiedModel, refit_input_matrix
from flexarm.ident.excitation import shaped_multisine
from flexarm.inversion.design import build_inverse
from flexarm.inversion.filtered import interval_mean
from flexarm.lti import abcd, bounded_response, steady_state
from flexarm.trajectory import CircleTrajectory, SampledTrajectory
from flexarm.trajectory.cylindrical import ARC_RADIUS, from_frame, to_frame

CONTROLLER_KEYS = {"radius_error_m", "centre_deviation_m", "rms_error_m", "max_error_m",
                   "peak_3hz", "peak_7hz", "peak_joint_velocity_rad_s"}


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    out = tmp_path_factory.mktemp("inverse")
    return inverse.run(InverseConfig(seed=0, quick=True), out=out), out


def _finding(res, start):
    return [f for f in res.findings if f.claim.startswith(start)]


# ---------------------------------------------------------------- the experiment
def test_metric_keys_and_files(result):
    res, out = result
    m = res.metrics
    assert res.name == "inverse"
    assert m["order"] == 10 and m["method"] == "cva" and m["input_kind"] == "commanded"
    assert len(m["fit_percent"]) == 3 and len(m["poles"]) == 10
    assert isinstance(m["unstable_zeros"], int) and m["unstable_zeros"] >= 0
    assert m["sim_error_max_m"] >= 0
    assert set(m["controllers"]) == set(inverse.LABELS.values())
    for c in m["controllers"].values():
        assert set(c) == CONTROLLER_KEYS
        assert all(np.isfinite(v) and v >= 0 for v in c.values())
    saved = json.loads((out / "metrics.json").read_text())
    for label, c in m["controllers"].items():
        assert saved["controllers"][label] == pytest.approx(c)
    assert saved["fit_percent"] == pytest.approx(m["fit_percent"])
    for name in ("fig5_validation", "fig9_pole_zero", "fig10_bode", "fig12_filtered_bode",
                 "fig13_sim_error", "fig14_inverse_tip"):
        assert res.figure(name) == out / f"{name}.png"
        assert (out / f"{name}.png").read_bytes()[:4] == b"\x89PNG"


def test_identified_models_fit_validation_data(result):
    m = result[0].metrics
    for kind in inverse_models.MODELS:
        assert min(m["models"][kind]["fit_percent"]) >= 90.0
    assert all(f.match for f in _finding(result[0], "identified model"))


def test_inverse_and_model_reproduce_the_circle_within_5mm(result):
    m = result[0].metrics
    for kind in inverse.MODELS:
        assert m["models"][kind]["sim_error_max_m"] <= 5e-3
    assert m["sim_error_max_m"] == m["models"]["paper"]["sim_error_max_m"]
    # the paper's closest minimum-phase model lags the circle; the non-causal inverse does not
    other = m["models"]["paper"]["sim_error_other_nmp"]
    assert other["nmp"] == "mirror" and other["sim_error_max_m"] > 2 * m["sim_error_max_m"]
    assert all(f.match for f in _finding(result[0], "filtered inverse + identified"))


def test_inverse_halves_the_rms_error_of_ik_on_the_arm(result):
    c = result[0].metrics["controllers"]
    ik = c[inverse.LABELS["ik"]]["rms_error_m"]
    for kind in inverse.MODELS:
        assert c[inverse.LABELS[kind]]["rms_error_m"] <= 0.5 * ik
    # the deviation model does not have to absorb the curvature of the kinematics
    assert (c[inverse.LABELS["deviation"]]["rms_error_m"]
            < c[inverse.LABELS["paper"]]["rms_error_m"])


def test_three_hz_finding_is_the_metric_comparison(result):
    """Fig. 14b holds only when IK + P shows a 3 Hz tip peak (at least PEAK_FLOOR_FACTOR
    times the noise floor of its band) and the inverse's is below it; without a peak the
    finding is `not`, with the measured peak-to-floor ratio as its reason."""
    res = result[0]
    c = res.metrics["controllers"]
    ik = c[inverse.LABELS["ik"]]["peak_3hz"]
    floor = res.metrics["runs"]["ik"]["tip_noise_floor_max_m"]
    assert floor > 0 and ik > floor  # the band maximum lies above its median
    seen = ik >= PEAK_FLOOR_FACTOR * floor
    for kind in inverse.MODELS:
        (f,) = _finding(res, f"{inverse.LABELS[kind]} on the arm: 3 Hz")
        assert f.match == (seen and c[inverse.LABELS[kind]]["peak_3hz"] < ik)
        if not seen:
            assert f.verdict == "not"
            assert f"{ik / floor:.1f}x the noise floor" in f.reason


def test_inverse_poles_are_model_zeros(result):
    m = result[0].metrics
    for kind in inverse.MODELS:
        assert m["models"][kind]["inverse_poles_vs_model_zeros"] < 1e-3
        assert m["models"][kind]["inverse_zeros_vs_model_poles"] < 1e-3
    assert _finding(result[0], "the inverse's poles")[0].match


def test_command_line_json(tmp_path, capsys):
    from flexarm.cli import main

    assert main(["experiment", "inverse", "--quick", "--json", "--out", str(tmp_path)]) == 0
    m = json.loads(capsys.readouterr().out)
    assert m["experiment"] == "inverse" and m["order"] == 10
    assert set(m["controllers"]) == set(inverse.LABELS.values())
    assert (tmp_path / "inverse" / "metrics.json").exists()


def test_bad_options_are_user_errors():
    with pytest.raises(FlexarmError, match="input_kind"):
        inverse.run(InverseConfig(quick=True, input_kind="tacho"))
    with pytest.raises(FlexarmError, match="operating_point"):
        inverse.run(InverseConfig(quick=True, operating_point="centre"))
    with pytest.raises(FlexarmError, match="nmp"):
        InverseConfig(nmp="flip")
    with pytest.raises(FlexarmError, match="excitation"):
        InverseConfig(excitation="noise")
    s = SimpleNamespace(period=0.01, circle=CircleTrajectory())
    with pytest.raises(FlexarmError, match="excitation"):
        excitation_references(s, "noise")


# ---------------------------------------------------------------- helpers
def test_sampled_trajectory_interpolates_and_shifts():
    t = np.linspace(0, 1, 101)
    p = np.c_[2 * t, t**2]
    tr = SampledTrajectory(t, p, shift=0.05)
    q, v, a = tr.sample(np.array([0.25, 0.5]))
    assert q[:, 0] == pytest.approx([0.6, 1.1])
    assert v[:, 0] == pytest.approx([2.0, 2.0])
    assert v[:, 1] == pytest.approx([0.6, 1.1], abs=1e-9)
    assert a[1, 1] == pytest.approx(2.0, abs=1e-6)
    with pytest.raises(FlexarmError):
        SampledTrajectory(t[::-1], p)


def test_interval_mean_keeps_lines_and_averages_steps():
    x = np.linspace(0, 1, 201)
    assert interval_mean(3 * x + 1, 10)[20:-20] == pytest.approx((3 * x + 1)[20:-20])
    step = (np.arange(200) >= 100).astype(float)
    m = interval_mean(step, 10)
    assert m[100] == pytest.approx(0.55) and m[95] == pytest.approx(0.05)


def test_shaped_multisine_is_periodic_with_the_peak_amplitude():
    t, u = shaped_multisine(40.0, 0.01, [0.1, 0.2, 0.3], [1.0, 0.0, -1.0], 20.0, seed=3)
    assert u.shape == (4000, 3)
    assert np.abs(u - [1.0, 0.0, -1.0]).max(axis=0) == pytest.approx([0.1, 0.2, 0.3])
    assert u[:2000] == pytest.approx(u[2000:])


def test_bounded_response_of_an_unstable_system_is_the_periodic_solution():
    # H(s) = 1 / (s - a), a > 0: the bounded response to sin(w t) is the steady sinusoid
    a, w = 5.0, 2.0
    sys = control.ss([[a]], [[1.0]], [[1.0]], [[0.0]])
    t = np.linspace(0, 20, 20001)
    r = np.sin(w * t)[:, None]
    u = bounded_response(sys, t, r)[:, 0]
    h = 1.0 / (1j * w - a)
    exact = np.abs(h) * np.sin(w * t + np.angle(h))
    mid = (t > 3) & (t < 17)
    assert np.abs(u - exact)[mid].max() < 1e-4
    # without unstable poles it is the causal response from the steady state
    stable = control.ss([[-a]], [[1.0]], [[1.0]], [[0.0]])
    _, causal, _ = scipy.signal.lsim(abcd(stable)[:4], r, t, X0=steady_state(stable, r[0]))
    assert bounded_response(stable, t, r)[:, 0] == pytest.approx(causal, abs=1e-9)


def _linear_model(dt=0.01):
    """3x3 ZOH model M g(s), g = (1 - s/20) / ((s/5 + 1)(s/30 + 1)): an unstable zero."""
    g = control.tf([-1 / 20, 1], np.polymul([1 / 5, 1], [1 / 30, 1]))
    gs = control.ss(g)
    M = np.array([[1.0, 0.2, 0.0], [0.1, 0.8, 0.3], [0.0, -0.2, 1.2]])
    A = np.kron(np.eye(3), np.asarray(gs.A))
    B = np.kron(np.eye(3), np.asarray(gs.B))
    C = np.kron(M, np.asarray(gs.C))
    sd = control.c2d(control.ss(A, B, C, np.zeros((3, 3))), dt)
    n = A.shape[0]
    return IdentifiedModel(A=np.asarray(sd.A), B=np.asarray(sd.B), C=np.asarray(sd.C),
                           D=np.zeros((3, 3)), K=np.zeros((n, 3)), dt=dt,
                           singular_values=np.ones(n), method="cva", order=n,
                           u_offset=np.array([0.1, 0.2, 0.3]),
                           y_offset=np.array([0.0, 0.8, 0.5]))


@pytest.mark.parametrize("nmp, tol", [("stable", 1.5e-3), ("mirror", 0.05)])
def test_offline_references_reproduce_the_circle_on_a_linear_model(nmp, tol):
    model = _linear_model()
    s = SimpleNamespace(circle=CircleTrajectory(), settle=1.0, period=0.01,
                        duration=1.0 + CircleTrajectory().period)
    design = build_inverse(model, 50.0, nmp)
    assert design.n_unstable == 3 and design.nmp == nmp
    assert design.inverted is (design.continuous if nmp == "stable" else design.minimum_phase)
    ref = inverse_models.references(s, "paper", model, design.filtered)
    e = inverse_models.model_tracking(s, "paper", model, ref).e
    err = np.abs(e).max()
    assert err < tol
    if nmp == "mirror":  # the all-pass factors of the mirrored zeros lag the circle
        assert err > 5e-3


def test_refit_restores_the_input_matrix_of_a_linear_model():
    """With A, C exact, the simulation-error refit recovers B (and the DC gain) from a
    record, whatever the B it starts from."""
    from flexarm.ident import make_iodata

    model = _linear_model()
    rng = np.random.default_rng(0)
    u = rng.standard_normal((3000, 3))
    x = np.linalg.solve(np.eye(model.order) - model.A, model.B @ [0.0, 0.0, 0.0])
    y = np.empty((u.shape[0], 3))
    for k in range(u.shape[0]):
        y[k] = model.C @ x
        x = model.A @ x + model.B @ u[k]
    rec = make_iodata(u, y, dt=model.dt)
    from dataclasses import replace

    wrong = replace(model, B=1.3 * model.B + 0.01)
    fixed = refit_input_matrix(wrong, rec)
    assert fixed.B == pytest.approx(model.B, abs=1e-8)
    assert fixed.A is wrong.A and fixed.u_offset is wrong.u_offset


def test_circle_operating_point_is_the_mean_over_whole_revolutions(result):
    m = result[0].metrics
    dev = m["models"]["deviation"]
    # the rigid kinematics of the IK references average to the circle's mean in the
    # model's cylindrical frame (up to the loop samples within one revolution)
    c = CircleTrajectory()
    ring = to_frame(c.sample(np.linspace(0, c.period, 2001)[:-1])[0])
    assert dev["circle_u_offset"] == pytest.approx(ring.mean(axis=0), abs=1e-3)
    assert dev["input_names"] == ["p_arc", "p_rho", "p_z"]
    assert dev["output_names"] == ["arc", "rho", "z"]
    # the tip's mean on the circle differs from the excitation's by the rigid targets'
    # difference (the circle's mean reach exceeds the centre's by 7 mm) and the sag change
    dy = np.subtract(dev["circle_y_offset"], dev["y_offset"])
    du = np.subtract(dev["circle_u_offset"], dev["u_offset"])
    assert du[1] > 5e-3
    assert np.abs(dy - du).max() < 5e-3
    assert m["refit"] is True and m["operating_point"] == "circle"


def test_quantisation_check_reruns_the_circles_with_motor_shaft_encoders(result):
    """By default the encoders sit on the 50:1 motor shafts (the paper), so there is no
    rerun. With joint-side encoders (1.57 mrad counts) the check reruns the circles on the
    motor shafts (a 50x finer resolution); the count steps through the P loop excite the
    arm, so the noise-free tip's 3 Hz content is larger with the coarse encoder."""
    from flexarm.control import JointPController

    res, _ = result
    assert res.metrics["encoder_gear_ratio"] == [50.0, 50.0, 50.0]
    assert all("quantisation_free" not in r for r in res.metrics["runs"].values())
    assert "quantisation_note" not in res.metrics
    f = _finding(res, inverse.LABELS["paper"] + " on the arm: 3 Hz")[0]
    assert "motor shafts" not in f.ours
    s = circle_setup.setup(InverseConfig(quick=True, periods=1.0, encoder_gear_ratio=1.0))
    sens = s.sensors(seed_offset=0)
    coarse = s.metrics(s.run(JointPController(s.reference, kp=3.0), sens), sens)
    qf = inverse.quantisation_free_peaks(s, {"paper": s.reference, "deviation": s.reference},
                                         3.0)
    for v in qf.values():
        assert v["encoder_gear_ratio"] == [50.0, 50.0, 50.0]
        assert v["encoder_resolution_rad"] == pytest.approx([2 * np.pi / 4000 / 50] * 3)
    # the same reference and noise sequence give the same run
    assert qf["paper"]["tip_peak_3hz_m"] == qf["ik"]["tip_peak_3hz_m"]
    assert qf["ik"]["true_tip_peak_3hz_m"] < coarse.true_tip_peak_3hz


def test_no_quantisation_check_when_the_encoders_already_sit_on_the_motors():
    s = circle_setup.setup(InverseConfig(quick=True, encoder_gear_ratio=50.0))
    assert s.encoder_gear_ratio == 50.0
    assert inverse.quantisation_free_peaks(s, {}, 3.0) == {}
    s = circle_setup.setup(InverseConfig(quick=True, encoder_gear_ratio=[50, 50, 50]))
    assert inverse.quantisation_free_peaks(s, {}, 3.0) == {}
    assert inverse._ratio_text([50.0, 50.0]) == "50:1"
    assert inverse._ratio_text([50.0, 100.0]) == "(50, 100):1"
    for bad in (0.0, [50.0, -1.0, 50.0], [[50.0]], []):
        with pytest.raises(FlexarmError, match="encoder_gear_ratio"):
            InverseConfig(quick=True, encoder_gear_ratio=bad)


def test_cylindrical_frame_round_trip_and_azimuth():
    """The deviation model's frame: arc = ARC_RADIUS * theta_1 of the rigid arm, reach, z."""
    from flexarm.trajectory import forward_kinematics

    q = np.array([[1.2, 0.4, 0.9], [1.9, 0.1, 1.3], [np.pi / 2, -0.2, 0.6]])
    p = forward_kinematics(q)
    c = to_frame(p)
    assert c[:, 0] == pytest.approx(ARC_RADIUS * q[:, 0], abs=1e-12)
    assert c[:, 1] == pytest.approx(np.hypot(p[:, 0], p[:, 1]), abs=1e-12)
    assert from_frame(c) == pytest.approx(p, abs=1e-12)
    assert to_frame(p, "cartesian") == pytest.approx(p)
    assert from_frame(p, "cartesian") == pytest.approx(p)
    # one point, and a path crossing phi = pi stays continuous (unwrapped)
    assert to_frame(p[0]) == pytest.approx(c[0])
    phi = np.linspace(3.0, 3.3, 7)
    ring = np.stack([np.cos(phi), np.sin(phi), np.zeros(7)], axis=1)
    assert np.all(np.diff(to_frame(ring)[:, 0]) > 0)
    for bad in (to_frame, from_frame):
        with pytest.raises(FlexarmError, match="frame"):
            bad(p, "polar")
    with pytest.raises(FlexarmError, match="shape"):
        to_frame(np.zeros((2, 2, 3)))
    # the azimuth branch is fixed, not taken from the first point of each call
    assert to_frame(p[:1])[0, 0] == pytest.approx(to_frame(p)[0, 0])
    behind = to_frame([[-1.0, -0.1, 0.0], [-1.0, 0.1, 0.0]])[:, 0] / ARC_RADIUS
    assert behind == pytest.approx([np.pi + 0.0997, np.pi - 0.0997], abs=1e-4)
    # another scale and branch: the arc scales, the round trip holds
    c2 = to_frame(p, arc_radius=1.0, azimuth_ref=0.0)
    assert c2[:, 0] == pytest.approx(q[:, 0], abs=1e-12)
    assert from_frame(c2, arc_radius=1.0) == pytest.approx(p, abs=1e-12)
    with pytest.raises(FlexarmError, match="frame"):
        inverse.run(InverseConfig(quick=True, frame="polar"))


def test_the_circle_starts_with_the_papers_rate_step(result):
    """The inverse's circle starts as the paper's (and experiments 1 and 2): the angular
    rate steps to 1.25 rad/s, full excitation of the modes (1 for a step); a ramp-in would
    shape it away, the more the longer it is."""
    def excitation(T, f):
        return CircleTrajectory(ramp_time=T).start_excitation(f)

    m = result[0].metrics
    assert m["ramp_time"] == 0.0 and InverseConfig().ramp_time == 0.0
    assert m["ramp_step_excitation_3hz"] == excitation(0.0, 3.0) == 1.0
    assert np.shape(excitation(0.1, 3.0)) == ()
    assert excitation(0.1, [[2.0, 3.0]]).shape == (1, 2)
    x = [excitation(T, 3.0) for T in (0.05, 0.1, 0.2, 0.3)]
    assert np.all(np.diff(x) < 0) and x[0] < 1.0
    # far below 1/T the ramp is a step
    assert excitation(0.1, 0.01) == pytest.approx(1.0, abs=1e-4)
