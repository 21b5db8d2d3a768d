"""Newton-type frequency-domain inversion of the nonlinear multi-link arm
(flexarm.inversion.frequency_newton) against the frozen-inertia iteration and the model."""

import numpy as np
import pytest

from flexarm.dynamics import ForearmArm, load_model
from flexarm.errors import FlexarmError
from flexarm.experiments.lecture_multilink import lecture_arm
from flexarm.experiments.lecture_two_link import lecture_motions
from flexarm.inversion import multilink_frequency_inversion
from flexarm.inversion.frequency_multilink import model_terms
from flexarm.inversion.frequency_newton import multilink_newton_inversion


def _eom_residual_public(model, it):
    """max |M q'' + c + g + [0; D delta' + K delta] - [tau; 0]| from the model's public
    methods (independent of the inversion's fast path)."""
    N = model.n_joints
    worst = 0.0
    for k in range(it.t.size):
        q, qd, qdd = it.q[:, k], it.qd[:, k], it.qdd[:, k]
        lhs = (model.mass_matrix(q) @ qdd + model.bias_forces(q, qd)
               + model.gravity_forces(q))
        lhs[N:] += model.stiffness @ q[N:] + model.damping @ qd[N:]
        lhs[:N] -= it.tau[:, k]
        worst = max(worst, float(np.max(np.abs(lhs))))
    return worst


def test_model_terms_match_the_public_methods():
    rng = np.random.default_rng(4)
    for model in (load_model("planar-2link"), load_model("gifu-3dof"), ForearmArm()):
        terms = model_terms(model, model.create_data())
        for _ in range(3):
            q = rng.normal(size=model.nq) * 0.5
            qd = rng.normal(size=model.nq)
            M, h = terms(q, qd)
            assert np.allclose(M, model.mass_matrix(q), rtol=1e-13, atol=1e-14)
            assert np.allclose(h, model.bias_forces(q, qd) + model.gravity_forces(q),
                               rtol=1e-12, atol=1e-13)


def test_newton_on_the_forearm_arm_agrees_with_the_frozen_iteration():
    arm = ForearmArm()
    ev = lecture_motions(1.5)["bang_bang"]
    newton = multilink_newton_inversion(arm, arm.tip_angle_matrix, *ev, (0.0, 1.5),
                                        n_samples=256, tol=1e-11)
    frozen = multilink_frequency_inversion(arm, arm.tip_angle_matrix, *ev, (0.0, 1.5),
                                           n_samples=256, max_iter=30, tol=1e-12)
    assert newton.converged and frozen.converged and newton.method == "newton"
    assert np.max(np.abs(newton.tau - frozen.tau)) < 1e-8 * np.max(np.abs(newton.tau))
    assert _eom_residual_public(arm, newton) < 1e-10 * np.max(np.abs(newton.tau))
    # superlinear: above rounding, each step's residual ratio is smaller than the last
    r = np.asarray(newton.eom_residual)
    r = r[r > 1e-12 * np.max(np.abs(newton.tau))]
    ratios = r[1:] / r[:-1]
    assert len(newton.eom_residual) <= 5 and len(ratios) >= 2 and np.all(np.diff(ratios) < 0)
    # the output really is the desired tip angle
    y = newton.q[:2] + arm.tip_angle_matrix @ newton.q[2:]
    assert np.max(np.abs(y - ev[0](newton.t))) < 1e-12


def test_newton_converges_where_the_frozen_iteration_diverges():
    """40 deg in 2 s on the lecture's two-link arm (two modes per link, zeta = 0.05): the
    inertia varies too much along the motion for the frozen-inertia fixed point."""
    model = lecture_arm("planar-2link-horizontal", damping=0.05)
    C_e = model.tip_angle_matrix
    ev = lecture_motions(2.0, 40 / 90)["bang_bang"]
    frozen = multilink_frequency_inversion(model, C_e, *ev, (0.0, 2.0), period=20.0,
                                           n_samples=256, max_iter=15, tol=1e-9)
    assert not frozen.converged and frozen.eom_residual[-1] > frozen.eom_residual[0]
    newton = multilink_newton_inversion(model, C_e, *ev, (0.0, 2.0), period=20.0,
                                        n_samples=256, tol=1e-9)
    assert newton.converged
    assert _eom_residual_public(model, newton) < 1e-8 * np.max(np.abs(newton.tau))
    y = newton.q[:2] + C_e @ newton.q[2:]
    assert np.max(np.abs(y - ev[0](newton.t))) < 1e-12


def test_newton_rejects_an_odd_sample_count():
    arm = ForearmArm()
    ev = lecture_motions(1.5)["bang_bang"]
    with pytest.raises(FlexarmError, match="n_samples"):
        multilink_newton_inversion(arm, arm.tip_angle_matrix, *ev, (0.0, 1.5), n_samples=255)
