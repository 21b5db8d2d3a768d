"""Prediction-error refinement of a subspace model, and asymptotic pole uncertainty.

``refine_pem`` minimises the weighted simulation error (output-error criterion, MATLAB
``ssest``/``pem`` with ``Focus = "simulation"``)

    V(θ) = Σ_k || W (y_k - ŷ_k(θ)) ||^2,   θ = (A, B, C, D, x_0)  (full parameterisation),

summed over the records of several experiments, each with its own ``x_0`` in θ;
``W = diag(1 / std(y_i))``, with :func:`scipy.optimize.least_squares` (trust-region
reflective, finite-difference Jacobian), started from the subspace model. A trial θ with a
pole on or outside the unit circle gets a large constant residual (the refined model stays
stable). Memory and time grow like N p x dim θ: meant for records up to ~1e5 samples and
small models (the subspace path itself is memory-bounded).

``pole_uncertainty``: asymptotic standard deviations of the output-error (PEM) estimate
(Ljung 1999, sec. 9.3; for an unrefined subspace model they are a lower bound: the
subspace estimate is less efficient):
``cov θ ≈ σ² (J^T J)^{-1}`` from the Jacobian J of the residual at the estimate
(pseudo-inverse: the full parameterisation has n² redundant directions, the similarity
transforms, which leave the poles unchanged), and for each pole λ with right/left
eigenvectors v, w the first-order perturbation ``dλ = w^H dA v / (w^H v)``; frequency
``f = |log λ| / (2 π dt)`` [Hz] and damping by the same delta method.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import scipy.optimize

from flexarm.errors import FlexarmError


def _unpack(th, n, m, p, E=1):
    """(A, B, C, D, x0s): x0s (E, n), one initial state per record."""
    i = 0
    A = th[i:i + n * n].reshape(n, n)
    i += n * n
    B = th[i:i + n * m].reshape(n, m)
    i += n * m
    C = th[i:i + p * n].reshape(p, n)
    i += p * n
    D = th[i:i + p * m].reshape(p, m)
    i += p * m
    return A, B, C, D, th[i:i + E * n].reshape(E, n)


def _records(data) -> list:
    return list(data) if isinstance(data, (list, tuple)) else [data]


def _setup(model, data):
    """(θ0, residual, E): the stacked weighted residual of every record (experiments share
    A, B, C, D and have one initial state each)."""
    from flexarm.ident.validation import _aligned, _delayed_input, _initial_state, initial_samples

    n, m, p = model.order, model.n_inputs, model.n_outputs
    recs = []
    for d in _records(data):
        u, y = _aligned(model, d)
        recs.append((_delayed_input(model, u), y))
    x0s = [_initial_state(model.A, model.B, model.C, model.D, u, y, initial_samples(n))
           for u, y in recs]
    th0 = np.concatenate([model.A.ravel(), model.B.ravel(), model.C.ravel(), model.D.ravel(),
                          *x0s])
    y_all = np.concatenate([y for _, y in recs])
    sd = y_all.std(axis=0)
    w = 1.0 / np.where(sd > 0, sd, 1.0)
    size = y_all.size
    with_d = bool(np.any(model.D != 0))
    E = len(recs)

    def residual(th):
        from flexarm.ident.validation import dsim

        A, B, C, D, xs = _unpack(th, n, m, p, E)
        if not with_d:
            D = np.zeros_like(D)
        if not np.all(np.isfinite(th)) or np.max(np.abs(np.linalg.eigvals(A))) >= 1.0:
            return np.full(size, 1e3)
        return np.concatenate([((dsim(A, B, C, D, u, x) - y) * w).ravel()
                               for (u, y), x in zip(recs, xs)])

    return th0, residual, E


def refine_pem(model, data, max_nfev: int = 40):
    """The model with (A, B, C, D) refined by output-error minimisation (module docstring);
    ``data`` one :class:`IOData` or a list (experiments: one criterion, summed, with an
    initial state per record)."""
    n, m, p = model.order, model.n_inputs, model.n_outputs
    N = sum(d.n_samples for d in _records(data))
    if N * p > 5e6:
        raise FlexarmError(f"--refine pem on {N} samples x {p} outputs would "
                           "need a Jacobian of more than 5e6 rows; refine on a shorter record")
    th0, residual, E = _setup(model, data)
    sol = scipy.optimize.least_squares(residual, th0, method="trf", x_scale="jac",
                                       max_nfev=int(max_nfev))
    if 2 * sol.cost > float(residual(th0) @ residual(th0)):
        return model
    A, B, C, D, _ = _unpack(sol.x, n, m, p, E)
    if not np.any(model.D != 0):
        D = np.zeros_like(D)
    return replace(model, A=A, B=B, C=C, D=D, method=f"{model.method}+pem")


def pole_uncertainty(model, data) -> list[dict]:
    """Per pole: ``{"pole", "std_real", "std_imag", "frequency_hz", "std_frequency_hz",
    "damping", "std_damping"}`` (module docstring); ``data`` one record or a list."""
    from scipy.optimize._numdiff import approx_derivative

    n = model.order
    th0, residual, _ = _setup(model, data)
    r0 = residual(th0)
    J = approx_derivative(residual, th0, method="2-point", f0=r0)
    dof = max(r0.size - th0.size, 1)
    sigma2 = float(r0 @ r0) / dof
    cov = sigma2 * np.linalg.pinv(J.T @ J, rcond=1e-10)
    covA = cov[:n * n, :n * n]
    lam, V = np.linalg.eig(model.A)
    W = np.linalg.inv(V).conj().T  # left eigenvectors, w_k^H v_k = 1
    out = []
    dt = model.dt
    for k, lk in enumerate(lam):
        g = np.outer(W[:, k].conj(), V[:, k]).ravel()  # d lambda / d vec(A)
        gr, gi = g.real, g.imag
        var_r, var_i = gr @ covA @ gr, gi @ covA @ gi
        cov_ri = gr @ covA @ gi
        s = np.log(complex(lk)) / dt
        ws = abs(s)
        # ds/dλ = 1 / (λ dt); |s| and ζ = -Re s / |s| by the chain rule on (Re λ, Im λ)
        ds = 1.0 / (lk * dt)
        J_s = np.array([[ds.real, -ds.imag], [ds.imag, ds.real]])  # d(Re s, Im s)/d(Re, Im λ)
        Cl = np.array([[var_r, cov_ri], [cov_ri, var_i]])
        Cs = J_s @ Cl @ J_s.T
        gw = np.array([s.real, s.imag]) / max(ws, 1e-300)
        var_w = gw @ Cs @ gw
        gz = np.array([-1.0 / ws + s.real ** 2 / ws ** 3, s.real * s.imag / ws ** 3]) \
            if ws > 0 else np.zeros(2)
        out.append({"pole": [float(lk.real), float(lk.imag)],
                    "std_real": float(np.sqrt(max(var_r, 0))),
                    "std_imag": float(np.sqrt(max(var_i, 0))),
                    "frequency_hz": float(ws / (2 * np.pi)),
                    "std_frequency_hz": float(np.sqrt(max(var_w, 0)) / (2 * np.pi)),
                    "damping": float(-s.real / ws) if ws > 0 else 1.0,
                    "std_damping": float(np.sqrt(max(gz @ Cs @ gz, 0)))})
    return out
