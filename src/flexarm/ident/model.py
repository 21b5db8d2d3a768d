"""The identified model: :class:`IdentifiedModel`, its conversions and its NPZ file format."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg

from flexarm.errors import FlexarmError
from flexarm.io import READ_ERRORS

# python-control (and flexarm.lti, which imports it, matplotlib and scipy.signal) are
# imported where they are used: import time is most of a short `flexarm identify`
if TYPE_CHECKING:
    import control


@dataclass(frozen=True)
class IdentifiedModel:
    """A discrete-time innovations model identified from data.

    .. math::
        x_{k+1} = A x_k + B u_k + K e_k, \\qquad y_k = C x_k + D u_k + e_k,

    with ``e`` white with covariance ``noise_cov``. Inputs and outputs are deviations from the
    operating point ``u_offset`` / ``y_offset`` of the data it was identified from.

    Attributes
    ----------
    A (n, n), B (n, m), C (p, n), D (p, m), K (n, p) : arrays
    dt : float, sampling interval [s]
    singular_values : (i p,) array, the weighted singular values used to pick the order
    method : "moesp", "n4sid", "cva", "pbsid", "arx" (``+pem`` when refined)
    order : int, n
    horizon : int, number of block rows i of the Hankel matrices
    noise_cov : (p, p) array, innovation covariance
    input_condition : float, condition number of the input block Hankel matrix (excitation
        diagnostic: ~1 for white inputs, large for band-limited ones)
    input_delay : (m,) int array, delay nk_j [samples] of input j in front of the model:
        the state-space part is driven by ``u_j(k - nk_j)`` (MATLAB's ``InputDelay``)
    stabilised : bool, True when poles on or outside the unit circle were moved inside
        (:mod:`flexarm.ident.stability`)
    raw_spectral_radius : float, max |pole| of the estimate before stabilisation
    order_scan : tuple of dicts ``{"order", "fit_percent", "aic", "poles"}`` (and
        ``"fit_folds"``, the per-fold fits of the cross-validation) when the order was
        chosen by :func:`flexarm.ident.identify` (empty otherwise)
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    K: np.ndarray
    dt: float
    singular_values: np.ndarray
    method: str
    order: int
    horizon: int = 0
    noise_cov: np.ndarray = field(default=None)  # type: ignore[assignment]
    input_condition: float = float("nan")
    input_names: tuple[str, ...] = ()
    output_names: tuple[str, ...] = ()
    u_offset: np.ndarray = field(default=None)  # type: ignore[assignment]
    y_offset: np.ndarray = field(default=None)  # type: ignore[assignment]
    input_delay: np.ndarray = field(default=None)  # type: ignore[assignment]
    stabilised: bool = False
    raw_spectral_radius: float = float("nan")
    order_scan: tuple = ()

    def __post_init__(self) -> None:
        p, m = np.shape(self.D)
        if self.input_delay is None:
            object.__setattr__(self, "input_delay", np.zeros(m, dtype=int))
        else:
            object.__setattr__(self, "input_delay",
                               np.asarray(self.input_delay, dtype=int).reshape(m))
        if self.noise_cov is None:
            object.__setattr__(self, "noise_cov", np.zeros((p, p)))
        if self.u_offset is None:
            object.__setattr__(self, "u_offset", np.zeros(m))
        if self.y_offset is None:
            object.__setattr__(self, "y_offset", np.zeros(p))

    @property
    def n_inputs(self) -> int:
        return int(self.B.shape[1])

    @property
    def n_outputs(self) -> int:
        return int(self.C.shape[0])

    @property
    def poles(self) -> np.ndarray:
        """Discrete poles, eigenvalues of A, sorted by frequency |angle| (conjugates
        together, negative imaginary part first), then modulus."""
        ev = np.linalg.eigvals(self.A)
        return ev[np.lexsort((np.abs(ev), np.round(np.angle(ev), 12),
                              np.round(np.abs(np.angle(ev)), 12)))]

    def to_statespace(self, delays: bool = True) -> control.StateSpace:
        """The deterministic part as a discrete ``control.StateSpace`` with dt.

        Input delays (``input_delay``) become ``sum(nk)`` extra shift-register states
        (poles at z = 0) unless ``delays=False``, which returns the delay-free (A, B, C, D).
        """
        import control

        if not delays or not np.any(self.input_delay):
            return control.ss(self.A, self.B, self.C, self.D, self.dt)
        return control.ss(*_absorb_delays(self.A, self.B, self.C, self.D, self.input_delay),
                          self.dt)

    def to_control(self, noise: bool = False) -> control.StateSpace:
        """python-control ``StateSpace`` (delays absorbed); ``noise=True`` appends the
        innovation inputs: ``[u; e] -> y`` with ``[B K]`` and ``[D I]``."""
        import control

        if not noise:
            return self.to_statespace()
        A, B, C, D = _absorb_delays(self.A, self.B, self.C, self.D, self.input_delay)
        nd = A.shape[0] - self.order
        K = np.vstack([self.K, np.zeros((nd, self.n_outputs))])
        return control.ss(A, np.hstack([B, K]), C, np.hstack([D, np.eye(self.n_outputs)]),
                          self.dt)

    def predictor(self) -> control.StateSpace:
        """The one-step-ahead predictor from [u; y] to y-hat (Kalman filter in predictor form).

        x_{k+1} = (A - K C) x_k + (B - K D) u_k + K y_k,   yhat_k = C x_k + D u_k.
        """
        import control

        A = self.A - self.K @ self.C
        B = np.hstack([self.B - self.K @ self.D, self.K])
        D = np.hstack([self.D, np.zeros((self.n_outputs, self.n_outputs))])
        return control.ss(A, B, self.C, D, self.dt)

    def to_continuous(self) -> control.StateSpace:
        """The zero-order-hold equivalent continuous-time model (inverse of ZOH sampling).

        Solves ``expm([[Ac, Bc], [0, 0]] dt) = [[A, B], [0, I]]`` with the principal matrix
        logarithm (:func:`scipy.linalg.logm`); ``Cc = C``, ``Dc = D``.

        Raises
        ------
        FlexarmError
            If A has an eigenvalue at or near 0 (singular A) or on the negative real axis:
            such a discrete pole has no real continuous-time ZOH equivalent.
        """
        if np.any(self.input_delay):
            raise FlexarmError("the model has input delays: convert to_statespace(delays="
                               "False) and add the dead time input_delay * dt [s]")
        return d2c(self.to_statespace(), fallback=False)

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the model as NPZ (read back with :func:`load_identified_model`)."""
        return save_model(path, self)


def _absorb_delays(A, B, C, D, delay):
    """State-space of the model with input j delayed by ``delay[j]`` shift-register states."""
    n, m = B.shape
    p = C.shape[0]
    nd = int(np.sum(delay))
    Aa = np.zeros((n + nd, n + nd))
    Aa[:n, :n] = A
    Ba = np.zeros((n + nd, m))
    Ca = np.hstack([C, np.zeros((p, nd))])
    Da = D.copy()
    k = n
    for j, d in enumerate(delay):
        if d == 0:
            Ba[:n, j] = B[:, j]
            continue
        Ba[k, j] = 1.0  # first register takes u_j(k)
        for r in range(d - 1):
            Aa[k + r + 1, k + r] = 1.0
        last = k + d - 1
        Aa[:n, last] = B[:, j]  # the plant sees u_j(k - d)
        Ca[:, last] = D[:, j]
        Da[:, j] = 0.0
        k += d
    return Aa, Ba, Ca, Da


def d2c_tustin(sys: control.StateSpace) -> control.StateSpace:
    """Continuous-time Tustin (bilinear) equivalent of a discrete ``StateSpace``.

    With ``z = (1 + s T/2) / (1 - s T/2)`` and ``W = (I + A)^{-1}``:
    ``Ac = (2/T) W (A - I)``, ``Bc = sqrt(4/T) W B``, ``Cc = sqrt(4/T) C W``,
    ``Dc = D - C W B`` (same transfer function, frequency warped by the bilinear map).
    Defined unless A has a pole at z = -1.
    """
    import control

    from flexarm.lti.statespace import abcd

    T = float(sys.dt)
    A, B, C, D, _ = abcd(sys)
    n = A.shape[0]
    I = np.eye(n)
    if np.min(np.abs(np.linalg.eigvals(A) + 1.0), initial=np.inf) < 1e-10:
        raise FlexarmError("cannot convert to continuous time: a pole at z = -1 has no "
                           "Tustin equivalent")
    W = np.linalg.inv(I + A)
    g = np.sqrt(4.0 / T)
    return control.ss((2.0 / T) * W @ (A - I), g * W @ B, g * C @ W, D - C @ W @ B)


def d2c(sys: control.StateSpace, method: str = "zoh", fallback: bool = True):
    """Continuous-time equivalent of a discrete ``control.StateSpace``.

    ``method="zoh"`` (default) inverts zero-order-hold sampling (see
    :meth:`IdentifiedModel.to_continuous`); where ZOH has no real logarithm (a pole at
    z = 0 or on the negative real axis) and ``fallback`` is True, the Tustin equivalent
    (:func:`d2c_tustin`) is returned instead and ``sys.d2c_method`` says which. ``"tustin"``
    asks for the bilinear map directly.
    """
    if method not in ("zoh", "tustin"):
        raise FlexarmError(f"d2c method must be 'zoh' or 'tustin', got {method!r}")
    if not sys.dt:
        raise FlexarmError("d2c needs a discrete-time system (dt > 0)")
    if method == "tustin":
        out = d2c_tustin(sys)
        out.d2c_method = "tustin"
        return out
    try:
        out = _d2c_zoh(sys)
        out.d2c_method = "zoh"
        return out
    except FlexarmError:
        if not fallback:
            raise
        out = d2c_tustin(sys)
        out.d2c_method = "tustin"
        return out


def _d2c_zoh(sys: control.StateSpace) -> control.StateSpace:
    import control

    from flexarm.lti.statespace import abcd

    A, B, C, D, dt = abcd(sys)
    if not dt:
        raise FlexarmError("d2c needs a discrete-time system (dt > 0)")
    n, m = B.shape
    ev = np.linalg.eigvals(A)
    tol = 1e-8 * max(1.0, float(np.max(np.abs(ev), initial=0.0)))
    if np.any(np.abs(ev) < tol):
        raise FlexarmError("cannot convert to continuous time: A is singular (a pole at z = 0)")
    neg = ev[(np.abs(ev.imag) <= 1e-9 * np.abs(ev)) & (ev.real < 0)]
    if neg.size:
        raise FlexarmError(
            "cannot convert to continuous time: pole(s) on the negative real axis "
            f"({', '.join(f'{z.real:.4g}' for z in neg)}) have no real ZOH equivalent"
        )
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:], M[n:, n:] = A, B, np.eye(m)
    L = scipy.linalg.logm(M)
    if np.iscomplexobj(L):
        if np.max(np.abs(L.imag)) > 1e-8 * max(1.0, np.max(np.abs(L.real))):
            raise FlexarmError("cannot convert to continuous time: the matrix logarithm is "
                               "not real (poles on the negative real axis)")
        L = L.real
    L = L / dt
    return control.ss(L[:n, :n], L[:n, n:], C, D)


def save_model(path: str | os.PathLike[str], model: IdentifiedModel) -> Path:
    """Write ``model`` to an NPZ file atomically."""
    from flexarm.io import atomic_path

    with atomic_path(path) as tmp:
        np.savez(
            tmp, A=model.A, B=model.B, C=model.C, D=model.D, K=model.K, dt=model.dt,
            singular_values=model.singular_values, method=np.array(model.method),
            order=model.order, horizon=model.horizon, noise_cov=model.noise_cov,
            input_condition=model.input_condition,
            input_names=np.array(model.input_names, dtype=str),
            output_names=np.array(model.output_names, dtype=str),
            u_offset=model.u_offset, y_offset=model.y_offset, input_delay=model.input_delay,
            stabilised=model.stabilised, raw_spectral_radius=model.raw_spectral_radius,
        )
    return Path(path)


def export_mat(path: str | os.PathLike[str], model: IdentifiedModel) -> Path:
    """Write ``A B C D K Ts`` (and ``InputDelay``, ``NoiseVariance``, ``InputName``,
    ``OutputName``) to a MATLAB ``.mat`` file (``scipy.io.savemat``), atomically; in MATLAB
    ``s = load(f); sys = idss(s.A, s.B, s.C, s.D, s.K, zeros(size(s.A, 1), 1), s.Ts)``."""
    import scipy.io

    from flexarm.io import atomic_path

    with atomic_path(path) as tmp:
        scipy.io.savemat(tmp, {
            "A": model.A, "B": model.B, "C": model.C, "D": model.D, "K": model.K,
            "Ts": float(model.dt), "InputDelay": model.input_delay.astype(float),
            "NoiseVariance": model.noise_cov,
            "InputName": np.array(model.input_names, dtype=object),
            "OutputName": np.array(model.output_names, dtype=object),
        })
    return Path(path)


def load_identified_model(path: str | os.PathLike[str]) -> IdentifiedModel:
    """Read an identified model written by :func:`save_model` (``flexarm identify --save``)."""
    p = Path(path)
    if not p.is_file():
        raise FlexarmError(f"model file not found: {p}")
    try:
        with np.load(p, allow_pickle=False) as z:
            return IdentifiedModel(
                A=z["A"], B=z["B"], C=z["C"], D=z["D"], K=z["K"], dt=float(z["dt"]),
                singular_values=z["singular_values"], method=str(z["method"]),
                order=int(z["order"]), horizon=int(z["horizon"]), noise_cov=z["noise_cov"],
                input_condition=float(z["input_condition"]) if "input_condition" in z.files
                else float("nan"),
                input_names=tuple(str(s) for s in z["input_names"]),
                output_names=tuple(str(s) for s in z["output_names"]),
                u_offset=z["u_offset"], y_offset=z["y_offset"],
                input_delay=z["input_delay"] if "input_delay" in z.files else None,
                stabilised=bool(z["stabilised"]) if "stabilised" in z.files else False,
                raw_spectral_radius=float(z["raw_spectral_radius"])
                if "raw_spectral_radius" in z.files else float("nan"),
            )
    except READ_ERRORS as exc:
        raise FlexarmError(f"{p} is not a flexarm model file: {exc}") from None
