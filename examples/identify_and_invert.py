"""Identify a MIMO model from data and build its filtered inverse (paper, section 5).

The data here come from a known random system so the script is self-contained; use
``flexarm.ident.load_csv`` for your own records.

Run: python examples/identify_and_invert.py
"""

import control
import numpy as np

from flexarm.ident import identify, make_iodata
from flexarm.ident.validation import compare
from flexarm.inversion import filtered_inverse


def main(seed: int = 0) -> None:
    rng = np.random.default_rng(seed)
    dt = 0.01
    # two lightly coupled second-order channels (1.0 Hz and 1.5 Hz), sampled at 100 Hz
    A = np.array([[0, 1, 0, 0], [-40, -4, 2, 0], [0, 0, 0, 1], [3, 0, -90, -6.0]])
    B = np.array([[0, 0], [40, 0], [0, 0], [0, 90.0]])
    C = np.array([[1, 0, 0, 0], [0, 0, 1, 0.0]])
    true = control.c2d(control.ss(A, B, C, 0), dt)
    u = rng.standard_normal((4000, 2))
    y = control.forced_response(true, U=u.T).outputs.T
    y += 0.01 * np.std(y, axis=0) * rng.standard_normal(y.shape)
    est, val = make_iodata(u, y, dt=dt).split(0.7)
    model = identify(est, order=4, method="cva", include_d=False, horizon=20)
    print("poles:", np.round(model.poles, 4))
    print("validation fit [%]:", np.round(compare(model, val).fit_percent, 2))
    # The sampled model has relative degree 1 with very fast zeros where the true plant has
    # relative degree 2: a second-order filter keeps the inverse's gain bounded.
    inv = filtered_inverse(model.to_continuous(), cutoff_hz=20.0, order=2)
    t = np.arange(0.0, 5.0, 1e-3)
    r = np.column_stack([np.sin(2 * np.pi * 0.5 * t), 0.5 * np.sin(2 * np.pi * 0.3 * t)])
    u_ff = inv.simulate(t, r)
    y_ff = control.forced_response(control.ss(A, B, C, 0), T=t, U=u_ff.T).outputs.T
    err = np.max(np.abs(y_ff - r)[t > 1.0], axis=0)
    print("true plant driven by the filtered inverse: max |y - r| after 1 s =", np.round(err, 4))


if __name__ == "__main__":
    main()
