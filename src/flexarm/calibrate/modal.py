"""The model side of a calibration: the modes and sag of the linearised arm in a condition.

Three loops (``loop`` of a condition):

- ``free``: torque-free joints (:func:`flexarm.dynamics.modal_analysis` with
  ``joints="free"``), e.g. a link on a free hub;
- ``held``: the joints held at the pose by their servos, what ``flexarm modes`` reports
  (``joints="held"``);
- ``operated``: the linearised arm with its actuators (:func:`flexarm.dynamics.linearize`:
  velocity commands through the servo amplifiers, or torques) under the joint P loop
  ``u = Kp (theta_ref - theta)``. Continuous time by default, ``A_cl = A - B Kp C_theta``;
  with ``sample_period`` T the loop is sampled: the plant is discretised with a zero-order
  hold (``Phi = e^{AT}``, ``Gamma = int_0^T e^{As} ds B``), ``x_{k+1} = (Phi - Gamma Kp
  C_theta) x_k``, and each eigenvalue z is mapped back by ``s = ln(z) / T`` (principal
  branch: a mode above the Nyquist frequency 1/(2T) appears at its alias, as in a record
  sampled by the loop; eigenvalues on the negative real axis have no continuous-time
  counterpart and are not modes).

A mode is an eigenvalue pair with damping ratio below ``max_damping`` (1: every oscillatory
pair) and frequency inside ``band_hz``; they are numbered by frequency, 0-based.
Mode shapes are the outputs' response ``C v`` to the mode's state vector ``v``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from flexarm.calibrate.targets import ResolvedCondition


@dataclass(frozen=True)
class ModelModes:
    """Modes of the model in one condition, ascending in frequency (after the band and
    damping filters).

    Attributes
    ----------
    frequencies_hz : (m,) |lambda| / 2 pi [Hz]
    damping : (m,) -Re lambda / |lambda| [-]
    shapes : (n_out, m) complex, or None when the condition has no shape outputs
    static_tip_deflection_m : float or None (computed only when the condition asks for it)
    """

    frequencies_hz: np.ndarray
    damping: np.ndarray
    shapes: np.ndarray | None
    static_tip_deflection_m: float | None


def _filter(f: np.ndarray, zeta: np.ndarray, vecs: np.ndarray | None,
            cond: ResolvedCondition):
    """Keep the modes (one entry per mode) with zeta below ``max_damping`` (and below 1:
    overdamped and real eigenvalues are not modes) inside the band, sorted by frequency."""
    lo, hi = cond.band_hz
    keep = (f >= lo) & (f <= hi) & (zeta < min(cond.max_damping, 1.0 - 1e-12))
    idx = np.flatnonzero(keep)
    idx = idx[np.argsort(f[idx], kind="stable")]
    shapes = None if vecs is None else vecs[:, idx]
    return f[idx], zeta[idx], shapes


def _pairs(lam: np.ndarray, vecs: np.ndarray | None):
    """Frequencies [Hz], damping ratios and vectors of the upper-half-plane eigenvalues."""
    up = np.flatnonzero(lam.imag > 1e-9 * np.maximum(np.abs(lam), 1.0))
    w = np.abs(lam[up])
    return w / (2 * np.pi), -lam[up].real / w, None if vecs is None else vecs[:, up]


def _output_rows(model, cond: ResolvedCondition) -> np.ndarray:
    """Rows (n_out, nq) mapping public coordinates q to the shape outputs at the pose."""
    lin = model.linearize(cond.pose, outputs=cond.shape_outputs)
    return np.asarray(lin.C, float)[:, : model.nq]


def _modal(model, cond: ResolvedCondition):
    from flexarm.dynamics import modal_analysis

    res = modal_analysis(model, cond.pose, joints=cond.loop)
    vecs = None
    if cond.shape_outputs:
        vecs = (_output_rows(model, cond) @ np.asarray(res.shapes, float)).astype(complex)
    return _filter(np.asarray(res.frequencies_hz, float), np.asarray(res.damping, float),
                   vecs, cond)


def _zoh(A: np.ndarray, B: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretisation (Phi, Gamma) by the block exponential."""
    n, m = B.shape
    E = scipy.linalg.expm(np.block([[A, B], [np.zeros((m, n + m))]]) * T)
    return E[:n, :n], E[:n, n:]


def _operated(model, cond: ResolvedCondition):
    N = model.n_joints
    lin = model.linearize(cond.pose, outputs=("joints", *cond.shape_outputs))
    A, B, C = (np.asarray(x, float) for x in (lin.A, lin.B, lin.C))
    K = np.diag(cond.kp) @ C[:N]
    want_vecs = bool(cond.shape_outputs)
    if cond.sample_period is None:
        Acl = A - B @ K
        lam, V = np.linalg.eig(Acl) if want_vecs else (np.linalg.eigvals(Acl), None)
    else:
        T = cond.sample_period
        Phi, Gam = _zoh(A, B, T)
        z, V = np.linalg.eig(Phi - Gam @ K) if want_vecs else (
            np.linalg.eigvals(Phi - Gam @ K), None)
        z = z.astype(complex)
        # z on the negative real axis (at Nyquist) or at 0 has no unique continuous-time
        # counterpart: not a mode
        ok = (np.abs(z) > 0) & (np.abs(np.angle(z)) < np.pi - 1e-9)
        lam = np.zeros(z.shape, complex)
        lam[ok] = np.log(z[ok]) / T
    f, zeta, vecs = _pairs(lam, C[N:] @ V if want_vecs else None)
    return _filter(f, zeta, vecs, cond)


def condition_modes(model, cond: ResolvedCondition) -> ModelModes:
    """The model's modes (and static tip sag, when asked for) in condition ``cond``.

    ``model`` is an :class:`flexarm.dynamics.ArmModel`; see the module docstring for the
    three loops. The static sag is :func:`flexarm.dynamics.static_tip_deflection` (joints at
    the pose, links deflected by gravity).
    """
    from flexarm.dynamics import static_tip_deflection

    if cond.loop == "operated":
        f, z, shapes = _operated(model, cond)
    else:
        f, z, shapes = _modal(model, cond)
    sag = float(static_tip_deflection(model, cond.pose)) if cond.needs_static else None
    return ModelModes(f, z, shapes, sag)
